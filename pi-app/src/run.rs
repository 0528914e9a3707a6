//! `laserline run`: live capture in, a JSON line per frame and GPIO out.
//!
//! The loop ([`run_loop`]) is written against [`FrameSource`] and the
//! kernel's [`Steer`]/[`LaserSwitch`] traits, so the watchdog, the strobe
//! pairing and every fault path are tested with a fake source and mock
//! pins. Safety rules:
//!
//! * no frame within two frame periods → `stop` and a `watchdog` line;
//! * a bad frame (flagged by the driver, short, undecodable), overflow or
//!   no line → `stop` for that frame;
//! * a lost device → `stop`, laser off, a `device_lost` line, then retries
//!   with backoff until it is back (`device_back`);
//! * any other capture error, a GPIO fault, SIGINT or SIGTERM → `stop`,
//!   laser off, a final line, exit.

use crate::annotate;
use crate::capture::{
    self, CaptureError, FrameSource, Geometry, Next, Request, StdinSource, V4lSource, Wire,
};
use crate::gpio::{self, PinArgs};
use crate::options::DetectArgs;
use crate::pipeline::{Ambient, FrameRef, Pipeline};
use crate::report::{EventLine, FrameLine};
use crate::strobe::{Step, Strobe};
use anyhow::{anyhow, bail, Result};
use clap::Args;
use laserline_kernel::decide::Decision;
use laserline_kernel::drive::{LaserSwitch, Outputs, Steer};
use laserline_kernel::PixelFormat;
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub detect: DetectArgs,
    #[command(flatten)]
    pub pins: PinArgs,
    /// V4L2 capture device.
    #[arg(long, default_value = "/dev/video0")]
    pub device: PathBuf,
    /// Read raw frames from standard input instead (needs --size and
    /// --format: grey, rgb3, bgr3, yuyv or uyvy).
    #[arg(long)]
    pub stdin: bool,
    /// Frame size `WxH` to ask the driver for.
    #[arg(long)]
    pub size: Option<String>,
    /// Frame rate to ask the driver for.
    #[arg(long, default_value_t = 30)]
    pub fps: u32,
    /// Pixel format: yuyv, uyvy, rgb3, bgr3, grey or mjpg.
    #[arg(long)]
    pub format: Option<String>,
    /// Exposure to set (the driver's units, see `laserline devices`).
    #[arg(long, allow_negative_numbers = true)]
    pub exposure: Option<i64>,
    /// Leave automatic exposure, gain and white balance on.
    #[arg(long)]
    pub auto_exposure: bool,
    /// List the devices, their formats and sizes, and exit.
    #[arg(long)]
    pub list: bool,
    /// Stop after this many frames.
    #[arg(long)]
    pub frames: Option<u64>,
    /// Strobe the laser on alternate frames and score each lit frame minus
    /// the dark one before it (needs --laser-pin).
    #[arg(long)]
    pub strobe: bool,
    /// Write an annotated PNG every --every frames into this folder.
    #[arg(long, value_name = "DIR")]
    pub annotate: Option<PathBuf>,
    /// With --annotate: one picture every N frames.
    #[arg(long, default_value_t = 30)]
    pub every: u64,
    /// Watchdog limit in milliseconds (default: two frame periods).
    #[arg(long)]
    pub watchdog_ms: Option<u64>,
    /// Driver buffers for mmap streaming.
    #[arg(long, default_value_t = 4)]
    pub buffers: u32,
    /// TOML file whose keys mirror these flags (flags given here win).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

/// How the loop behaves, from the options and the source's geometry.
#[derive(Clone, Debug)]
pub struct LoopOpts {
    pub frames: Option<u64>,
    pub strobe: bool,
    pub annotate: Option<(PathBuf, u64)>,
    /// No frame for this long → stop.
    pub watchdog: Duration,
    /// The first frame after (re)starting may take this long.
    pub first_frame: Duration,
    pub backoff_min: Duration,
    pub backoff_max: Duration,
}

/// A signal number set by the handlers (0 = none).
pub type StopFlag = Arc<AtomicUsize>;

/// How the loop ended.
#[derive(Debug, PartialEq, Eq)]
pub enum End {
    /// `--frames` reached, end of input, or a signal: exit 0.
    Clean,
    /// A fault: exit 1.
    Fault,
}

fn signal_name(n: usize) -> &'static str {
    match n as i32 {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        _ => "signal",
    }
}

fn emit<T: Serialize>(out: &mut dyn Write, v: &T) -> std::io::Result<()> {
    let mut buf = serde_json::to_vec(v).map_err(std::io::Error::other)?;
    buf.push(b'\n');
    out.write_all(&buf)?;
    out.flush()
}

fn event(
    fault: Option<&'static str>,
    event: Option<&'static str>,
    detail: String,
    frames: u64,
) -> EventLine {
    EventLine {
        decision: "stop",
        fault,
        event,
        detail,
        frames,
    }
}

/// A frame line for a frame that was not scored (bad frame).
fn bad_line(name: String, seq: u32, t_ms: f64, detail: String) -> FrameLine {
    FrameLine {
        frame: name,
        seq: Some(seq),
        t_ms: Some(t_ms),
        decision: Decision::Stop.as_str(),
        reason: "bad_frame",
        corridor_blocked: true,
        fault: Some(detail),
        ..FrameLine::default()
    }
}

struct State {
    frames: u64,
    scored: u64,
    since_start: u64,
    last_frame: Instant,
    tripped: bool,
    strobe: Strobe,
    dark: Vec<u8>,
    decoded: Vec<u8>,
}

/// Runs until `--frames`, the end of the input, a signal or a fault. Every
/// way out leaves the outputs stopped with the laser off.
pub fn run_loop<S: Steer, L: LaserSwitch>(
    src: &mut dyn FrameSource,
    outputs: &mut Outputs<S, L>,
    pipe: &mut Pipeline,
    o: &LoopOpts,
    stop: &AtomicUsize,
    out: &mut dyn Write,
) -> Result<End> {
    let mut st = State {
        frames: 0,
        scored: 0,
        since_start: 0,
        last_frame: Instant::now(),
        tripped: false,
        strobe: Strobe::default(),
        dark: Vec::new(),
        decoded: Vec::new(),
    };
    let end = run_inner(src, outputs, pipe, o, stop, out, &mut st);
    // Whatever happened: stop and laser off.
    let safe = outputs.safe();
    let end = end?;
    if let Err(e) = safe {
        let _ = emit(
            out,
            &event(Some("gpio"), None, format!("GPIO: {e}"), st.frames),
        );
        return Ok(End::Fault);
    }
    Ok(end)
}

fn run_inner<S: Steer, L: LaserSwitch>(
    src: &mut dyn FrameSource,
    outputs: &mut Outputs<S, L>,
    pipe: &mut Pipeline,
    o: &LoopOpts,
    stop: &AtomicUsize,
    out: &mut dyn Write,
    st: &mut State,
) -> Result<End> {
    let name = src.name();
    // Fault lines are best effort: a consumer that has gone away must not
    // keep the outputs from going safe.
    macro_rules! fatal {
        ($fault:expr, $detail:expr) => {{
            let _ = outputs.safe();
            let _ = emit(out, &event(Some($fault), None, $detail, st.frames));
            return Ok(End::Fault);
        }};
    }
    macro_rules! line {
        ($v:expr) => {
            if let Err(e) = emit(out, $v) {
                fatal!("output", format!("stdout: {e}"));
            }
        };
    }
    if let Err(e) = outputs.laser.set_laser(!o.strobe || st.strobe.laser_for(0)) {
        fatal!("gpio", format!("GPIO: {e}"));
    }
    loop {
        let sig = stop.load(Ordering::SeqCst);
        if sig != 0 {
            let _ = outputs.safe();
            line!(&event(
                None,
                Some("shutdown"),
                signal_name(sig).to_string(),
                st.frames
            ));
            return Ok(End::Clean);
        }
        let limit = if st.since_start == 0 {
            o.first_frame.max(o.watchdog)
        } else {
            o.watchdog
        };
        let elapsed = st.last_frame.elapsed();
        let wait = limit
            .saturating_sub(elapsed)
            .clamp(Duration::from_millis(1), Duration::from_millis(100));
        let geom = src.geometry();
        match src.next_frame(wait) {
            Ok(Next::Frame(c)) => {
                st.frames += 1;
                st.since_start += 1;
                st.last_frame = Instant::now();
                if st.tripped {
                    st.tripped = false;
                    line!(&event(
                        None,
                        Some("frames_back"),
                        format!("{name}: frames arrive again"),
                        st.frames
                    ));
                }
                let (seq, t_ms) = (c.seq, c.t_ms);
                let fname = format!("{name}:{seq}");
                let frame = if c.corrupt {
                    Err("the driver flagged the buffer as corrupt".to_string())
                } else {
                    to_frame(&geom, c.data, &mut st.decoded)
                };
                let f = match frame {
                    Ok(f) => f,
                    Err(detail) => {
                        if let Err(e) = outputs.apply(Decision::Stop) {
                            fatal!("gpio", format!("GPIO: {e}"));
                        }
                        line!(&bad_line(fname, seq, t_ms, detail));
                        if o.frames.is_some_and(|n| st.frames >= n) {
                            break;
                        }
                        continue;
                    }
                };
                let ambient_ok = if o.strobe {
                    let energy = match pipe.stripe_energy(&f) {
                        Ok(e) => e,
                        Err(e) => fatal!("config", format!("{e:#}")),
                    };
                    let step = st.strobe.push(seq, energy);
                    if let Err(e) = outputs
                        .laser
                        .set_laser(st.strobe.laser_for(seq.wrapping_add(1)))
                    {
                        fatal!("gpio", format!("GPIO: {e}"));
                    }
                    match step {
                        Step::Dark => {
                            let (top, bottom) = pipe.stripe(&f)?;
                            let from = (top as usize * f.stride).min(f.data.len());
                            let to = (bottom as usize * f.stride).min(f.data.len());
                            st.dark.clear();
                            st.dark.extend_from_slice(&f.data[from..to]);
                            false
                        }
                        Step::Discard(_) => false,
                        Step::Score => true,
                    }
                } else {
                    true
                };
                if ambient_ok {
                    let ambient = if o.strobe {
                        Ambient::Stripe(&st.dark)
                    } else {
                        Ambient::None
                    };
                    let outcome = match pipe.process(&fname, &f, ambient, st.scored == 0) {
                        Ok(x) => x,
                        Err(e) => fatal!("config", format!("{name}: {e:#}")),
                    };
                    st.scored += 1;
                    if let Err(e) = outputs.apply(outcome.verdict.decision) {
                        fatal!("gpio", format!("GPIO: {e}"));
                    }
                    let mut l = outcome.line;
                    l.seq = Some(seq);
                    l.t_ms = Some(t_ms);
                    if o.strobe {
                        l.strobe_discarded = Some(st.strobe.discarded);
                    }
                    line!(&l);
                    if let Some((dir, every)) = &o.annotate {
                        if (st.scored - 1) % (*every).max(1) == 0 {
                            if let Some(det) = pipe.detector() {
                                let img = annotate::render(&f, det, &outcome.verdict, &fname);
                                if let Err(e) =
                                    annotate::save(dir, &format!("frame-{seq:08}"), &img)
                                {
                                    eprintln!("laserline: {e:#}");
                                }
                            }
                        }
                    }
                }
                if o.frames.is_some_and(|n| st.frames >= n) {
                    break;
                }
            }
            Ok(Next::Timeout) => {
                let since = st.last_frame.elapsed();
                if !st.tripped && since >= limit {
                    st.tripped = true;
                    if let Err(e) = outputs.apply(Decision::Stop) {
                        fatal!("gpio", format!("GPIO: {e}"));
                    }
                    line!(&event(
                        Some("watchdog"),
                        None,
                        format!(
                            "{name}: no frame for {} ms (limit {} ms)",
                            since.as_millis(),
                            limit.as_millis()
                        ),
                        st.frames
                    ));
                }
            }
            Ok(Next::End) => {
                let _ = outputs.safe();
                line!(&event(
                    None,
                    Some("end_of_stream"),
                    format!("{name}: no more frames"),
                    st.frames
                ));
                return Ok(End::Clean);
            }
            Err(CaptureError::Interrupted) => continue,
            Err(CaptureError::Other(msg)) => fatal!("capture_error", msg),
            Err(CaptureError::Lost(msg)) => {
                if let Err(e) = outputs.safe() {
                    fatal!("gpio", format!("GPIO: {e}"));
                }
                line!(&event(Some("device_lost"), None, msg, st.frames));
                let mut backoff = o.backoff_min;
                loop {
                    let t = Instant::now();
                    while t.elapsed() < backoff {
                        if stop.load(Ordering::SeqCst) != 0 {
                            break;
                        }
                        std::thread::sleep(Duration::from_millis(20).min(backoff));
                    }
                    let sig = stop.load(Ordering::SeqCst);
                    if sig != 0 {
                        line!(&event(
                            None,
                            Some("shutdown"),
                            signal_name(sig).to_string(),
                            st.frames
                        ));
                        return Ok(End::Clean);
                    }
                    match src.reconnect() {
                        Ok(()) => break,
                        Err(CaptureError::Lost(_)) | Err(CaptureError::Interrupted) => {
                            backoff = (backoff * 2).min(o.backoff_max);
                        }
                        Err(CaptureError::Other(m)) => fatal!("capture_error", m),
                    }
                }
                line!(&event(None, Some("device_back"), src.name(), st.frames));
                st.since_start = 0;
                st.scored = 0;
                st.tripped = false;
                st.last_frame = Instant::now();
                st.strobe.reset();
                if let Err(e) = outputs.laser.set_laser(!o.strobe || st.strobe.laser_for(0)) {
                    fatal!("gpio", format!("GPIO: {e}"));
                }
            }
        }
    }
    let _ = outputs.safe();
    line!(&event(
        None,
        Some("done"),
        format!("{} frames", st.frames),
        st.frames
    ));
    Ok(End::Clean)
}

/// The frame in a kernel format: the driver's bytes as they are, or MJPEG
/// decoded into `decoded`.
fn to_frame<'a>(
    g: &Geometry,
    data: &'a [u8],
    decoded: &'a mut Vec<u8>,
) -> Result<FrameRef<'a>, String> {
    match g.wire {
        Wire::Raw(format) => {
            let need = g.frame_bytes();
            if data.len() < need {
                return Err(format!("short buffer: {} bytes, {need} needed", data.len()));
            }
            Ok(FrameRef {
                data,
                stride: g.stride,
                width: g.width,
                height: g.height,
                format,
            })
        }
        Wire::Mjpeg => {
            let img = image::load_from_memory_with_format(data, image::ImageFormat::Jpeg)
                .map_err(|e| format!("MJPEG frame does not decode: {e}"))?;
            if img.width() != g.width || img.height() != g.height {
                return Err(format!(
                    "MJPEG frame is {}x{}, the stream {}x{}",
                    img.width(),
                    img.height(),
                    g.width,
                    g.height
                ));
            }
            *decoded = img.into_rgb8().into_raw();
            Ok(FrameRef {
                data: decoded,
                stride: g.width as usize * 3,
                width: g.width,
                height: g.height,
                format: PixelFormat::Rgb24,
            })
        }
    }
}

fn stdin_format(s: &str) -> Result<PixelFormat> {
    Ok(match s.to_ascii_lowercase().as_str() {
        "grey" | "gray" => PixelFormat::Gray8,
        "rgb3" | "rgb" | "rgb24" => PixelFormat::Rgb24,
        "bgr3" | "bgr" | "bgr24" => PixelFormat::Bgr24,
        "yuyv" => PixelFormat::Yuyv,
        "uyvy" => PixelFormat::Uyvy,
        _ => bail!("--format {s:?}: with --stdin use grey, rgb3, bgr3, yuyv or uyvy"),
    })
}

/// The outputs, put in the safe state when dropped (also on a panic).
struct Guard<S: Steer, L: LaserSwitch>(Outputs<S, L>);
impl<S: Steer, L: LaserSwitch> Drop for Guard<S, L> {
    fn drop(&mut self) {
        let _ = self.0.safe();
    }
}

pub fn run(a: RunArgs) -> Result<ExitCode> {
    if a.list {
        capture::list_devices(&mut std::io::stdout().lock())?;
        return Ok(ExitCode::SUCCESS);
    }
    // Everything that can be checked is checked before a pin or the camera
    // is touched.
    a.detect.validate()?;
    let layout = a.pins.layout()?;
    if a.strobe && a.pins.laser_pin.is_none() {
        bail!("--strobe: needs --laser-pin (the laser must be switched to strobe it)");
    }
    if a.every == 0 {
        bail!("--every 0: must be at least 1");
    }
    if a.fps == 0 || a.fps > 1000 {
        bail!("--fps {}: must be in 1..=1000", a.fps);
    }
    if a.buffers < 2 || a.buffers > 32 {
        bail!("--buffers {}: must be in 2..=32", a.buffers);
    }
    if a.frames == Some(0) {
        bail!("--frames 0: must be at least 1");
    }
    let size = a.size.as_deref().map(capture::parse_size).transpose()?;
    if let Some(dir) = &a.annotate {
        annotate::ensure_dir(dir)?;
    }
    let _ = layout;
    let stop: StopFlag = Arc::new(AtomicUsize::new(0));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register_usize(sig, Arc::clone(&stop), sig as usize).map_err(|e| {
            anyhow!(
                "cannot install the {} handler: {e}",
                signal_name(sig as usize)
            )
        })?;
    }
    let mut src: Box<dyn FrameSource> = if a.stdin {
        let (w, h) = size.ok_or_else(|| anyhow!("--stdin: needs --size WxH"))?;
        let fmt = a
            .format
            .as_deref()
            .ok_or_else(|| anyhow!("--stdin: needs --format (grey, rgb3, bgr3, yuyv or uyvy)"))?;
        Box::new(StdinSource::new(w, h, stdin_format(fmt)?, a.fps as f64))
    } else {
        let fourcc = a.format.as_deref().map(capture::parse_format).transpose()?;
        Box::new(V4lSource::open(Request {
            device: a.device.clone(),
            size,
            fps: a.fps,
            fourcc,
            lock: !a.auto_exposure,
            exposure: a.exposure,
            buffers: a.buffers,
        })?)
    };
    let geom = src.geometry();
    let mut pipe = Pipeline::new(a.detect.clone())?;
    let kernel_format = match geom.wire {
        Wire::Raw(f) => f,
        Wire::Mjpeg => PixelFormat::Rgb24,
    };
    pipe.prepare(geom.width, geom.height, kernel_format)
        .map_err(|e| {
            anyhow!(
                "{}x{} frames from {}: {e:#}",
                geom.width,
                geom.height,
                src.name()
            )
        })?;
    let (steer, laser) = gpio::open(&a.pins)?;
    let mut guard = Guard(Outputs::new(steer, laser));
    let period = Duration::from_secs_f64(1.0 / geom.fps.max(0.1));
    let opts = LoopOpts {
        frames: a.frames,
        strobe: a.strobe,
        annotate: a.annotate.clone().map(|d| (d, a.every)),
        watchdog: a
            .watchdog_ms
            .map(Duration::from_millis)
            .unwrap_or(period * 2),
        first_frame: Duration::from_secs(2),
        backoff_min: Duration::from_millis(100),
        backoff_max: Duration::from_secs(2),
    };
    eprintln!(
        "laserline: {}: {}x{} {:?} at {:.1} fps, watchdog {} ms",
        src.name(),
        geom.width,
        geom.height,
        geom.wire,
        geom.fps,
        opts.watchdog.as_millis()
    );
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let end = run_loop(&mut *src, &mut guard.0, &mut pipe, &opts, &stop, &mut out)?;
    Ok(match end {
        End::Clean => ExitCode::SUCCESS,
        End::Fault => ExitCode::from(1),
    })
}
