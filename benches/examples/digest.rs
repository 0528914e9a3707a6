//! Prints a digest of everything the kernel outputs for raw frames — frame
//! summary, every blob, every column's line point, runner-up and peak —
//! under several configurations, so that a performance change can
//! be checked bit for bit against the code before it:
//!
//! ```text
//! cargo run --release -p laserline-benches --example digest -- W H TOP BOTTOM FILE.rgb...
//! ```
//!
//! Each frame runs in RGB24 and in YUYV (converted), with the defaults and
//! plain scores (`smooth 1, ridge 0`), with an automatic threshold both
//! primed per frame and as a stream, with a fixed one, and minus the
//! previous frame as a laser-off reference. One line per configuration
//! (FNV-1a of the outputs' `Debug` text), then one over all of them.
use laserline_benches::rgb_to_yuyv;
use laserline_kernel::{Config, Detector, PixelFormat, Span, Threshold};
use std::fmt::Write as _;

type Det = Detector<2048, 1024, 2048, 1024>;

fn fnv(h: &mut u64, s: &str) {
    for b in s.bytes() {
        *h ^= b as u64;
        *h = h.wrapping_mul(0x100_0000_01b3);
    }
}

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    assert!(a.len() >= 5, "usage: digest W H TOP BOTTOM FILE.rgb...");
    let n = |i: usize| a[i].parse::<usize>().expect("number");
    let (w, h, top, bottom) = (n(0), n(1), n(2) as u16, n(3) as u16);
    let rgb: Vec<Vec<u8>> = a[4..]
        .iter()
        .map(|p| std::fs::read(p).expect("read"))
        .collect();
    let yuyv: Vec<Vec<u8>> = rgb.iter().map(|f| rgb_to_yuyv(f, w, h)).collect();
    let mut all = 0xcbf2_9ce4_8422_2325u64;
    for (fname, format, frames) in [
        ("rgb24", PixelFormat::Rgb24, &rgb),
        ("yuyv", PixelFormat::Yuyv, &yuyv),
    ] {
        for (cname, smooth, ridge) in [("defaults", None, None), ("plain", Some(1), Some(0))] {
            for mode in ["primed", "stream", "fixed40", "minus"] {
                let mut c = Config::new(w as u16, h as u16, format);
                c.stripe = Span::new(top, bottom);
                c.min_area = 1;
                if let Some(s) = smooth {
                    c.smooth = s;
                }
                if let Some(r) = ridge {
                    c.ridge = r;
                }
                if mode == "fixed40" {
                    c.threshold = Threshold::Fixed(40);
                }
                let mut det = Box::new(Det::new(c).expect("config"));
                let stride = format.row_bytes(w);
                let mut hsh = 0xcbf2_9ce4_8422_2325u64;
                let mut s = String::new();
                for (i, f) in frames.iter().enumerate() {
                    let sum = match mode {
                        "minus" => {
                            let off = &frames[(i + 1) % frames.len()];
                            det.process_frame_minus(f, off, stride, i == 0)
                        }
                        "primed" => det.process_frame(f, stride, true),
                        _ => det.process_frame(f, stride, false),
                    }
                    .expect("frame");
                    s.clear();
                    write!(s, "{sum:?}").unwrap();
                    for b in det.blobs() {
                        write!(s, "{b:?}").unwrap();
                    }
                    let p = det.profile();
                    for x in 0..p.width() {
                        write!(s, "{:?}{:?}{:?}", p.at(x), p.second(x), p.peak(x)).unwrap();
                    }
                    fnv(&mut hsh, &s);
                }
                println!("{fname} {cname} {mode}: {hsh:016x}");
                fnv(&mut all, &format!("{hsh:x}"));
            }
        }
    }
    println!("all: {all:016x}");
}
