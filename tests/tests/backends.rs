//! The closed loop gives bitwise-identical trajectories with the in-process navigator and
//! with the packaged FMU, on the shipped scenarios.

use std::path::Path;

use models::scenario::Scenario;
use tests::{Fmu, FmuController};
use tuner::sim::{SimOptions, scenario_params};
use tuner::{InProcess, simulate};

#[test]
fn in_process_and_fmu_trajectories_are_identical() {
    let fmu = Fmu::load();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/scenarios");
    for name in [
        "paper-fig2.toml",
        "paper-fig3.toml",
        "paper-fig4.toml",
        "hard/gnron.toml",
        "hard/u-trap.toml",
    ] {
        let scenario = Scenario::load(&root.join(name)).unwrap();
        let opts = SimOptions::default();
        let params = scenario_params(&scenario, 360, None).unwrap();
        let a = simulate(&scenario, &mut InProcess::new(params).unwrap(), &opts).unwrap();
        let overrides: Vec<(&str, f64)> = scenario
            .params
            .iter()
            .map(|(n, v)| (n.as_str(), *v))
            .collect();
        let b = simulate(&scenario, &mut FmuController::new(&fmu, &overrides), &opts).unwrap();
        assert_eq!(a.samples.len(), b.samples.len(), "{name}");
        assert_eq!(a.end, b.end, "{name}");
        for (x, y) in a.samples.iter().zip(&b.samples) {
            assert_eq!(x, y, "{name} differs at t = {}", x.t_s);
        }
    }
}
