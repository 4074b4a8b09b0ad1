//! Ray casting against a [`World`].
//!
//! Circles are kept as circles; polygons and boxes become their edges.
//!
//! Whole scans, [`RayCaster::scan`], by an angular sweep: each shape within range is
//! projected once onto the scan's angles, which gives the few beams it can cover; only those
//! beams are tested against it, exactly ([`ray_circle`], [`ray_segment`]). A scan costs one
//! projection per shape plus one exact test per (beam, shape it covers). It gives the answer
//! of testing every beam against every shape, which the tests check. (The benchmark also
//! measures a uniform-grid index with one cast per beam, which this sweep replaced; it lives
//! beside the benchmark.)

use crate::world::{Shape, World};

/// A world prepared for fast ray casts: its circles (x, y, r) and segments
/// (ax, ay, bx, by) [m].
#[derive(Clone, Debug)]
pub struct RayCaster {
    circles: Vec<(f64, f64, f64)>,
    segments: Vec<(f64, f64, f64, f64)>,
}

/// Distance along a unit ray (ox, oy) + t·(dx, dy) to a circle, if hit at t ≥ 0.
#[inline]
pub fn ray_circle(ox: f64, oy: f64, dx: f64, dy: f64, c: (f64, f64, f64)) -> f64 {
    let (px, py) = (ox - c.0, oy - c.1);
    let b = px * dx + py * dy;
    let cc = px * px + py * py - c.2 * c.2;
    if b > 0.0 && cc > 0.0 {
        return f64::INFINITY; // outside, and pointing away
    }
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
pub fn ray_segment(ox: f64, oy: f64, dx: f64, dy: f64, s: (f64, f64, f64, f64)) -> f64 {
    let (ex, ey) = (s.2 - s.0, s.3 - s.1);
    let denom = dx * ey - dy * ex;
    if denom.abs() < 1e-15 {
        return f64::INFINITY;
    }
    let (wx, wy) = (s.0 - ox, s.1 - oy);
    let t = (wx * ey - wy * ex) / denom;
    let u = (wx * dy - wy * dx) / denom;
    if t >= 0.0 && (0.0..=1.0).contains(&u) {
        t
    } else {
        f64::INFINITY
    }
}

/// atan2(y, x) within 2e-5 rad (a minimax polynomial on [0, 1] and octant folding). The
/// sweep pads every interval by a whole beam, so this error never drops a beam.
#[inline]
fn fast_atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let (num, den, swap) = if ay > ax {
        (ax, ay, true)
    } else {
        (ay, ax, false)
    };
    if den == 0.0 {
        return 0.0;
    }
    let t = num / den;
    let t2 = t * t;
    let mut a = t
        * (0.999_866_0
            + t2 * (-0.330_299_5 + t2 * (0.180_141_0 + t2 * (-0.085_133_0 + t2 * 0.020_835_1))));
    if swap {
        a = std::f64::consts::FRAC_PI_2 - a;
    }
    if x < 0.0 {
        a = std::f64::consts::PI - a;
    }
    if y < 0.0 { -a } else { a }
}

/// An upper bound of asin(x) for x in [0, 1], tight for small x.
#[inline]
fn fast_asin_upper(x: f64) -> f64 {
    if x < 0.5 {
        // x + x³/6 + 3x⁵/40 + 5x⁷/112 + (rest ≤ 1.2e-3 at 0.5), padded.
        let x2 = x * x;
        x * (1.0 + x2 * (1.0 / 6.0 + x2 * (3.0 / 40.0 + x2 * (5.0 / 112.0 + x2 * 0.1)))) + 1e-9
    } else {
        x.min(1.0).asin()
    }
}

/// The beams of a scan: angles `a0 + i·inc`, i < n; `full` when they close the circle.
struct Fan {
    a0: f64,
    inc: f64,
    n: usize,
    full: bool,
}

impl Fan {
    /// Tests `hit` on every beam whose angle lies in [lo, hi] (hi − lo < 2π), keeping the
    /// nearest hit per beam. The interval is widened by 1e-4 rad, more than the angle
    /// approximations' error, so a beam is never missed; extra beams only cost a test.
    #[inline]
    fn visit(&self, lo: f64, hi: f64, out: &mut [f64], hit: impl Fn(usize) -> f64) {
        self.range(lo, hi, out, &hit);
        if !self.full {
            // A fan's angles are taken near its middle; an interval that crosses the
            // opposite direction also covers the fan's other end.
            self.range(
                lo - std::f64::consts::TAU,
                hi - std::f64::consts::TAU,
                out,
                &hit,
            );
            self.range(
                lo + std::f64::consts::TAU,
                hi + std::f64::consts::TAU,
                out,
                &hit,
            );
        }
    }

    #[inline]
    fn range(&self, lo: f64, hi: f64, out: &mut [f64], hit: &impl Fn(usize) -> f64) {
        let n = self.n as i64;
        let first = ((lo - 1e-4 - self.a0) / self.inc).floor() as i64;
        let last = ((hi + 1e-4 - self.a0) / self.inc).ceil() as i64;
        let mut visit = |i: usize| {
            let t = hit(i);
            if t < out[i] {
                out[i] = t;
            }
        };
        if self.full {
            let count = (last - first).min(n - 1) + 1;
            let mut i = first.rem_euclid(n) as usize;
            for _ in 0..count {
                visit(i);
                i += 1;
                if i == self.n {
                    i = 0;
                }
            }
        } else {
            for i in first.max(0)..=last.min(n - 1) {
                visit(i as usize);
            }
        }
    }
}

/// Squared distance from (x, y) to a segment (ax, ay, bx, by).
fn segment_distance_sq(s: (f64, f64, f64, f64), x: f64, y: f64) -> f64 {
    let (px, py) = crate::world::segment_nearest((s.0, s.1), (s.2, s.3), x, y);
    (x - px) * (x - px) + (y - py) * (y - py)
}

impl RayCaster {
    /// The shapes of `world` as circles and segments (polygons become their edges).
    pub fn new(world: &World) -> Self {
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
        Self { circles, segments }
    }

    /// The circles (x, y, r) [m].
    pub fn circles(&self) -> &[(f64, f64, f64)] {
        &self.circles
    }

    /// The segments (ax, ay, bx, by) [m].
    pub fn segments(&self) -> &[(f64, f64, f64, f64)] {
        &self.segments
    }

    /// The number of primitive shapes (circles and segments).
    pub fn primitives(&self) -> usize {
        self.circles.len() + self.segments.len()
    }

    /// A whole scan by the angular sweep (module docs). Beam `i` leaves the origin along
    /// `dirs[i]` (unit vectors, world frame), whose angles are `a0 + i·inc` [rad]; `out[i]`
    /// gets the distance to the first hit, or `+inf` beyond `max_m`.
    pub fn scan(
        &self,
        (ox, oy): (f64, f64),
        a0: f64,
        inc: f64,
        dirs: &[(f64, f64)],
        max_m: f64,
        out: &mut [f64],
    ) {
        let n = dirs.len().min(out.len());
        let out = &mut out[..n];
        out.fill(f64::INFINITY);
        if n == 0 {
            return;
        }
        let pi = std::f64::consts::PI;
        let tau = std::f64::consts::TAU;
        // Shape angles are taken within π of the fan's middle. The middle is wrapped into
        // (−π, π], so that one conditional turn brings any atan2 result there, and the fan's
        // first angle is turned by the same whole turns.
        let mid_raw = a0 + 0.5 * inc * (n as f64 - 1.0);
        let turns = tau * ((mid_raw + pi) / tau).floor();
        let mid = mid_raw - turns;
        let fan = Fan {
            a0: a0 - turns,
            inc,
            n,
            full: inc * n as f64 >= tau - 0.5 * inc,
        };
        let near = |a: f64, reference: f64| {
            let d = a - reference;
            if d > pi {
                a - tau
            } else if d <= -pi {
                a + tau
            } else {
                a
            }
        };
        for &c in &self.circles {
            let (px, py) = (c.0 - ox, c.1 - oy);
            let d2 = px * px + py * py;
            if d2 <= c.2 * c.2 {
                // Inside: every beam sees the far wall.
                fan.visit(mid - pi, mid + pi - 1e-9, out, |i| {
                    ray_circle(ox, oy, dirs[i].0, dirs[i].1, c)
                });
                continue;
            }
            let d = d2.sqrt();
            if d - c.2 > max_m {
                continue;
            }
            let phi = near(fast_atan2(py, px), mid);
            let w = fast_asin_upper(c.2 / d);
            fan.visit(phi - w, phi + w, out, |i| {
                ray_circle(ox, oy, dirs[i].0, dirs[i].1, c)
            });
        }
        for &s in &self.segments {
            if segment_distance_sq(s, ox, oy) > max_m * max_m {
                continue;
            }
            let a = near(fast_atan2(s.1 - oy, s.0 - ox), mid);
            let mut b = near(fast_atan2(s.3 - oy, s.2 - ox), a);
            if (b - a).abs() >= pi - 1e-9 {
                // The origin is (nearly) on the segment's line between its ends: all beams.
                b = a + tau - 1e-9;
            }
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            fan.visit(lo, hi, out, |i| {
                ray_segment(ox, oy, dirs[i].0, dirs[i].1, s)
            });
        }
        for v in out.iter_mut() {
            if *v > max_m {
                *v = f64::INFINITY;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Every shape against one ray: the reference.
    fn cast_brute(rc: &RayCaster, ox: f64, oy: f64, angle: f64, max_m: f64) -> f64 {
        let (dy, dx) = angle.sin_cos();
        let best = rc
            .circles
            .iter()
            .map(|&c| ray_circle(ox, oy, dx, dy, c))
            .chain(rc.segments.iter().map(|&s| ray_segment(ox, oy, dx, dy, s)))
            .fold(f64::INFINITY, f64::min);
        if best <= max_m { best } else { f64::INFINITY }
    }

    fn random_world(rng: &mut ChaCha8Rng) -> World {
        let mut shapes = Vec::new();
        for _ in 0..rng.gen_range(1..60) {
            let (x, y) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
            shapes.push(match rng.gen_range(0..3) {
                0 => Shape::Circle {
                    x,
                    y,
                    r: rng.gen_range(0.05..0.8),
                },
                1 => Shape::Segment(
                    (x, y),
                    (x + rng.gen_range(-2.0..2.0), y + rng.gen_range(-2.0..2.0)),
                ),
                _ => Shape::Polygon(crate::world::box_corners(
                    x,
                    y,
                    rng.gen_range(-3.0..3.0),
                    rng.gen_range(0.1..1.5),
                    rng.gen_range(0.1..1.5),
                )),
            });
        }
        World {
            name: "random".into(),
            shapes,
        }
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn sweep_scan_equals_brute_force_on_random_worlds() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for case in 0..300 {
            let w = random_world(&mut rng);
            let rc = RayCaster::new(&w);
            let n = [4usize, 90, 360, 720][case % 4];
            // Full circles and partial fans.
            let span = if case % 3 == 0 {
                std::f64::consts::TAU
            } else {
                rng.gen_range(0.5..6.0)
            };
            let inc = span / n as f64;
            let a0 = rng.gen_range(-7.0..7.0);
            let (ox, oy) = (rng.gen_range(-7.0..7.0), rng.gen_range(-7.0..7.0));
            let dirs: Vec<(f64, f64)> = (0..n)
                .map(|i| {
                    let (s, c) = (a0 + i as f64 * inc).sin_cos();
                    (c, s)
                })
                .collect();
            let max = rng.gen_range(1.0..15.0);
            let mut out = vec![0.0; n];
            rc.scan((ox, oy), a0, inc, &dirs, max, &mut out);
            for i in 0..n {
                let b = cast_brute(&rc, ox, oy, a0 + i as f64 * inc, max);
                if !(out[i] == b || (out[i] - b).abs() < 1e-9) {
                    let a = a0 + i as f64 * inc;
                    let (dy, dx) = a.sin_cos();
                    for id in 0..rc.primitives() as u32 {
                        let nc = rc.circles.len() as u32;
                        let t = if id < nc {
                            ray_circle(ox, oy, dx, dy, rc.circles[id as usize])
                        } else {
                            ray_segment(ox, oy, dx, dy, rc.segments[(id - nc) as usize])
                        };
                        if (t - b).abs() < 1e-12 {
                            eprintln!(
                                "missed primitive {id} (circles {}): {:?} {:?} origin ({ox}, {oy}) a0 {a0} inc {inc} n {n}",
                                rc.circles.len(),
                                rc.circles.get(id as usize),
                                rc.segments
                                    .get(id as usize - rc.circles.len().min(id as usize))
                            );
                        }
                    }
                }
                assert!(
                    out[i] == b || (out[i] - b).abs() < 1e-9,
                    "case {case} beam {i}: sweep {} vs brute {b}",
                    out[i]
                );
            }
        }
    }

    #[test]
    fn fast_trig_bounds() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for _ in 0..100_000 {
            let (y, x) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
            assert!(
                (fast_atan2(y, x) - f64::atan2(y, x)).abs() < 2e-5,
                "{y} {x}"
            );
            let v: f64 = rng.gen_range(0.0..1.0);
            assert!(fast_asin_upper(v) >= v.asin());
        }
    }

    #[test]
    fn axis_aligned_rays_and_empty_worlds() {
        let w = World {
            name: "w".into(),
            shapes: vec![Shape::Circle {
                x: 2.0,
                y: 0.0,
                r: 0.5,
            }],
        };
        // Four beams from the origin: +x, +y, −x, −y.
        let scan = |rc: &RayCaster, max_m: f64| {
            let inc = std::f64::consts::FRAC_PI_2;
            let dirs: Vec<(f64, f64)> = (0..4)
                .map(|i| (f64::from(i) * inc).sin_cos())
                .map(|(s, c)| (c, s))
                .collect();
            let mut out = vec![0.0; 4];
            rc.scan((0.0, 0.0), 0.0, inc, &dirs, max_m, &mut out);
            out
        };
        let rc = RayCaster::new(&w);
        let out = scan(&rc, 12.0);
        assert!((out[0] - 1.5).abs() < 1e-12, "{out:?}");
        assert_eq!(out[2], f64::INFINITY);
        assert_eq!(scan(&rc, 1.0)[0], f64::INFINITY, "beyond max range");
        let empty = RayCaster::new(&World::default());
        assert!(scan(&empty, 12.0).iter().all(|r| *r == f64::INFINITY));
    }
}
