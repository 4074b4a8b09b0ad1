//! Ray casting against a [`World`], with a uniform-grid spatial index.
//!
//! Circles are kept as circles; polygons and boxes become their edges. Each grid cell lists
//! the shapes whose bounding box overlaps it. A ray walks the cells it crosses in order
//! (Amanatides & Woo) and stops as soon as the nearest hit found lies within the cells
//! already walked, so it tests only the shapes near its path.

use crate::world::{Shape, World};

/// A world prepared for fast ray casts.
#[derive(Clone, Debug)]
pub struct RayCaster {
    circles: Vec<(f64, f64, f64)>,
    segments: Vec<(f64, f64, f64, f64)>,
    x0: f64,
    y0: f64,
    cell_m: f64,
    nx: usize,
    ny: usize,
    /// Per cell, the start of its list in `items`; `nx·ny + 1` entries.
    offsets: Vec<u32>,
    /// Shape ids: circles first, then segments offset by `circles.len()`.
    items: Vec<u32>,
}

/// Distance along a unit ray (ox, oy) + t·(dx, dy) to a circle, if hit at t ≥ 0.
#[inline]
fn hit_circle(ox: f64, oy: f64, dx: f64, dy: f64, c: (f64, f64, f64)) -> f64 {
    let (px, py) = (ox - c.0, oy - c.1);
    let b = px * dx + py * dy;
    let cc = px * px + py * py - c.2 * c.2;
    let disc = b * b - cc;
    if disc < 0.0 {
        return f64::INFINITY;
    }
    let s = disc.sqrt();
    let t = -b - s;
    if t >= 0.0 {
        t
    } else if -b + s >= 0.0 {
        -b + s // the origin is inside: the far wall
    } else {
        f64::INFINITY
    }
}

/// Distance along a unit ray to a segment (ax, ay)–(bx, by), if hit at t ≥ 0.
#[inline]
fn hit_segment(ox: f64, oy: f64, dx: f64, dy: f64, s: (f64, f64, f64, f64)) -> f64 {
    let (ex, ey) = (s.2 - s.0, s.3 - s.1);
    let denom = dx * ey - dy * ex;
    if denom.abs() < 1e-15 {
        return f64::INFINITY;
    }
    let (wx, wy) = (s.0 - ox, s.1 - oy);
    let t = (wx * ey - wy * ex) / denom;
    let u = (wx * dy - wy * dx) / denom;
    if t >= 0.0 && (0.0..=1.0).contains(&u) { t } else { f64::INFINITY }
}

impl RayCaster {
    /// Indexes `world` with cells of about `cell_m` metres (enlarged for huge worlds).
    pub fn new(world: &World, cell_m: f64) -> Self {
        let mut circles = Vec::new();
        let mut segments = Vec::new();
        for s in &world.shapes {
            match s {
                Shape::Circle { x, y, r } => circles.push((*x, *y, *r)),
                Shape::Segment(a, b) => segments.push((a.0, a.1, b.0, b.1)),
                Shape::Polygon(p) => {
                    for i in 0..p.len() {
                        let (a, b) = (p[i], p[(i + 1) % p.len()]);
                        segments.push((a.0, a.1, b.0, b.1));
                    }
                }
            }
        }
        let (bx0, by0, bx1, by1) = world.bounds().unwrap_or((0.0, 0.0, 1.0, 1.0));
        let (w, h) = ((bx1 - bx0).max(1e-6), (by1 - by0).max(1e-6));
        let mut cell_m = cell_m.max(1e-3);
        while (w / cell_m) * (h / cell_m) > 1.0e6 {
            cell_m *= 2.0;
        }
        let nx = (w / cell_m).ceil() as usize + 1;
        let ny = (h / cell_m).ceil() as usize + 1;
        let boxes: Vec<(f64, f64, f64, f64)> = circles
            .iter()
            .map(|&(x, y, r)| (x - r, y - r, x + r, y + r))
            .chain(segments.iter().map(|&(ax, ay, bx, by)| (ax.min(bx), ay.min(by), ax.max(bx), ay.max(by))))
            .collect();
        let cell_of = |v: f64, v0: f64, n: usize| (((v - v0) / cell_m).floor().max(0.0) as usize).min(n - 1);
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for (id, b) in boxes.iter().enumerate() {
            for cy in cell_of(b.1, by0, ny)..=cell_of(b.3, by0, ny) {
                for cx in cell_of(b.0, bx0, nx)..=cell_of(b.2, bx0, nx) {
                    lists[cy * nx + cx].push(id as u32);
                }
            }
        }
        let mut offsets = Vec::with_capacity(nx * ny + 1);
        let mut items = Vec::new();
        for l in &lists {
            offsets.push(items.len() as u32);
            items.extend_from_slice(l);
        }
        offsets.push(items.len() as u32);
        Self { circles, segments, x0: bx0, y0: by0, cell_m, nx, ny, offsets, items }
    }

    /// The number of primitive shapes (circles and segments).
    pub fn primitives(&self) -> usize {
        self.circles.len() + self.segments.len()
    }

    #[inline]
    fn hit(&self, id: u32, ox: f64, oy: f64, dx: f64, dy: f64) -> f64 {
        let id = id as usize;
        if id < self.circles.len() {
            hit_circle(ox, oy, dx, dy, self.circles[id])
        } else {
            hit_segment(ox, oy, dx, dy, self.segments[id - self.circles.len()])
        }
    }

    /// Distance [m] from (ox, oy) along the direction `angle` [rad] to the first obstacle,
    /// or `+inf` when nothing lies within `max_m`.
    pub fn cast(&self, ox: f64, oy: f64, angle: f64, max_m: f64) -> f64 {
        let (dy, dx) = angle.sin_cos();
        self.cast_dir(ox, oy, dx, dy, max_m)
    }

    /// As [`RayCaster::cast`], with a unit direction (dx, dy).
    pub fn cast_dir(&self, ox: f64, oy: f64, dx: f64, dy: f64, max_m: f64) -> f64 {
        if self.items.is_empty() {
            return f64::INFINITY;
        }
        let c = self.cell_m;
        let (gx1, gy1) = (self.x0 + self.nx as f64 * c, self.y0 + self.ny as f64 * c);
        // Clip the ray to the grid's box.
        let (mut t0, mut t1) = (0.0f64, max_m);
        for (o, d, lo, hi) in [(ox, dx, self.x0, gx1), (oy, dy, self.y0, gy1)] {
            if d.abs() < 1e-15 {
                if o < lo || o > hi {
                    return f64::INFINITY;
                }
            } else {
                let (a, b) = ((lo - o) / d, (hi - o) / d);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        if t0 > t1 {
            return f64::INFINITY;
        }
        let (px, py) = (ox + t0 * dx, oy + t0 * dy);
        let mut cx = (((px - self.x0) / c).floor().max(0.0) as usize).min(self.nx - 1) as isize;
        let mut cy = (((py - self.y0) / c).floor().max(0.0) as usize).min(self.ny - 1) as isize;
        let step_x: isize = if dx > 0.0 { 1 } else { -1 };
        let step_y: isize = if dy > 0.0 { 1 } else { -1 };
        let next = |cell: isize, step: isize, v0: f64, o: f64, d: f64| {
            if d.abs() < 1e-15 {
                f64::INFINITY
            } else {
                let edge = v0 + (cell + if step > 0 { 1 } else { 0 }) as f64 * c;
                (edge - o) / d
            }
        };
        let mut t_max_x = next(cx, step_x, self.x0, ox, dx);
        let mut t_max_y = next(cy, step_y, self.y0, oy, dy);
        let t_dx = if dx.abs() < 1e-15 { f64::INFINITY } else { c / dx.abs() };
        let t_dy = if dy.abs() < 1e-15 { f64::INFINITY } else { c / dy.abs() };
        let mut best = f64::INFINITY;
        loop {
            let cell = cy as usize * self.nx + cx as usize;
            let (a, b) = (self.offsets[cell] as usize, self.offsets[cell + 1] as usize);
            for &id in &self.items[a..b] {
                best = best.min(self.hit(id, ox, oy, dx, dy));
            }
            let t_exit = t_max_x.min(t_max_y);
            if best <= t_exit || t_exit > t1 {
                break;
            }
            if t_max_x < t_max_y {
                cx += step_x;
                t_max_x += t_dx;
                if cx < 0 || cx >= self.nx as isize {
                    break;
                }
            } else {
                cy += step_y;
                t_max_y += t_dy;
                if cy < 0 || cy >= self.ny as isize {
                    break;
                }
            }
        }
        if best <= max_m { best } else { f64::INFINITY }
    }

    /// The same answer as [`RayCaster::cast`] by testing every shape: the baseline.
    pub fn cast_brute(&self, ox: f64, oy: f64, angle: f64, max_m: f64) -> f64 {
        let (dy, dx) = angle.sin_cos();
        let best = (0..self.primitives() as u32).map(|id| self.hit(id, ox, oy, dx, dy)).fold(f64::INFINITY, f64::min);
        if best <= max_m { best } else { f64::INFINITY }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_world(rng: &mut ChaCha8Rng) -> World {
        let mut shapes = Vec::new();
        for _ in 0..rng.gen_range(1..60) {
            let (x, y) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
            shapes.push(match rng.gen_range(0..3) {
                0 => Shape::Circle { x, y, r: rng.gen_range(0.05..0.8) },
                1 => Shape::Segment((x, y), (x + rng.gen_range(-2.0..2.0), y + rng.gen_range(-2.0..2.0))),
                _ => Shape::Polygon(crate::world::box_corners(x, y, rng.gen_range(-3.0..3.0), rng.gen_range(0.1..1.5), rng.gen_range(0.1..1.5))),
            });
        }
        World { name: "random".into(), shapes }
    }

    #[test]
    fn grid_cast_equals_brute_force_on_random_worlds() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let w = random_world(&mut rng);
            let rc = RayCaster::new(&w, rng.gen_range(0.1..1.0));
            for _ in 0..200 {
                let (ox, oy) = (rng.gen_range(-8.0..8.0), rng.gen_range(-8.0..8.0));
                let a = rng.gen_range(-4.0..4.0);
                let max = rng.gen_range(0.5..15.0);
                let (g, b) = (rc.cast(ox, oy, a, max), rc.cast_brute(ox, oy, a, max));
                assert!(g == b || (g - b).abs() < 1e-9, "grid {g} vs brute {b}");
            }
        }
    }

    #[test]
    fn axis_aligned_rays_and_empty_worlds() {
        let w = World { name: "w".into(), shapes: vec![Shape::Circle { x: 2.0, y: 0.0, r: 0.5 }] };
        let rc = RayCaster::new(&w, 0.3);
        assert!((rc.cast(0.0, 0.0, 0.0, 12.0) - 1.5).abs() < 1e-12);
        assert_eq!(rc.cast(0.0, 0.0, std::f64::consts::PI, 12.0), f64::INFINITY);
        assert_eq!(rc.cast(0.0, 0.0, 0.0, 1.0), f64::INFINITY, "beyond max range");
        let empty = RayCaster::new(&World::default(), 0.3);
        assert_eq!(empty.cast(0.0, 0.0, 0.3, 12.0), f64::INFINITY);
    }
}
