//! Per-stage benches on one 640x480 stripe (20 %): score, score+threshold
//! (run extraction), labelling, line profile, decision (the thesis's rule
//! on the blobs, and the product's steering on the detector's line profile,
//! without and with a calibrated floor), on a line frame and
//! on the noise worst case, in RGB24 and YUYV.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use laserline_benches::{render, stripe_rows, Frame, Scene};
use laserline_kernel::config::default_line_gap;
use laserline_kernel::decide::{PriorBand, Steering, SteeringParams};
use laserline_kernel::label::{AreaFilter, Connectivity, Labeler};
use laserline_kernel::pixel::score_row;
use laserline_kernel::runs::{extract, Run};
use laserline_kernel::{decide, Channel, Config, Detector, LineProfile, PixelFormat, Span};
use std::hint::black_box;
use std::time::Duration;

const W: usize = 640;
const H: usize = 480;
const T: u8 = 60;

struct Stripe {
    frame: Frame,
    top: usize,
    bottom: usize,
    scores: Vec<Vec<u8>>,
    runs: Vec<Vec<Run>>,
}

fn stripe(format: PixelFormat, scene: Scene) -> Stripe {
    let (top, bottom) = stripe_rows(H, 0.7, 0.9);
    let frame = render(W, H, format, (top, bottom), scene, 11);
    let mut scores = Vec::new();
    let mut runs = Vec::new();
    for y in top..bottom {
        let mut s = vec![0u8; W];
        score_row(format, Channel::Redness, frame.rows(y, y + 1), &mut s).unwrap();
        let mut r: heapless::Vec<Run, 320> = heapless::Vec::new();
        extract(&s, T, &mut r).unwrap();
        runs.push(r.to_vec());
        scores.push(s);
    }
    Stripe {
        frame,
        top,
        bottom,
        scores,
        runs,
    }
}

fn stages(c: &mut Criterion) {
    let mut g = c.benchmark_group("stage_640x480_stripe20");
    g.warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
        .sample_size(20);
    for (fname, format) in [("rgb24", PixelFormat::Rgb24), ("yuyv", PixelFormat::Yuyv)] {
        for (sname, scene) in [("line", Scene::Line), ("noise", Scene::Noise)] {
            let s = stripe(format, scene);
            let id = format!("{fname}_{sname}");
            let rows = s.bottom - s.top;
            g.throughput(Throughput::Elements((rows * W) as u64));
            let mut out = vec![0u8; W];
            g.bench_function(BenchmarkId::new("score", &id), |b| {
                b.iter(|| {
                    for y in s.top..s.bottom {
                        score_row(format, Channel::Redness, s.frame.rows(y, y + 1), &mut out)
                            .unwrap();
                        black_box(&out);
                    }
                })
            });
            let mut runs: heapless::Vec<Run, 320> = heapless::Vec::new();
            g.bench_function(BenchmarkId::new("score_threshold_runs", &id), |b| {
                b.iter(|| {
                    for y in s.top..s.bottom {
                        score_row(format, Channel::Redness, s.frame.rows(y, y + 1), &mut out)
                            .unwrap();
                        extract(&out, T, &mut runs).unwrap();
                        black_box(&runs);
                    }
                })
            });
            if format == PixelFormat::Rgb24 {
                g.bench_function(BenchmarkId::new("runs", sname), |b| {
                    b.iter(|| {
                        for sc in &s.scores {
                            extract(sc, T, &mut runs).unwrap();
                            black_box(&runs);
                        }
                    })
                });
                let mut l: Box<Labeler<320, 640, 4096>> =
                    Box::new(Labeler::new(W as u16, Connectivity::Eight, AreaFilter::ALL));
                g.bench_function(BenchmarkId::new("label", sname), |b| {
                    b.iter(|| {
                        l.reset();
                        for (i, r) in s.runs.iter().enumerate() {
                            l.push_row((s.top + i) as u16, r).unwrap();
                        }
                        black_box(l.finish().len())
                    })
                });
                let mut p: Box<LineProfile<W>> = Box::default();
                g.bench_function(BenchmarkId::new("line_profile", sname), |b| {
                    b.iter(|| {
                        p.reset(W as u16, s.top as u16, default_line_gap(H as u16));
                        for (i, (sc, r)) in s.scores.iter().zip(&s.runs).enumerate() {
                            p.push_row((s.top + i) as u16, sc, r, T);
                        }
                        p.finish();
                        black_box(p.at(320))
                    })
                });
                l.reset();
                for (i, r) in s.runs.iter().enumerate() {
                    l.push_row((s.top + i) as u16, r).unwrap();
                }
                let blobs = l.finish().to_vec();
                g.bench_function(BenchmarkId::new("decide_thesis", sname), |b| {
                    b.iter(|| black_box(decide::thesis(black_box(&blobs), W as u16)))
                });
                // The product's steering on the same frame's line profile,
                // found by the detector with its defaults, without a
                // calibrated floor (the floor fit from the frame alone).
                let mut cfg = Config::new(W as u16, H as u16, format);
                cfg.stripe = Span::new(s.top as u16, s.bottom as u16);
                let mut det: Box<Detector<W, 320, 640, 4096>> =
                    Box::new(Detector::new(cfg).unwrap());
                let summary = det
                    .process_frame(&s.frame.data, s.frame.stride(), true)
                    .unwrap();
                let mut steering: Box<Steering<W>> =
                    Box::new(Steering::new(SteeringParams::default()));
                g.bench_function(BenchmarkId::new("decide_steering", sname), |b| {
                    b.iter(|| black_box(steering.decide(det.profile(), &summary, &cfg).decision))
                });
                // With a calibrated floor: a straight line near the frame's
                // own floor (row 0.8 of the height, where the line frame
                // draws it), the band 4 % of the height, so that every
                // frame goes through the prior's candidates instead.
                let floor_row = 0.8 * H as f32;
                steering
                    .set_prior(
                        W as u16,
                        |_| Some(floor_row),
                        PriorBand::uniform(0.04 * H as f32),
                    )
                    .unwrap();
                g.bench_function(BenchmarkId::new("decide_steering_calibrated", sname), |b| {
                    b.iter(|| black_box(steering.decide(det.profile(), &summary, &cfg).decision))
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, stages);
criterion_main!(benches);
