//! Every shipped BARN world under the BARN protocol, default gains: each run completes with
//! finite metrics, and none collides.

use std::path::Path;

use models::scenario::Scenario;
use rayon::prelude::*;
use tuner::sim::{SimOptions, scenario_params};
use tuner::{InProcess, Metrics, simulate};

#[test]
fn barn_protocol_runs_complete_on_every_shipped_world() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/worlds/barn");
    let mut worlds: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "world"))
        .collect();
    worlds.sort();
    assert_eq!(worlds.len(), 30);
    let metrics: Vec<Metrics> = worlds
        .par_iter()
        .map(|w| {
            let s = Scenario::load(w).unwrap();
            let opts = SimOptions::default();
            let mut ctl = InProcess::new(scenario_params(&s, 360, None).unwrap()).unwrap();
            Metrics::of(&s, &simulate(&s, &mut ctl, &opts).unwrap())
        })
        .collect();
    for m in &metrics {
        assert!(
            m.time_s > 0.0 && m.time_s <= 100.0 && m.path_length_m.is_finite(),
            "{m:?}"
        );
        assert!(!m.collision, "{} collided", m.scenario);
        let score = m.barn_score.unwrap();
        assert!((0.0..=0.5).contains(&score) && (score > 0.0) == m.success);
    }
    let rate = metrics.iter().filter(|m| m.success).count() as f64 / 30.0;
    println!("BARN success rate with default gains: {rate:.3}");
}
