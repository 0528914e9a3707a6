//! Ground truth: what the laser really hits in each image column, and what
//! the robot should do about it.
//!
//! The laser fan is cast directly (several rays per column); each hit is
//! projected into the camera to find its column and, when the camera can see
//! it, its row. A column's kind is the worst of its hits (obstacle, then
//! hole, then floor), so box edges count as obstacle.
//!
//! The decision from geometry:
//! * the corridor is the columns the robot's body covers at the laser
//!   distance (the scene's `corridor` fractions; [`Truth::robot_width_m`] is
//!   the body width that corresponds to them);
//! * **blocked** when more than [`Truth::min_block`] corridor columns are not
//!   floor;
//! * expected = forward when not blocked; else the half of the image
//!   (left/right of the centre column) with more floor columns when it is
//!   clearly freer (by more than 20 % of a half's width), else stop.
//!
//! A scene is **ambiguous** when the call is a matter of a few pixels: a
//! sliver of obstacle inside the corridor (fewer than 3 × `min_block`
//! columns), or a clear corridor with something non-floor within 2 % of the
//! width outside it. Random scene generation re-draws ambiguous scenes.

use super::scenes::Scene;
use super::world::{HitKind, World};
use laserline_kernel::Decision;
use serde::Serialize;

/// What one column of the image shows of the laser.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ColumnTruth {
    /// What the laser hits in this column.
    pub kind: HitKind,
    /// Forward distance of that hit along the floor, mm (None: no hit).
    pub distance_mm: Option<f32>,
    /// Image row of the laser there, when the camera sees it.
    pub row: Option<f32>,
    /// Image row of the laser on the clear floor (calibration).
    pub floor_row: Option<f32>,
}

/// The truth of one frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Truth {
    /// Per column, left to right.
    pub columns: Vec<ColumnTruth>,
    /// Corridor columns `[left, right)`.
    pub corridor: [u16; 2],
    /// Corridor as fractions of the width.
    pub corridor_fraction: [f32; 2],
    /// Robot body width (m) the corridor corresponds to at the laser line.
    pub robot_width_m: f32,
    /// Non-floor columns that make the corridor blocked (more than this).
    pub min_block: u32,
    /// Non-floor columns inside the corridor.
    pub blocked_columns: u32,
    /// Whether the corridor is blocked.
    pub blocked: bool,
    /// Floor columns left of the centre.
    pub free_left: u32,
    /// Floor columns right of the centre.
    pub free_right: u32,
    /// Whether one side is clearly freer.
    pub clearly_freer: bool,
    /// What the robot should do.
    #[serde(serialize_with = "decision_str")]
    pub expected: Decision,
    /// Whether the call hangs on a few pixels (see the module docs).
    pub ambiguous: bool,
    /// Light level name.
    pub light: &'static str,
    /// Ambient light, lux.
    pub lux: f32,
    /// Nominal laser distance on the floor, mm.
    pub nominal_distance_mm: f32,
    /// What the scene is.
    pub label: String,
}

fn decision_str<S: serde::Serializer>(d: &Decision, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(d.as_str())
}

struct Acc {
    kinds: [u32; 4],
    dist: [f64; 4],
    rows: [(f64, u32); 4],
}

fn idx(k: HitKind) -> usize {
    match k {
        HitKind::Obstacle => 0,
        HitKind::Hole => 1,
        HitKind::Floor => 2,
        HitKind::Nothing => 3,
    }
}

const KINDS: [HitKind; 4] = [
    HitKind::Obstacle,
    HitKind::Hole,
    HitKind::Floor,
    HitKind::Nothing,
];

/// Casts the fan against `world` and folds the hits into columns.
/// A column's folded hits: kind, distance (mm), row.
type Folded = Option<(HitKind, Option<f32>, Option<f32>)>;

fn columns(scene: &Scene, world: &World) -> Vec<Folded> {
    let (w, h) = (scene.width as usize, scene.height);
    let cam = scene.rig.camera(scene.width, h);
    let laser = scene.rig.laser();
    let mut acc: Vec<Acc> = (0..w)
        .map(|_| Acc {
            kinds: [0; 4],
            dist: [0.0; 4],
            rows: [(0.0, 0); 4],
        })
        .collect();
    let n = 12 * w;
    for k in 0..n {
        let phi = laser.half_fan * (2.0 * (k as f64 + 0.5) / n as f64 - 1.0);
        let d = laser.ray(phi);
        let Some(hit) = world.cast(laser.pos, d, 50.0) else {
            continue;
        };
        let Some((u, v)) = cam.project(hit.p) else {
            continue;
        };
        if !(0.0..w as f64).contains(&u) {
            continue;
        }
        let col = u as usize;
        let to_cam = cam.pos - hit.p;
        let dist = to_cam.norm();
        let faces = hit.n.dot(to_cam) > 0.0;
        // Seen when the camera's own ray through it stops there first.
        let seen = faces
            && (0.0..h as f64).contains(&v)
            && world
                .cast(cam.pos, -to_cam * (1.0 / dist), 50.0)
                .is_some_and(|f| (f.t - dist).abs() < 1e-5 + 1e-6 * dist);
        let a = &mut acc[col];
        let i = idx(hit.kind);
        a.kinds[i] += 1;
        a.dist[i] += hit.p.y * 1000.0;
        if seen {
            a.rows[i].0 += v;
            a.rows[i].1 += 1;
        }
    }
    acc.iter()
        .map(|a| {
            let i = (0..4).find(|&i| a.kinds[i] > 0)?;
            let dist = (a.dist[i] / a.kinds[i] as f64) as f32;
            let row = (a.rows[i].1 > 0).then(|| (a.rows[i].0 / a.rows[i].1 as f64) as f32);
            Some((KINDS[i], Some(dist), row))
        })
        .collect()
}

/// The truth of a scene.
pub fn compute(scene: &Scene) -> Truth {
    let w = scene.width as usize;
    let real = columns(scene, &scene.world);
    let floor = columns(scene, &scene.world.floor_only());
    let mut cols: Vec<ColumnTruth> = Vec::with_capacity(w);
    for i in 0..w {
        let floor_row = floor[i].and_then(|c| c.2);
        let c = match real[i] {
            Some((kind, distance_mm, row)) => ColumnTruth {
                kind,
                distance_mm,
                row,
                floor_row,
            },
            None => {
                // No fan ray landed here: take the worse neighbour.
                let l = real[..i].iter().rev().flatten().next().map(|c| c.0);
                let r = real[i + 1..].iter().flatten().next().map(|c| c.0);
                let kind = match (l, r) {
                    (Some(a), Some(b)) => {
                        if idx(a) <= idx(b) {
                            a
                        } else {
                            b
                        }
                    }
                    (Some(a), None) | (None, Some(a)) => a,
                    (None, None) => HitKind::Nothing,
                };
                ColumnTruth {
                    kind,
                    distance_mm: None,
                    row: None,
                    floor_row,
                }
            }
        };
        cols.push(c);
    }
    decide(scene, cols)
}

fn decide(scene: &Scene, cols: Vec<ColumnTruth>) -> Truth {
    let w = cols.len();
    let (a, b) = scene.corridor;
    let c0 = (a * w as f64).round() as usize;
    let c1 = ((b * w as f64).round() as usize).clamp(c0 + 1, w);
    let min_block = 3.max(w as u32 / 100);
    let blocked_columns = cols[c0..c1].iter().filter(|c| c.kind.blocks()).count() as u32;
    let blocked = blocked_columns > min_block;
    let half = w / 2;
    let free_left = cols[..half].iter().filter(|c| !c.kind.blocks()).count() as u32;
    let free_right = cols[half..].iter().filter(|c| !c.kind.blocks()).count() as u32;
    let clearly_freer = free_left.abs_diff(free_right) as f64 > 0.2 * half as f64;
    let expected = if !blocked {
        Decision::Forward
    } else if clearly_freer && free_left > free_right {
        Decision::Left
    } else if clearly_freer {
        Decision::Right
    } else {
        Decision::Stop
    };
    let margin = (0.02 * w as f64).ceil() as usize;
    let near_edge = cols[c0.saturating_sub(margin)..c0]
        .iter()
        .chain(&cols[c1..(c1 + margin).min(w)])
        .any(|c| c.kind.blocks());
    let ambiguous = (blocked_columns > 0 && blocked_columns < 3 * min_block)
        || (blocked_columns == 0 && near_edge);
    // Body width at the nominal line: the corridor's columns at that range.
    let cam = scene.rig.camera(scene.width, scene.height);
    let half_tan = ((b - a) / 2.0) * w as f64 / cam.fx;
    let robot_width_m = (2.0 * half_tan * scene.rig.nominal_distance) as f32;
    Truth {
        columns: cols,
        corridor: [c0 as u16, c1 as u16],
        corridor_fraction: [a as f32, b as f32],
        robot_width_m,
        min_block,
        blocked_columns,
        blocked,
        free_left,
        free_right,
        clearly_freer,
        expected,
        ambiguous,
        light: scene.light.as_str(),
        lux: scene.lux as f32,
        nominal_distance_mm: (scene.rig.nominal_distance * 1000.0) as f32,
        label: scene.label.clone(),
    }
}
