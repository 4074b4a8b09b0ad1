//! The angular sweep without the near-first culling, the benchmark's baseline: every circle
//! in the order given, floor/ceil index bounds
//! through libm, an integer remainder per interval. The benchmark measures it in the same run
//! as [`RayCaster::scan`], which gives the same bits (checked in `raycast`'s unit tests).

#![allow(clippy::all)]

// The helpers this sweep shares with the culled one, from the parent module: the bench's
// root imports them from `models::raycast`, and in `models`' own unit tests the parent is
// `raycast` itself.
use super::{
    RayCaster, fan_middle, fast_asin_upper, fast_atan2, near_angle, ray_circle, ray_segment,
    segment_distance_sq,
};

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

/// A whole scan by the angular sweep (module docs). Beam `i` leaves the origin along
/// `dirs[i]` (unit vectors, world frame), whose angles are `a0 + i·inc` (rad); `out[i]`
/// gets the distance to the first hit, or `+inf` beyond `max_m`.
pub fn scan(
    rc: &RayCaster,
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
    let (mid, turns) = fan_middle(a0, inc, n);
    let fan = Fan {
        a0: a0 - turns,
        inc,
        n,
        full: inc * n as f64 >= tau - 0.5 * inc,
    };
    let near = near_angle;
    for &c in rc.circles() {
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
    for &s in rc.segments() {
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
