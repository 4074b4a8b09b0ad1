//! The FMU's outputs against the paper's equations 1–9, computed here independently of
//! the navigator crate, on seeded random inputs.

use std::f64::consts::PI;

use kobuki::angle::wrap;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tests::{Fmu, step};

#[test]
fn outputs_obey_equations_1_to_9_on_random_inputs() {
    let fmu = Fmu::load();
    let n = fmu.beams();
    let mut rng = ChaCha8Rng::seed_from_u64(20261213);
    let mut checked_goal = 0;
    let mut checked_middle = 0;
    let mut checked_behind = 0;
    for case in 0..300 {
        let (k_rho, zeta, eta, q_star) = (
            rng.gen_range(0.1..1.0),
            rng.gen_range(0.1..2.0),
            rng.gen_range(0.05..2.0),
            rng.gen_range(0.4..2.0),
        );
        let k_alpha = k_rho + rng.gen_range(0.1..2.0);
        let k_beta = -rng.gen_range(0.05..1.0);
        let step_max: f64 = rng.gen_range(0.2..1.5);
        let (x, y, th) = (
            rng.gen_range(-5.0..5.0),
            rng.gen_range(-5.0..5.0),
            rng.gen_range(-PI..PI),
        );
        // Goal: sometimes within one step (final approach), mostly farther.
        let gd = if case % 4 == 0 {
            rng.gen_range(0.1..step_max)
        } else {
            rng.gen_range(step_max + 0.1..8.0)
        };
        let ga = rng.gen_range(-PI..PI);
        let (gx, gy, gth) = (x + gd * ga.cos(), y + gd * ga.sin(), rng.gen_range(-PI..PI));
        // A few isolated returns: no two on adjacent beams, so each is its own cluster.
        let mut ranges = vec![f64::INFINITY; n];
        let k = rng.gen_range(0..5);
        for j in 0..k {
            let beam = j * (n / 5) + rng.gen_range(0..n / 5 - 1);
            ranges[beam] = rng.gen_range(0.3..2.5);
        }
        let mut i = fmu.ready(
            "eq",
            &[
                ("k_rho", k_rho),
                ("k_alpha", k_alpha),
                ("k_beta", k_beta),
                ("zeta", zeta),
                ("eta", eta),
                ("q_star", q_star),
                ("apf.step_max", step_max),
            ],
        );
        fmu.set(
            &mut i,
            &[
                ("odom.x", x),
                ("odom.y", y),
                ("odom.theta", th),
                ("goal.x", gx),
                ("goal.y", gy),
                ("goal.theta", gth),
            ],
        );
        fmu.set_scan(&mut i, &ranges);
        step(&mut i, 0.0, 0.05).unwrap();

        // Eqs. 6–9, independently.
        let att = (zeta * (gx - x), zeta * (gy - y));
        let mut rep = (0.0, 0.0);
        let mut nearest = f64::INFINITY;
        for (b, &r) in ranges.iter().enumerate() {
            if !r.is_finite() {
                continue;
            }
            let a = th + (-PI + b as f64 * 2.0 * PI / n as f64);
            let (ox, oy) = (x + r * a.cos(), y + r * a.sin());
            let d = (x - ox).hypot(y - oy);
            nearest = nearest.min(d);
            if d <= q_star {
                let m = eta * (1.0 / d - 1.0 / q_star) / (d * d);
                rep.0 += m * (x - ox) / d;
                rep.1 += m * (y - oy) / d;
            }
        }
        let f = (att.0 + rep.0, att.1 + rep.1);
        let close = |name: &str, got: f64, want: f64| {
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1.0),
                "case {case}: {name} = {got}, expected {want}"
            );
        };
        let get = |i: &mut fmi::fmi2::instance::InstanceCS, name: &str| fmu.get(i, name);
        close("apf.attractive.x", get(&mut i, "apf.attractive.x"), att.0);
        close("apf.attractive.y", get(&mut i, "apf.attractive.y"), att.1);
        close("apf.repulsive.x", get(&mut i, "apf.repulsive.x"), rep.0);
        close("apf.repulsive.y", get(&mut i, "apf.repulsive.y"), rep.1);
        close("apf.force.x", get(&mut i, "apf.force.x"), f.0);
        close("apf.force.y", get(&mut i, "apf.force.y"), f.1);
        close(
            "obstacle.distance",
            get(&mut i, "obstacle.distance"),
            if nearest.is_finite() { nearest } else { 12.0 },
        );

        // Middle goal: the goal itself within one step with no obstacle inside Q*.
        let (tx, ty, tth) = if gd <= step_max && nearest > q_star {
            checked_goal += 1;
            (gx, gy, gth)
        } else {
            checked_middle += 1;
            let fm = f.0.hypot(f.1);
            let s = fm.min(step_max);
            (x + s * f.0 / fm, y + s * f.1 / fm, f.1.atan2(f.0))
        };
        close("mid.x", get(&mut i, "mid.x"), tx);
        close("mid.y", get(&mut i, "mid.y"), ty);
        close("mid.theta", get(&mut i, "mid.theta"), tth);
        // Eqs. 1–5 to the target.
        let rho = (tx - x).hypot(ty - y);
        let alpha = wrap((ty - y).atan2(tx - x) - th);
        let beta = wrap(-(ty - y).atan2(tx - x) + tth);
        close("polar.rho", get(&mut i, "polar.rho"), rho);
        close("polar.alpha", get(&mut i, "polar.alpha"), alpha);
        close("polar.beta", get(&mut i, "polar.beta"), beta);
        let (v, w) = if alpha.abs() <= PI / 2.0 {
            (k_rho * rho, k_alpha * alpha + k_beta * beta)
        } else {
            checked_behind += 1;
            (0.0, k_alpha * alpha) // documented rule: turn in place toward a target behind
        };
        close("polar.v", get(&mut i, "polar.v"), v);
        close("polar.omega", get(&mut i, "polar.omega"), w);
        // Wheel speeds are the inverse kinematics of the filtered command, within the limits.
        let (cv, cw) = (get(&mut i, "cmd.v"), get(&mut i, "cmd.omega"));
        let (left, right) = kobuki::drive::wheel_speeds(
            kobuki::base::WHEEL_RADIUS_M,
            kobuki::base::WHEEL_SEPARATION_M,
            cv,
            cw,
        );
        close("wheel.left", get(&mut i, "wheel.left"), left);
        close("wheel.right", get(&mut i, "wheel.right"), right);
        assert!(
            get(&mut i, "wheel.left").abs() <= 20.0 + 1e-9
                && get(&mut i, "wheel.right").abs() <= 20.0 + 1e-9
        );
        // First step from rest: |Δv| ≤ a·h, |Δω| ≤ α·h, unless the filter reports that it
        // relaxed the acceleration rows to keep a safety row (a return inside d_safe).
        let relaxed = fmu.get_int(&mut i, "filter.status") == 2;
        if !relaxed {
            assert!(
                cv.abs() <= 0.5 * 0.05 + 1e-9 && cw.abs() <= 3.5 * 0.05 + 1e-9,
                "case {case}: ({cv}, {cw})"
            );
        } else {
            assert!(fmu.get(&mut i, "filter.slack") > 0.0);
        }
    }
    assert!(
        checked_goal > 20 && checked_middle > 100 && checked_behind > 10,
        "{checked_goal} {checked_middle} {checked_behind}"
    );
}

#[test]
fn a_wall_counts_once_not_once_per_beam() {
    // A wall 0.5 m ahead seen by 41 adjacent beams is one cluster: the repulsion equals that
    // of its nearest point alone.
    let fmu = Fmu::load();
    let n = fmu.beams();
    let mut i = fmu.ready("wall", &[]);
    let mut ranges = vec![f64::INFINITY; n];
    for (b, r) in ranges.iter_mut().enumerate() {
        let a = -PI + b as f64 * 2.0 * PI / n as f64;
        if a.abs() <= 20f64.to_radians() + 1e-9 {
            *r = 0.5 / a.cos();
        }
    }
    fmu.set(&mut i, &[("goal.x", 5.0)]);
    fmu.set_scan(&mut i, &ranges);
    step(&mut i, 0.0, 0.05).unwrap();
    let eta = 0.5;
    let expected = -eta * (1.0 / 0.5 - 1.0) / 0.25;
    assert!((fmu.get(&mut i, "apf.repulsive.x") - expected).abs() < 1e-9);
    assert!(fmu.get(&mut i, "apf.repulsive.y").abs() < 1e-9);
    assert_eq!(fmu.get_int(&mut i, "obstacle.clusters"), 1);
}
