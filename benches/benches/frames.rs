//! Whole-frame benches: the kernel (`kernel`: the configuration's defaults,
//! with smoothing and ridge scores; `kernel_plain`: plain redness, the work
//! the peers do) against the plain read of the same stripe bytes (the
//! memory floor) and imageproc's connected components, for
//! 320x240 to 1640x1232 frames, stripe 20 % and full height, RGB24 and
//! YUYV, line frames and the noise worst case.
//!
//! `cargo bench -p laserline-benches --bench frames -- 640x480` runs one
//! size; criterion's filter takes any part of the id
//! `frame/<peer>/<size>_<stripe>_<format>_<scene>`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use laserline_benches::{imageproc_peer, memscan, plain, render, stripe_rows, Frame, Scene, SIZES};
use laserline_kernel::{Config, Detector, PixelFormat, Span, Threshold};
use std::hint::black_box;
use std::time::Duration;

/// Large enough for 1640 wide and for the noise worst case without overflow.
type BenchDetector = Detector<2048, 1024, 2048, 65535>;

fn frames(c: &mut Criterion) {
    let mut g = c.benchmark_group("frame");
    g.warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(15);
    for (w, h) in SIZES {
        for (stripe_name, (a, b)) in [("s20", (0.7f32, 0.9f32)), ("full", (0.0, 1.0))] {
            let stripe = stripe_rows(h, a, b);
            for (fname, format) in [("rgb24", PixelFormat::Rgb24), ("yuyv", PixelFormat::Yuyv)] {
                for (sname, scene) in [("line", Scene::Line), ("noise", Scene::Noise)] {
                    let frames: Vec<Frame> = (0..4)
                        .map(|i| render(w, h, format, stripe, scene, i))
                        .collect();
                    let id = format!("{w}x{h}_{stripe_name}_{fname}_{sname}");
                    let stride = frames[0].stride();
                    let bytes = (stripe.1 - stripe.0) * stride;
                    g.throughput(Throughput::Bytes(bytes as u64));
                    let mut cfg = Config::new(w as u16, h as u16, format);
                    cfg.stripe = Span::new(stripe.0 as u16, stripe.1 as u16);
                    cfg.threshold = Threshold::Auto;
                    let mut det = Box::new(BenchDetector::new(cfg).unwrap());
                    det.process_frame(&frames[0].data, stride, true).unwrap();
                    let mut plain_det = Box::new(BenchDetector::new(plain(cfg)).unwrap());
                    plain_det
                        .process_frame(&frames[0].data, stride, true)
                        .unwrap();
                    let mut k = 0usize;
                    g.bench_function(BenchmarkId::new("kernel_plain", &id), |bch| {
                        bch.iter(|| {
                            k = (k + 1) % frames.len();
                            black_box(
                                plain_det
                                    .process_frame(black_box(&frames[k].data), stride, false)
                                    .unwrap(),
                            )
                        })
                    });
                    g.bench_function(BenchmarkId::new("kernel", &id), |bch| {
                        bch.iter(|| {
                            k = (k + 1) % frames.len();
                            black_box(
                                det.process_frame(black_box(&frames[k].data), stride, false)
                                    .unwrap(),
                            )
                        })
                    });
                    g.bench_function(BenchmarkId::new("memscan", &id), |bch| {
                        bch.iter(|| {
                            k = (k + 1) % frames.len();
                            black_box(memscan(black_box(frames[k].rows(stripe.0, stripe.1))))
                        })
                    });
                    // imageproc is slow; time it on the 20 % stripes only.
                    if stripe_name == "s20" && format == PixelFormat::Rgb24 {
                        let mut scratch = Vec::new();
                        let t = det.threshold();
                        g.bench_function(BenchmarkId::new("imageproc", &id), |bch| {
                            bch.iter(|| {
                                k = (k + 1) % frames.len();
                                black_box(imageproc_peer(&frames[k], stripe, t, &mut scratch).len())
                            })
                        });
                    }
                }
            }
        }
    }
    g.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
