//! Frame sources for `run`: V4L2 mmap streaming, raw frames on standard
//! input, and the [`FrameSource`] trait the run loop is written against (so
//! the watchdog and the fault paths are tested with a fake source).
//!
//! The V4L2 source hands the driver's own buffer to the detector: nothing is
//! copied or converted (YUYV/UYVY are scored from their own bytes, and only
//! the stripe rows are read). MJPEG is the exception: it is decoded.

use anyhow::{anyhow, bail, Result};
use laserline_kernel::PixelFormat;
use std::io::{self, Read};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;
use v4l::buffer::{Flags, Type};
use v4l::control::{Control, Description, Type as CtrlType, Value};
use v4l::framesize::FrameSizeEnum;
use v4l::io::mmap::Stream;
use v4l::io::traits::{CaptureStream, Stream as _};
use v4l::video::Capture;
use v4l::{Device, FourCC};

/// How the frame's bytes are laid out on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wire {
    /// A format the kernel scores directly.
    Raw(PixelFormat),
    /// Motion JPEG: decoded before scoring.
    Mjpeg,
}

/// What a source delivers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry {
    pub width: u32,
    pub height: u32,
    /// Bytes per row (raw formats).
    pub stride: usize,
    pub wire: Wire,
    /// Frames per second the source promised.
    pub fps: f64,
}

impl Geometry {
    /// Bytes a raw frame needs up to the end of its last row.
    pub fn frame_bytes(&self) -> usize {
        match self.wire {
            Wire::Raw(f) => {
                self.stride * (self.height as usize - 1) + f.row_bytes(self.width as usize)
            }
            Wire::Mjpeg => 0,
        }
    }
}

/// One captured frame, borrowed from the source until the next call.
pub struct Captured<'a> {
    pub data: &'a [u8],
    pub seq: u32,
    pub t_ms: f64,
    /// The driver flagged the buffer as corrupt.
    pub corrupt: bool,
}

/// The result of waiting for a frame.
pub enum Next<'a> {
    Frame(Captured<'a>),
    /// Nothing arrived within the timeout.
    Timeout,
    /// The source ended (standard input closed).
    End,
}

/// A capture failure, sorted by what the run loop does about it.
#[derive(Debug)]
pub enum CaptureError {
    /// A signal interrupted the wait; check the stop flag and go on.
    Interrupted,
    /// The device went away (unplugged, unbound): retry until it is back.
    Lost(String),
    /// Anything else: stop.
    Other(String),
}

impl std::fmt::Display for CaptureError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CaptureError::Interrupted => f.write_str("interrupted"),
            CaptureError::Lost(s) | CaptureError::Other(s) => f.write_str(s),
        }
    }
}

/// A stream of frames.
pub trait FrameSource {
    fn geometry(&self) -> Geometry;
    /// A name for messages (`/dev/video0`, `stdin`).
    fn name(&self) -> String;
    /// Waits up to `timeout` for the next frame.
    fn next_frame(&mut self, timeout: Duration) -> Result<Next<'_>, CaptureError>;
    /// After [`CaptureError::Lost`]: tries once to get the device back.
    fn reconnect(&mut self) -> Result<(), CaptureError>;
}

/// Errors that mean "the device is gone".
fn is_lost(e: &io::Error) -> bool {
    matches!(
        e.raw_os_error(),
        Some(
            libc_errno::ENODEV
                | libc_errno::ENXIO
                | libc_errno::EIO
                | libc_errno::ENOENT
                | libc_errno::EBADF
                | libc_errno::ESHUTDOWN
        )
    )
}

/// The errno values we sort on (Linux).
mod libc_errno {
    pub const ENOENT: i32 = 2;
    pub const EIO: i32 = 5;
    pub const ENXIO: i32 = 6;
    pub const EBADF: i32 = 9;
    pub const EBUSY: i32 = 16;
    pub const ENODEV: i32 = 19;
    pub const EACCES: i32 = 13;
    pub const ESHUTDOWN: i32 = 108;
}

fn classify(what: &str, e: io::Error) -> CaptureError {
    if e.kind() == io::ErrorKind::Interrupted {
        CaptureError::Interrupted
    } else if is_lost(&e) {
        CaptureError::Lost(format!("{what}: {e}"))
    } else {
        CaptureError::Other(format!("{what}: {e}"))
    }
}

/// The `--format` names and their V4L2 four-character codes.
pub const FORMATS: &[(&str, &[u8; 4])] = &[
    ("yuyv", b"YUYV"),
    ("uyvy", b"UYVY"),
    ("rgb3", b"RGB3"),
    ("bgr3", b"BGR3"),
    ("grey", b"GREY"),
    ("mjpg", b"MJPG"),
];

pub fn parse_format(s: &str) -> Result<FourCC> {
    let l = s.to_ascii_lowercase();
    FORMATS
        .iter()
        .find(|(n, _)| *n == l || (l == "gray" && *n == "grey") || (l == "mjpeg" && *n == "mjpg"))
        .map(|(_, c)| FourCC::new(c))
        .ok_or_else(|| {
            let names: Vec<&str> = FORMATS.iter().map(|f| f.0).collect();
            anyhow!(
                "--format {s:?}: not supported; use one of {}",
                names.join(", ")
            )
        })
}

/// The wire format of a V4L2 four-character code.
pub fn wire_of(fourcc: FourCC) -> Option<Wire> {
    Some(match &fourcc.repr {
        b"YUYV" => Wire::Raw(PixelFormat::Yuyv),
        b"UYVY" => Wire::Raw(PixelFormat::Uyvy),
        b"RGB3" => Wire::Raw(PixelFormat::Rgb24),
        b"BGR3" => Wire::Raw(PixelFormat::Bgr24),
        b"GREY" => Wire::Raw(PixelFormat::Gray8),
        b"MJPG" | b"JPEG" => Wire::Mjpeg,
        _ => return None,
    })
}

/// What `run` asks of a V4L2 device.
#[derive(Clone, Debug)]
pub struct Request {
    pub device: PathBuf,
    pub size: Option<(u32, u32)>,
    pub fps: u32,
    pub fourcc: Option<FourCC>,
    /// Lock exposure, gain and white balance (auto exposure chases the
    /// laser and ruins thresholds).
    pub lock: bool,
    pub exposure: Option<i64>,
    pub buffers: u32,
}

/// V4L2 mmap streaming.
pub struct V4lSource {
    req: Request,
    path: PathBuf,
    card: String,
    geom: Geometry,
    // Field order matters: the stream unmaps before the device closes.
    stream: Option<Stream<'static>>,
    dev: Option<Device>,
    started: bool,
}

/// Opens a device by path with errors that say what would fix them.
fn open_device(path: &Path) -> Result<Device> {
    Device::with_path(path).map_err(|e| {
        let fix = match e.raw_os_error() {
            Some(libc_errno::ENOENT) => "no such device; `laserline devices` lists the cameras",
            Some(libc_errno::EACCES) => "permission denied; add the user to the `video` group",
            Some(libc_errno::EBUSY) => "busy; another program is using the camera",
            _ => "cannot open",
        };
        anyhow!("{}: {fix} ({e})", path.display())
    })
}

impl V4lSource {
    /// Opens, negotiates and starts streaming.
    pub fn open(req: Request) -> Result<V4lSource> {
        let path = req.device.clone();
        let (dev, geom, card) = negotiate(&path, &req, true)?;
        let mut s = V4lSource {
            req,
            path,
            card,
            geom,
            stream: None,
            dev: Some(dev),
            started: false,
        };
        s.start().map_err(|e| anyhow!("{e}"))?;
        Ok(s)
    }

    fn start(&mut self) -> Result<(), CaptureError> {
        let dev = self
            .dev
            .as_ref()
            .ok_or_else(|| CaptureError::Lost("device closed".into()))?;
        let mut stream = Stream::with_buffers(dev, Type::VideoCapture, self.req.buffers.max(2))
            .map_err(|e| {
                if e.raw_os_error() == Some(libc_errno::EBUSY) {
                    CaptureError::Other(format!(
                        "{}: busy; another program is streaming from it (close it and retry)",
                        self.path.display()
                    ))
                } else {
                    classify(
                        &format!("{}: cannot allocate buffers", self.path.display()),
                        e,
                    )
                }
            })?;
        // Queue every buffer but the first: the stream's own `next` queues
        // its current buffer before dequeuing, so buffer 0 goes in on the
        // first call. Starting here lets us poll with our own timeout.
        let n = self.req.buffers.max(2) as usize;
        for i in 1..n {
            CaptureStream::queue(&mut stream, i).map_err(|e| classify("queue buffer", e))?;
        }
        stream
            .start()
            .map_err(|e| classify(&format!("{}: stream on", self.path.display()), e))?;
        self.stream = Some(stream);
        self.started = false;
        Ok(())
    }

    fn close(&mut self) {
        // `v4l` panics in drop on errors other than ENODEV; a vanished
        // device can give others, and a panic here must not skip the safe
        // state of the outputs.
        if let Some(s) = self.stream.take() {
            let prev = std::panic::take_hook();
            std::panic::set_hook(Box::new(|_| {}));
            let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || drop(s)));
            std::panic::set_hook(prev);
        }
        self.dev = None;
    }
}

impl Drop for V4lSource {
    fn drop(&mut self) {
        self.close();
    }
}

/// Applies the request to an open device; returns the geometry the driver
/// gave and the card name.
fn negotiate(path: &Path, req: &Request, verbose: bool) -> Result<(Device, Geometry, String)> {
    let dev = open_device(path)?;
    let caps = dev
        .query_caps()
        .map_err(|e| anyhow!("{}: not a V4L2 device ({e})", path.display()))?;
    let cap = v4l::capability::Flags::VIDEO_CAPTURE;
    if !caps.capabilities.contains(cap)
        || !caps
            .capabilities
            .contains(v4l::capability::Flags::STREAMING)
    {
        bail!(
            "{}: {} is not a streaming capture device; `laserline devices` lists the cameras",
            path.display(),
            caps.card
        );
    }
    let mut fmt = dev
        .format()
        .map_err(|e| anyhow!("{}: cannot read the format ({e})", path.display()))?;
    let mut want = fmt;
    if let Some((w, h)) = req.size {
        want.width = w;
        want.height = h;
    }
    if let Some(fc) = req.fourcc {
        want.fourcc = fc;
    }
    if req.size.is_some() || req.fourcc.is_some() || wire_of(fmt.fourcc).is_none() {
        if req.fourcc.is_none() && wire_of(fmt.fourcc).is_none() {
            want.fourcc = FourCC::new(b"YUYV");
        }
        fmt = dev.set_format(&want).map_err(|e| {
            if e.raw_os_error() == Some(libc_errno::EBUSY) {
                anyhow!(
                    "{}: busy; another program is streaming from it (close it and retry)",
                    path.display()
                )
            } else {
                anyhow!(
                    "{}: cannot set format {}x{} {} ({e})",
                    path.display(),
                    want.width,
                    want.height,
                    want.fourcc
                )
            }
        })?;
        if verbose
            && (fmt.width != want.width || fmt.height != want.height || fmt.fourcc != want.fourcc)
        {
            eprintln!(
                "laserline: {}: asked for {}x{} {}, the driver gave {}x{} {}",
                path.display(),
                want.width,
                want.height,
                want.fourcc,
                fmt.width,
                fmt.height,
                fmt.fourcc
            );
        }
    }
    let Some(wire) = wire_of(fmt.fourcc) else {
        let offered: Vec<String> = dev
            .enum_formats()
            .unwrap_or_default()
            .iter()
            .map(|d| d.fourcc.to_string())
            .collect();
        bail!(
            "{}: format {} is not supported; pass --format with one of yuyv, uyvy, rgb3, bgr3, grey, mjpg (the device offers {})",
            path.display(),
            fmt.fourcc,
            offered.join(", ")
        );
    };
    if let Wire::Raw(pf) = wire {
        if (fmt.stride as usize) < pf.row_bytes(fmt.width as usize) {
            bail!(
                "{}: driver reports {} bytes per row, fewer than {}x{} {} needs",
                path.display(),
                fmt.stride,
                fmt.width,
                fmt.height,
                fmt.fourcc
            );
        }
    }
    let mut fps = req.fps as f64;
    match dev.set_params(&v4l::video::capture::Parameters::with_fps(req.fps)) {
        Ok(p) if p.interval.numerator > 0 && p.interval.denominator > 0 => {
            let got = p.interval.denominator as f64 / p.interval.numerator as f64;
            if verbose && (got - fps).abs() > 0.5 {
                eprintln!(
                    "laserline: {}: asked for {} fps, the driver gave {got:.1}",
                    path.display(),
                    req.fps
                );
            }
            fps = got;
        }
        Ok(_) => {}
        Err(e) => {
            if verbose {
                eprintln!(
                    "laserline: {}: cannot set the frame rate ({e}); assuming {fps} fps",
                    path.display()
                );
            }
        }
    }
    lock_controls(&dev, path, req, verbose)?;
    let geom = Geometry {
        width: fmt.width,
        height: fmt.height,
        stride: fmt.stride as usize,
        wire,
        fps,
    };
    Ok((dev, geom, caps.card))
}

const CID_AUTO_WHITE_BALANCE: u32 = 0x0098_090c;
const CID_EXPOSURE: u32 = 0x0098_0911;
const CID_AUTOGAIN: u32 = 0x0098_0912;
const CID_EXPOSURE_AUTO: u32 = 0x009a_0901;
const CID_EXPOSURE_ABSOLUTE: u32 = 0x009a_0902;
const CID_WHITE_BALANCE_PRESET: u32 = 0x009a_0914;
/// `V4L2_EXPOSURE_MANUAL`.
const EXPOSURE_MANUAL: i64 = 1;

fn value_for(d: &Description, v: i64) -> Value {
    if d.typ == CtrlType::Boolean {
        Value::Boolean(v != 0)
    } else {
        Value::Integer(v)
    }
}

/// Turns off automatic exposure, gain and white balance where the driver
/// offers the controls, and sets `--exposure`.
fn lock_controls(dev: &Device, path: &Path, req: &Request, verbose: bool) -> Result<()> {
    let ctrls = dev.query_controls().unwrap_or_default();
    let find = |id| ctrls.iter().find(|d| d.id == id);
    let mut done = Vec::new();
    let mut set = |d: &Description, v: i64, what: &str| {
        let inactive = d.flags.contains(v4l::control::Flags::READ_ONLY)
            || d.flags.contains(v4l::control::Flags::DISABLED);
        if inactive {
            return;
        }
        match dev.set_control(Control {
            id: d.id,
            value: value_for(d, v),
        }) {
            Ok(()) => done.push(what.to_string()),
            Err(e) => {
                if verbose {
                    eprintln!("laserline: {}: cannot set {} ({e})", path.display(), d.name)
                }
            }
        }
    };
    if req.lock {
        if let Some(d) = find(CID_EXPOSURE_AUTO) {
            set(d, EXPOSURE_MANUAL, "exposure manual");
        }
        if let Some(d) = find(CID_AUTOGAIN) {
            set(d, 0, "auto gain off");
        }
        if let Some(d) = find(CID_AUTO_WHITE_BALANCE) {
            set(d, 0, "auto white balance off");
        }
        if let Some(d) = find(CID_WHITE_BALANCE_PRESET) {
            set(d, 0, "white balance preset manual");
        }
    }
    if let Some(v) = req.exposure {
        let d = find(CID_EXPOSURE_ABSOLUTE)
            .or_else(|| find(CID_EXPOSURE))
            .ok_or_else(|| {
                anyhow!(
                    "--exposure {v}: {} has no exposure control; leave --exposure out",
                    path.display()
                )
            })?;
        if v < d.minimum || v > d.maximum {
            bail!(
                "--exposure {v}: {} accepts {}..={} ({})",
                path.display(),
                d.minimum,
                d.maximum,
                d.name
            );
        }
        set(d, v, &format!("exposure {v}"));
    }
    if verbose {
        if done.is_empty() {
            if req.lock {
                eprintln!(
                    "laserline: {}: no exposure, gain or white balance controls to lock",
                    path.display()
                );
            }
        } else {
            eprintln!("laserline: {}: {}", path.display(), done.join(", "));
        }
    }
    Ok(())
}

impl FrameSource for V4lSource {
    fn geometry(&self) -> Geometry {
        self.geom
    }

    fn name(&self) -> String {
        self.path.display().to_string()
    }

    fn next_frame(&mut self, timeout: Duration) -> Result<Next<'_>, CaptureError> {
        let name = self.path.display().to_string();
        let stream = self
            .stream
            .as_mut()
            .ok_or_else(|| CaptureError::Lost(format!("{name}: not streaming")))?;
        let ms = timeout.as_millis().min(i32::MAX as u128) as i32;
        // Poll ourselves: `Stream::next` re-queues its buffer before
        // waiting, so a timeout inside it would queue the buffer twice.
        match stream.handle().poll(0x001 /* POLLIN */, ms) {
            Ok(0) => return Ok(Next::Timeout),
            Ok(_) => {}
            Err(e) => return Err(classify(&name, e)),
        }
        self.started = true;
        let (data, meta) = stream.next().map_err(|e| classify(&name, e))?;
        let used = (meta.bytesused as usize).min(data.len());
        let used = if used == 0 { data.len() } else { used };
        Ok(Next::Frame(Captured {
            data: &data[..used],
            seq: meta.sequence,
            t_ms: meta.timestamp.sec as f64 * 1e3 + meta.timestamp.usec as f64 / 1e3,
            corrupt: meta.flags.contains(Flags::ERROR),
        }))
    }

    fn reconnect(&mut self) -> Result<(), CaptureError> {
        self.close();
        // The same path first; a re-bound device may come back under a new
        // /dev/videoN, so then look for the same card name.
        let mut candidates = vec![self.path.clone()];
        for n in v4l::context::enum_devices() {
            if n.path() != self.path && n.name().as_deref() == Some(self.card.as_str()) {
                candidates.push(n.path().to_path_buf());
            }
        }
        let mut last = format!("{}: not there", self.path.display());
        for p in candidates {
            match negotiate(&p, &self.req, false) {
                Ok((dev, geom, card)) if card == self.card => {
                    if geom.width != self.geom.width
                        || geom.height != self.geom.height
                        || geom.wire != self.geom.wire
                    {
                        return Err(CaptureError::Other(format!(
                            "{}: came back as {}x{} {:?}, was {}x{} {:?}",
                            p.display(),
                            geom.width,
                            geom.height,
                            geom.wire,
                            self.geom.width,
                            self.geom.height,
                            self.geom.wire
                        )));
                    }
                    self.dev = Some(dev);
                    self.geom = geom;
                    self.path = p;
                    return self.start();
                }
                Ok((_, _, card)) => {
                    last = format!("{}: now a different camera ({card})", p.display())
                }
                Err(e) => last = format!("{e:#}"),
            }
        }
        Err(CaptureError::Lost(last))
    }
}

/// Raw frames of a fixed size on standard input (`rpicam-vid ... -o - |`).
/// A reader thread fills buffers so the run loop can wait with a timeout.
pub struct StdinSource {
    geom: Geometry,
    rx: mpsc::Receiver<io::Result<Option<Vec<u8>>>>,
    recycle: mpsc::SyncSender<Vec<u8>>,
    current: Option<Vec<u8>>,
    seq: u32,
    t0: std::time::Instant,
    ended: bool,
}

impl StdinSource {
    /// Frames of `frame_bytes` each (at least `format`'s `width × height`;
    /// more for I420, whose chroma planes follow the luma rows read here).
    pub fn new(
        width: u32,
        height: u32,
        format: PixelFormat,
        frame_bytes: usize,
        fps: f64,
    ) -> StdinSource {
        Self::from_reader(
            Box::new(io::stdin()),
            width,
            height,
            format,
            frame_bytes,
            fps,
        )
    }

    pub fn from_reader(
        mut input: Box<dyn Read + Send>,
        width: u32,
        height: u32,
        format: PixelFormat,
        frame_bytes: usize,
        fps: f64,
    ) -> StdinSource {
        let stride = format.row_bytes(width as usize);
        let size = frame_bytes.max(stride * height as usize);
        let (tx, rx) = mpsc::sync_channel(2);
        let (recycle, free) = mpsc::sync_channel::<Vec<u8>>(4);
        std::thread::spawn(move || loop {
            let mut buf = free.try_recv().unwrap_or_else(|_| vec![0; size]);
            let mut got = 0;
            while got < size {
                match input.read(&mut buf[got..]) {
                    Ok(0) => break,
                    Ok(n) => got += n,
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        return;
                    }
                }
            }
            let msg = if got == size {
                Ok(Some(buf))
            } else if got == 0 {
                Ok(None)
            } else {
                Err(io::Error::new(
                    io::ErrorKind::UnexpectedEof,
                    format!("short last frame: {got} of {size} bytes"),
                ))
            };
            let last = !matches!(msg, Ok(Some(_)));
            if tx.send(msg).is_err() || last {
                return;
            }
        });
        StdinSource {
            geom: Geometry {
                width,
                height,
                stride,
                wire: Wire::Raw(format),
                fps,
            },
            rx,
            recycle,
            current: None,
            seq: 0,
            t0: std::time::Instant::now(),
            ended: false,
        }
    }
}

impl FrameSource for StdinSource {
    fn geometry(&self) -> Geometry {
        self.geom
    }

    fn name(&self) -> String {
        "stdin".into()
    }

    fn next_frame(&mut self, timeout: Duration) -> Result<Next<'_>, CaptureError> {
        if self.ended {
            return Ok(Next::End);
        }
        if let Some(b) = self.current.take() {
            let _ = self.recycle.try_send(b);
        }
        match self.rx.recv_timeout(timeout) {
            Ok(Ok(Some(buf))) => {
                let seq = self.seq;
                self.seq += 1;
                let buf = self.current.insert(buf);
                Ok(Next::Frame(Captured {
                    data: buf,
                    seq,
                    t_ms: self.t0.elapsed().as_secs_f64() * 1e3,
                    corrupt: false,
                }))
            }
            Ok(Ok(None)) | Err(mpsc::RecvTimeoutError::Disconnected) => {
                self.ended = true;
                Ok(Next::End)
            }
            Ok(Err(e)) => {
                self.ended = true;
                Err(CaptureError::Other(format!("stdin: {e}")))
            }
            Err(mpsc::RecvTimeoutError::Timeout) => Ok(Next::Timeout),
        }
    }

    fn reconnect(&mut self) -> Result<(), CaptureError> {
        Err(CaptureError::Other("stdin cannot be reopened".into()))
    }
}

/// `laserline devices`: every V4L2 node with its formats and sizes.
pub fn list_devices(out: &mut dyn io::Write) -> Result<usize> {
    let mut nodes = v4l::context::enum_devices();
    nodes.sort_by_key(|n| n.index());
    if nodes.is_empty() {
        writeln!(out, "no V4L2 devices (/dev/video* is empty); is the camera connected and its driver loaded?")?;
        return Ok(0);
    }
    for n in &nodes {
        let path = n.path().display().to_string();
        let dev = match Device::with_path(n.path()) {
            Ok(d) => d,
            Err(e) => {
                writeln!(out, "{path}: cannot open ({e})")?;
                continue;
            }
        };
        let Ok(caps) = dev.query_caps() else {
            writeln!(out, "{path}: not a V4L2 device")?;
            continue;
        };
        let capture = caps
            .capabilities
            .contains(v4l::capability::Flags::VIDEO_CAPTURE);
        writeln!(
            out,
            "{path}: {} ({}, {}){}",
            caps.card,
            caps.driver,
            caps.bus,
            if capture { "" } else { " - not a capture node" }
        )?;
        if !capture {
            continue;
        }
        for f in dev.enum_formats().unwrap_or_default() {
            let ok = if wire_of(f.fourcc).is_some() {
                ""
            } else {
                "  (not supported)"
            };
            writeln!(out, "  {} {}{ok}", f.fourcc, f.description)?;
            let mut sizes = Vec::new();
            for s in dev.enum_framesizes(f.fourcc).unwrap_or_default() {
                match s.size {
                    FrameSizeEnum::Discrete(d) => sizes.push(format!("{}x{}", d.width, d.height)),
                    FrameSizeEnum::Stepwise(st) => sizes.push(format!(
                        "{}x{}..{}x{} step {}x{}",
                        st.min_width,
                        st.min_height,
                        st.max_width,
                        st.max_height,
                        st.step_width,
                        st.step_height
                    )),
                }
            }
            if !sizes.is_empty() {
                writeln!(out, "    {}", sizes.join(" "))?;
            }
        }
    }
    Ok(nodes.len())
}
