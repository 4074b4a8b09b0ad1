//! The tuner's two backends agree: the same gains score bit for bit the same with the
//! in-process navigator and with the packaged FMU (one instance per thread, reset between
//! runs), including a scenario whose own parameters override the gains.

use std::path::Path;

use models::scenario::Scenario;
use tuner::eval::{Backend, evaluate};
use tuner::gains::GainsFile;
use tuner::sim::SimOptions;

#[test]
fn in_process_and_fmu_backends_score_identically() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let set: Vec<Scenario> = [
        "scenarios/paper-fig4.toml",
        "scenarios/hard/u-trap.toml",
        "scenarios/hard/weak-repulsion.toml",
        "worlds/barn/world_20.world",
        "worlds/barn/world_30.world",
    ]
    .iter()
    .map(|p| Scenario::load(&root.join(p)).unwrap())
    .collect();
    // k_rho, k_alpha, k_beta, zeta, eta, q_star.
    let gains = GainsFile::from_values([0.7, 1.9, -0.4, 0.6, 0.4, 1.2]);
    let fmu = Backend::Fmu(Box::new(
        tuner::fmu::FmuBackend::load(&tests::fmu_path()).unwrap(),
    ));
    let opts = SimOptions::default();
    let a = evaluate(&set, &gains, &Backend::InProcess, &opts).unwrap();
    // Twice through the FMU: the second pass reuses each thread's instance after a reset.
    for pass in 0..2 {
        let b = evaluate(&set, &gains, &fmu, &opts).unwrap();
        assert_eq!(a.cost.to_bits(), b.cost.to_bits(), "pass {pass}");
        for (x, y) in a.runs.iter().zip(&b.runs) {
            assert_eq!(x.metrics, y.metrics, "pass {pass}");
            assert!(y.error.is_none());
        }
    }
}
