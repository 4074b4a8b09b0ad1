//! One ray against one shape: the exact tests of the sweep and of its reference.

/// Distance along a unit ray (ox, oy) + t·(dx, dy) to a circle, if hit at t ≥ 0.
#[inline]
pub fn ray_circle(ox: f64, oy: f64, dx: f64, dy: f64, c: (f64, f64, f64)) -> f64 {
    let (b, cc) = ray_circle_terms(ox, oy, dx, dy, c);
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

/// The terms of the ray–circle quadratic t² + 2bt + cc = 0: b = (o − c)·d and
/// cc = |o − c|² − r²; its discriminant is b² − cc.
#[inline(always)]
pub(super) fn ray_circle_terms(
    ox: f64,
    oy: f64,
    dx: f64,
    dy: f64,
    c: (f64, f64, f64),
) -> (f64, f64) {
    let (px, py) = (ox - c.0, oy - c.1);
    (px * dx + py * dy, px * px + py * py - c.2 * c.2)
}

/// [`ray_circle`] from an origin outside the circle (|o − c|² > r²), the same bits.
#[inline(always)]
pub(super) fn ray_circle_outside(ox: f64, oy: f64, dx: f64, dy: f64, c: (f64, f64, f64)) -> f64 {
    let (b, cc) = ray_circle_terms(ox, oy, dx, dy, c);
    let disc = b * b - cc;
    // With cc > 0, disc ≤ fl(b²), whose root is |b|: so −b − √disc ≥ 0 when b ≤ 0, and
    // `ray_circle` returns it.
    if b > 0.0 || disc < 0.0 {
        f64::INFINITY
    } else {
        -b - disc.sqrt()
    }
}

/// Beam `i` keeps the hit `t()` when nearer than its hit so far; `t` is worked out only
/// when that hit lies farther than `limit` (m), which no hit of the shape can be nearer
/// than. Always true, to go on. The nearer of the two is a select, not a branch, since
/// whether a tested beam's hit is nearer is hard to predict.
#[inline(always)]
pub(super) fn keep_nearer(out: &mut [f64], i: usize, limit: f64, t: impl FnOnce() -> f64) -> bool {
    let now = out[i];
    if now > limit {
        let t = t();
        out[i] = if t < now { t } else { now };
    }
    true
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

/// Squared distance from (x, y) to a segment (ax, ay, bx, by).
#[doc(hidden)] // shared with the benchmark's baseline sweep
#[inline]
pub fn segment_distance_sq(s: (f64, f64, f64, f64), x: f64, y: f64) -> f64 {
    let (px, py) = crate::world::segment_nearest((s.0, s.1), (s.2, s.3), x, y);
    (x - px) * (x - px) + (y - py) * (y - py)
}
