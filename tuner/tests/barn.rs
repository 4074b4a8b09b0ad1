//! Every shipped BARN world under the BARN protocol (start (−2.25, 3, π/2), goal (−2.25, 13),
//! within 1 m, within 100 s), default gains, with the plain paper method and with the escape:
//! each run completes with finite metrics, none collides, and the escape arrives in at least
//! 95 % of the worlds.

use std::path::Path;

use models::scenario::Scenario;
use rayon::prelude::*;
use tuner::sim::{SimOptions, scenario_params};
use tuner::{InProcess, Metrics, simulate};

fn barn(escape: bool) -> Vec<Metrics> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/worlds/barn");
    let mut worlds: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "world"))
        .collect();
    worlds.sort();
    assert_eq!(worlds.len(), 30);
    worlds
        .par_iter()
        .map(|w| {
            let s = Scenario::load(w).unwrap();
            let mut p = scenario_params(&s, 360, None).unwrap();
            p.escape.enabled = escape;
            let mut ctl = InProcess::new(p).unwrap();
            Metrics::of(&s, &simulate(&s, &mut ctl, &SimOptions::default()).unwrap())
        })
        .collect()
}

fn check(metrics: &[Metrics]) -> (f64, f64) {
    for m in metrics {
        assert!(
            m.time_s > 0.0 && m.time_s <= 100.0 && m.path_length_m.is_finite(),
            "{m:?}"
        );
        assert!(!m.collision, "{} collided", m.scenario);
        let score = m.barn_score.unwrap();
        assert!((0.0..=0.5).contains(&score) && (score > 0.0) == m.success);
    }
    let n = metrics.len() as f64;
    let rate = metrics.iter().filter(|m| m.success).count() as f64 / n;
    let score = metrics.iter().map(|m| m.barn_score.unwrap()).sum::<f64>() / n;
    (rate, score)
}

#[test]
fn the_escape_arrives_where_the_plain_field_is_trapped() {
    let (plain_rate, plain_score) = check(&barn(false));
    let (rate, score) = check(&barn(true));
    println!(
        "BARN, default gains: plain field success {plain_rate:.3} (mean score {plain_score:.4}), with the escape {rate:.3} (mean score {score:.4})"
    );
    assert!(rate >= 0.95, "success with the escape {rate}");
    assert!(rate > plain_rate && score > plain_score);
}
