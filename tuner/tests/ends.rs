//! How a failed run ended is told apart by what the navigator last reported: arrival with
//! the true pose off the goal (odometry drift), giving up, or still driving at the time limit.

use std::path::Path;

use models::profile::Profile;
use models::scenario::Scenario;
use tuner::sim::{End, SimOptions, scenario_params};
use tuner::{InProcess, Metrics, simulate};

fn run(rel: &str, opts: &SimOptions, edit: impl Fn(&mut Scenario)) -> Metrics {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models/scenarios")
        .join(rel);
    let mut s = Scenario::load(&path).unwrap();
    edit(&mut s);
    let p = scenario_params(&s, 360, None).unwrap();
    let t = simulate(&s, &mut InProcess::new(p).unwrap(), opts).unwrap();
    Metrics::of(&s, &t)
}

#[test]
fn a_robot_that_arrives_by_drifting_odometry_ends_off_the_goal_not_in_a_timeout() {
    // Seed 4 of the realistic robot draws an odometry scale error of about 1.6 %: over the
    // 16 m of Fig. 1 the navigator stops where odometry puts the goal, decimetres from it.
    let opts = SimOptions {
        profile: Profile::Realistic,
        seed: 4,
        ..SimOptions::default()
    };
    let m = run("paper-fig1.toml", &opts, |_| {});
    assert!(!m.success && !m.collision, "{m:?}");
    assert_eq!(m.end, End::ArrivedOffGoal, "{m:?}");
    assert_eq!(m.final_status, 1, "{m:?}");
    assert!(m.final_position_error_m > 0.3, "{m:?}");
}

#[test]
fn a_success_rule_tighter_than_the_goal_tolerance_ends_off_the_goal() {
    // The navigator stops within `goal.tolerance` (0.03 m), which a 1 mm rule does not accept.
    let m = run("paper-fig4.toml", &SimOptions::default(), |s| {
        s.success.position_tolerance_m = 0.001;
        s.time_limit_s = 30.0;
    });
    assert_eq!(m.end, End::ArrivedOffGoal, "{m:?}");
    assert!(
        m.final_position_error_m > 0.001 && m.final_position_error_m <= 0.03,
        "{m:?}"
    );
}

#[test]
fn a_robot_still_driving_at_the_time_limit_times_out() {
    let m = run("paper-fig4.toml", &SimOptions::default(), |s| {
        s.time_limit_s = 3.0
    });
    assert_eq!(m.end, End::Timeout, "{m:?}");
    assert_eq!(m.final_status, 0, "{m:?}");
}
