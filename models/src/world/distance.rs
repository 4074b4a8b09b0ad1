//! Distances from a point to the world's shapes: to one shape, and to the nearest of many
//! through a grid of the circles ([`DistanceIndex`]).

use crate::circle_grid::CircleGrid;

use super::{Shape, World};

/// `best` (m), or the distance from (x, y) to circle `c` = (x, y, r) (m) when that is less:
/// estimated first by a square root, within a few ulps of libm's `hypot`, and measured by
/// [`shape_distance`] only when the estimate, less a thousand times its error, is below
/// `best`.
#[inline(always)]
pub(super) fn nearer_circle(best: f64, (cx, cy, r): (f64, f64, f64), x: f64, y: f64) -> f64 {
    let (dx, dy) = (x - cx, y - cy);
    // |estimate − exact| ≤ 1e-15 · (|dx| + |dy| + |r|). A non-finite estimate (NaN, or an
    // overflow beyond 1e154 m) is measured.
    let estimate = (dx * dx + dy * dy).sqrt() - r;
    let margin = 1e-12 * (1.0 + estimate.abs() + dx.abs() + dy.abs() + r.abs());
    if estimate.is_finite() && estimate - margin > best {
        return best;
    }
    best.min(shape_distance(&Shape::Circle { x: cx, y: cy, r }, x, y))
}

/// Side of a [`DistanceIndex`]'s grid cells (m): a query measures the circles of the cells
/// nearest its point first, and stops at the first ring that cannot hold a nearer one.
const DISTANCE_CELL_M: f64 = 1.0;

/// A world prepared for many [`World::distance`] queries, with the same answers bit for bit:
/// its circles bucketed by the cells of a grid of their centres and visited nearest cells
/// first, so that a query stops once no circle left can come nearer than the nearest
/// measured. The other shapes are measured at every query.
#[derive(Clone, Debug)]
pub struct DistanceIndex {
    circles: CircleGrid,
    others: Vec<Shape>,
}

impl DistanceIndex {
    /// The index of `world`'s shapes.
    pub fn new(world: &World) -> Self {
        let circles: Vec<(f64, f64, f64)> = world
            .shapes
            .iter()
            .filter_map(|s| match s {
                Shape::Circle { x, y, r } => Some((*x, *y, *r)),
                _ => None,
            })
            .collect();
        Self {
            circles: CircleGrid::new(&circles, DISTANCE_CELL_M),
            others: world
                .shapes
                .iter()
                .filter(|s| !matches!(s, Shape::Circle { .. }))
                .cloned()
                .collect(),
        }
    }

    /// [`World::distance`]: from point (x, y) (m) to the nearest obstacle surface; negative
    /// inside a circle or polygon, `+inf` in an empty world.
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let mut best = self
            .others
            .iter()
            .fold(f64::INFINITY, |best, s| best.min(shape_distance(s, x, y)));
        let g = &self.circles;
        // Far off (or at a non-finite point), cell indices would overflow: every circle.
        if !(x.abs() < 1e9 && y.abs() < 1e9) {
            return g.all().iter().fold(best, |b, &c| nearer_circle(b, c, x, y));
        }
        if g.is_empty() {
            return best;
        }
        let (home, k_min, k_max) = g.rings_around(x, y);
        for k in k_min..=k_max {
            // The point lies in cell `home`, or within rounding of it: the bound holds
            // within its rounding.
            let bound = g.ring_floor_m(k);
            if bound - 1e-9 * (1.0 + bound.abs() + x.abs() + y.abs()) > best {
                break;
            }
            for (ix, iy) in g.ring(home, k) {
                for &c in g.cell(ix, iy) {
                    best = nearer_circle(best, c, x, y);
                }
            }
        }
        best
    }
}

/// The point of segment a–b nearest to (x, y).
pub fn segment_nearest(a: (f64, f64), b: (f64, f64), x: f64, y: f64) -> (f64, f64) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((x - a.0) * dx + (y - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a.0 + t * dx, a.1 + t * dy)
}

/// The point of a shape's boundary nearest to (x, y).
pub fn shape_nearest(s: &Shape, x: f64, y: f64) -> (f64, f64) {
    match s {
        Shape::Circle { x: cx, y: cy, r } => {
            let d = (x - cx).hypot(y - cy);
            if d > 0.0 {
                (cx + r * (x - cx) / d, cy + r * (y - cy) / d)
            } else {
                (cx + r, *cy)
            }
        }
        Shape::Segment(a, b) => segment_nearest(*a, *b, x, y),
        Shape::Polygon(p) => (0..p.len())
            .map(|i| segment_nearest(p[i], p[(i + 1) % p.len()], x, y))
            .min_by(|u, v| {
                (u.0 - x)
                    .hypot(u.1 - y)
                    .total_cmp(&(v.0 - x).hypot(v.1 - y))
            })
            .unwrap_or((x, y)),
    }
}

/// Distance from (x, y) to a segment.
pub fn segment_distance(a: (f64, f64), b: (f64, f64), x: f64, y: f64) -> f64 {
    let (px, py) = segment_nearest(a, b, x, y);
    (x - px).hypot(y - py)
}

/// Signed distance from (x, y) to one shape: negative inside.
pub fn shape_distance(s: &Shape, x: f64, y: f64) -> f64 {
    match s {
        Shape::Circle { x: cx, y: cy, r } => (x - cx).hypot(y - cy) - r,
        Shape::Segment(a, b) => segment_distance(*a, *b, x, y),
        Shape::Polygon(p) => {
            let n = p.len();
            let mut d = f64::INFINITY;
            let mut inside = false;
            for i in 0..n {
                let (a, b) = (p[i], p[(i + 1) % n]);
                d = d.min(segment_distance(a, b, x, y));
                if (a.1 > y) != (b.1 > y) && x < a.0 + (y - a.1) * (b.0 - a.0) / (b.1 - a.1) {
                    inside = !inside;
                }
            }
            if inside { -d } else { d }
        }
    }
}
