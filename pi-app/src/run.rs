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
use crate::pipeline::{self, check_stripe, BandSearch, FrameRef, Pipeline, StripeCheck};
use crate::report::{EventLine, FrameLine};
use anyhow::{anyhow, bail, Result};
use clap::Args;
use laserline_kernel::decide::Decision;
use laserline_kernel::drive::{LaserSwitch, Outputs, Steer};
use laserline_kernel::strobe::{Step, Strobe};
use laserline_kernel::PixelFormat;
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Frames at the start of `run` with a fixed stripe in which the line is
/// looked for once, to say when the stripe misses it.
const HINT_FRAMES: u8 = 8;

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
    /// --format: grey, rgb3, bgr3, yuyv, uyvy or i420).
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

/// A frame line for a frame that only fed the `--stripe auto` search.
fn finding_stripe_line(name: String, seq: u32, t_ms: f64) -> FrameLine {
    FrameLine {
        frame: name,
        seq: Some(seq),
        t_ms: Some(t_ms),
        decision: Decision::Stop.as_str(),
        reason: "finding_stripe",
        corridor_blocked: true,
        ..FrameLine::default()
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
    /// The last dark frame of a strobed pair, at the frame's layout (only
    /// its stripe rows are written).
    dark: Vec<u8>,
    decoded: Vec<u8>,
    /// `--stripe auto`: the band search, until it is done.
    band: Option<BandSearch>,
    /// With a fixed stripe: frames left in which to look for the line once
    /// and say on stderr when the stripe misses it (a laser-off frame of a
    /// strobe, or a dark first frame, shows none).
    hint_frames: u8,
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
        band: None,
        hint_frames: 0,
    };
    if pipe.args().stripe_is_auto() {
        st.band = Some(BandSearch::new(pipe.args())?);
    } else {
        st.hint_frames = HINT_FRAMES;
    }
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
    // The laser stays on while `--stripe auto` looks for the line.
    let steady = !o.strobe || st.band.is_some();
    if let Err(e) = outputs.laser.set_laser(steady || st.strobe.laser_for(0)) {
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
                if st.hint_frames > 0 {
                    st.hint_frames -= 1;
                    match check_stripe(pipe.args(), &f) {
                        StripeCheck::NoLine => {}
                        StripeCheck::Holds => st.hint_frames = 0,
                        StripeCheck::Misses { line, stripe } => {
                            st.hint_frames = 0;
                            eprintln!(
                                "{}",
                                pipeline::stripe_hint(pipe.args(), &fname, f.height, line, stripe)
                            );
                        }
                    }
                }
                if let Some(search) = st.band.as_mut() {
                    // `--stripe auto`: the first frames find the band; the
                    // robot waits (stop) until the stripe is known.
                    search.add(&f, &fname);
                    if search.done() {
                        if let Some((size, band)) = search.finish() {
                            eprintln!(
                                "laserline: --stripe auto: rows {}..{} from {} frames",
                                band.start,
                                band.end,
                                search.frames()
                            );
                            pipe.set_band(size, band);
                        }
                        st.band = None;
                        if o.strobe {
                            if let Err(e) = outputs
                                .laser
                                .set_laser(st.strobe.laser_for(seq.wrapping_add(1)))
                            {
                                fatal!("gpio", format!("GPIO: {e}"));
                            }
                        }
                    }
                    if let Err(e) = outputs.apply(Decision::Stop) {
                        fatal!("gpio", format!("GPIO: {e}"));
                    }
                    line!(&finding_stripe_line(fname, seq, t_ms));
                    if o.frames.is_some_and(|n| st.frames >= n) {
                        break;
                    }
                    continue;
                }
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
                            let (top, bottom) = match pipe.stripe(&f) {
                                Ok(s) => s,
                                Err(e) => fatal!("config", format!("{name}: {e:#}")),
                            };
                            let from = (top as usize * f.stride).min(f.data.len());
                            let to = (bottom as usize * f.stride).min(f.data.len());
                            st.dark.resize(f.data.len(), 0);
                            st.dark[from..to].copy_from_slice(&f.data[from..to]);
                            false
                        }
                        Step::Discard(_) => false,
                        Step::Score => true,
                    }
                } else {
                    true
                };
                if ambient_ok {
                    let dark = o.strobe.then_some(&st.dark[..]);
                    let outcome = match pipe.process(&fname, &f, dark, st.scored == 0) {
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
                        if (st.scored - 1).is_multiple_of((*every).max(1)) {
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
                pipe.new_sequence();
                let steady = !o.strobe || st.band.is_some();
                if let Err(e) = outputs.laser.set_laser(steady || st.strobe.laser_for(0)) {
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
            // Strictly: a corrupt frame is a bad frame, not grey pixels.
            let img = crate::frames::decode(data)
                .map_err(|e| format!("MJPEG frame does not decode: {e:#}"))?;
            if img.width != g.width || img.height != g.height {
                return Err(format!(
                    "MJPEG frame is {}x{}, the stream {}x{}",
                    img.width, img.height, g.width, g.height
                ));
            }
            let (format, stride) = (img.format, img.stride());
            *decoded = img.data;
            Ok(FrameRef {
                data: decoded,
                stride,
                width: g.width,
                height: g.height,
                format,
            })
        }
    }
}

/// The kernel format and the bytes per frame of a `--stdin` format.
///
/// I420 (`rpicam-vid --codec yuv420`) is read whole but scored from its Y
/// plane alone, which is a grey image: `--channel luma`. (The kernel's
/// planar formats will score chroma from the V plane.)
fn stdin_format(s: &str, w: u32, h: u32, channel: &str) -> Result<(PixelFormat, usize)> {
    let (w, h) = (w as usize, h as usize);
    Ok(match s.to_ascii_lowercase().as_str() {
        "grey" | "gray" => (PixelFormat::Gray8, w * h),
        "rgb3" | "rgb" | "rgb24" => (PixelFormat::Rgb24, 3 * w * h),
        "bgr3" | "bgr" | "bgr24" => (PixelFormat::Bgr24, 3 * w * h),
        "yuyv" => (PixelFormat::Yuyv, PixelFormat::Yuyv.row_bytes(w) * h),
        "uyvy" => (PixelFormat::Uyvy, PixelFormat::Uyvy.row_bytes(w) * h),
        "i420" | "yuv420" => {
            if channel != "luma" {
                bail!("--format i420 --channel {channel}: only the luma plane is scored for now; add --channel luma");
            }
            (
                PixelFormat::Gray8,
                w * h + 2 * (w.div_ceil(2) * h.div_ceil(2)),
            )
        }
        _ => bail!("--format {s:?}: with --stdin use grey, rgb3, bgr3, yuyv, uyvy or i420"),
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
    a.pins.layout()?;
    if a.strobe && a.pins.laser_pin.is_none() {
        bail!("--strobe: needs --laser-pin (the laser must be switched to strobe it)");
    }
    if a.strobe && a.detect.laser_off.is_some() {
        bail!("--strobe and --laser-off: both are an ambient reference; give one");
    }
    if a.detect.rule == "thesis" {
        eprintln!(
            "laserline: --rule thesis is the 2022 baseline: it never stops for a missing line; do not drive with it"
        );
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
    let size = a
        .size
        .as_deref()
        .map(crate::options::parse_size)
        .transpose()?;
    if let Some(dir) = &a.annotate {
        annotate::ensure_dir(dir)?;
    }
    // Loads --laser-off and --range before the camera is opened.
    let mut pipe = Pipeline::new(DetectArgs {
        auto_exposure: a.auto_exposure,
        ..a.detect.clone()
    })?;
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
        let (pf, bytes) = stdin_format(fmt, w, h, &a.detect.channel)?;
        Box::new(StdinSource::new(w, h, pf, bytes, a.fps as f64))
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
    let kernel_format = match geom.wire {
        Wire::Raw(f) => f,
        Wire::Mjpeg => PixelFormat::Rgb24,
    };
    pipe.check_laser_off((geom.width, geom.height, kernel_format))
        .map_err(|e| anyhow!("{} gives {e:#}", src.name()))?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::Captured;
    use crate::pipeline::BAND_FRAMES;
    use laserline_kernel::drive::{DriveError, Output};
    use std::collections::VecDeque;
    use std::sync::Mutex;

    const W: u32 = 64;
    const H: u32 = 40;

    /// A scripted source: frames, timeouts, losses.
    enum Ev {
        Frame(Vec<u8>),
        Corrupt(Vec<u8>),
        Timeout,
        Lost,
        Fail,
        Signal(&'static AtomicUsize),
    }

    struct Fake {
        script: VecDeque<Ev>,
        /// Answers to `reconnect`, in order (true = back).
        reconnects: VecDeque<bool>,
        seq: u32,
        current: Vec<u8>,
    }

    impl FrameSource for Fake {
        fn geometry(&self) -> Geometry {
            Geometry {
                width: W,
                height: H,
                stride: W as usize,
                wire: Wire::Raw(PixelFormat::Gray8),
                fps: 30.0,
            }
        }
        fn name(&self) -> String {
            "fake".into()
        }
        fn next_frame(&mut self, timeout: Duration) -> Result<Next<'_>, CaptureError> {
            let (data, corrupt) = match self.script.pop_front() {
                None => return Ok(Next::End),
                Some(Ev::Frame(d)) => (d, false),
                Some(Ev::Corrupt(d)) => (d, true),
                Some(Ev::Timeout) => {
                    std::thread::sleep(timeout);
                    return Ok(Next::Timeout);
                }
                Some(Ev::Lost) => {
                    return Err(CaptureError::Lost(
                        "fake: No such device (os error 19)".into(),
                    ))
                }
                Some(Ev::Fail) => return Err(CaptureError::Other("fake: Invalid argument".into())),
                Some(Ev::Signal(flag)) => {
                    flag.store(signal_hook::consts::SIGTERM as usize, Ordering::SeqCst);
                    return Err(CaptureError::Interrupted);
                }
            };
            self.current = data;
            let seq = self.seq;
            self.seq += 1;
            Ok(Next::Frame(Captured {
                data: &self.current,
                seq,
                t_ms: seq as f64 * 33.3,
                corrupt,
            }))
        }
        fn reconnect(&mut self) -> Result<(), CaptureError> {
            match self.reconnects.pop_front() {
                Some(true) => Ok(()),
                Some(false) => Err(CaptureError::Lost("fake: not there".into())),
                None => Err(CaptureError::Other("fake: gone for good".into())),
            }
        }
    }

    /// Everything the mock pins were told, in order.
    #[derive(Default)]
    struct Pins {
        log: Mutex<Vec<String>>,
        steer_fails: std::sync::atomic::AtomicBool,
    }
    struct MockSteer<'a>(&'a Pins);
    struct MockLaser<'a>(&'a Pins);
    impl Steer for MockSteer<'_> {
        fn steer(&mut self, d: Decision) -> Result<(), DriveError> {
            if self.0.steer_fails.load(Ordering::SeqCst) && d != Decision::Stop {
                self.0.log.lock().unwrap().push("steer-failed".into());
                return Err(DriveError {
                    output: Output::Forward,
                });
            }
            self.0.log.lock().unwrap().push(d.as_str().into());
            Ok(())
        }
    }
    impl LaserSwitch for MockLaser<'_> {
        fn set_laser(&mut self, on: bool) -> Result<(), DriveError> {
            self.0
                .log
                .lock()
                .unwrap()
                .push(if on { "laser-on" } else { "laser-off" }.into());
            Ok(())
        }
    }
    impl Pins {
        fn last(&self, what: &[&str]) -> Option<String> {
            self.log
                .lock()
                .unwrap()
                .iter()
                .rev()
                .find(|s| what.contains(&s.as_str()))
                .cloned()
        }
        fn last_steer(&self) -> Option<String> {
            self.last(&["forward", "left", "right", "stop"])
        }
        fn laser(&self) -> Option<String> {
            self.last(&["laser-on", "laser-off"])
        }
    }

    /// A clean floor: a full line on row 32 (laser score `level`).
    fn floor(level: u8) -> Vec<u8> {
        let mut f = vec![20u8; (W * H) as usize];
        f[(32 * W) as usize..(33 * W) as usize].fill(level);
        f
    }

    /// No line at all.
    fn dark() -> Vec<u8> {
        vec![20u8; (W * H) as usize]
    }

    fn opts() -> LoopOpts {
        LoopOpts {
            frames: None,
            strobe: false,
            annotate: None,
            watchdog: Duration::from_millis(5),
            first_frame: Duration::from_millis(5),
            backoff_min: Duration::from_millis(1),
            backoff_max: Duration::from_millis(4),
        }
    }

    /// The detector options of these tests, plus `extra` flags.
    fn detect_args(extra: &[&str]) -> DetectArgs {
        let mut v = vec!["--channel", "luma", "--threshold", "100", "--min-area", "1"];
        v.extend_from_slice(extra);
        crate::options::test_args(&v)
    }

    /// Runs the script; returns the JSON lines and how it ended.
    fn go(
        script: Vec<Ev>,
        reconnects: Vec<bool>,
        o: LoopOpts,
        pins: &Pins,
    ) -> (Vec<serde_json::Value>, End) {
        go_with(script, reconnects, o, pins, &AtomicUsize::new(0))
    }

    fn go_with(
        script: Vec<Ev>,
        reconnects: Vec<bool>,
        o: LoopOpts,
        pins: &Pins,
        stop: &AtomicUsize,
    ) -> (Vec<serde_json::Value>, End) {
        go_args(script, reconnects, o, pins, stop, detect_args(&[]))
    }

    fn go_args(
        script: Vec<Ev>,
        reconnects: Vec<bool>,
        o: LoopOpts,
        pins: &Pins,
        stop: &AtomicUsize,
        args: DetectArgs,
    ) -> (Vec<serde_json::Value>, End) {
        let mut src = Fake {
            script: script.into(),
            reconnects: reconnects.into(),
            seq: 0,
            current: Vec::new(),
        };
        let mut outputs = Outputs::new(MockSteer(pins), MockLaser(pins));
        let mut out = Vec::new();
        let mut pipe = Pipeline::new(args).unwrap();
        let end = run_loop(&mut src, &mut outputs, &mut pipe, &o, stop, &mut out).unwrap();
        let lines = String::from_utf8(out)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        (lines, end)
    }

    fn field<'a>(v: &'a serde_json::Value, k: &str) -> &'a str {
        v.get(k).and_then(|x| x.as_str()).unwrap_or("")
    }

    #[test]
    fn a_frame_per_line_and_frames_n_ends_safe() {
        let pins = Pins::default();
        let o = LoopOpts {
            frames: Some(2),
            ..opts()
        };
        let (lines, end) = go(
            vec![
                Ev::Frame(floor(200)),
                Ev::Frame(floor(200)),
                Ev::Frame(floor(200)),
            ],
            vec![],
            o,
            &pins,
        );
        assert_eq!(end, End::Clean);
        assert_eq!(lines.len(), 3, "{lines:?}");
        assert_eq!(field(&lines[0], "decision"), "forward");
        assert_eq!(lines[1]["seq"], 1);
        assert_eq!(field(&lines[2], "event"), "done");
        assert!(lines[2].get("seq").is_none());
        let log = pins.log.lock().unwrap().clone();
        assert_eq!(log[0], "laser-on");
        assert!(log.contains(&"forward".to_string()));
        assert_eq!(pins.last_steer().as_deref(), Some("stop"));
        assert_eq!(pins.laser().as_deref(), Some("laser-off"));
    }

    #[test]
    fn no_line_and_bad_frames_stop_for_that_frame() {
        let pins = Pins::default();
        let (lines, _) = go(
            vec![
                Ev::Frame(floor(200)),
                Ev::Frame(dark()),
                Ev::Frame(floor(200)),
                Ev::Corrupt(floor(200)),
                Ev::Frame(vec![0; 10]),
            ],
            vec![],
            opts(),
            &pins,
        );
        let d: Vec<&str> = lines.iter().map(|l| field(l, "decision")).collect();
        assert_eq!(d, ["forward", "stop", "forward", "stop", "stop", "stop"]);
        assert_eq!(field(&lines[1], "reason"), "no_line");
        assert_eq!(field(&lines[3], "reason"), "bad_frame");
        assert!(
            field(&lines[4], "fault").contains("short buffer"),
            "{}",
            lines[4]
        );
        assert_eq!(field(&lines[5], "event"), "end_of_stream");
        let log = pins.log.lock().unwrap().clone();
        let steer: Vec<&str> = log
            .iter()
            .map(String::as_str)
            .filter(|s| !s.starts_with("laser"))
            .collect();
        assert_eq!(&steer[..5], ["forward", "stop", "forward", "stop", "stop"]);
        assert!(steer[5..].iter().all(|s| *s == "stop"), "{steer:?}");
    }

    #[test]
    fn the_watchdog_stops_when_frames_stop_and_clears_when_they_return() {
        let pins = Pins::default();
        let (lines, _) = go(
            vec![
                Ev::Frame(floor(200)),
                Ev::Timeout,
                Ev::Timeout,
                Ev::Timeout,
                Ev::Frame(floor(200)),
            ],
            vec![],
            opts(),
            &pins,
        );
        assert_eq!(field(&lines[0], "decision"), "forward");
        assert_eq!(field(&lines[1], "fault"), "watchdog", "{lines:?}");
        assert_eq!(field(&lines[1], "decision"), "stop");
        assert!(field(&lines[1], "detail").contains("no frame for"));
        // One watchdog line however long the silence lasts.
        assert_eq!(
            lines
                .iter()
                .filter(|l| field(l, "fault") == "watchdog")
                .count(),
            1
        );
        assert_eq!(field(&lines[2], "event"), "frames_back");
        assert_eq!(field(&lines[3], "decision"), "forward");
        let log = pins.log.lock().unwrap().clone();
        let steer: Vec<&str> = log
            .iter()
            .map(String::as_str)
            .filter(|s| !s.starts_with("laser"))
            .collect();
        assert_eq!(&steer[..3], ["forward", "stop", "forward"]);
    }

    #[test]
    fn a_lost_device_stops_retries_and_resumes() {
        let pins = Pins::default();
        let (lines, end) = go(
            vec![Ev::Frame(floor(200)), Ev::Lost, Ev::Frame(floor(200))],
            vec![false, false, true],
            opts(),
            &pins,
        );
        assert_eq!(end, End::Clean);
        let kinds: Vec<String> = lines
            .iter()
            .map(|l| {
                format!(
                    "{}{}{}",
                    field(l, "fault"),
                    field(l, "event"),
                    if l.get("seq").is_some() {
                        field(l, "decision")
                    } else {
                        ""
                    }
                )
            })
            .collect();
        assert_eq!(
            kinds,
            [
                "forward",
                "device_lost",
                "device_back",
                "forward",
                "end_of_stream"
            ]
        );
        let log = pins.log.lock().unwrap().clone();
        // Lost: stop and laser off before anything else; back: laser on.
        let i = log.iter().position(|s| s == "laser-off").unwrap();
        assert_eq!(log[i - 1], "stop");
        assert_eq!(log[i + 1], "laser-on");
    }

    #[test]
    fn a_device_that_cannot_come_back_or_a_capture_error_is_final() {
        let pins = Pins::default();
        let (lines, end) = go(
            vec![Ev::Frame(floor(200)), Ev::Lost],
            vec![false],
            opts(),
            &pins,
        );
        assert_eq!(end, End::Fault);
        assert_eq!(field(lines.last().unwrap(), "fault"), "capture_error");
        assert_eq!(pins.laser().as_deref(), Some("laser-off"));
        let pins = Pins::default();
        let (lines, end) = go(
            vec![Ev::Frame(floor(200)), Ev::Fail, Ev::Frame(floor(200))],
            vec![],
            opts(),
            &pins,
        );
        assert_eq!(end, End::Fault);
        assert_eq!(lines.len(), 2);
        assert_eq!(field(&lines[1], "fault"), "capture_error");
        assert_eq!(field(&lines[1], "decision"), "stop");
        assert_eq!(pins.last_steer().as_deref(), Some("stop"));
        assert_eq!(pins.laser().as_deref(), Some("laser-off"));
    }

    #[test]
    fn a_signal_ends_with_a_final_line_and_safe_outputs() {
        static STOP: AtomicUsize = AtomicUsize::new(0);
        let pins = Pins::default();
        let (lines, end) = go_with(
            vec![
                Ev::Frame(floor(200)),
                Ev::Signal(&STOP),
                Ev::Frame(floor(200)),
            ],
            vec![],
            opts(),
            &pins,
            &STOP,
        );
        assert_eq!(end, End::Clean);
        assert_eq!(lines.len(), 2);
        assert_eq!(field(&lines[1], "event"), "shutdown");
        assert_eq!(field(&lines[1], "detail"), "SIGTERM");
        assert_eq!(pins.last_steer().as_deref(), Some("stop"));
        assert_eq!(pins.laser().as_deref(), Some("laser-off"));
    }

    #[test]
    fn a_gpio_fault_is_final_and_turns_the_laser_off() {
        let pins = Pins::default();
        pins.steer_fails.store(true, Ordering::SeqCst);
        let (lines, end) = go(
            vec![Ev::Frame(floor(200)), Ev::Frame(floor(200))],
            vec![],
            opts(),
            &pins,
        );
        assert_eq!(end, End::Fault);
        assert_eq!(lines.len(), 1);
        assert_eq!(field(&lines[0], "fault"), "gpio");
        assert!(field(&lines[0], "detail").contains("forward"));
        assert_eq!(pins.laser().as_deref(), Some("laser-off"));
        assert_eq!(pins.last_steer().as_deref(), Some("stop"));
    }

    #[test]
    fn strobe_scores_lit_minus_dark_and_counts_mixed_frames() {
        let pins = Pins::default();
        let o = LoopOpts {
            strobe: true,
            ..opts()
        };
        // Ambient 150 everywhere (alone it would be all "laser" at 100);
        // the laser adds to row 32 on odd frames; frame 5 is half lit.
        let lit = |level: u8| {
            let mut f = vec![150u8; (W * H) as usize];
            f[(32 * W) as usize..(33 * W) as usize].fill(level);
            f
        };
        let amb = vec![150u8; (W * H) as usize];
        let script = vec![
            Ev::Frame(amb.clone()),
            Ev::Frame(lit(255)),
            Ev::Frame(amb.clone()),
            Ev::Frame(lit(255)),
            Ev::Frame(amb.clone()),
            Ev::Frame(lit(190)),
            Ev::Frame(amb.clone()),
            Ev::Frame(lit(255)),
        ];
        let (lines, _) = go(script, vec![], o, &pins);
        let frames: Vec<&serde_json::Value> =
            lines.iter().filter(|l| l.get("seq").is_some()).collect();
        let seqs: Vec<u64> = frames.iter().map(|l| l["seq"].as_u64().unwrap()).collect();
        assert_eq!(seqs, [1, 3, 7], "{lines:?}");
        for l in &frames {
            assert_eq!(field(l, "decision"), "forward", "{l}");
            assert_eq!(l["blob_count"], 1, "{l}");
        }
        assert_eq!(frames[0]["strobe_discarded"], 0);
        assert_eq!(frames[2]["strobe_discarded"], 1);
        // The laser follows the sequence: on before odd frames.
        let log = pins.log.lock().unwrap().clone();
        let laser: Vec<&str> = log
            .iter()
            .map(String::as_str)
            .filter(|s| s.starts_with("laser"))
            .collect();
        assert_eq!(
            &laser[..5],
            [
                "laser-off",
                "laser-on",
                "laser-off",
                "laser-on",
                "laser-off"
            ]
        );
        assert_eq!(*laser.last().unwrap(), "laser-off");
    }

    /// The floor line with a gap across the middle of the corridor.
    fn blocked() -> Vec<u8> {
        let mut f = floor(200);
        f[(32 * W + 24) as usize..(32 * W + 40) as usize].fill(20);
        f
    }

    fn decisions(lines: &[serde_json::Value]) -> Vec<String> {
        lines
            .iter()
            .filter(|l| l.get("seq").is_some())
            .map(|l| format!("{}/{}", field(l, "decision"), field(l, "reason")))
            .collect()
    }

    #[test]
    fn stripe_auto_stops_until_the_band_is_found_then_scores_inside_it() {
        let pins = Pins::default();
        let script = (0..BAND_FRAMES + 2)
            .map(|_| Ev::Frame(floor(200)))
            .collect();
        let (lines, end) = go_args(
            script,
            vec![],
            opts(),
            &pins,
            &AtomicUsize::new(0),
            detect_args(&["--stripe", "auto"]),
        );
        assert_eq!(end, End::Clean);
        let d = decisions(&lines);
        assert_eq!(d.len(), BAND_FRAMES + 2);
        assert!(
            d[..BAND_FRAMES].iter().all(|x| x == "stop/finding_stripe"),
            "{d:?}"
        );
        assert_eq!(&d[BAND_FRAMES..], ["forward/clear", "forward/clear"]);
        // The band holds the line (row 32), and is not the whole height.
        let stripe = &lines[BAND_FRAMES]["stripe"];
        let (top, bottom) = (stripe[0].as_u64().unwrap(), stripe[1].as_u64().unwrap());
        assert!(
            top <= 32 && bottom > 32 && (top, bottom) != (0, H as u64),
            "{stripe}"
        );
        // The outputs stayed stopped while the band was sought.
        let log = pins.log.lock().unwrap().clone();
        let steer: Vec<&str> = log
            .iter()
            .map(String::as_str)
            .filter(|s| !s.starts_with("laser"))
            .collect();
        assert!(
            steer[..BAND_FRAMES].iter().all(|s| *s == "stop"),
            "{steer:?}"
        );
        assert_eq!(steer[BAND_FRAMES], "forward");
    }

    #[test]
    fn run_takes_the_detect_options_hysteresis_and_thesis() {
        let script = || {
            vec![
                Ev::Frame(floor(200)),
                Ev::Frame(blocked()),
                Ev::Frame(floor(200)),
                Ev::Frame(floor(200)),
            ]
        };
        let run = |extra: &[&str]| {
            let pins = Pins::default();
            let (lines, _) = go_args(
                script(),
                vec![],
                opts(),
                &pins,
                &AtomicUsize::new(0),
                detect_args(extra),
            );
            decisions(&lines)
        };
        let plain = run(&[]);
        assert_eq!(plain[0], "forward/clear");
        assert!(!plain[1].starts_with("forward"), "{plain:?}");
        assert_eq!(plain[2], "forward/clear");
        // Two clear frames are needed to go forward again.
        let held = run(&["--hysteresis", "2"]);
        assert_eq!(held[1], plain[1]);
        assert!(held[2].ends_with("/holding") && !held[2].starts_with("forward"));
        assert_eq!(held[3], "forward/clear");
        // The thesis rule judges the same frames by its own rule.
        let thesis = run(&["--rule", "thesis", "--blobs"]);
        assert_eq!(thesis.len(), 4);
        assert!(thesis[0].starts_with("forward"), "{thesis:?}");
    }

    #[test]
    fn a_laser_off_frame_is_subtracted_in_run() {
        // Ambient 150 everywhere: without the reference every pixel is laser
        // (with the ridge score off: it would take the flat ambient away
        // by itself).
        let dir = tempfile::tempdir().unwrap();
        let off = dir.path().join("off.png");
        image::GrayImage::from_pixel(W, H, image::Luma([150]))
            .save(&off)
            .unwrap();
        let lit = || {
            let mut f = vec![150u8; (W * H) as usize];
            f[(32 * W) as usize..(33 * W) as usize].fill(255);
            f
        };
        let pins = Pins::default();
        let off_s = off.to_str().unwrap();
        let (lines, _) = go_args(
            vec![Ev::Frame(lit()), Ev::Frame(lit())],
            vec![],
            opts(),
            &pins,
            &AtomicUsize::new(0),
            detect_args(&["--laser-off", off_s, "--stripe", "0.5:1", "--ridge", "0"]),
        );
        assert_eq!(decisions(&lines), ["forward/clear", "forward/clear"]);
        // Only row 32 is laser: one run, the floor line on it.
        assert_eq!(lines[0]["runs"], 1, "{}", lines[0]);
        let row = lines[0]["floor_row"][0].as_f64().unwrap();
        assert!((row - 32.0).abs() < 0.5, "{}", lines[0]);
        // Without it every stripe row is laser.
        let (lines, _) = go_args(
            vec![Ev::Frame(lit())],
            vec![],
            opts(),
            &pins,
            &AtomicUsize::new(0),
            detect_args(&["--stripe", "0.5:1", "--ridge", "0"]),
        );
        assert_eq!(lines[0]["runs"], 20, "{}", lines[0]);
        // A reference of another size or format is named before streaming.
        let p = Pipeline::new(detect_args(&["--laser-off", off_s])).unwrap();
        let e = p
            .check_laser_off((W, H, PixelFormat::Yuyv))
            .unwrap_err()
            .to_string();
        assert!(e.contains("--laser-off") && e.contains("Gray8"), "{e}");
    }

    #[test]
    fn mjpeg_frames_are_decoded_and_checked() {
        let img = image::RgbImage::from_fn(W, H, |_, y| {
            if y == 32 {
                image::Rgb([250, 40, 40])
            } else {
                image::Rgb([60, 60, 60])
            }
        });
        let mut jpg = Vec::new();
        image::DynamicImage::ImageRgb8(img)
            .write_to(
                &mut std::io::Cursor::new(&mut jpg),
                image::ImageFormat::Jpeg,
            )
            .unwrap();
        let g = Geometry {
            width: W,
            height: H,
            stride: 0,
            wire: Wire::Mjpeg,
            fps: 30.0,
        };
        let mut buf = Vec::new();
        let f = to_frame(&g, &jpg, &mut buf).unwrap();
        assert_eq!(
            (f.format, f.stride, f.data.len()),
            (PixelFormat::Rgb24, 3 * W as usize, (3 * W * H) as usize)
        );
        assert!(f.data[(32 * W * 3) as usize] > 200);
        let small = Geometry { width: W / 2, ..g };
        assert!(to_frame(&small, &jpg, &mut buf)
            .unwrap_err()
            .contains("MJPEG frame is 64x40"));
        assert!(to_frame(&g, &jpg[..20], &mut buf)
            .unwrap_err()
            .contains("does not decode"));
    }

    #[test]
    fn stdin_frames_and_a_short_last_frame() {
        let n = (W * H) as usize;
        let data = vec![7u8; n * 2 + n / 2];
        let mut s = StdinSource::from_reader(
            Box::new(std::io::Cursor::new(data)),
            W,
            H,
            PixelFormat::Gray8,
            n,
            30.0,
        );
        let long = Duration::from_secs(5);
        for want in 0..2 {
            match s.next_frame(long).unwrap() {
                Next::Frame(c) => assert_eq!((c.seq, c.data.len()), (want, n)),
                _ => panic!("frame {want} expected"),
            }
        }
        match s.next_frame(long) {
            Err(CaptureError::Other(m)) => assert!(m.contains("short last frame"), "{m}"),
            _ => panic!("a short last frame is an error"),
        }
        // I420 frames are longer than their luma plane.
        let (pf, bytes) = stdin_format("i420", 640, 480, "luma").unwrap();
        assert_eq!((pf, bytes), (PixelFormat::Gray8, 640 * 480 * 3 / 2));
        assert!(stdin_format("i420", 640, 480, "redness")
            .unwrap_err()
            .to_string()
            .contains("--channel luma"));
    }
}
