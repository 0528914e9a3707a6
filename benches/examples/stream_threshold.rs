//! How far a stream's automatic threshold is from the one a frame primes
//! for itself. A stream samples its statistics while it labels (a quarter
//! of the columns of every fourth row, `Histogram::add_quarter`); priming
//! counts every score of the stripe. Each frame is processed primed, then
//! again as a stream whose statistics are that same frame's, and the two
//! thresholds are compared:
//!
//! ```text
//! cargo run --release -p laserline-benches --example stream_threshold -- W H TOP BOTTOM FILE.rgb...
//! ```
//!
//! On the 85 real photographs (rows 179..310): with the defaults the two
//! are always equal; with plain scores 23 (RGB24) and 26 (YUYV) of 85
//! differ, by at most 4 (one
//! bin of the 75th percentile, times the rule's `noise_k`). Counting every
//! column of every fourth row, as before, 17 and 16 differed, also by at
//! most 4.

use laserline_benches::rgb_to_yuyv;
use laserline_kernel::{Config, Detector, PixelFormat, Span};
/// Room for any frame up to 2048 wide.
type Det = Detector<2048, 1024, 2048, 1024>;
fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n = |i: usize| a[i].parse::<usize>().expect("number");
    let (w, h, top, bottom) = (n(0), n(1), n(2) as u16, n(3) as u16);
    let rgb: Vec<Vec<u8>> = a[4..].iter().map(|p| std::fs::read(p).unwrap()).collect();
    let yuyv: Vec<Vec<u8>> = rgb.iter().map(|f| rgb_to_yuyv(f, w, h)).collect();
    for (fname, format, frames) in [
        ("rgb24", PixelFormat::Rgb24, &rgb),
        ("yuyv", PixelFormat::Yuyv, &yuyv),
    ] {
        for (cname, smooth, ridge) in [("defaults", None, None), ("plain", Some(1), Some(0))] {
            let mut c = Config::new(w as u16, h as u16, format);
            c.stripe = Span::new(top, bottom);
            if let Some(s) = smooth {
                c.smooth = s;
            }
            if let Some(r) = ridge {
                c.ridge = r;
            }
            let mut det = Box::new(Det::new(c).unwrap());
            let stride = format.row_bytes(w);
            let mut diffs = vec![];
            let mut ts = vec![];
            for f in frames.iter() {
                det.process_frame(f, stride, true).unwrap();
                let tp = det.threshold();
                det.process_frame(f, stride, false).unwrap();
                let ts_ = det.threshold();
                diffs.push(ts_ as i32 - tp as i32);
                ts.push(tp);
            }
            diffs.sort();
            let mx = diffs.iter().map(|d| d.abs()).max().unwrap();
            let nz = diffs.iter().filter(|&&d| d != 0).count();
            println!("{fname} {cname}: thresholds {}..{} stream-primed min {} max {} |max| {mx} nonzero {nz}/{}", ts.iter().min().unwrap(), ts.iter().max().unwrap(), diffs[0], diffs[diffs.len()-1], diffs.len());
        }
    }
}
