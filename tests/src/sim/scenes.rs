//! Scenes: random ones from a seed, and the named samples.

use super::render::{Beam, Rig, Sensor};
use super::rng::Rng;
use super::truth;
use super::world::{Block, Decal, FloorShape, Hole, Material, Wall, World};
use super::V3;

/// Ambient light level bins.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Light {
    /// Near-dark: a pipe, a night room (0.3-3 lux).
    Dark,
    /// Dim room (3-30 lux).
    Dim,
    /// Lit room (30-200 lux), like the real photos.
    Lit,
    /// Bright room (200-600 lux).
    Bright,
}

impl Light {
    /// All bins, darkest first.
    pub const ALL: [Light; 4] = [Light::Dark, Light::Dim, Light::Lit, Light::Bright];

    /// Name used in tables and JSON.
    pub const fn as_str(self) -> &'static str {
        match self {
            Light::Dark => "dark",
            Light::Dim => "dim",
            Light::Lit => "lit",
            Light::Bright => "bright",
        }
    }

    /// Lux range `[lo, hi)`.
    pub const fn lux_range(self) -> (f64, f64) {
        match self {
            Light::Dark => (0.3, 3.0),
            Light::Dim => (3.0, 30.0),
            Light::Lit => (30.0, 200.0),
            Light::Bright => (200.0, 600.0),
        }
    }
}

/// Everything needed to render one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Frame width, pixels.
    pub width: u32,
    /// Frame height, pixels.
    pub height: u32,
    /// What is in front of the robot.
    pub world: World,
    /// Camera and laser mounting.
    pub rig: Rig,
    /// The laser.
    pub beam: Beam,
    /// The camera's sensor.
    pub sensor: Sensor,
    /// Ambient light, lux.
    pub lux: f64,
    /// Ambient colour after white balance (linear RGB, ~1).
    pub ambient: [f64; 3],
    /// Light level bin.
    pub light: Light,
    /// Robot corridor as fractions of the width.
    pub corridor: (f64, f64),
    /// Noise seed.
    pub seed: u64,
    /// What the scene is.
    pub label: String,
}

/// Floor colours: beige concrete (the real photos), grey, wood, white tile,
/// dark lino.
const FLOORS: [([f64; 3], f64); 5] = [
    ([0.50, 0.43, 0.20], 0.0),
    ([0.40, 0.40, 0.38], 0.0),
    ([0.55, 0.40, 0.24], 0.0),
    ([0.72, 0.72, 0.68], 0.30),
    ([0.16, 0.15, 0.14], 0.0),
];

/// Obstacle colours: wood, dark (5 %), bright white, red, grey, blue cloth.
const BOXES: [[f64; 3]; 6] = [
    [0.60, 0.45, 0.28],
    [0.05, 0.05, 0.05],
    [0.88, 0.88, 0.85],
    [0.70, 0.07, 0.06],
    [0.30, 0.30, 0.30],
    [0.12, 0.16, 0.35],
];

impl Scene {
    /// A plain scene: default rig, beige floor, lit room, far wall.
    pub fn plain(width: u32, height: u32) -> Scene {
        Scene {
            width,
            height,
            world: World {
                floor: FloorShape::Flat,
                floor_material: Material {
                    albedo: FLOORS[0].0,
                    texture: 0.18,
                    tile: 0.0,
                    seed: 11,
                },
                blocks: Vec::new(),
                holes: Vec::new(),
                decals: Vec::new(),
                wall: Wall {
                    y: 3.0,
                    material: Material {
                        albedo: [0.6, 0.58, 0.52],
                        texture: 0.05,
                        tile: 0.0,
                        seed: 12,
                    },
                },
            },
            rig: Rig::default(),
            beam: Beam::default(),
            sensor: Sensor::default(),
            lux: 100.0,
            ambient: [1.0, 0.95, 0.78],
            light: Light::Lit,
            corridor: (0.30, 0.70),
            seed: 1,
            label: "plain".into(),
        }
    }

    /// Half-width of the corridor at forward distance `y`, as `x / y`.
    fn corridor_slope(&self) -> (f64, f64) {
        let t = (self.rig.hfov_deg.to_radians() / 2.0).tan();
        (
            (2.0 * self.corridor.0 - 1.0) * t,
            (2.0 * self.corridor.1 - 1.0) * t,
        )
    }

    /// Height of the laser sheet above a flat floor at distance `y`.
    fn sheet_height(&self, y: f64) -> f64 {
        self.rig.laser_height * (1.0 - y / self.rig.nominal_distance)
    }
}

fn material(rng: &mut Rng, albedo: [f64; 3], texture: f64) -> Material {
    let k = rng.range(0.85, 1.15);
    Material {
        albedo: albedo.map(|a| (a * k).min(0.95)),
        texture,
        tile: 0.0,
        seed: rng.next_u32() as u64,
    }
}

/// A box whose front face is at `y` and whose x-extent in slope units
/// (`x / y`) is `[s0, s1]`, tall enough for the laser to hit it.
fn block_at(scene: &Scene, rng: &mut Rng, y: f64, s0: f64, s1: f64, albedo: [f64; 3]) -> Block {
    let depth = rng.range(0.03, 0.3);
    let need = scene.sheet_height(y).max(0.0);
    let height = need + rng.range(0.012, 0.25);
    Block {
        min: V3::new(s0 * y, y, 0.0),
        max: V3::new(s1 * y, y + depth, height),
        material: {
            let tex = rng.range(0.0, 0.2);
            material(rng, albedo, tex)
        },
    }
}

fn pick_box_colour(rng: &mut Rng) -> [f64; 3] {
    BOXES[rng.below(BOXES.len() as u32) as usize]
}

fn draw(seed: u64, index: u64, attempt: u64, width: u32, height: u32) -> Scene {
    let mut rng = Rng::new(seed, index.wrapping_mul(97).wrapping_add(attempt));
    let mut s = Scene::plain(width, height);
    s.seed = rng.next_u32() as u64 | ((rng.next_u32() as u64) << 32);
    s.light = Light::ALL[(index % 4) as usize];
    let (lo, hi) = s.light.lux_range();
    s.lux = rng.log_range(lo, hi);
    let warm = rng.f64();
    s.ambient = [1.0, 1.0 - 0.06 * warm, 1.0 - 0.25 * warm];
    // The robot.
    // Usually the camera sits above the laser; some builds have it below.
    let (hc, hl) = if rng.chance(0.7) {
        let hl = rng.range(0.03, 0.07);
        (rng.range(hl + 0.05, 0.18), hl)
    } else {
        let hc = rng.range(0.04, 0.08);
        (hc, rng.range(hc + 0.05, 0.16))
    };
    s.rig = Rig {
        camera_height: hc,
        laser_height: hl,
        nominal_distance: rng.range(0.30, 0.50),
        line_row: rng.range(0.76, 0.84),
        roll: rng.normal() * 0.01,
        pitch: rng.normal() * 0.005,
        ..Rig::default()
    };
    s.beam = Beam {
        power: rng.log_range(0.8, 1.25),
        sigma0: rng.range(0.15e-3, 0.35e-3),
        divergence: rng.range(0.2e-3, 0.6e-3),
        ..Beam::default()
    };
    s.sensor = Sensor {
        full_well: rng.range(2500.0, 4500.0),
        output_noise: rng.range(7.0, 13.0),
        blur: rng.range(0.4, 0.9),
        bloom: rng.range(0.01, 0.04),
        ..Sensor::default()
    };
    // The floor.
    let pipe = if s.light == Light::Dark {
        rng.chance(0.5)
    } else {
        rng.chance(0.06)
    };
    let mut tags: Vec<&str> = Vec::new();
    if pipe {
        s.world.floor = FloorShape::Pipe {
            radius: rng.range(0.4, 1.0),
        };
        s.world.floor_material = material(&mut rng, [0.35, 0.31, 0.26], 0.25);
        tags.push("pipe");
    } else {
        let (alb, tile) = FLOORS[rng.below(FLOORS.len() as u32) as usize];
        let tex = rng.range(0.05, 0.25);
        let mut m = material(&mut rng, alb, tex);
        m.tile = tile;
        s.world.floor_material = m;
        if rng.chance(0.2) {
            s.rig.roll = rng.range(-0.03, 0.03);
            s.rig.pitch = rng.range(-0.02, 0.02);
            tags.push("tilted");
        }
    }
    let d0 = s.rig.nominal_distance;
    s.world.wall.y = rng.range(d0 + 0.4, 4.0);
    s.world.wall.material = material(&mut rng, [0.6, 0.58, 0.52], 0.05);
    let (sl, sr) = s.corridor_slope();
    let span = sr - sl;
    let edge = (s.rig.hfov_deg.to_radians() / 2.0).tan();
    let r = rng.f64();
    if r < 0.45 {
        tags.push("free");
        // Side boxes, well clear of the corridor.
        for _ in 0..rng.below(3) {
            let y = rng.range(0.15, d0 - 0.02);
            let (a, b) = if rng.chance(0.5) {
                let b = rng.range(sl - 0.6 * span, sl - 0.08);
                (b - rng.range(0.05, 0.6), b)
            } else {
                let a = rng.range(sr + 0.08, sr + 0.6 * span);
                (a, a + rng.range(0.05, 0.6))
            };
            let c = pick_box_colour(&mut rng);
            let blk = block_at(&s, &mut rng, y, a, b, c);
            s.world.blocks.push(blk);
        }
    } else if r < 0.90 || pipe {
        let y = rng.range((d0 - 0.25).max(0.12), d0 - 0.015);
        let kind = rng.f64();
        let (a, b) = if kind < 0.35 {
            // Left part of the corridor (or centre-left).
            let b = rng.range(sl + 0.3 * span, sl + 0.8 * span);
            (b - rng.range(0.1, 1.2) * span, b)
        } else if kind < 0.7 {
            let a = rng.range(sl + 0.2 * span, sl + 0.7 * span);
            (a, a + rng.range(0.1, 1.2) * span)
        } else if kind < 0.9 {
            // Centred, narrow to wider than the corridor.
            let c = rng.range(-0.15, 0.15) * span;
            let h = rng.range(0.15, 0.8) * span;
            (c - h, c + h)
        } else {
            // A long low obstacle across most of the view.
            let a = rng.range(-1.2 * edge, sl);
            (a, rng.range(sr, 1.2 * edge))
        };
        if r < 0.76 || pipe {
            let c = pick_box_colour(&mut rng);
            tags.push(
                [
                    "box-wood",
                    "box-dark",
                    "box-white",
                    "box-red",
                    "box-grey",
                    "box-blue",
                ][BOXES.iter().position(|x| *x == c).unwrap_or(0)],
            );
            let blk = block_at(&s, &mut rng, y, a, b, c);
            s.world.blocks.push(blk);
            if rng.chance(0.3) {
                // A second obstacle anywhere.
                let y2 = rng.range(0.15, d0 - 0.02);
                let a2 = rng.range(-edge, edge);
                let c2 = pick_box_colour(&mut rng);
                let b2 = a2 + rng.range(0.05, 0.5);
                let blk = block_at(&s, &mut rng, y2, a2, b2, c2);
                s.world.blocks.push(blk);
                tags.push("two-boxes");
            }
        } else {
            // A hole under the line.
            let y0 = rng.range(d0 - 0.15, d0 - 0.02);
            let y1 = rng.range(d0 + 0.05, d0 + 0.4);
            let depth = if rng.chance(0.3) {
                3.0
            } else {
                rng.log_range(0.03, 0.5)
            };
            let fm = s.world.floor_material;
            s.world.holes.push(Hole {
                x0: a * d0,
                x1: b * d0,
                y0,
                y1,
                depth,
                material: material(&mut rng, fm.albedo.map(|v| v * 0.6), 0.2),
            });
            s.world.wall.y = s.world.wall.y.max(y1 + 0.3);
            tags.push(if depth > 1.0 { "drop" } else { "hole" });
        }
    } else if r < 0.95 {
        // A wall across the view nearer than the line: blocked both sides.
        s.world.wall.y = rng.range(0.15, d0 - 0.04);
        tags.push("near-wall");
    } else {
        tags.push("free");
    }
    // Distractors beyond the line (in the stripe, never hit by the laser).
    if rng.chance(0.35) {
        for _ in 0..1 + rng.below(2) {
            let y = rng.range(d0 + 0.04, d0 + 0.6);
            if y + 0.05 > s.world.wall.y {
                continue;
            }
            let a = rng.range(-edge, edge);
            let c = if rng.chance(0.5) {
                BOXES[3]
            } else {
                pick_box_colour(&mut rng)
            };
            let b = a + rng.range(0.05, 0.4);
            let mut blk = block_at(&s, &mut rng, y, a, b, c);
            blk.max.y = blk.max.y.min(s.world.wall.y - 0.01);
            if !s.world.holes.iter().any(|h| blk.min.y < h.y1 + 0.01) {
                s.world.blocks.push(blk);
                tags.push(if c == BOXES[3] {
                    "red-distractor"
                } else {
                    "distractor"
                });
            }
        }
    }
    // Decals: paper and tape on the floor; dark ones never under the line
    // (a laser on black tape is invisible to any laser sensor).
    if rng.chance(0.3) {
        for _ in 0..1 + rng.below(3) {
            let dark = rng.chance(0.3);
            let alb = if dark {
                [0.05, 0.05, 0.05]
            } else if rng.chance(0.5) {
                [0.65, 0.10, 0.08]
            } else {
                [0.85, 0.85, 0.82]
            };
            let mut y0 = rng.range(0.15, d0 + 0.5);
            let len = rng.range(0.03, 0.25);
            if dark && y0 < d0 + 0.04 && y0 + len > d0 - 0.04 {
                y0 = d0 + 0.04;
            }
            let x0 = rng.range(-edge, edge) * y0;
            s.world.decals.push(Decal {
                x0,
                x1: x0 + rng.range(0.03, 0.25),
                y0,
                y1: y0 + len,
                material: material(&mut rng, alb, 0.05),
            });
        }
        tags.push("decals");
    }
    tags.push(s.light.as_str());
    s.label = tags.join(" ");
    s
}

/// Random scene number `index` of the suite seeded with `seed`:
/// `width × height`, light bins in turn (dark, dim, lit, bright), about 40 %
/// with a clear corridor. Scenes whose truth is ambiguous (see
/// [`truth`]) are drawn again, so every scene has a clear answer.
pub fn random_scene(seed: u64, index: u64, width: u32, height: u32) -> Scene {
    let mut last = draw(seed, index, 0, width, height);
    for attempt in 1..32 {
        if !truth::compute(&last).ambiguous {
            break;
        }
        last = draw(seed, index, attempt, width, height);
    }
    last
}

/// The named sample frames: `(file stem, scene)`.
pub fn sample_scenes(width: u32, height: u32) -> Vec<(&'static str, Scene)> {
    let mut base = Scene::plain(width, height);
    // A slightly cleaner sensor than the random scenes' average, so that the
    // committed PNGs stay small (noise does not compress).
    base.sensor.output_noise = 9.0;
    let d0 = base.rig.nominal_distance;
    let (sl, sr) = base.corridor_slope();
    let span = sr - sl;
    let mut out = Vec::new();
    let boxed = |name: &'static str, y: f64, a: f64, b: f64, alb: [f64; 3], h: f64| {
        let mut s = base.clone();
        s.world.blocks.push(Block {
            min: V3::new(a * y, y, 0.0),
            max: V3::new(b * y, y + 0.12, h),
            material: Material {
                albedo: alb,
                texture: 0.12,
                tile: 0.0,
                seed: 5,
            },
        });
        s.label = name.into();
        s
    };
    let mut clear = base.clone();
    clear.label = "clear floor, lit room".into();
    out.push(("01-clear-floor", clear));
    out.push((
        "02-box-left",
        boxed(
            "wooden box, left part of the corridor",
            d0 - 0.1,
            sl - 0.6 * span,
            sl + 0.35 * span,
            BOXES[0],
            0.09,
        ),
    ));
    out.push((
        "03-box-right",
        boxed(
            "wooden box, right part of the corridor",
            d0 - 0.1,
            sr - 0.35 * span,
            sr + 0.6 * span,
            BOXES[0],
            0.09,
        ),
    ));
    out.push((
        "04-box-centre",
        boxed(
            "grey box across the corridor",
            d0 - 0.12,
            sl - 0.05 * span,
            sr + 0.05 * span,
            BOXES[4],
            0.12,
        ),
    ));
    let mut hole = base.clone();
    hole.world.holes.push(Hole {
        x0: (sl - 0.3 * span) * d0,
        x1: (sl + 0.45 * span) * d0,
        y0: d0 - 0.08,
        y1: d0 + 0.25,
        depth: 0.15,
        material: Material::plain([0.3, 0.27, 0.18]),
    });
    hole.label = "hole under the line, left".into();
    out.push(("05-hole", hole));
    out.push((
        "06-red-box",
        boxed(
            "red box, right part of the corridor",
            d0 - 0.08,
            sr - 0.4 * span,
            sr + 0.4 * span,
            BOXES[3],
            0.07,
        ),
    ));
    let mut pipe = base.clone();
    pipe.world.floor = FloorShape::Pipe { radius: 0.6 };
    pipe.world.floor_material = Material {
        albedo: [0.35, 0.31, 0.26],
        texture: 0.25,
        tile: 0.0,
        seed: 9,
    };
    pipe.lux = 0.8;
    pipe.light = Light::Dark;
    pipe.ambient = [1.0, 1.0, 1.0];
    pipe.label = "dark pipe, clear".into();
    out.push(("07-dark-pipe", pipe));
    let mut room = base.clone();
    room.lux = 400.0;
    room.light = Light::Bright;
    room.world.blocks.push(Block {
        min: V3::new(-0.45, 0.25, 0.0),
        max: V3::new(-0.25, 0.45, 0.2),
        material: Material::plain(BOXES[2]),
    });
    room.world.blocks.push(Block {
        min: V3::new(0.05, d0 + 0.1, 0.0),
        max: V3::new(0.2, d0 + 0.2, 0.1),
        material: Material::plain(BOXES[3]),
    });
    room.label = "bright room, white box aside, red box beyond the line".into();
    out.push(("08-lit-room", room));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{render, HitKind};
    use laserline_kernel::Decision;

    #[test]
    fn sample_scenes_have_the_truth_their_names_say() {
        let want = [
            ("01-clear-floor", Decision::Forward),
            ("02-box-left", Decision::Right),
            ("03-box-right", Decision::Left),
            ("04-box-centre", Decision::Stop),
            ("05-hole", Decision::Right),
            ("06-red-box", Decision::Left),
            ("07-dark-pipe", Decision::Forward),
            ("08-lit-room", Decision::Forward),
        ];
        let scenes = sample_scenes(320, 240);
        assert_eq!(scenes.len(), want.len());
        for ((name, scene), (wname, wdec)) in scenes.iter().zip(want) {
            assert_eq!(*name, wname);
            let t = truth::compute(scene);
            assert_eq!(t.expected, wdec, "{name}: {t:?}");
            assert!(!t.ambiguous, "{name}");
        }
    }

    #[test]
    fn clear_floor_truth_is_all_floor_on_the_nominal_row() {
        let s = Scene::plain(320, 240);
        let t = truth::compute(&s);
        assert!(t.columns.iter().all(|c| c.kind == HitKind::Floor));
        for c in &t.columns {
            let (r, f) = (c.row.unwrap(), c.floor_row.unwrap());
            assert_eq!(r, f);
            assert!((r - 0.8 * 240.0).abs() < 1.0, "{r}");
            assert!((c.distance_mm.unwrap() - 400.0).abs() < 1.0);
        }
        assert_eq!(t.corridor, [96, 224]);
        assert!((t.robot_width_m - 0.19).abs() < 0.02, "{}", t.robot_width_m);
    }

    #[test]
    fn an_obstacle_moves_the_line_down_for_a_camera_above_the_laser() {
        // Camera 0.14 m above a laser at 0.045 m: the box's line is nearer,
        // and lower in the image (larger row). Below the laser: higher.
        let scenes = sample_scenes(320, 240);
        let s = &scenes[1].1;
        let t = truth::compute(s);
        let c = t
            .columns
            .iter()
            .find(|c| c.kind == HitKind::Obstacle && c.row.is_some())
            .unwrap();
        assert!(c.row.unwrap() > c.floor_row.unwrap() + 5.0, "{c:?}");
        assert!(c.distance_mm.unwrap() < 310.0);
        let mut low = s.clone();
        low.rig.camera_height = 0.05;
        low.rig.laser_height = 0.12;
        let t = truth::compute(&low);
        let c = t
            .columns
            .iter()
            .find(|c| c.kind == HitKind::Obstacle && c.row.is_some())
            .unwrap();
        assert!(c.row.unwrap() < c.floor_row.unwrap() - 5.0, "{c:?}");
    }

    #[test]
    fn random_scenes_are_deterministic_and_unambiguous() {
        for i in 0..6 {
            let a = random_scene(7, i, 160, 120);
            let b = random_scene(7, i, 160, 120);
            assert_eq!(a, b);
            assert_eq!(render(&a).data, render(&b).data);
            assert!(!truth::compute(&a).ambiguous, "scene {i}");
        }
        assert_ne!(random_scene(7, 0, 160, 120), random_scene(8, 0, 160, 120));
    }

    #[test]
    fn lit_room_frames_look_like_the_real_photos() {
        // ../shared/data/real/floor-blocks: beige floor redness mostly 10-40,
        // a thin pinkish-red line with redness 60-120 at 640x480.
        let s = Scene::plain(640, 480);
        let f = render(&s);
        let red = |x: usize, y: usize| {
            let p = &f.data[(y * 640 + x) * 3..];
            p[0] as i32 - (p[1] as i32).max(p[2] as i32)
        };
        let mut floor: Vec<i32> = (440..470)
            .flat_map(|y| (0..640).map(move |x| (x, y)))
            .map(|(x, y)| red(x, y))
            .collect();
        floor.sort();
        let median = floor[floor.len() / 2];
        let p95 = floor[floor.len() * 95 / 100];
        assert!(
            (0..=25).contains(&median) && (15..=50).contains(&p95),
            "floor redness {median} / {p95}"
        );
        let mut widths = Vec::new();
        for x in (20..620).step_by(40) {
            // Peak of a 3-row smoothed column near the nominal row 384.
            let col: Vec<i32> = (370..400)
                .map(|y| red(x, y - 1) + red(x, y) + red(x, y + 1))
                .collect();
            let peak = *col.iter().max().unwrap() / 3;
            assert!(
                (60..=160).contains(&peak),
                "column {x}: line redness {peak}"
            );
            widths.push(col.iter().filter(|&&v| v / 3 > peak / 2).count());
        }
        widths.sort();
        let w = widths[widths.len() / 2];
        assert!((2..=7).contains(&w), "line {w} rows thick");
    }
}
