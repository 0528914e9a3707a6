//! What stands in front of the robot, and ray casting against it.
//!
//! Robot frame: `x` right, `y` forward, `z` up, metres; the floor is `z = 0`
//! (or the inside of a pipe whose lowest line is `z = 0`). Boxes are
//! axis-aligned and stand on the floor; holes are rectangles cut out of a flat
//! floor with a depth (their walls and bottom are surfaces); decals are flat
//! patches of another colour on the floor; a back wall closes the view.

use super::rng::value_noise;
use super::V3;
use serde::Serialize;

/// What a ray (or the laser) hits, as the ground truth names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum HitKind {
    /// The floor the robot drives on (flat, tilted or pipe), decals included.
    Floor,
    /// Anything standing up: boxes and walls.
    Obstacle,
    /// Inside a hole (its walls or bottom).
    Hole,
    /// Nothing at all.
    Nothing,
}

impl HitKind {
    /// True for anything but the floor.
    pub fn blocks(self) -> bool {
        self != HitKind::Floor
    }
}

/// Shape of the floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FloorShape {
    /// The plane `z = 0`.
    Flat,
    /// The inside of a pipe along `y` with this radius; its axis is at
    /// `x = 0, z = radius`.
    Pipe {
        /// Radius, metres.
        radius: f64,
    },
}

/// A surface's colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Linear RGB reflectance (0..1), red = the laser's wavelength.
    pub albedo: [f64; 3],
    /// Relative amplitude of the procedural texture (0 = plain).
    pub texture: f64,
    /// Tile size in metres for a grout grid (0 = none).
    pub tile: f64,
    /// Texture seed.
    pub seed: u64,
}

impl Material {
    /// A plain material.
    pub const fn plain(albedo: [f64; 3]) -> Material {
        Material {
            albedo,
            texture: 0.0,
            tile: 0.0,
            seed: 0,
        }
    }

    /// Reflectance at surface coordinates `(a, b)` (metres).
    fn at(&self, a: f64, b: f64) -> [f64; 3] {
        let mut k = 1.0;
        if self.texture > 0.0 {
            let n = 0.6 * value_noise(self.seed, a / 0.04, b / 0.04)
                + 0.4 * value_noise(self.seed ^ 0x55, a / 0.005, b / 0.005);
            k += self.texture * n;
        }
        if self.tile > 0.0 {
            let fa = (a / self.tile).rem_euclid(1.0);
            let fb = (b / self.tile).rem_euclid(1.0);
            let g = 0.004 / self.tile;
            if fa < g || fb < g {
                k *= 0.55;
            }
        }
        let k = k.max(0.0);
        [self.albedo[0] * k, self.albedo[1] * k, self.albedo[2] * k]
    }
}

/// An axis-aligned box standing on the floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block {
    /// Corner with the smallest coordinates (`min.z` is normally 0).
    pub min: V3,
    /// Corner with the largest coordinates.
    pub max: V3,
    /// Colour.
    pub material: Material,
}

/// A rectangular hole in a flat floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hole {
    /// Left edge, x.
    pub x0: f64,
    /// Right edge, x.
    pub x1: f64,
    /// Near edge, y.
    pub y0: f64,
    /// Far edge, y.
    pub y1: f64,
    /// Depth below the floor, metres.
    pub depth: f64,
    /// Colour of its walls and bottom.
    pub material: Material,
}

/// A flat patch of another colour on the floor (paper, tape, a mat).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decal {
    /// Left edge, x.
    pub x0: f64,
    /// Right edge, x.
    pub x1: f64,
    /// Near edge, y.
    pub y0: f64,
    /// Far edge, y.
    pub y1: f64,
    /// Colour.
    pub material: Material,
}

/// A wall across the whole view at `y`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// Distance ahead, metres.
    pub y: f64,
    /// Colour.
    pub material: Material,
}

/// Everything in the scene except the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// Floor shape.
    pub floor: FloorShape,
    /// Floor colour.
    pub floor_material: Material,
    /// Boxes.
    pub blocks: Vec<Block>,
    /// Holes (flat floors only).
    pub holes: Vec<Hole>,
    /// Decals.
    pub decals: Vec<Decal>,
    /// The back wall.
    pub wall: Wall,
}

/// Which surface a ray hit, for the texture lookup.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Surface {
    /// The floor or pipe.
    Floor,
    /// Block `k`, face `f` (0..6).
    Block(u16, u8),
    /// Hole `k`, face `f` (0..6).
    Hole(u16, u8),
    /// The back wall.
    Wall,
}

/// A ray's first hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter (distance for unit directions).
    pub t: f64,
    /// Point.
    pub p: V3,
    /// Unit normal facing the ray's side.
    pub n: V3,
    /// What the truth calls it.
    pub kind: HitKind,
    /// Which surface.
    pub surface: Surface,
}

const EPS: f64 = 1e-9;

/// Entry into an axis-aligned box from outside: `(t, axis, sign of normal)`.
fn slab_entry(o: V3, d: V3, min: V3, max: V3) -> Option<(f64, usize, f64)> {
    let (mut tn, mut tf) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut axis = (0, 0.0);
    let comps = [
        (o.x, d.x, min.x, max.x),
        (o.y, d.y, min.y, max.y),
        (o.z, d.z, min.z, max.z),
    ];
    for (i, &(oo, dd, lo, hi)) in comps.iter().enumerate() {
        if dd.abs() < EPS {
            if oo < lo || oo > hi {
                return None;
            }
            continue;
        }
        let (mut t1, mut t2) = ((lo - oo) / dd, (hi - oo) / dd);
        let mut sign = -1.0;
        if t1 > t2 {
            std::mem::swap(&mut t1, &mut t2);
            sign = 1.0;
        }
        if t1 > tn {
            tn = t1;
            axis = (i, sign);
        }
        tf = tf.min(t2);
    }
    if tn > tf || tn <= 1e-7 {
        return None;
    }
    Some((tn, axis.0, axis.1))
}

/// Exit from an axis-aligned box the ray is inside: `(t, axis, sign of the
/// inward normal)`.
fn slab_exit(o: V3, d: V3, min: V3, max: V3) -> (f64, usize, f64) {
    let mut best = (f64::INFINITY, 2, 1.0);
    let comps = [
        (o.x, d.x, min.x, max.x),
        (o.y, d.y, min.y, max.y),
        (o.z, d.z, min.z, max.z),
    ];
    for (i, &(oo, dd, lo, hi)) in comps.iter().enumerate() {
        if dd.abs() < EPS {
            continue;
        }
        let (t, sign) = if dd > 0.0 {
            ((hi - oo) / dd, -1.0)
        } else {
            ((lo - oo) / dd, 1.0)
        };
        if t < best.0 {
            best = (t, i, sign);
        }
    }
    best
}

fn axis_normal(axis: usize, sign: f64) -> V3 {
    match axis {
        0 => V3::new(sign, 0.0, 0.0),
        1 => V3::new(0.0, sign, 0.0),
        _ => V3::new(0.0, 0.0, sign),
    }
}

impl World {
    /// The same floor, wall moved far away, nothing else: what the line
    /// looks like on a clear floor.
    pub fn floor_only(&self) -> World {
        World {
            floor: self.floor,
            floor_material: self.floor_material,
            blocks: Vec::new(),
            holes: Vec::new(),
            decals: Vec::new(),
            wall: Wall {
                y: 20.0,
                material: self.wall.material,
            },
        }
    }

    /// The first surface along `o + t·d` with `0 < t < tmax`.
    pub fn cast(&self, o: V3, d: V3, tmax: f64) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut limit = tmax;
        let mut take = |h: Hit, limit: &mut f64| {
            if h.t < *limit {
                *limit = h.t;
                best = Some(h);
            }
        };
        match self.floor {
            FloorShape::Flat => {
                if d.z < -EPS && o.z > 0.0 {
                    let t = -o.z / d.z;
                    if t < limit {
                        let p = o + d * t;
                        match self.hole_at(p.x, p.y) {
                            None => take(
                                Hit {
                                    t,
                                    p,
                                    n: V3::new(0.0, 0.0, 1.0),
                                    kind: HitKind::Floor,
                                    surface: Surface::Floor,
                                },
                                &mut limit,
                            ),
                            Some(k) => {
                                let h = &self.holes[k];
                                let (t2, axis, sign) = slab_exit(
                                    o,
                                    d,
                                    V3::new(h.x0, h.y0, -h.depth),
                                    V3::new(h.x1, h.y1, 0.0),
                                );
                                take(
                                    Hit {
                                        t: t2,
                                        p: o + d * t2,
                                        n: axis_normal(axis, sign),
                                        kind: HitKind::Hole,
                                        surface: Surface::Hole(
                                            k as u16,
                                            (axis * 2) as u8 + (sign > 0.0) as u8,
                                        ),
                                    },
                                    &mut limit,
                                );
                            }
                        }
                    }
                }
            }
            FloorShape::Pipe { radius } => {
                let (ox, oz) = (o.x, o.z - radius);
                let a = d.x * d.x + d.z * d.z;
                if a > EPS {
                    let b = 2.0 * (ox * d.x + oz * d.z);
                    let c = ox * ox + oz * oz - radius * radius;
                    let disc = b * b - 4.0 * a * c;
                    if disc >= 0.0 {
                        let t = (-b + disc.sqrt()) / (2.0 * a);
                        if t > 1e-7 && t < limit {
                            let p = o + d * t;
                            let n = V3::new(-p.x, 0.0, radius - p.z).unit();
                            take(
                                Hit {
                                    t,
                                    p,
                                    n,
                                    kind: HitKind::Floor,
                                    surface: Surface::Floor,
                                },
                                &mut limit,
                            );
                        }
                    }
                }
            }
        }
        if d.y > EPS {
            let t = (self.wall.y - o.y) / d.y;
            if t > 1e-7 && t < limit {
                let p = o + d * t;
                let inside = match self.floor {
                    FloorShape::Flat => p.z >= 0.0,
                    FloorShape::Pipe { radius } => {
                        p.x * p.x + (p.z - radius) * (p.z - radius) <= radius * radius
                    }
                };
                if inside {
                    take(
                        Hit {
                            t,
                            p,
                            n: V3::new(0.0, -1.0, 0.0),
                            kind: HitKind::Obstacle,
                            surface: Surface::Wall,
                        },
                        &mut limit,
                    );
                }
            }
        }
        for (k, b) in self.blocks.iter().enumerate() {
            if let Some((t, axis, sign)) = slab_entry(o, d, b.min, b.max) {
                if t < limit {
                    take(
                        Hit {
                            t,
                            p: o + d * t,
                            n: axis_normal(axis, sign),
                            kind: HitKind::Obstacle,
                            surface: Surface::Block(
                                k as u16,
                                (axis * 2) as u8 + (sign > 0.0) as u8,
                            ),
                        },
                        &mut limit,
                    );
                }
            }
        }
        best
    }

    fn hole_at(&self, x: f64, y: f64) -> Option<usize> {
        self.holes
            .iter()
            .position(|h| h.x0 <= x && x <= h.x1 && h.y0 <= y && y <= h.y1)
    }

    /// Linear RGB reflectance at a hit.
    pub fn albedo(&self, h: &Hit) -> [f64; 3] {
        let p = h.p;
        match h.surface {
            Surface::Floor => {
                let m = self
                    .decals
                    .iter()
                    .find(|d| d.x0 <= p.x && p.x <= d.x1 && d.y0 <= p.y && p.y <= d.y1)
                    .map(|d| &d.material)
                    .unwrap_or(&self.floor_material);
                // Unroll the pipe so its texture does not stretch.
                let a = match self.floor {
                    FloorShape::Flat => p.x,
                    FloorShape::Pipe { radius } => radius * f64::atan2(p.x, radius - p.z),
                };
                m.at(a, p.y)
            }
            Surface::Block(k, f) => {
                let m = &self.blocks[k as usize].material;
                // Grain along the face's long direction.
                match f / 2 {
                    0 => m.at(p.y * 0.3, p.z),
                    1 => m.at(p.x * 0.3, p.z),
                    _ => m.at(p.x, p.y * 0.3),
                }
            }
            Surface::Hole(k, f) => {
                let m = &self.holes[k as usize].material;
                match f / 2 {
                    0 => m.at(p.y, p.z),
                    1 => m.at(p.x, p.z),
                    _ => m.at(p.x, p.y),
                }
            }
            Surface::Wall => self.wall.material.at(p.x, p.z),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world() -> World {
        World {
            floor: FloorShape::Flat,
            floor_material: Material::plain([0.5; 3]),
            blocks: vec![Block {
                min: V3::new(-0.1, 0.3, 0.0),
                max: V3::new(0.1, 0.4, 0.05),
                material: Material::plain([0.6; 3]),
            }],
            holes: vec![Hole {
                x0: 0.5,
                x1: 0.7,
                y0: 0.2,
                y1: 0.6,
                depth: 0.1,
                material: Material::plain([0.3; 3]),
            }],
            decals: vec![],
            wall: Wall {
                y: 3.0,
                material: Material::plain([0.7; 3]),
            },
        }
    }

    #[test]
    fn floor_box_hole_and_wall() {
        let w = world();
        let o = V3::new(0.0, 0.0, 0.1);
        // Straight down: floor.
        let h = w.cast(o, V3::new(0.0, 0.1, -1.0).unit(), 10.0).unwrap();
        assert_eq!(h.kind, HitKind::Floor);
        assert!(h.p.z.abs() < 1e-12);
        // Forward, low: the box front face at y = 0.3, normal toward us.
        let h = w.cast(o, V3::new(0.0, 1.0, -0.2).unit(), 10.0).unwrap();
        assert_eq!(h.kind, HitKind::Obstacle);
        assert!((h.p.y - 0.3).abs() < 1e-9 && h.n.y == -1.0);
        // Toward the hole: lands on its far wall or bottom, below the floor.
        let d = (V3::new(0.6, 0.5, 0.0) - o).unit();
        let h = w.cast(o, d, 10.0).unwrap();
        assert_eq!(h.kind, HitKind::Hole);
        assert!(h.p.z < 0.0 && h.p.z >= -0.1 - 1e-9);
        // Level: the wall.
        let h = w
            .cast(V3::new(0.5, 0.0, 0.1), V3::new(0.0, 1.0, 0.0), 10.0)
            .unwrap();
        assert_eq!(h.surface, Surface::Wall);
        assert!((h.t - 3.0).abs() < 1e-9);
        // tmax cuts it.
        assert!(w
            .cast(V3::new(0.5, 0.0, 0.1), V3::new(0.0, 1.0, 0.0), 2.0)
            .is_none());
    }

    #[test]
    fn pipe_is_hit_from_inside() {
        let mut w = world();
        w.floor = FloorShape::Pipe { radius: 0.5 };
        w.blocks.clear();
        let o = V3::new(0.0, 0.0, 0.1);
        let h = w.cast(o, V3::new(0.0, 0.5, -1.0).unit(), 10.0).unwrap();
        assert_eq!(h.kind, HitKind::Floor);
        assert!(h.p.z.abs() < 1e-9);
        let h = w.cast(o, V3::new(1.0, 0.0, 0.0), 10.0).unwrap();
        let r = (h.p.x * h.p.x + (h.p.z - 0.5).powi(2)).sqrt();
        assert!((r - 0.5).abs() < 1e-9);
        assert!(h.n.x < 0.0);
    }
}
