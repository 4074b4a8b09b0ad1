//! The exact minimiser of a strictly convex quadratic in two variables, u = (v, ω), over
//! rows a·u ≤ b, by enumerating candidate active sets: the unconstrained minimiser, the
//! minimiser on each row's line, and each pair of lines' intersection. The filter uses it
//! for the limits-only QP and to refine Clarabel's answer to machine precision.

/// A row (a, b) of a·u ≤ b over u = (v, ω).
pub(super) type Row = ([f64; 2], f64);

/// a·x − b: ≤ 0 when x satisfies the row.
pub(super) fn resid(r: &Row, x: [f64; 2]) -> f64 {
    r.0[0] * x[0] + r.0[1] * x[1] - r.1
}

/// (x − ud)ᵀ M (x − ud).
pub(super) fn quadratic(m: [[f64; 2]; 2], ud: [f64; 2], x: [f64; 2]) -> f64 {
    let d = [x[0] - ud[0], x[1] - ud[1]];
    d[0] * (m[0][0] * d[0] + m[0][1] * d[1]) + d[1] * (m[1][0] * d[0] + m[1][1] * d[1])
}

/// The cheapest of the candidate minimisers of (u − ud)ᵀ M (u − ud) that satisfies every row
/// of `all` (to `tol`, relative), with its cost. The candidates: the unconstrained
/// minimiser ud, the minimiser on each row line of `lines`, and the intersection of each pair
/// of them. Among equal costs the earliest candidate wins. `None` when M is not positive
/// definite or no candidate is feasible.
pub(super) fn cheapest_candidate(
    m: [[f64; 2]; 2],
    ud: [f64; 2],
    lines: &[Row],
    all: &[Row],
    tol: f64,
) -> Option<([f64; 2], f64)> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    if !(det > 0.0 && m[0][0] > 0.0) {
        return None;
    }
    let minv = [
        [m[1][1] / det, -m[0][1] / det],
        [-m[1][0] / det, m[0][0] / det],
    ];
    let feasible = |x: [f64; 2]| {
        x[0].is_finite()
            && x[1].is_finite()
            && all.iter().all(|r| resid(r, x) <= tol * (1.0 + r.1.abs()))
    };
    let mut best: Option<([f64; 2], f64)> = None;
    // The cost is cheap and the feasibility test is not: a candidate that cannot beat the
    // cheapest feasible one so far is not tested.
    let mut offer = |x: [f64; 2]| {
        let c = quadratic(m, ud, x);
        if best.is_none_or(|(_, b)| c.total_cmp(&b).is_lt()) && feasible(x) {
            best = Some((x, c));
        }
    };
    offer(ud);
    for (a, c) in lines {
        let ma = [
            minv[0][0] * a[0] + minv[0][1] * a[1],
            minv[1][0] * a[0] + minv[1][1] * a[1],
        ];
        let den = a[0] * ma[0] + a[1] * ma[1];
        if den > 1e-15 {
            let lam = (a[0] * ud[0] + a[1] * ud[1] - c) / den;
            offer([ud[0] - lam * ma[0], ud[1] - lam * ma[1]]);
        }
    }
    for i in 0..lines.len() {
        for j in i + 1..lines.len() {
            let (a, b) = (&lines[i], &lines[j]);
            let d = a.0[0] * b.0[1] - a.0[1] * b.0[0];
            if d.abs() > 1e-12 {
                offer([
                    (a.1 * b.0[1] - a.0[1] * b.1) / d,
                    (a.0[0] * b.1 - a.1 * b.0[0]) / d,
                ]);
            }
        }
    }
    best
}
