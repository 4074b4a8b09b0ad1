//! The velocity-limit filter: a small QP, solved with Clarabel, between the polar law and
//! the wheels.
//!
//! Over u = (v, ω) it minimises
//!
//! ```text
//! (u − u_des)ᵀ W (u − u_des) + w_κ (n·u)²  +  M_safe σ
//! ```
//!
//! with W = diag(`filter.weight_v`, `filter.weight_omega`) and n the unit normal of u_des in
//! the (v, ω) plane: the `filter.weight_curvature` term w_κ pulls the answer onto the ray
//! through u_des, which keeps the commanded path's curvature ω/v. Subject to
//!
//! * wheel speeds: |v ± ω·L/2| ≤ r·w_max, and speed: |v| ≤ v_max, |ω| ≤ ω_max;
//! * acceleration: |v − v_prev| ≤ a·h, |ω − ω_prev| ≤ α·h;
//! * safety (option `filter.cbf`): for the nearest return o of each of the (at most
//!   [`MAX_SAFETY_ROWS`]) nearest obstacle clusters, a control-barrier-function row on the
//!   look-ahead point p = q + l·(cos θ, sin θ): with h = ‖p − o‖² − d_safe²,
//!   ḣ = 2(p − o)·ṗ ≥ −min(γ·h, 2‖p − o‖·√(a·g)) − σ, linear in u, with a the acceleration
//!   limit and g = ‖p − o‖ − d_safe ≥ 0: the look-ahead point never approaches a return
//!   faster than the robot can brake for;
//! * σ ≥ 0, one slack shared by the safety rows: the QP minimises their largest violation.
//!
//! **Priority.** The wheel, speed and acceleration rows are hard; the safety rows are soft,
//! with an exact (linear) penalty M_safe = 10⁸ on their slacks, far above the objective's
//! scale, so a slack is non-zero only when no command within the limits satisfies the
//! safety rows. The Kobuki's own limiter enforces 0.5 m/s² and 3.5 rad/s² whatever it is
//! sent, so a command that brakes harder than that would not brake harder: it would only
//! make the command and the motion disagree. Within the limits, safety comes first: the
//! QP gives up as little of the safety rows as the limits force, and reports it
//! ([`FilterStatus::Relaxed`], with the largest slack). The hard rows are always feasible
//! together, since the previous command satisfies the speed and wheel limits.
//!
//! **Fast path.** When u_des already satisfies every row, it is returned without a solve.
//!
//! **Screening.** Otherwise the QP without the safety rows (two variables, twelve rows) is
//! solved first, exactly, by enumerating its candidate active sets; when its minimiser also
//! satisfies the safety rows it is the answer. Otherwise the full QP is solved: by the same
//! enumeration over every row when the rows admit a command together (the slack is then 0),
//! and only when they do not by Clarabel, with the safety rows and their slack.
//!
//! **The curvature term yields to safety.** The full QP, solved when a safety row binds,
//! minimises (u − u_des)ᵀ W (u − u_des) without the curvature term. With the term, a robot
//! whose forward motion a safety row blocks (v near 0) would also be held near ω = 0, since
//! the term keeps ω/v on the ray through u_des: it would wait in front of an obstacle,
//! creeping, instead of turning toward its goal, which moves the look-ahead point sideways
//! and is what the safety rows allow. While only the limits bind, the term keeps the path's
//! curvature.
//!
//! **Failure.** A solver failure or a non-finite answer never reaches the wheels: the
//! command brakes toward standstill as fast as the acceleration limits allow, inside the
//! speed limits ([`FilterStatus::Fallback`]).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};

use crate::geometry::{Planar, Pose2};
use crate::kinematics::speed_scale;
use crate::params::{FilterParams, Limits, Robot};
use crate::polar::Twist;
use crate::scan::Obstacle;

mod exact;

use exact::{Row, cheapest_candidate, quadratic, resid};

/// At most this many safety rows, one per nearest obstacle cluster.
pub const MAX_SAFETY_ROWS: usize = 4;
const M_SAFE: f64 = 1e8;
/// Quadratic weight on the safety slack, beside its linear weight M_safe.
const SLACK_CURVATURE: f64 = 1.0;
/// A slack above this counts as a relaxed row.
const SLACK_TOL: f64 = 1e-7;
const K: usize = MAX_SAFETY_ROWS;
const NVAR: usize = 3;
const NROW: usize = 12 + K + 1;

/// What the filter did (`filter.status` in the FMU).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(i32)]
pub enum FilterStatus {
    /// The desired command satisfied every row: passed through unchanged.
    #[default]
    PassThrough = 0,
    /// The QP changed the command; every row holds.
    Solved = 1,
    /// The QP changed the command and relaxed a safety row (a slack is non-zero): no
    /// command within the limits keeps the safety distance.
    Relaxed = 2,
    /// The solver failed: the command brakes within the limits.
    Fallback = 3,
    /// `filter.enabled` is false: the polar command goes to the wheels unlimited.
    Disabled = 4,
}

/// One step's question to the filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Request {
    /// The command the polar law wants.
    pub desired: Twist,
    /// The command sent in the previous step (the acceleration rows start from it).
    pub previous: Twist,
    /// The step (s).
    pub h_s: f64,
    /// The robot's pose (the safety rows' look-ahead point follows from it).
    pub pose: Pose2,
}

/// The filter's answer.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Filtered {
    /// The command to send.
    pub command: Twist,
    /// What happened.
    pub status: FilterStatus,
    /// The largest slack of the solve (0 without a solve).
    pub slack: f64,
}

/// The problem data of one step, in the solver's layout: the limit rows of [`LIMIT_ROWS`],
/// then the safety rows, then σ ≥ 0.
#[derive(Clone, Debug, PartialEq)]
struct Problem {
    /// P, upper triangle: [P₀₀, P₀₁, P₁₁] of the (v, ω) block and P_σσ, a small curvature on
    /// the slack that keeps the problem strictly convex.
    p: [f64; 4],
    /// q for every variable (v, ω, σ).
    q: [f64; NVAR],
    /// CBF coefficients (a_v, a_ω) of each safety row (zero for unused rows).
    cbf: [(f64, f64); K],
    /// Right-hand sides of every row.
    b: [f64; NROW],
    /// Half the wheel separation L/2 (m).
    half_l: f64,
}

/// The QP filter of one navigator. The solver is built once and reused through Clarabel's
/// data-update API; cloning gives a filter that builds its own solver on first use.
pub struct SafetyFilter {
    solver: Option<DefaultSolver<f64>>,
    /// L/2 the solver was built with (m) (it is part of the constraint matrix).
    built_half_l: f64,
    obstacles: Vec<(f64, Obstacle)>,
}

impl Clone for SafetyFilter {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl Default for SafetyFilter {
    fn default() -> Self {
        Self {
            solver: None,
            built_half_l: f64::NAN,
            obstacles: Vec::with_capacity(64),
        }
    }
}

impl std::fmt::Debug for SafetyFilter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SafetyFilter")
            .field("built", &self.solver.is_some())
            .finish()
    }
}

/// The twelve limit rows a·u ≤ b over u = (v, ω), in the solver's row order: the four
/// wheel rows |v ± ω·L/2| ≤ r·w_max, the speed rows |v| ≤ v_max and |ω| ≤ ω_max, and the
/// acceleration rows |v − v_prev| ≤ a·h and |ω − ω_prev| ≤ α·h. The one table of their
/// layout: the constraint matrix, the residuals and the exact solve all read it, and
/// [`limit_bounds`] gives the right-hand sides in the same order.
fn limit_rows(half_l: f64) -> [[f64; 2]; 12] {
    let hl = half_l;
    [
        [1.0, hl],
        [-1.0, -hl],
        [1.0, -hl],
        [-1.0, hl],
        [1.0, 0.0],
        [-1.0, 0.0],
        [0.0, 1.0],
        [0.0, -1.0],
        [1.0, 0.0],
        [-1.0, 0.0],
        [0.0, 1.0],
        [0.0, -1.0],
    ]
}

/// The right-hand sides of [`limit_rows`].
fn limit_bounds(robot: &Robot, limits: &Limits, previous: Twist, h_s: f64) -> [f64; 12] {
    let wheel = robot.wheel_radius_m * limits.wheel_max_rad_s;
    let (dv, dw) = (limits.accel_m_s2 * h_s, limits.alpha_rad_s2 * h_s);
    [
        wheel,
        wheel,
        wheel,
        wheel,
        limits.v_max_m_s,
        limits.v_max_m_s,
        limits.omega_max_rad_s,
        limits.omega_max_rad_s,
        previous.v_m_s + dv,
        -previous.v_m_s + dv,
        previous.omega_rad_s + dw,
        -previous.omega_rad_s + dw,
    ]
}

/// a·u with the zero coefficients left out, so that a row reads exactly v, −ω, v + ω·L/2, …
fn dot(a: [f64; 2], v: f64, w: f64) -> f64 {
    match (a[0] == 0.0, a[1] == 0.0) {
        (true, _) => a[1] * w,
        (_, true) => a[0] * v,
        _ => a[0] * v + a[1] * w,
    }
}

/// The constraint matrix A (CSC) for L/2 and CBF coefficients: [`limit_rows`], the safety
/// rows, σ ≥ 0. Its sparsity does not depend on L/2, so that the solver's data updates
/// find every coefficient where it was.
fn matrix(half_l: f64, cbf: &[(f64, f64); K]) -> CscMatrix<f64> {
    let (rows, pattern) = (limit_rows(half_l), limit_rows(1.0));
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for c in 0..2 {
        for (i, row) in rows.iter().enumerate() {
            if pattern[i][c] != 0.0 {
                rowval.push(i);
                nzval.push(row[c]);
            }
        }
        for (k, &(av, aw)) in cbf.iter().enumerate() {
            rowval.push(12 + k);
            nzval.push(if c == 0 { av } else { aw });
        }
        colptr.push(rowval.len());
    }
    // One slack σ shared by the safety rows (their largest violation), σ ≥ 0.
    for k in 0..=K {
        rowval.push(12 + k);
        nzval.push(-1.0);
    }
    colptr.push(rowval.len());
    CscMatrix::new(NROW, NVAR, colptr, rowval, nzval)
}

/// Positions 0, 1, 2, … for Clarabel's selective, allocation-free data updates.
const INDEX: [usize; NROW] = {
    let mut a = [0; NROW];
    let mut i = 0;
    while i < NROW {
        a[i] = i;
        i += 1;
    }
    a
};

/// Positions of the safety-row coefficients in [`matrix`]'s nonzeros: the v column holds
/// 8 limit entries then the K safety entries, the ω column likewise after it.
const CBF_NZ: [usize; 2 * K] = {
    let mut a = [0; 2 * K];
    let mut k = 0;
    while k < K {
        a[k] = 8 + k;
        a[K + k] = (8 + K) + 8 + k;
        k += 1;
    }
    a
};

/// P (upper triangle of the (v, ω) block, then P_σσ) and q of the objective
/// (u − u_des)ᵀ W (u − u_des) + w_κ (n·u)² + M_safe σ, with W = diag(w_v, w_ω) and n the
/// unit normal of u_des (no curvature term without a direction).
fn objective_terms(wv: f64, ww: f64, wk: f64, desired: Twist) -> ([f64; 4], [f64; NVAR]) {
    let norm = desired.v_m_s.hypot(desired.omega_rad_s);
    let (nx, ny) = if norm > 1e-12 {
        (-desired.omega_rad_s / norm, desired.v_m_s / norm)
    } else {
        (0.0, 0.0)
    };
    let w00 = wv + wk * nx * nx;
    let w01 = wk * nx * ny;
    let w11 = ww + wk * ny * ny;
    let p = [2.0 * w00, 2.0 * w01, 2.0 * w11, 2.0 * SLACK_CURVATURE];
    let mut q = [M_SAFE; NVAR];
    q[0] = -2.0 * (w00 * desired.v_m_s + w01 * desired.omega_rad_s);
    q[1] = -2.0 * (w01 * desired.v_m_s + w11 * desired.omega_rad_s);
    (p, q)
}

/// The largest −ḣ (m²/s) of a safety row at ‖d‖ = `distance_m` (m) from its return that
/// the robot can still brake for: −ḣ is 2‖d‖ times the approach speed −d̂·ṗ, and that speed
/// is held to √(a·g) (m/s), with a the acceleration limit and g = ‖d‖ − d_safe the gap.
/// The bound falls at a/2 while the robot approaches at it, so braking at a keeps up with
/// it; it is half the braking envelope √(2a·g), so that where it meets the barrier's own
/// decay γh, whose bound falls faster near the return, the two together still ask for no
/// more than a. Zero at and inside d_safe, where γh < 0 is the smaller bound.
fn braking(distance_m: f64, d_safe_m: f64, limits: &Limits) -> f64 {
    let gap_m = (distance_m - d_safe_m).max(0.0);
    2.0 * distance_m * (limits.accel_m_s2 * gap_m).sqrt()
}

/// The outcome of a solve, when it produced a usable point.
fn solution(s: &DefaultSolver<f64>) -> Option<&[f64]> {
    match s.solution.status {
        SolverStatus::Solved
        | SolverStatus::AlmostSolved
        | SolverStatus::MaxIterations
        | SolverStatus::InsufficientProgress => Some(&s.solution.x),
        _ => None,
    }
}

impl SafetyFilter {
    /// Builds the problem data of one step: objective, constraint right-hand sides and the
    /// safety rows for the nearest obstacles.
    fn problem(
        &mut self,
        robot: &Robot,
        limits: &Limits,
        fp: &FilterParams,
        req: Request,
        obstacles: &[Obstacle],
    ) -> Problem {
        let Request {
            desired,
            previous,
            h_s,
            pose,
        } = req;
        let (p, q) = objective_terms(fp.weight_v, fp.weight_omega, fp.weight_curvature, desired);
        let mut b = [0.0; NROW];
        b[..12].copy_from_slice(&limit_bounds(robot, limits, previous, h_s));
        let mut cbf = [(0.0, 0.0); K];
        for r in &mut b[12..12 + K] {
            *r = 1.0; // unused safety rows: −σ ≤ 1
        }
        if fp.cbf {
            self.obstacles.clear();
            self.obstacles
                .extend(obstacles.iter().map(|o| (o.safety_distance_m, *o)));
            let n = self.obstacles.len().min(K);
            if self.obstacles.len() > K {
                self.obstacles
                    .select_nth_unstable_by(K - 1, |a, b| a.0.total_cmp(&b.0));
            }
            let (s, c) = pose.heading_sin_cos();
            let l = fp.lookahead_m;
            let (px, py) = (pose.x() + l * c, pose.y() + l * s);
            for (k, (_, o)) in self.obstacles[..n].iter().enumerate() {
                let (dx, dy) = (px - o.safety_point.x, py - o.safety_point.y);
                let d2 = dx * dx + dy * dy;
                let hval = d2 - fp.d_safe_m * fp.d_safe_m;
                // −ḣ − σ ≤ γh, ḣ = 2(d·e₁)v + 2l(d·e₂)ω.
                cbf[k] = (-2.0 * (dx * c + dy * s), -2.0 * l * (-dx * s + dy * c));
                b[12 + k] = (fp.cbf_gamma * hval).min(braking(d2.sqrt(), fp.d_safe_m, limits));
            }
        }
        Problem {
            p,
            q,
            cbf,
            b,
            half_l: 0.5 * robot.wheel_separation_m,
        }
    }

    /// The rows of a problem evaluated at u with zero slacks: `A·x − b` for the first
    /// 12 + K rows (each must be ≤ 0 for u to be feasible).
    fn rows(pr: &Problem, u: Twist) -> [f64; 12 + K] {
        let (v, w) = (u.v_m_s, u.omega_rad_s);
        let a = limit_rows(pr.half_l);
        std::array::from_fn(|i| {
            let lhs = if i < 12 {
                dot(a[i], v, w)
            } else {
                let (av, aw) = pr.cbf[i - 12];
                av * v + aw * w
            };
            lhs - pr.b[i]
        })
    }

    /// Filters the request's desired command (module docs).
    pub fn filter(
        &mut self,
        robot: &Robot,
        limits: &Limits,
        fp: &FilterParams,
        req: Request,
        obstacles: &[Obstacle],
    ) -> Filtered {
        let pr = self.problem(robot, limits, fp, req, obstacles);
        let Request {
            desired,
            previous,
            h_s,
            ..
        } = req;
        if desired.v_m_s.is_finite()
            && desired.omega_rad_s.is_finite()
            && Self::rows(&pr, desired).iter().all(|r| *r <= 0.0)
        {
            return Filtered {
                command: desired,
                status: FilterStatus::PassThrough,
                slack: 0.0,
            };
        }
        // Screening: the minimiser under the limits alone is the answer whenever it also
        // satisfies the safety rows (a relaxation's optimum that is feasible for the tighter
        // problem is optimal for it). That smaller QP is cheaper.
        if let Some(u) = Self::exact(&pr, desired, &limit_row_pairs(&pr)) {
            let u = Self::polish(u, robot, limits, previous, h_s);
            if Self::rows(&pr, u)[12..].iter().all(|r| *r <= 0.0) {
                return Filtered {
                    command: u,
                    status: FilterStatus::Solved,
                    slack: 0.0,
                };
            }
        }
        // A safety row binds: the full QP, without the curvature term (module docs).
        let (p, q) = objective_terms(fp.weight_v, fp.weight_omega, 0.0, desired);
        let pr = Problem { p, q, ..pr };
        // When the limits and the safety rows admit a command together, the full QP's
        // minimiser has no slack: it is the exact minimiser over every row, enumerated as in
        // the screening. Clarabel solves only when they do not, and a row must give way.
        let (all, n) = every_row(&pr);
        if let Some(u) = Self::exact(&pr, desired, &all[..n]) {
            let u = Self::polish(u, robot, limits, previous, h_s);
            let slack = Self::violation(&pr, u);
            if slack <= SLACK_TOL {
                return Filtered {
                    command: u,
                    status: FilterStatus::Solved,
                    slack,
                };
            }
        }
        match self.solve(&pr) {
            Some((u, slack)) if u.v_m_s.is_finite() && u.omega_rad_s.is_finite() => {
                let u = if slack <= SLACK_TOL {
                    Self::refine(&pr, desired, u, &all[..n])
                } else {
                    u
                };
                let u = Self::polish(u, robot, limits, previous, h_s);
                // The slack reported is the safety rows' actual violation by the command sent.
                let slack = Self::violation(&pr, u);
                let status = if slack > SLACK_TOL {
                    FilterStatus::Relaxed
                } else {
                    FilterStatus::Solved
                };
                Filtered {
                    command: u,
                    status,
                    slack,
                }
            }
            _ => Filtered {
                command: brake(robot, limits, previous, h_s),
                status: FilterStatus::Fallback,
                slack: 0.0,
            },
        }
    }

    /// The exact minimiser of the problem's objective over `rows`, without slack: the
    /// limit rows alone (the screening), or every row ([`every_row`]). Two variables, a
    /// strictly convex objective: the minimiser is the unconstrained one, or the objective's
    /// minimiser on one row's line, or the intersection of two rows' lines. All candidates
    /// are formed (1 + 12 + 66 for the limits), and the cheapest that satisfies every row
    /// (to 1e-10, relative) wins; it is finite. `None` when none does or the objective is
    /// degenerate.
    fn exact(pr: &Problem, desired: Twist, rows: &[Row]) -> Option<Twist> {
        let ud = [desired.v_m_s, desired.omega_rad_s];
        cheapest_candidate(objective(pr), ud, rows, rows, 1e-10)
            .map(|(x, _)| Twist::new(x[0], x[1]))
    }

    /// The safety rows' largest violation at u with zero slack (0 when every row holds).
    fn violation(pr: &Problem, u: Twist) -> f64 {
        Self::rows(pr, u)[12..]
            .iter()
            .fold(0.0f64, |m, r| m.max(*r))
    }

    /// Solves the QP; `None` when the solver fails.
    fn solve(&mut self, pr: &Problem) -> Option<(Twist, f64)> {
        match self.solver.as_mut() {
            Some(s) if self.built_half_l.to_bits() == pr.half_l.to_bits() => {
                let mut cbf = [0.0; 2 * K];
                for (k, &(av, aw)) in pr.cbf.iter().enumerate() {
                    cbf[k] = av;
                    cbf[K + k] = aw;
                }
                s.update_P(&INDEX[..4].iter().zip(&pr.p)).ok()?;
                s.update_q(&INDEX[..NVAR].iter().zip(&pr.q)).ok()?;
                s.update_A(&CBF_NZ.iter().zip(&cbf)).ok()?;
                s.update_b(&INDEX.iter().zip(&pr.b)).ok()?;
            }
            _ => {
                self.solver = Some(build(pr)?);
                self.built_half_l = pr.half_l;
            }
        }
        let s = self.solver.as_mut()?;
        s.solve();
        solution(s).map(|x| {
            (
                Twist::new(x[0], x[1]),
                x[2..].iter().fold(0.0f64, |m, v| m.max(*v)),
            )
        })
    }

    /// Active-set refinement of an interior-point answer without relaxed rows `g`: the rows
    /// within 1e-6 of active are taken as equalities and the 2-variable problem is solved
    /// on them exactly. The result replaces the solver's when it satisfies every row and is
    /// no worse; this brings the answer from the solver's tolerance to machine precision.
    fn refine(pr: &Problem, desired: Twist, u: Twist, g: &[Row]) -> Twist {
        let m = objective(pr);
        let ud = [desired.v_m_s, desired.omega_rad_s];
        let x0 = [u.v_m_s, u.omega_rad_s];
        // Rows near active at the solver's answer (its error can reach ~1e-3 along weakly
        // penalised directions): every subset of at most two of the nearest eight is a
        // candidate active set; the cheapest feasible candidate wins, if it is no worse
        // than the solver's answer.
        let mut near: Vec<Row> = g
            .iter()
            .copied()
            .filter(|r| resid(r, x0).abs() <= 1e-2 * (1.0 + r.1.abs()))
            .collect();
        near.sort_by(|a, b| resid(a, x0).abs().total_cmp(&resid(b, x0).abs()));
        near.truncate(8);
        match cheapest_candidate(m, ud, &near, g, 1e-12) {
            Some((c, cost)) if cost <= quadratic(m, ud, x0) + 1e-9 => Twist::new(c[0], c[1]),
            _ => u,
        }
    }

    /// Removes the solver's last ~1e-9 of infeasibility: exactly inside the acceleration box,
    /// then exactly inside the speed limits.
    fn polish(u: Twist, robot: &Robot, limits: &Limits, previous: Twist, h_s: f64) -> Twist {
        let (dv, dw) = (limits.accel_m_s2 * h_s, limits.alpha_rad_s2 * h_s);
        let u = Twist::new(
            u.v_m_s.clamp(previous.v_m_s - dv, previous.v_m_s + dv),
            u.omega_rad_s
                .clamp(previous.omega_rad_s - dw, previous.omega_rad_s + dw),
        );
        within_speed_limits(robot, limits, u)
    }
}

/// `u` scaled down along its own direction until it meets the wheel and speed limits.
fn within_speed_limits(robot: &Robot, limits: &Limits, u: Twist) -> Twist {
    let s = speed_scale(robot, limits, u);
    if s < 1.0 {
        Twist::new(u.v_m_s * s, u.omega_rad_s * s)
    } else {
        u
    }
}

/// The objective's matrix M: the QP minimises (u − u_des)ᵀ M (u − u_des) over u.
fn objective(pr: &Problem) -> [[f64; 2]; 2] {
    [
        [pr.p[0] / 2.0, pr.p[1] / 2.0],
        [pr.p[1] / 2.0, pr.p[2] / 2.0],
    ]
}

/// The limit rows and the safety rows in use, as (a, b) with a·u ≤ b, and how many: the
/// unused safety rows (0·u ≤ 1) are left out.
fn every_row(pr: &Problem) -> ([Row; 12 + K], usize) {
    let mut g = [([0.0, 0.0], 0.0); 12 + K];
    g[..12].copy_from_slice(&limit_row_pairs(pr));
    let mut n = 12;
    for (&(av, aw), &b) in pr.cbf.iter().zip(&pr.b[12..12 + K]) {
        if (av, aw) != (0.0, 0.0) {
            g[n] = ([av, aw], b);
            n += 1;
        }
    }
    (g, n)
}

/// The twelve limit rows of a problem as (a, b) with a·u ≤ b ([`limit_rows`]).
fn limit_row_pairs(pr: &Problem) -> [Row; 12] {
    let a = limit_rows(pr.half_l);
    std::array::from_fn(|i| (a[i], pr.b[i]))
}

/// The solver, built once per filter. Tolerances 1e-8 (Clarabel's defaults are looser than
/// this 2-variable problem needs), no iterative refinement: [`SafetyFilter::refine`] takes
/// the answer to machine precision afterwards, which the property test checks to 1e-6.
fn build(pr: &Problem) -> Option<DefaultSolver<f64>> {
    let p = CscMatrix::new(
        NVAR,
        NVAR,
        {
            let mut c = vec![0, 1, 3, 4];
            c.extend(std::iter::repeat_n(4, NVAR - 3));
            c
        },
        vec![0, 0, 1, 2],
        pr.p.to_vec(),
    );
    let a = matrix(pr.half_l, &pr.cbf);
    let settings = settings()?;
    DefaultSolver::new(&p, &pr.q, &a, &pr.b, &[NonnegativeConeT(NROW)], settings).ok()
}

fn settings() -> Option<clarabel::solver::DefaultSettings<f64>> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .tol_gap_abs(1e-8)
        .tol_gap_rel(1e-8)
        .tol_feas(1e-8)
        .tol_ktratio(1e-8)
        .max_iter(100)
        .iterative_refinement_enable(false)
        .equilibrate_enable(true)
        .build()
        .ok()
}

/// The fallback: brake toward standstill as fast as the acceleration limits allow, inside
/// the speed limits.
fn brake(robot: &Robot, limits: &Limits, previous: Twist, h_s: f64) -> Twist {
    let toward_zero = |x: f64, d: f64| {
        if x.is_finite() {
            x - x.clamp(-d, d)
        } else {
            0.0
        }
    };
    let u = Twist::new(
        toward_zero(previous.v_m_s, limits.accel_m_s2 * h_s),
        toward_zero(previous.omega_rad_s, limits.alpha_rad_s2 * h_s),
    );
    within_speed_limits(robot, limits, u)
}

#[cfg(test)]
mod tests;
