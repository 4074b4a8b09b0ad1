//! The velocity-limit filter: a small QP, solved with Clarabel, between the polar law and
//! the wheels.
//!
//! Over u = (v, ω) it minimises
//!
//! ```text
//! (u − u_des)ᵀ W (u − u_des) + w_κ (n·u)²  +  M_acc (σ_v + σ_ω)  +  M_safe Σ σ_k
//! ```
//!
//! with W = diag(`filter.weight_v`, `filter.weight_omega`) and n the unit normal of u_des in
//! the (v, ω) plane: the `filter.weight_curvature` term w_κ pulls the answer onto the ray
//! through u_des, which keeps the commanded path's curvature ω/v. Subject to
//!
//! * wheel speeds: |v ± ω·L/2| ≤ r·w_max, and speed: |v| ≤ v_max, |ω| ≤ ω_max (hard);
//! * acceleration: |v − v_prev| ≤ a·h + σ_v, |ω − ω_prev| ≤ α·h + σ_ω;
//! * safety (option `filter.cbf`): for the nearest return o of each of the (at most
//!   [`MAX_SAFETY_ROWS`]) nearest obstacle clusters, a control-barrier-function row on the
//!   look-ahead point p = q + l·(cos θ, sin θ): with h = ‖p − o‖² − d_safe²,
//!   ḣ = 2(p − o)·ṗ ≥ −γ·h − σ_k, linear in u;
//! * σ ≥ 0.
//!
//! **Priority.** The wheel and speed limits are hard: they are physical saturations, and
//! they are always feasible together with the previous command's acceleration box. The
//! slacks carry exact (linear) penalties, M_safe = 10⁵ ≫ M_acc = 10³ ≫ the objective's scale:
//! when the rows conflict, for example braking harder than the acceleration limit allows,
//! the acceleration rows give way before the safety rows. Without conflict every slack is
//! zero. [`FilterStatus::Relaxed`] reports a non-zero slack.
//!
//! **Fast path.** When u_des already satisfies every row, it is returned without a solve.
//!
//! **Failure.** A solver failure or a non-finite answer never reaches the wheels: the
//! command brakes toward standstill as fast as the acceleration limits allow, inside the
//! speed limits ([`FilterStatus::Fallback`]).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};

use crate::geometry::Pose2;
use crate::kinematics::speed_scale;
use crate::params::{FilterParams, Limits, Robot};
use crate::polar::Twist;
use crate::scan::Obstacle;

/// At most this many safety rows, one per nearest obstacle cluster.
pub const MAX_SAFETY_ROWS: usize = 8;
const M_ACC: f64 = 1e3;
const M_SAFE: f64 = 1e5;
/// A slack above this counts as a relaxed row.
const SLACK_TOL: f64 = 1e-7;
const K: usize = MAX_SAFETY_ROWS;
const NVAR: usize = 4 + K;
const NROW: usize = 12 + K + 2 + K;

/// What the filter did (`filter.status` in the FMU).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(i32)]
pub enum FilterStatus {
    /// The desired command satisfied every row: passed through unchanged.
    #[default]
    PassThrough = 0,
    /// The QP changed the command; every row holds.
    Solved = 1,
    /// The QP changed the command and relaxed a row (a slack is non-zero): safety was kept
    /// at the cost of the acceleration limits, or safety itself could not be kept.
    Relaxed = 2,
    /// The solver failed: the command brakes within the limits.
    Fallback = 3,
    /// `filter.enabled` is false: the polar command goes to the wheels unlimited.
    Disabled = 4,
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

/// The problem data of one step, in the solver's layout (see [`SafetyFilter::rows`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// P, upper triangle of the (v, ω) block: [P₀₀, P₀₁, P₁₁].
    pub p: [f64; 3],
    /// q for every variable (v, ω, σ_v, σ_ω, σ_1…σ_K).
    pub q: [f64; NVAR],
    /// CBF coefficients (a_v, a_ω) of each safety row (zero for unused rows).
    pub cbf: [(f64, f64); K],
    /// Right-hand sides of every row.
    pub b: [f64; NROW],
    /// Half the wheel separation L/2 [m].
    pub half_l: f64,
}

/// The QP filter of one navigator. The solver is built once and reused through Clarabel's
/// data-update API; cloning gives a filter that builds its own solver on first use.
pub struct SafetyFilter {
    solver: Option<DefaultSolver<f64>>,
    /// L/2 the solver was built with [m] (it is part of the constraint matrix).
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

/// The constraint matrix A (CSC) for L/2 and CBF coefficients, rows as in the module docs.
fn matrix(half_l: f64, cbf: &[(f64, f64); K]) -> CscMatrix<f64> {
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    let mut col = |entries: &[(usize, f64)]| {
        for &(r, v) in entries {
            rowval.push(r);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    };
    // v
    let mut e: Vec<(usize, f64)> = vec![
        (0, 1.0),
        (1, -1.0),
        (2, 1.0),
        (3, -1.0),
        (4, 1.0),
        (5, -1.0),
        (8, 1.0),
        (9, -1.0),
    ];
    e.extend((0..K).map(|k| (12 + k, cbf[k].0)));
    col(&e);
    // ω
    let mut e: Vec<(usize, f64)> = vec![
        (0, half_l),
        (1, -half_l),
        (2, -half_l),
        (3, half_l),
        (6, 1.0),
        (7, -1.0),
        (10, 1.0),
        (11, -1.0),
    ];
    e.extend((0..K).map(|k| (12 + k, cbf[k].1)));
    col(&e);
    col(&[(8, -1.0), (9, -1.0), (12 + K, -1.0)]);
    col(&[(10, -1.0), (11, -1.0), (13 + K, -1.0)]);
    for k in 0..K {
        col(&[(12 + k, -1.0), (14 + K + k, -1.0)]);
    }
    CscMatrix::new(NROW, NVAR, colptr, rowval, nzval)
}

/// The nonzeros of [`matrix`] in CSC order, for `update_A`.
fn matrix_values(half_l: f64, cbf: &[(f64, f64); K]) -> Vec<f64> {
    matrix(half_l, cbf).nzval
}

impl SafetyFilter {
    /// Builds the problem data of one step: objective, constraint right-hand sides and the
    /// safety rows for the nearest obstacles.
    #[allow(clippy::too_many_arguments)]
    pub fn problem(
        &mut self,
        robot: &Robot,
        limits: &Limits,
        fp: &FilterParams,
        desired: Twist,
        previous: Twist,
        h_s: f64,
        pose: Pose2,
        obstacles: &[Obstacle],
    ) -> Problem {
        let (wv, ww, wk) = (fp.weight_v, fp.weight_omega, fp.weight_curvature);
        // Curvature term: n ⊥ u_des; without a direction, none.
        let norm = desired.v_m_s.hypot(desired.omega_rad_s);
        let (nx, ny) = if norm > 1e-12 {
            (-desired.omega_rad_s / norm, desired.v_m_s / norm)
        } else {
            (0.0, 0.0)
        };
        let w00 = wv + wk * nx * nx;
        let w01 = wk * nx * ny;
        let w11 = ww + wk * ny * ny;
        let p = [2.0 * w00, 2.0 * w01, 2.0 * w11];
        let mut q = [M_SAFE; NVAR];
        q[0] = -2.0 * (w00 * desired.v_m_s + w01 * desired.omega_rad_s);
        q[1] = -2.0 * (w01 * desired.v_m_s + w11 * desired.omega_rad_s);
        q[2] = M_ACC;
        q[3] = M_ACC;
        let wheel = robot.wheel_radius_m * limits.wheel_max_rad_s;
        let mut b = [0.0; NROW];
        b[..4].fill(wheel);
        b[4] = limits.v_max_m_s;
        b[5] = limits.v_max_m_s;
        b[6] = limits.omega_max_rad_s;
        b[7] = limits.omega_max_rad_s;
        b[8] = previous.v_m_s + limits.accel_m_s2 * h_s;
        b[9] = -previous.v_m_s + limits.accel_m_s2 * h_s;
        b[10] = previous.omega_rad_s + limits.alpha_rad_s2 * h_s;
        b[11] = -previous.omega_rad_s + limits.alpha_rad_s2 * h_s;
        let mut cbf = [(0.0, 0.0); K];
        for r in &mut b[12..12 + K] {
            *r = 1.0; // unused safety rows: −σ ≤ 1
        }
        if fp.cbf {
            self.obstacles.clear();
            self.obstacles
                .extend(obstacles.iter().map(|o| (o.distance_m, *o)));
            let n = self.obstacles.len().min(K);
            if self.obstacles.len() > K {
                self.obstacles
                    .select_nth_unstable_by(K - 1, |a, b| a.0.total_cmp(&b.0));
            }
            let (s, c) = pose.theta.sin_cos();
            let l = fp.lookahead_m;
            let (px, py) = (pose.x + l * c, pose.y + l * s);
            for (k, (_, o)) in self.obstacles[..n].iter().enumerate() {
                let (dx, dy) = (px - o.point.x, py - o.point.y);
                let hval = dx * dx + dy * dy - fp.d_safe_m * fp.d_safe_m;
                // −ḣ − σ ≤ γh, ḣ = 2(d·e₁)v + 2l(d·e₂)ω.
                cbf[k] = (-2.0 * (dx * c + dy * s), -2.0 * l * (-dx * s + dy * c));
                b[12 + k] = fp.cbf_gamma * hval;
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
    pub fn rows(pr: &Problem, u: Twist) -> [f64; 12 + K] {
        let (v, w, hl) = (u.v_m_s, u.omega_rad_s, pr.half_l);
        let mut r = [0.0; 12 + K];
        let lhs = [
            v + hl * w,
            -v - hl * w,
            v - hl * w,
            -v + hl * w,
            v,
            -v,
            w,
            -w,
            v,
            -v,
            w,
            -w,
        ];
        for i in 0..12 {
            r[i] = lhs[i] - pr.b[i];
        }
        for k in 0..K {
            r[12 + k] = pr.cbf[k].0 * v + pr.cbf[k].1 * w - pr.b[12 + k];
        }
        r
    }

    /// Filters `desired` (module docs).
    #[allow(clippy::too_many_arguments)]
    pub fn filter(
        &mut self,
        robot: &Robot,
        limits: &Limits,
        fp: &FilterParams,
        desired: Twist,
        previous: Twist,
        h_s: f64,
        pose: Pose2,
        obstacles: &[Obstacle],
    ) -> Filtered {
        let pr = self.problem(robot, limits, fp, desired, previous, h_s, pose, obstacles);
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
        match self.solve(&pr) {
            Some((u, slack)) if u.v_m_s.is_finite() && u.omega_rad_s.is_finite() => {
                let u = Self::polish(u, slack, robot, limits, previous, h_s);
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

    /// Solves the QP; `None` when the solver fails.
    pub fn solve(&mut self, pr: &Problem) -> Option<(Twist, f64)> {
        if self.solver.is_none() || self.built_half_l.to_bits() != pr.half_l.to_bits() {
            self.solver = Some(build(pr)?);
            self.built_half_l = pr.half_l;
        } else {
            let s = self.solver.as_mut().expect("built above");
            s.update_P(&pr.p.to_vec()).ok()?;
            s.update_q(&pr.q.to_vec()).ok()?;
            s.update_A(&matrix_values(pr.half_l, &pr.cbf)).ok()?;
            s.update_b(&pr.b.to_vec()).ok()?;
        }
        let s = self.solver.as_mut().expect("built above");
        s.solve();
        match s.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let x = &s.solution.x;
                let slack = x[2..].iter().fold(0.0f64, |m, v| m.max(*v));
                Some((Twist::new(x[0], x[1]), slack))
            }
            _ => None,
        }
    }

    /// Removes the solver's last ~1e-9 of infeasibility: exactly inside the acceleration box
    /// when no acceleration row was relaxed, then exactly inside the speed limits.
    fn polish(
        u: Twist,
        slack: f64,
        robot: &Robot,
        limits: &Limits,
        previous: Twist,
        h_s: f64,
    ) -> Twist {
        let mut u = u;
        if slack <= SLACK_TOL {
            let (dv, dw) = (limits.accel_m_s2 * h_s, limits.alpha_rad_s2 * h_s);
            u.v_m_s = u.v_m_s.clamp(previous.v_m_s - dv, previous.v_m_s + dv);
            u.omega_rad_s = u
                .omega_rad_s
                .clamp(previous.omega_rad_s - dw, previous.omega_rad_s + dw);
        }
        let s = speed_scale(robot, limits, u);
        if s < 1.0 {
            Twist::new(u.v_m_s * s, u.omega_rad_s * s)
        } else {
            u
        }
    }
}

fn build(pr: &Problem) -> Option<DefaultSolver<f64>> {
    let p = CscMatrix::new(
        NVAR,
        NVAR,
        {
            let mut c = vec![0, 1, 3];
            c.extend(std::iter::repeat_n(3, NVAR - 2));
            c
        },
        vec![0, 0, 1],
        pr.p.to_vec(),
    );
    let a = matrix(pr.half_l, &pr.cbf);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .tol_ktratio(1e-8)
        .max_iter(100)
        .build()
        .ok()?;
    DefaultSolver::new(&p, &pr.q, &a, &pr.b, &[NonnegativeConeT(NROW)], settings).ok()
}

/// The fallback: brake toward standstill as fast as the acceleration limits allow, inside
/// the speed limits.
pub fn brake(robot: &Robot, limits: &Limits, previous: Twist, h_s: f64) -> Twist {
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
    let s = speed_scale(robot, limits, u);
    if s < 1.0 {
        Twist::new(u.v_m_s * s, u.omega_rad_s * s)
    } else {
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec2;

    #[test]
    fn feasible_commands_pass_through_without_a_solve() {
        let mut f = SafetyFilter::default();
        let r = f.filter(
            &Robot::default(),
            &Limits::default(),
            &FilterParams::default(),
            Twist::new(0.2, 0.1),
            Twist::new(0.19, 0.1),
            0.05,
            Pose2::default(),
            &[],
        );
        assert_eq!(r.status, FilterStatus::PassThrough);
        assert_eq!(r.command, Twist::new(0.2, 0.1));
        assert!(f.solver.is_none());
    }

    #[test]
    fn the_solve_respects_the_limits_and_keeps_curvature() {
        let mut f = SafetyFilter::default();
        let (robot, limits) = (Robot::default(), Limits::default());
        let prev = Twist::new(0.5, 1.0);
        let r = f.filter(
            &robot,
            &limits,
            &FilterParams::default(),
            Twist::new(2.0, 4.0),
            prev,
            1.0,
            Pose2::default(),
            &[],
        );
        assert_eq!(r.status, FilterStatus::Solved);
        let w = crate::kinematics::wheel_speeds(&robot, r.command);
        assert!(w.left_rad_s.abs() <= 20.0 + 1e-12 && w.right_rad_s.abs() <= 20.0 + 1e-12);
        assert!(r.command.v_m_s <= 0.7 + 1e-12);
        assert!(
            (r.command.omega_rad_s / r.command.v_m_s - 2.0).abs() < 0.02,
            "{:?}",
            r.command
        );
    }

    #[test]
    fn an_obstacle_ahead_slows_the_robot() {
        let mut f = SafetyFilter::default();
        let o = Obstacle {
            point: Vec2::new(0.45, 0.0),
            distance_m: 0.45,
        };
        let r = f.filter(
            &Robot::default(),
            &Limits::default(),
            &FilterParams::default(),
            Twist::new(0.5, 0.0),
            Twist::new(0.5, 0.0),
            0.05,
            Pose2::default(),
            &[o],
        );
        assert!(r.command.v_m_s < 0.5, "{r:?}");
        // ḣ ≥ −γh at the look-ahead point.
        let (d, l) = (0.45 - 0.1, 0.1);
        let _ = l;
        let hval = d * d - 0.3 * 0.3;
        assert!(
            -2.0 * d * r.command.v_m_s >= -2.0 * hval - 1e-9 || r.status == FilterStatus::Relaxed
        );
    }
}
