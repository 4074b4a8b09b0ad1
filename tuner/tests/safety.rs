//! The filter's safety rows on a shipped scenario where the bare polar law collides.

use std::path::Path;

use models::scenario::Scenario;
use tuner::sim::{End, SimOptions, scenario_params};
use tuner::{InProcess, Metrics, simulate};

fn run(cbf: bool) -> Metrics {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/scenarios/hard/weak-repulsion.toml");
    let s = Scenario::load(&path).unwrap();
    let mut p = scenario_params(&s, 360, None).unwrap();
    p.filter.cbf = cbf;
    let t = simulate(&s, &mut InProcess::new(p).unwrap(), &SimOptions::default()).unwrap();
    Metrics::of(&s, &t)
}

#[test]
fn the_bare_law_collides_and_the_safety_rows_prevent_it() {
    let bare = run(false);
    assert!(bare.collision && bare.end == End::Collision, "{bare:?}");
    let safe = run(true);
    assert!(!safe.collision && safe.min_clearance_m > 0.05, "{safe:?}");
}
