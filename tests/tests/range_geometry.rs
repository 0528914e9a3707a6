//! Range and gap classification on rendered frames of a pitched-down line
//! laser, with ground truth.
//!
//! A small self-contained ray caster (pinhole camera pitched down, a laser
//! sheet pitched down from below the camera, a textured floor, boxes and
//! pits) renders RGB frames; the kernel detects the line and
//! [`FloorGeometry`] turns rows into distances. The renderer shares no code
//! with `range.rs`: it casts a ray per sub-pixel and lights the surface
//! point by its distance to the laser plane (with the laser's own shadow
//! test), so the test checks the geometry, the sub-pixel line and the
//! inversion together.
//!
//! (The project's scene simulator, `tests/src/sim.rs`, had not landed when
//! this was written; these checks stand on their own.)
//!
//! * distances within 2 % of the truth for walls from 0.15 m to 0.6 m;
//! * boxes classified as obstacles and pits as holes in ≥ 95 % of scenes.
//!
//! `cargo test --test range_geometry -- --nocapture` prints both tables.

use laserline_kernel::decide::{GapKind, Steering, SteeringParams};
use laserline_kernel::range::{
    classify_gap, FloorGeometry, GapClass, Parallax, RangeModel, Ranging,
};
use laserline_kernel::{Config, Detector, PixelFormat, Span};

const W: usize = 320;
const H: usize = 240;
const F: f32 = 250.0;
const CX: f32 = 160.0;
const CY: f32 = 120.0;
const CAM_H: f32 = 150.0;
const LASER_H: f32 = 60.0;
/// Floor line 600 mm ahead.
const FLOOR_Z: f32 = 600.0;
const CAM_PITCH: f32 = 0.349; // 20°
/// Laser sheet half thickness (Gaussian σ), mm.
const SHEET: f32 = 1.5;

fn laser_pitch() -> f32 {
    (LASER_H / FLOOR_Z).atan()
}

fn geometry() -> FloorGeometry {
    FloorGeometry {
        camera_height_mm: CAM_H,
        laser_height_mm: LASER_H,
        pitch: laser_pitch(),
        camera_pitch: CAM_PITCH,
        focal_px: F,
        centre_row: CY,
    }
}

/// Deterministic xorshift.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn f(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.f()
    }
}

#[derive(Clone, Copy)]
struct Aabb {
    min: [f32; 3],
    max: [f32; 3],
}

#[derive(Clone, Copy)]
enum Object {
    /// A box standing on the floor, with an albedo.
    Box(Aabb, f32),
    /// A pit cut into the floor: x and z extent, depth.
    Pit {
        x: [f32; 2],
        z: [f32; 2],
        depth: f32,
    },
}

struct Scene {
    objects: Vec<Object>,
    ambient: f32,
    laser: f32,
    noise: f32,
    seed: u64,
}

/// Ray–box intersection (slabs), entry distance.
fn hit_box(o: [f32; 3], d: [f32; 3], b: &Aabb) -> Option<f32> {
    let (mut t0, mut t1) = (0.0f32, f32::INFINITY);
    for i in 0..3 {
        if d[i].abs() < 1e-12 {
            if o[i] < b.min[i] || o[i] > b.max[i] {
                return None;
            }
            continue;
        }
        let (a, c) = ((b.min[i] - o[i]) / d[i], (b.max[i] - o[i]) / d[i]);
        let (a, c) = if a < c { (a, c) } else { (c, a) };
        t0 = t0.max(a);
        t1 = t1.min(c);
        if t0 > t1 {
            return None;
        }
    }
    (t0 > 1e-4).then_some(t0)
}

/// First surface along the ray: distance and albedo.
fn cast(scene: &Scene, o: [f32; 3], d: [f32; 3]) -> Option<(f32, f32)> {
    let mut best: Option<(f32, f32)> = None;
    let mut take = |t: f32, a: f32| {
        if t > 1e-4 && best.is_none_or(|(b, _)| t < b) {
            best = Some((t, a));
        }
    };
    let pits = scene.objects.iter().filter_map(|o| match o {
        Object::Pit { x, z, depth } => Some((*x, *z, *depth)),
        _ => None,
    });
    // Floor, except over pits.
    if d[1] < 0.0 {
        let t = -o[1] / d[1];
        let p = [o[0] + t * d[0], 0.0, o[2] + t * d[2]];
        let in_pit = pits
            .clone()
            .any(|(x, z, _)| p[0] > x[0] && p[0] < x[1] && p[2] > z[0] && p[2] < z[1]);
        if !in_pit {
            take(t, 0.6);
        }
    }
    // A pit is the inside of a box below the floor: its bottom and walls.
    for (x, z, depth) in pits {
        // Bottom.
        if d[1] < 0.0 {
            let t = (-depth - o[1]) / d[1];
            let p = [o[0] + t * d[0], o[2] + t * d[2]];
            if p[0] > x[0] && p[0] < x[1] && p[1] > z[0] && p[1] < z[1] {
                take(t, 0.3);
            }
        }
        // Walls: planes x = x0, x1 and z = z0, z1, between the bottom and
        // the floor.
        for (axis, v, lo, hi) in [
            (0usize, x[0], z[0], z[1]),
            (0, x[1], z[0], z[1]),
            (2, z[0], x[0], x[1]),
            (2, z[1], x[0], x[1]),
        ] {
            if d[axis].abs() < 1e-9 {
                continue;
            }
            let t = (v - o[axis]) / d[axis];
            let p = [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
            let other = if axis == 0 { p[2] } else { p[0] };
            if p[1] < 0.0 && p[1] > -depth && other > lo && other < hi {
                take(t, 0.4);
            }
        }
    }
    for obj in &scene.objects {
        if let Object::Box(b, albedo) = obj {
            if let Some(t) = hit_box(o, d, b) {
                take(t, *albedo);
            }
        }
    }
    best
}

fn add(a: [f32; 3], b: [f32; 3], s: f32) -> [f32; 3] {
    [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
}

/// Signed distance of `p` from the laser plane (through the laser, containing
/// the x axis, pitched down).
fn plane_distance(p: [f32; 3]) -> f32 {
    let pitch = laser_pitch();
    (p[1] - LASER_H) * pitch.cos() + p[2] * pitch.sin()
}

/// Light from the laser sheet at point `p`: Gaussian in the distance to the
/// plane, zero when something stands between the laser and `p`.
fn laser_light(scene: &Scene, p: [f32; 3]) -> f32 {
    let d = plane_distance(p);
    if d.abs() > 4.0 * SHEET || p[2] <= 0.0 {
        return 0.0;
    }
    let o = [p[0], LASER_H, 0.0];
    let v = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let dir = [v[0] / len, v[1] / len, v[2] / len];
    match cast(scene, o, dir) {
        Some((t, _)) if t < len - 0.5 => 0.0,
        _ => (-d * d / (2.0 * SHEET * SHEET)).exp(),
    }
}

fn ray(u: f32, v: f32) -> [f32; 3] {
    let c = [(u - CX) / F, -(v - CY) / F, 1.0];
    let (s, co) = CAM_PITCH.sin_cos();
    let d = [c[0], c[1] * co - c[2] * s, c[1] * s + c[2] * co];
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    [d[0] / l, d[1] / l, d[2] / l]
}

/// Renders the rows `[top, bottom)` (the rest stays black) as RGB24.
fn render(scene: &Scene, top: usize, bottom: usize) -> Vec<u8> {
    let mut img = vec![0u8; W * H * 3];
    let mut rng = Rng(scene.seed | 1);
    let cam = [0.0, CAM_H, 0.0];
    const SS: i32 = 3;
    for y in top..bottom {
        for x in 0..W {
            // The surface from the pixel centre; the laser is supersampled
            // only where the sheet may cross the pixel.
            let d = ray(x as f32, y as f32);
            let Some((t, albedo)) = cast(scene, cam, d) else {
                continue;
            };
            let p = add(cam, d, t);
            // Floor texture: a little grain on the albedo.
            let grain = 0.9 + 0.2 * (((p[0] * 0.37).sin() * (p[2] * 0.23).cos()) * 0.5 + 0.5);
            let base = albedo * grain;
            let mut laser = 0.0f32;
            if plane_distance(p).abs() < 4.0 * SHEET + 3.0 * t / F {
                for sy in 0..SS {
                    for sx in 0..SS {
                        let u = x as f32 + (sx as f32 - 1.0) / SS as f32;
                        let v = y as f32 + (sy as f32 - 1.0) / SS as f32;
                        let d = ray(u, v);
                        if let Some((t, albedo)) = cast(scene, cam, d) {
                            laser += albedo * laser_light(scene, add(cam, d, t));
                        }
                    }
                }
                laser /= (SS * SS) as f32;
            }
            let mut px = [
                scene.ambient * base * 1.05 + scene.laser * laser,
                scene.ambient * base * 0.95 + 0.15 * scene.laser * laser,
                scene.ambient * base * 0.85 + 0.12 * scene.laser * laser,
            ];
            for c in &mut px {
                *c += scene.noise * (rng.f() - 0.5) * 2.0;
            }
            let at = (y * W + x) * 3;
            for (k, c) in px.iter().enumerate() {
                img[at + k] = c.round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    img
}

const STRIPE: (u16, u16) = (50, 220);

type Det = Detector<W, { W / 2 }, W, 64>;

fn detect(img: &[u8]) -> (Det, laserline_kernel::FrameSummary, Config) {
    let mut cfg = Config::new(W as u16, H as u16, PixelFormat::Rgb24);
    cfg.stripe = Span::new(STRIPE.0, STRIPE.1);
    cfg.corridor = Span::new(0, W as u16);
    let mut d = Det::new(cfg).unwrap();
    let s = d.process_frame(img, W * 3, true).unwrap();
    (d, s, cfg)
}

fn rows(d: &Det) -> Vec<Option<f32>> {
    d.profile().iter().map(|(_, p)| p.map(|p| p.row)).collect()
}

fn wall(z: f32) -> Object {
    Object::Box(
        Aabb {
            min: [-3000.0, 0.0, z],
            max: [3000.0, 800.0, z + 100.0],
        },
        0.8,
    )
}

#[test]
fn wall_distances_within_two_percent() {
    let g = geometry();
    g.validate().unwrap();
    println!("\nwall distance (pitched laser, {W}x{H}, f = {F} px; per-column errors)");
    println!("| true mm | columns | median mm | max rel error | mean rel error |");
    println!("| --- | --- | --- | --- | --- |");
    let mut worst: f32 = 0.0;
    let mut z = 150.0f32;
    while z <= 600.0 + 1e-3 {
        let scene = Scene {
            objects: if z < FLOOR_Z - 1.0 {
                vec![wall(z)]
            } else {
                vec![]
            },
            ambient: 90.0,
            laser: 200.0,
            noise: 4.0,
            seed: z as u64 * 7919,
        };
        let img = render(&scene, STRIPE.0 as usize, STRIPE.1 as usize);
        let (d, _, _) = detect(&img);
        let mut ds: Vec<f32> = rows(&d)
            .iter()
            .flatten()
            .filter_map(|&r| g.distance(r))
            .collect();
        assert!(
            ds.len() * 10 >= W * 9,
            "z = {z}: line in {} columns",
            ds.len()
        );
        let errs: Vec<f32> = ds.iter().map(|&v| (v - z).abs() / z).collect();
        let max = errs.iter().cloned().fold(0.0, f32::max);
        let mean = errs.iter().sum::<f32>() / errs.len() as f32;
        ds.sort_by(f32::total_cmp);
        println!(
            "| {z:.0} | {} | {:.1} | {:.4} | {:.4} |",
            ds.len(),
            ds[ds.len() / 2],
            max,
            mean
        );
        worst = worst.max(max);
        z += 50.0;
    }
    assert!(worst <= 0.02, "worst per-column relative error {worst}");
}

/// Pixel columns of world x `x` at depth `z` on the floor plane height `y`.
fn column_of(x: f32, y: f32, z: f32) -> f32 {
    let yc = y - CAM_H;
    let (s, c) = CAM_PITCH.sin_cos();
    let zc = -yc * s + z * c;
    CX + F * x / zc
}

struct Tally {
    total: u32,
    range_ok: u32,
    steering_ok: u32,
}

#[test]
fn obstacles_and_holes_are_told_apart() {
    let g = geometry();
    let parallax = g.parallax();
    assert_eq!(parallax, Parallax::NearerIsLower, "camera above the laser");
    // Per-column floor rows from a clear-floor frame, as `calibrate stripe`
    // would find them.
    let clear = Scene {
        objects: vec![],
        ambient: 90.0,
        laser: 200.0,
        noise: 3.0,
        seed: 1,
    };
    let (d, _, _) = detect(&render(&clear, STRIPE.0 as usize, STRIPE.1 as usize));
    let floor_rows = rows(&d);
    let floor_row = g.floor_row().unwrap();
    let tol = (0.01 * H as f32).max(2.0);
    let mut steering: Box<Steering<W>> = Box::new(Steering::new(SteeringParams {
        // The lead's flag: an obstacle moves the line up the image. For
        // this mount (camera above the laser) nearer is lower.
        nearer_is_up: parallax == Parallax::NearerIsHigher,
        ..SteeringParams::default()
    }));
    let mut rng = Rng(0x5eed_1234_abcd);
    let (mut boxes, mut pits) = (
        Tally {
            total: 0,
            range_ok: 0,
            steering_ok: 0,
        },
        Tally {
            total: 0,
            range_ok: 0,
            steering_ok: 0,
        },
    );
    let mut failures = Vec::new();
    for i in 0..120 {
        let is_box = i % 2 == 0;
        let (object, x0, x1, truth) = if is_box {
            let z = rng.range(150.0, 520.0);
            let w = rng.range(40.0, 250.0);
            let cx = rng.range(-250.0, 250.0);
            let h = rng.range(30.0, 200.0);
            let albedo = rng.range(0.4, 1.0);
            let hit_y = (LASER_H - z * laser_pitch().tan()).clamp(0.0, h);
            let (a, b) = (
                column_of(cx - w / 2.0, hit_y, z),
                column_of(cx + w / 2.0, hit_y, z),
            );
            (
                Object::Box(
                    Aabb {
                        min: [cx - w / 2.0, 0.0, z],
                        max: [cx + w / 2.0, h, z + rng.range(50.0, 300.0)],
                    },
                    albedo,
                ),
                a,
                b,
                GapClass::Obstacle,
            )
        } else {
            let z0 = rng.range(FLOOR_Z - 250.0, FLOOR_Z - 30.0);
            let z1 = FLOOR_Z + rng.range(40.0, 600.0);
            let w = rng.range(60.0, 300.0);
            let cx = rng.range(-250.0, 250.0);
            let depth = rng.range(20.0, 250.0);
            let (a, b) = (
                column_of(cx - w / 2.0, 0.0, FLOOR_Z),
                column_of(cx + w / 2.0, 0.0, FLOOR_Z),
            );
            (
                Object::Pit {
                    x: [cx - w / 2.0, cx + w / 2.0],
                    z: [z0, z1],
                    depth,
                },
                a,
                b,
                GapClass::Hole,
            )
        };
        let (l, r) = (
            (x0.ceil() as i32 + 2).max(0),
            (x1.floor() as i32 - 2).min(W as i32),
        );
        if r - l < 5 {
            continue;
        }
        let scene = Scene {
            objects: vec![object],
            ambient: rng.range(30.0, 140.0),
            laser: rng.range(150.0, 255.0),
            noise: rng.range(1.0, 8.0),
            seed: rng.next(),
        };
        let img = render(&scene, STRIPE.0 as usize, STRIPE.1 as usize);
        let (d, summary, cfg) = detect(&img);
        let line = rows(&d);
        let cols = (l as usize..r as usize).map(|x| (floor_rows[x].unwrap_or(floor_row), line[x]));
        let got = classify_gap(cols, parallax, tol, Some(&g));
        // The lead's steering on the same frame: the kind of the widest gap
        // overlapping the object's columns.
        let verdict = steering.decide(d.profile(), &summary, &cfg);
        let steer = verdict
            .gaps
            .iter()
            .filter(|gp| (gp.left as i32) < r && (gp.right as i32) > l)
            .max_by_key(|gp| gp.right - gp.left)
            .map(|gp| gp.kind);
        let steer_ok = matches!(
            (truth, steer),
            (GapClass::Obstacle, Some(GapKind::Obstacle)) | (GapClass::Hole, Some(GapKind::Hole))
        );
        let t = if is_box { &mut boxes } else { &mut pits };
        t.total += 1;
        t.range_ok += (got.class == truth) as u32;
        t.steering_ok += steer_ok as u32;
        if got.class != truth {
            failures.push(format!(
                "scene {i}: {truth:?} cols {l}..{r} got {:?} (near {}, far {}, missing {}, floor {})",
                got.class, got.nearer, got.farther, got.missing, got.floor
            ));
        }
    }
    let pct = |a: u32, b: u32| 100.0 * a as f64 / b.max(1) as f64;
    println!("\nobstacle vs hole (rendered scenes, floor row {floor_row:.1}, tolerance {tol} px)");
    println!("| scenes | count | range::classify_gap right | decide::Steering gap kind right |");
    println!("| --- | --- | --- | --- |");
    for (name, t) in [("boxes (obstacle)", &boxes), ("pits (hole)", &pits)] {
        println!(
            "| {name} | {} | {} ({:.1} %) | {} ({:.1} %) |",
            t.total,
            t.range_ok,
            pct(t.range_ok, t.total),
            t.steering_ok,
            pct(t.steering_ok, t.total)
        );
    }
    for f in &failures {
        println!("  {f}");
    }
    let (ok, n) = (boxes.range_ok + pits.range_ok, boxes.total + pits.total);
    assert!(n >= 100, "only {n} scenes");
    assert!(ok * 100 >= n * 95, "{ok} of {n} scenes right");
    assert!(boxes.range_ok * 100 >= boxes.total * 95);
    assert!(pits.range_ok * 100 >= pits.total * 95);
}

#[test]
fn paper_model_on_a_parallel_laser() {
    // The paper's mount: a laser parallel to the optical axis, 22.5 mm
    // above an unpitched camera. With rpc = 1/f the model is the pinhole's
    // small-angle form; the minimax fit on a few rendered distances keeps
    // the whole range within a few percent.
    let h = 22.5f64;
    let f = 250.0f64;
    let row_of = |z: f64| CY as f64 - f * (h / z); // pinhole: tan = h/z
    let samples: Vec<_> = [150.0, 250.0, 400.0, 600.0, 1000.0]
        .iter()
        .map(|&z| laserline_kernel::range::RangeSample {
            pfc: CY as f64 - row_of(z),
            distance: z,
        })
        .collect();
    let fit = laserline_kernel::range::fit_minimax(h, &samples).unwrap();
    let m: RangeModel = fit.model(h, CY, laserline_kernel::range::LaserSide::Above);
    for z in [150.0f32, 200.0, 300.0, 500.0, 800.0] {
        let d = m.distance(row_of(z as f64) as f32).unwrap();
        assert!((d - z).abs() / z < 0.01, "{z} -> {d}");
    }
}
