//! `vmprobe`: the small V4L2 tool the vivid VM tests run inside the guest.
//!
//! It proves the capture path without `laserline` (so the VM harness can be
//! checked on its own), sets vivid's controls and inputs, and writes
//! simulated laser frames to vivid's output node for the loop-back test.
//! The same frames can be rendered as PPM on the host, so `laserline replay`
//! can confirm their expected decisions there.
//!
//! Usage (every failure prints `vmprobe: error: ...` and exits 1):
//!   vmprobe capture DEV FOURCC WxH N [TIMEOUT_MS]
//!   vmprobe input DEV INDEX | vmprobe output DEV INDEX
//!   vmprobe ctrl DEV NAME VALUE       (VALUE: integer, true, false, or press)
//!   vmprobe ctrls DEV                 (lists the controls)
//!   vmprobe write DEV WxH PATTERN SECONDS
//!   vmprobe render WxH PATTERN FILE.ppm
//!   vmprobe stamp                     (copies stdin to stdout, each line
//!                                      prefixed with the boot clock in ms)
//!   vmprobe now                       (prints the boot clock in ms)
//! PATTERN: `clear` (an unbroken laser line), `gap-left` (the line is missing
//! over the left half of the default corridor) or `none` (no line at all).

use std::io::{self, Write};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use v4l::buffer::Type;
use v4l::control::{Control, Type as CtrlType, Value};
use v4l::io::traits::CaptureStream;
use v4l::prelude::*;
use v4l::video::{Capture, Output};
use v4l::FourCC;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vmprobe: error: {e}");
            ExitCode::from(1)
        }
    }
}

type Res<T> = Result<T, String>;

fn run(args: &[String]) -> Res<()> {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    match a.as_slice() {
        ["capture", dev, fourcc, size, n] => capture(dev, fourcc, size, n, "5000"),
        ["capture", dev, fourcc, size, n, t] => capture(dev, fourcc, size, n, t),
        ["input", dev, i] => select(dev, i, false),
        ["output", dev, i] => select(dev, i, true),
        ["ctrl", dev, name, value] => set_ctrl(dev, name, value),
        ["ctrls", dev] => list_ctrls(dev),
        ["write", dev, size, pattern, secs] => write(dev, size, pattern, secs),
        ["render", size, pattern, file] => render(size, pattern, file),
        ["stamp"] => stamp(),
        ["now"] => {
            println!("{}", boot_ms());
            Ok(())
        }
        _ => Err(format!(
            "bad arguments {a:?}; see the usage at the top of tests/vm/probe/src/main.rs"
        )),
    }
}

fn open(dev: &str) -> Res<Device> {
    Device::with_path(dev).map_err(|e| format!("{dev}: open: {e}"))
}

fn parse_size(s: &str) -> Res<(u32, u32)> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("size {s:?}: expected WxH"))?;
    let w: u32 = w.parse().map_err(|_| format!("size {s:?}: bad width"))?;
    let h: u32 = h.parse().map_err(|_| format!("size {s:?}: bad height"))?;
    if w == 0 || h == 0 || !w.is_multiple_of(2) || w > 8192 || h > 8192 {
        return Err(format!("size {s:?}: need even width, 0 < W,H <= 8192"));
    }
    Ok((w, h))
}

fn parse_num<T: std::str::FromStr>(what: &str, s: &str) -> Res<T> {
    s.parse().map_err(|_| format!("{what} {s:?}: not a number"))
}

fn fourcc(s: &str) -> Res<FourCC> {
    let b = s.as_bytes();
    if b.len() != 4 {
        return Err(format!("fourcc {s:?}: expected 4 characters, e.g. YUYV"));
    }
    Ok(FourCC::new(&[b[0], b[1], b[2], b[3]]))
}

/// Streams N frames by mmap and checks each one is full-sized.
fn capture(dev: &str, fcc: &str, size: &str, n: &str, timeout_ms: &str) -> Res<()> {
    let (w, h) = parse_size(size)?;
    let n: u32 = parse_num("frame count", n)?;
    let timeout_ms: u64 = parse_num("timeout", timeout_ms)?;
    let d = open(dev)?;
    let mut fmt = Capture::format(&d).map_err(|e| format!("{dev}: G_FMT: {e}"))?;
    fmt.width = w;
    fmt.height = h;
    fmt.fourcc = fourcc(fcc)?;
    // Let the driver choose the line stride: vivid keeps a larger one left
    // over from the previous format.
    fmt.stride = 0;
    fmt.size = 0;
    let got = Capture::set_format(&d, &fmt).map_err(|e| format!("{dev}: S_FMT: {e}"))?;
    if got.width != w || got.height != h || got.fourcc != fmt.fourcc {
        return Err(format!(
            "{dev}: asked {w}x{h} {fcc}, driver gave {}x{} {}",
            got.width, got.height, got.fourcc
        ));
    }
    let mut stream = MmapStream::with_buffers(&d, Type::VideoCapture, 4)
        .map_err(|e| format!("{dev}: REQBUFS: {e}"))?;
    stream.set_timeout(Duration::from_millis(timeout_ms));
    let t0 = Instant::now();
    let mut last_seq = None;
    for i in 0..n {
        let (buf, meta) = stream
            .next()
            .map_err(|e| format!("{dev}: frame {i}: {e}"))?;
        let used = meta.bytesused as usize;
        if used != got.size as usize || buf.len() < used {
            return Err(format!(
                "{dev}: frame {i}: {used} bytes used, expected {}",
                got.size
            ));
        }
        if let Some(prev) = last_seq {
            if meta.sequence <= prev {
                return Err(format!(
                    "{dev}: frame {i}: sequence {} after {prev}",
                    meta.sequence
                ));
            }
        }
        last_seq = Some(meta.sequence);
        let distinct = distinct_bytes(&buf[..used]);
        let rows = if got.fourcc == FourCC::new(b"YUYV") {
            // Mean V (red chroma) on the row where the simulated laser line
            // lies and on a floor row: tells looped laser frames from the
            // driver's own test pattern.
            let v = |row: u32| mean_v(&buf[..used], got.stride, row);
            format!(" v80={} v50={}", v(h * 4 / 5), v(h / 2))
        } else {
            String::new()
        };
        println!(
            "frame {i} seq={} bytes={used} distinct={distinct}{rows}",
            meta.sequence
        );
    }
    let ms = t0.elapsed().as_millis().max(1);
    println!(
        "captured {n} {w}x{h} {} in {ms} ms ({:.1} fps)",
        got.fourcc,
        n as f64 * 1000.0 / ms as f64
    );
    Ok(())
}

/// How many different byte values a frame holds: a test pattern has many,
/// a blank or unwritten buffer one.
fn distinct_bytes(b: &[u8]) -> usize {
    let mut seen = [false; 256];
    for &x in b {
        seen[x as usize] = true;
    }
    seen.iter().filter(|&&s| s).count()
}

/// Mean of the V samples of one YUYV row.
fn mean_v(frame: &[u8], stride: u32, row: u32) -> u32 {
    let start = (stride * row) as usize;
    let Some(line) = frame.get(start..start + stride as usize) else {
        return 0;
    };
    let (sum, n) = line
        .chunks_exact(4)
        .fold((0u64, 0u64), |(s, n), p| (s + p[3] as u64, n + 1));
    sum.checked_div(n).unwrap_or(0) as u32
}

fn select(dev: &str, index: &str, output: bool) -> Res<()> {
    let mut i: i32 = parse_num("index", index)?;
    let d = open(dev)?;
    let (req, name) = if output {
        (v4l::v4l2::vidioc::VIDIOC_S_OUTPUT, "S_OUTPUT")
    } else {
        (v4l::v4l2::vidioc::VIDIOC_S_INPUT, "S_INPUT")
    };
    // SAFETY: S_INPUT/S_OUTPUT take a pointer to one int, which lives here.
    unsafe { v4l::v4l2::ioctl(d.handle().fd(), req, &mut i as *mut i32 as *mut _) }
        .map_err(|e| format!("{dev}: {name} {i}: {e}"))?;
    println!("{dev}: {name} {i}");
    Ok(())
}

fn list_ctrls(dev: &str) -> Res<()> {
    let d = open(dev)?;
    let ctrls = d
        .query_controls()
        .map_err(|e| format!("{dev}: QUERYCTRL: {e}"))?;
    for c in ctrls {
        println!(
            "{:#010x} {:?} {:?} [{}..{}]",
            c.id, c.typ, c.name, c.minimum, c.maximum
        );
    }
    Ok(())
}

fn set_ctrl(dev: &str, name: &str, value: &str) -> Res<()> {
    let d = open(dev)?;
    let ctrls = d
        .query_controls()
        .map_err(|e| format!("{dev}: QUERYCTRL: {e}"))?;
    let c = ctrls
        .iter()
        .find(|c| c.name.eq_ignore_ascii_case(name))
        .ok_or_else(|| format!("{dev}: no control named {name:?}"))?;
    let v = match (c.typ, value) {
        (CtrlType::Button, "press") => Value::None,
        (CtrlType::Boolean, "true" | "1") => Value::Boolean(true),
        (CtrlType::Boolean, "false" | "0") => Value::Boolean(false),
        (CtrlType::Integer | CtrlType::Menu | CtrlType::Integer64, v) => {
            Value::Integer(parse_num("control value", v)?)
        }
        (t, v) => {
            return Err(format!(
                "{dev}: control {name:?} is {t:?}; value {v:?} unusable"
            ))
        }
    };
    d.set_control(Control { id: c.id, value: v })
        .map_err(|e| format!("{dev}: set {name:?} = {value}: {e}"))?;
    println!("{dev}: {name:?} = {value}");
    Ok(())
}

/// One simulated camera frame as RGB: a dark floor with a red laser line at
/// 80 % of the height, the line broken where the pattern says.
fn render_rgb(w: u32, h: u32, pattern: &str) -> Res<Vec<u8>> {
    let gap: Option<(f32, f32)> = match pattern {
        "clear" => None,
        "gap-left" => Some((0.25, 0.52)),
        "none" => Some((0.0, 1.0)),
        _ => {
            return Err(format!(
                "pattern {pattern:?}: expected clear, gap-left or none"
            ))
        }
    };
    let (wu, hu) = (w as usize, h as usize);
    let mut rgb = vec![0u8; wu * hu * 3];
    let line = (h as f32 * 0.80) as usize;
    for y in 0..hu {
        for x in 0..wu {
            // Floor: dim grey with a little texture so the frame is not flat.
            let t = ((x * 7 + y * 13) % 11) as u8;
            let mut px = [40 + t, 42 + t, 45 + t];
            let fx = x as f32 / w as f32;
            let in_gap = gap.is_some_and(|(a, b)| fx >= a && fx < b);
            let dy = y.abs_diff(line);
            if !in_gap && dy <= 2 {
                px = if dy <= 1 {
                    [240, 40, 40]
                } else {
                    [160, 50, 50]
                };
            }
            rgb[(y * wu + x) * 3..][..3].copy_from_slice(&px);
        }
    }
    Ok(rgb)
}

/// BT.601 limited-range RGB to YUYV, two pixels share U and V.
fn rgb_to_yuyv(rgb: &[u8], w: u32, h: u32) -> Vec<u8> {
    let (wu, hu) = (w as usize, h as usize);
    let mut out = vec![0u8; wu * hu * 2];
    let y_of = |p: &[u8]| {
        let (r, g, b) = (p[0] as f32, p[1] as f32, p[2] as f32);
        (16.0 + 0.257 * r + 0.504 * g + 0.098 * b).round() as u8
    };
    for y in 0..hu {
        for x in (0..wu).step_by(2) {
            let p0 = &rgb[(y * wu + x) * 3..][..3];
            let p1 = &rgb[(y * wu + x + 1) * 3..][..3];
            let avg = |i: usize| (p0[i] as f32 + p1[i] as f32) / 2.0;
            let (r, g, b) = (avg(0), avg(1), avg(2));
            let u = (128.0 - 0.148 * r - 0.291 * g + 0.439 * b).round() as u8;
            let v = (128.0 + 0.439 * r - 0.368 * g - 0.071 * b).round() as u8;
            let o = &mut out[(y * wu + x) * 2..][..4];
            o.copy_from_slice(&[y_of(p0), u, y_of(p1), v]);
        }
    }
    out
}

fn render(size: &str, pattern: &str, file: &str) -> Res<()> {
    let (w, h) = parse_size(size)?;
    let rgb = render_rgb(w, h, pattern)?;
    let mut f = std::fs::File::create(file).map_err(|e| format!("{file}: {e}"))?;
    write!(f, "P6\n{w} {h}\n255\n")
        .and_then(|_| f.write_all(&rgb))
        .map_err(|e| format!("{file}: {e}"))?;
    Ok(())
}

/// Streams the pattern to an output node for SECONDS (0: until killed).
///
/// All buffers stay queued (each one is re-queued as soon as the driver hands
/// it back, its content unchanged), so whenever vivid's capture side looks
/// for an output frame to loop back it finds one.
fn write(dev: &str, size: &str, pattern: &str, secs: &str) -> Res<()> {
    use v4l::v4l2::{ioctl, vidioc};
    use v4l::v4l_sys::{v4l2_buffer, v4l2_requestbuffers};
    const NBUF: u32 = 4;
    const V4L2_MEMORY_MMAP: u32 = 1;
    const V4L2_FIELD_NONE: u32 = 1;
    let (w, h) = parse_size(size)?;
    let secs: f64 = parse_num("seconds", secs)?;
    let frame = rgb_to_yuyv(&render_rgb(w, h, pattern)?, w, h);
    let d = open(dev)?;
    let mut fmt = Output::format(&d).map_err(|e| format!("{dev}: G_FMT: {e}"))?;
    fmt.width = w;
    fmt.height = h;
    fmt.fourcc = FourCC::new(b"YUYV");
    fmt.stride = 0;
    fmt.size = 0;
    let got = Output::set_format(&d, &fmt).map_err(|e| format!("{dev}: S_FMT: {e}"))?;
    if got.width != w || got.height != h || got.fourcc != fmt.fourcc || got.stride != w * 2 {
        return Err(format!(
            "{dev}: asked {w}x{h} YUYV (stride {}), driver gave {}x{} {} (stride {})",
            w * 2,
            got.width,
            got.height,
            got.fourcc,
            got.stride
        ));
    }
    let fd = d.handle().fd();
    let typ = Type::VideoOutput as u32;
    // SAFETY (all blocks below): each ioctl gets a pointer to a zero-initialised
    // struct of the type that request takes, living on this stack frame; the
    // mapped buffers are written only within the length the driver reported
    // and stay mapped until the process exits.
    let mut req: v4l2_requestbuffers = unsafe { std::mem::zeroed() };
    req.count = NBUF;
    req.type_ = typ;
    req.memory = V4L2_MEMORY_MMAP;
    unsafe { ioctl(fd, vidioc::VIDIOC_REQBUFS, &mut req as *mut _ as *mut _) }
        .map_err(|e| format!("{dev}: REQBUFS: {e}"))?;
    if req.count == 0 {
        return Err(format!("{dev}: REQBUFS gave no buffers"));
    }
    let desc = |index: u32| {
        let mut b: v4l2_buffer = unsafe { std::mem::zeroed() };
        b.index = index;
        b.type_ = typ;
        b.memory = V4L2_MEMORY_MMAP;
        b
    };
    for i in 0..req.count {
        let mut b = desc(i);
        unsafe { ioctl(fd, vidioc::VIDIOC_QUERYBUF, &mut b as *mut _ as *mut _) }
            .map_err(|e| format!("{dev}: QUERYBUF {i}: {e}"))?;
        let len = b.length as usize;
        let ptr = unsafe {
            v4l::v4l2::mmap(
                std::ptr::null_mut(),
                len,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                fd,
                b.m.offset as _,
            )
        }
        .map_err(|e| format!("{dev}: mmap {i}: {e}"))?;
        let n = frame.len().min(len);
        unsafe { std::ptr::copy_nonoverlapping(frame.as_ptr(), ptr as *mut u8, n) };
        b.bytesused = n as u32;
        b.field = V4L2_FIELD_NONE;
        unsafe { ioctl(fd, vidioc::VIDIOC_QBUF, &mut b as *mut _ as *mut _) }
            .map_err(|e| format!("{dev}: QBUF {i}: {e}"))?;
    }
    let mut t = typ as i32;
    unsafe { ioctl(fd, vidioc::VIDIOC_STREAMON, &mut t as *mut _ as *mut _) }
        .map_err(|e| format!("{dev}: STREAMON: {e}"))?;
    let t0 = Instant::now();
    let mut frames = 0u64;
    loop {
        match d.handle().poll(libc::POLLOUT, 5000) {
            Ok(0) => return Err(format!("{dev}: no buffer came back within 5 s")),
            Ok(_) => {}
            Err(e) => return Err(format!("{dev}: poll: {e}")),
        }
        let mut b = desc(0);
        unsafe { ioctl(fd, vidioc::VIDIOC_DQBUF, &mut b as *mut _ as *mut _) }
            .map_err(|e| format!("{dev}: DQBUF after {frames} frames: {e}"))?;
        b.bytesused = frame.len() as u32;
        b.field = V4L2_FIELD_NONE;
        unsafe { ioctl(fd, vidioc::VIDIOC_QBUF, &mut b as *mut _ as *mut _) }
            .map_err(|e| format!("{dev}: QBUF after {frames} frames: {e}"))?;
        frames += 1;
        if frames == 2 {
            // The driver has taken frames: tell the test script.
            println!("writer streaming {pattern} {w}x{h}");
            let _ = io::stdout().flush();
        }
        if secs > 0.0 && t0.elapsed().as_secs_f64() >= secs {
            break;
        }
    }
    println!("writer done frames={frames}");
    Ok(())
}

/// Milliseconds on CLOCK_BOOTTIME, the clock of /proc/uptime, so times taken
/// by different processes in the guest compare.
fn boot_ms() -> u64 {
    // SAFETY: clock_gettime writes one timespec, which lives here.
    let mut ts: libc::timespec = unsafe { std::mem::zeroed() };
    unsafe { libc::clock_gettime(libc::CLOCK_BOOTTIME, &mut ts) };
    ts.tv_sec as u64 * 1000 + ts.tv_nsec as u64 / 1_000_000
}

/// Time-stamps each line of stdin as it arrives.
fn stamp() -> Res<()> {
    use std::io::BufRead;
    let stdin = io::stdin();
    let mut out = io::stdout().lock();
    for line in stdin.lock().lines() {
        let line = line.map_err(|e| format!("stdin: {e}"))?;
        writeln!(out, "{} {line}", boot_ms())
            .and_then(|_| out.flush())
            .map_err(|e| format!("stdout: {e}"))?;
    }
    Ok(())
}
