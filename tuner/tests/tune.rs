//! The searches: bitwise identical results for any thread count, a resumed run that loses
//! nothing, and a tuned cost below the defaults'.

use std::path::Path;

use models::scenario::Scenario;
use tuner::eval::{Backend, evaluate};
use tuner::gains::GainsFile;
use tuner::search::{self, Budget, Outcome, Search, Solver};
use tuner::sim::SimOptions;

fn small_set() -> Vec<Scenario> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    [
        "scenarios/paper-fig2.toml",
        "scenarios/paper-fig4.toml",
        "scenarios/hard/gnron.toml",
        "worlds/barn/world_0.world",
        "worlds/barn/world_10.world",
    ]
    .iter()
    .map(|p| Scenario::load(&root.join(p)).unwrap())
    .collect()
}

fn tune(
    set: &[Scenario],
    solver: Solver,
    evaluations: usize,
    threads: usize,
    checkpoint: Option<(&Path, bool)>,
) -> Outcome {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let opts = SimOptions::default();
    let eval = |g: &GainsFile| evaluate(set, g, &Backend::InProcess, &opts).map(|e| e.cost);
    let header = tuner::checkpoint::header(
        &solver.name(),
        7,
        &["small".into()],
        "in-process",
        &tuner::eval::Robot::new(models::profile::Profile::Ideal, 1, 1),
        &[],
        &tuner::gains::Space::default(),
    );
    pool.install(|| {
        search::run(
            Search {
                solver,
                budget: Budget {
                    evaluations,
                    wall_s: None,
                },
                seed: 7,
                checkpoint: checkpoint.map(|(p, _)| (p.to_path_buf(), header.clone())),
                resume: checkpoint.is_some_and(|(_, r)| r),
                on_record: Box::new(|_, _| {}),
                space: tuner::gains::Space::default(),
            },
            &eval,
        )
        .unwrap()
    })
}

fn bits(o: &Outcome) -> Vec<u64> {
    o.history
        .iter()
        .flat_map(|r| r.z.iter().chain([&r.cost]).map(|v| v.to_bits()))
        .collect()
}

#[test]
fn one_and_two_threads_give_identical_searches() {
    let set = small_set();
    for (solver, evals) in [
        (Solver::NelderMead, 12),
        (Solver::ParticleSwarm, 24),
        (Solver::MultiStart, 28),
    ] {
        let a = tune(&set, solver, evals, 1, None);
        let b = tune(&set, solver, evals, 2, None);
        assert_eq!(a.history.len(), evals, "{solver:?}");
        assert_eq!(bits(&a), bits(&b), "{solver:?}: histories differ");
        assert_eq!(a.gains().to_json(), b.gains().to_json(), "{solver:?}");
    }
}

#[test]
fn the_tuned_cost_is_below_the_defaults() {
    let set = small_set();
    let before = evaluate(
        &set,
        &GainsFile::defaults(),
        &Backend::InProcess,
        &SimOptions::default(),
    )
    .unwrap();
    let o = tune(&set, Solver::NelderMead, 20, 2, None);
    // The search starts at the defaults (to rounding through the transform).
    for (a, b) in o
        .space
        .from_z(&o.history[0].z)
        .values()
        .iter()
        .zip(GainsFile::defaults().values())
    {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    assert!(
        o.best.cost < before.cost,
        "{} vs {}",
        o.best.cost,
        before.cost
    );
    let after = evaluate(
        &set,
        &o.gains(),
        &Backend::InProcess,
        &SimOptions::default(),
    )
    .unwrap();
    assert_eq!(after.cost.to_bits(), o.best.cost.to_bits());
    assert_eq!(after.runs.len(), set.len(), "per-scenario results are kept");
}

#[test]
fn an_interrupted_run_resumes_without_losing_an_evaluation() {
    let set = small_set();
    let dir = std::env::temp_dir().join(format!("tuner-resume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ck = dir.join("checkpoint.jsonl");
    let full = tune(&set, Solver::NelderMead, 16, 2, None);
    // Interrupted after 10 evaluations, in the middle of writing the 11th line.
    let first = tune(&set, Solver::NelderMead, 10, 2, Some((&ck, false)));
    let mut text = std::fs::read_to_string(&ck).unwrap();
    assert_eq!(text.lines().count(), 11, "header + 10 evaluations");
    text.push_str("{\"z\":[12,3");
    std::fs::write(&ck, &text).unwrap();
    let resumed = tune(&set, Solver::NelderMead, 16, 2, Some((&ck, true)));
    assert_eq!(resumed.replayed, 10, "every finished evaluation is reused");
    assert_eq!(
        bits(&resumed),
        bits(&full),
        "the resumed search is the uninterrupted one"
    );
    assert_eq!(bits(&first), bits(&full)[..bits(&first).len()]);
    // A checkpoint of another run is refused.
    let other = tuner::checkpoint::header(
        &Solver::ParticleSwarm.name(),
        7,
        &["small".into()],
        "in-process",
        &tuner::eval::Robot::new(models::profile::Profile::Ideal, 1, 1),
        &[],
        &tuner::gains::Space::default(),
    );
    let e = search::run(
        Search {
            solver: Solver::ParticleSwarm,
            budget: Budget {
                evaluations: 4,
                wall_s: None,
            },
            seed: 7,
            checkpoint: Some((ck.clone(), other)),
            resume: true,
            on_record: Box::new(|_, _| {}),
            space: tuner::gains::Space::default(),
        },
        &|_| Ok(0.0),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("checkpoint.jsonl:1") && e.contains("another run"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
