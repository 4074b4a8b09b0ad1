//! The escape on the shipped hard scenarios: traps are left and goals reached, an enclosed
//! goal ends in status 2, the Ge–Cui variant reaches a goal beside a post, and where no trap
//! is declared the trajectory is the paper method's, bit for bit.

use std::path::Path;

use models::profile::Profile;
use models::scenario::Scenario;
use navigator::Params;
use navigator::params::Repulsion;
use tuner::gains::GainsFile;
use tuner::sim::{End, SimOptions, Trajectory, scenario_params};
use tuner::{InProcess, Metrics, simulate};

fn load(rel: &str) -> Scenario {
    Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../models/scenarios")
            .join(rel),
    )
    .unwrap()
}

fn run_with(s: &Scenario, edit: impl Fn(&mut Params)) -> (Trajectory, Metrics) {
    let mut p = scenario_params(s, 360, None).unwrap();
    edit(&mut p);
    let t = simulate(s, &mut InProcess::new(p).unwrap(), &SimOptions::default()).unwrap();
    let m = Metrics::of(s, &t);
    (t, m)
}

#[test]
fn traps_are_escaped_and_the_goals_reached() {
    for rel in [
        "hard/u-trap.toml",
        "hard/narrow-gap.toml",
        "hard/gnron.toml",
    ] {
        let s = load(rel);
        let (t, m) = run_with(&s, |_| {});
        assert!(m.success && !m.collision, "{rel}: {m:?}");
        let (_, plain) = run_with(&s, |p| p.escape.enabled = false);
        assert!(!plain.success, "{rel}: the plain field is not trapped here");
        assert!(
            t.samples.iter().any(|x| x.control.status == 4),
            "{rel}: never reported escaping"
        );
    }
}

#[test]
fn a_goal_inside_an_obstacle_ends_in_status_2_and_a_stop() {
    let s = load("unreachable/goal-in-box.toml");
    let (t, m) = run_with(&s, |_| {});
    assert!(!m.success && !m.collision, "{m:?}");
    assert_eq!(
        m.end,
        End::GaveUp,
        "the run says the navigator gave up: {m:?}"
    );
    let first = t
        .samples
        .iter()
        .position(|x| x.control.status == 2)
        .expect("status 2 reported");
    let t2 = t.samples[first].t_s;
    assert!(t2 < 60.0, "unreachable found late, at {t2} s");
    // From then on: status 2 on every step, and the robot brakes to a standstill.
    assert!(t.samples[first..].iter().all(|x| x.control.status == 2));
    let late = t.samples.iter().filter(|x| x.t_s > t2 + 5.0);
    for x in late {
        assert!(x.control.v_m_s.abs() < 1e-9 && x.control.omega_rad_s.abs() < 1e-9);
    }
}

#[test]
fn ge_cui_reaches_a_goal_beside_a_post_where_the_classic_field_stalls() {
    // The goal 0.45 m from a post, inside Q*: the plain classic field balances short of it.
    let s = load("hard/gnron.toml");
    let (classic_t, classic) = run_with(&s, |p| p.escape.enabled = false);
    assert_eq!(classic.end, End::GaveUp, "{classic:?}");
    assert!(
        classic.final_position_error_m > 0.2,
        "the classic field stalls short: {classic:?}"
    );
    assert_eq!(classic_t.samples.last().unwrap().control.status, 2);
    let (_, ge_cui) = run_with(&s, |p| {
        p.escape.enabled = false;
        p.planner.repulsion = Repulsion::GeCui;
    });
    assert!(ge_cui.success && !ge_cui.collision, "{ge_cui:?}");
}

#[test]
fn without_a_trap_the_paper_trajectory_is_unchanged_bit_for_bit() {
    // Fig. 2 has no obstacle, so no return is ever in the trap's reach; on Fig. 4 the plain
    // field never goes 2 s without progress.
    for (rel, window_s) in [("paper-fig2.toml", None), ("paper-fig4.toml", Some(2.0))] {
        let s = load(rel);
        let run = |enabled: bool| {
            run_with(&s, |p| {
                if let Some(w) = window_s {
                    p.escape.window_s = w;
                }
                p.escape.enabled = enabled;
            })
        };
        let ((on, m), (off, _)) = (run(true), run(false));
        assert!(m.success, "{rel}: {m:?}");
        assert_eq!(on.samples.len(), off.samples.len(), "{rel}");
        for (a, b) in on.samples.iter().zip(&off.samples) {
            assert_eq!(a, b, "{rel}: trajectories differ at t = {} s", a.t_s);
        }
    }
}

#[test]
fn on_fig_4_the_default_window_takes_the_detours_sooner() {
    // Going round the boxes the goal distance stalls for longer than `escape.window`, so the
    // planner takes over there: the goal is reached, without touching, and sooner.
    let s = load("paper-fig4.toml");
    let (t, on) = run_with(&s, |_| {});
    let (_, off) = run_with(&s, |p| p.escape.enabled = false);
    assert!(on.success && !on.collision && off.success, "{on:?} {off:?}");
    assert!(t.samples.iter().any(|x| x.control.status == 4));
    assert!(on.time_s < off.time_s, "{on:?} {off:?}");
}

#[test]
fn the_realistic_robot_gets_through_barn_world_140_where_its_own_closures_left_no_route() {
    // With these seeds the escape once closed, one after another, the passages the velocity
    // filter would not let the noisy robot through, and then called the goal unreachable.
    // Now the closures are opened again before that verdict, and the robot gets through.
    let s = Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/worlds/barn/world_140.world"),
    )
    .unwrap();
    for seed in [1, 2] {
        let opts = SimOptions {
            profile: Profile::Realistic,
            seed,
            ..SimOptions::default()
        };
        let p = tuner::eval::run_params(&s, &GainsFile::defaults(), &opts, 360).unwrap();
        let t = simulate(&s, &mut InProcess::new(p).unwrap(), &opts).unwrap();
        let m = Metrics::of(&s, &t);
        assert!(m.success && !m.collision, "seed {seed}: {m:?}");
        assert!(
            t.samples.iter().any(|x| x.control.status == 4),
            "seed {seed}: it escaped on the way"
        );
    }
}
