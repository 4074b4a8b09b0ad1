//! Through the packaged FMU, on every shipped scenario (the paper's, the hard cases, and
//! every BARN world under the BARN protocol): the wheel speeds never exceed
//! `limit.wheel_max` and the command never changes faster than the acceleration limits
//! allow, to 1e-9; and with the safety rows on, no run collides.

use std::path::{Path, PathBuf};

use models::scenario::Scenario;
use tests::{Fmu, FmuController};
use tuner::sim::{End, SimOptions};
use tuner::simulate;

fn shipped() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut out = Vec::new();
    let mut stack = vec![root.join("scenarios"), root.join("worlds/barn")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() && !p.ends_with("path_files") {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "toml" || x == "world") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn limits_hold_and_nothing_collides_on_every_shipped_scenario() {
    let fmu = Fmu::load();
    let l = navigator::Params::default().limits;
    let (wheel_max, accel, alpha) = (l.wheel_max_rad_s, l.accel_m_s2, l.alpha_rad_s2);
    let files = shipped();
    assert!(files.len() >= 38, "{} scenarios", files.len());
    let mut relaxed = 0;
    for f in &files {
        let s = Scenario::load(f).unwrap();
        let overrides: Vec<(&str, f64)> = s.params.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        let t = simulate(
            &s,
            &mut FmuController::new(&fmu, &overrides),
            &SimOptions::default(),
        )
        .unwrap();
        assert_ne!(t.end, End::Collision, "{} collided", s.name);
        let h = s.control_period_s;
        let mut prev = (0.0, 0.0);
        for x in &t.samples {
            let c = &x.control;
            assert!(
                c.wheel_left_rad_s.abs() <= wheel_max + 1e-9
                    && c.wheel_right_rad_s.abs() <= wheel_max + 1e-9,
                "{} at {}",
                s.name,
                x.t_s
            );
            assert!(
                (c.v_m_s - prev.0).abs() <= accel * h + 1e-9,
                "{}: dv at {} s",
                s.name,
                x.t_s
            );
            assert!(
                (c.omega_rad_s - prev.1).abs() <= alpha * h + 1e-9,
                "{}: domega at {} s",
                s.name,
                x.t_s
            );
            relaxed += usize::from(c.filter_status == 2);
            prev = (c.v_m_s, c.omega_rad_s);
        }
    }
    println!("{relaxed} steps in which the limits left a safety row relaxed");
}
