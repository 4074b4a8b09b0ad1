#![allow(missing_docs)]
//! Batch throughput: the training set scored once with the default gains, on 1 and on 2
//! threads (simulated seconds per wall second, and the speedup), and on 1 thread with
//! `escape.clear_depth` = 0 (a map that only grows); one simulation of the
//! paper's Fig. 4 with the in-process navigator and with the packaged FMU; and, in turn
//! with those, the same simulation done the way a user would without this project:
//! Python driving the FMU through fmpy with a numpy plant and lidar, tuned by scipy's
//! Nelder–Mead (`tuner/bench/fmpy_baseline.py`, run with `target/venv/bin/python` when it
//! has fmpy and scipy).
//!
//! `cargo bench -p tuner --bench batch` (needs the packaged FMU).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use models::scenario::Scenario;
use tuner::eval::{Backend, evaluate, run_one};
use tuner::files::{expand, load_all};
use tuner::gains::GainsFile;
use tuner::sim::SimOptions;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // `cargo bench -- --list` probes bench binaries
    }
    let files = expand(&[root().join("tuner/sets/train.list")]).unwrap();
    let set = load_all(&files).unwrap();
    let opts = SimOptions::default();
    let gains = GainsFile::defaults();
    // The same set with `escape.clear_depth` = 0: no beam clears, the map only grows.
    let mut growing = set.clone();
    for s in &mut growing {
        s.params.push(("escape.clear_depth".into(), 0.0));
    }
    // Alternate 1 and 2 threads, and the growing map on 1 thread, 7 rounds of 3 batches
    // each, so that drift of the machine affects all alike; the median round counts.
    let pools: Vec<rayon::ThreadPool> = [1, 2]
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        })
        .collect();
    let runs = [(&set, &pools[0]), (&set, &pools[1]), (&growing, &pools[0])];
    let mut walls = [Vec::new(), Vec::new(), Vec::new()];
    let mut simulated = [0.0; 3];
    for _ in 0..7 {
        for (k, (set, pool)) in runs.iter().enumerate() {
            let t0 = Instant::now();
            for _ in 0..3 {
                let e = pool.install(|| evaluate(set, &gains, &Backend::InProcess, &opts).unwrap());
                simulated[k] = e.runs.iter().map(|r| r.metrics.time_s).sum::<f64>();
            }
            walls[k].push(t0.elapsed().as_secs_f64() / 3.0);
        }
    }
    let wall = walls.map(median);
    let rate = |k: usize| simulated[k] / wall[k];
    for k in 0..2 {
        println!(
            "batch of {} scenarios, {} thread(s): {:.3} s wall (median of 7 rounds of 3), {:.0} simulated s, {:.0} simulated s per wall s",
            set.len(),
            k + 1,
            wall[k],
            simulated[k],
            rate(k)
        );
    }
    println!("speedup 2 threads / 1 thread: {:.2}", rate(1) / rate(0));
    println!(
        "the same batch on 1 thread with escape.clear_depth = 0: {:.3} s wall, {:.0} simulated s, {:.0} simulated s per wall s",
        wall[2],
        simulated[2],
        rate(2)
    );

    let fig4 = Scenario::load(&root().join("models/scenarios/paper-fig4.toml")).unwrap();
    let per_sim = |backend: &Backend, n: usize| {
        let t0 = Instant::now();
        let mut sim_t = 0.0;
        for _ in 0..n {
            let (t, _, _) = run_one(&fig4, &gains, backend, &opts).unwrap();
            sim_t = t.samples.last().unwrap().t_s;
        }
        (t0.elapsed().as_secs_f64() / n as f64, sim_t)
    };
    let fmu_path = fmu_packager::packaged::dir().join("KobukiNavigator.fmu");
    #[cfg(not(feature = "fmu-backend"))]
    let fmu: Option<Backend> = {
        println!("FMU backend skipped: built without the tuner's `fmu-backend` feature");
        None
    };
    #[cfg(feature = "fmu-backend")]
    let fmu = match tuner::fmu::FmuBackend::load(&fmu_path) {
        Ok(f) => Some(Backend::Fmu(Box::new(f))),
        Err(e) => {
            println!("FMU backend skipped: {e}");
            None
        }
    };
    let python = root().join("target/venv/bin/python");
    let baseline = || -> Result<(f64, serde_json::Value), String> {
        let o = Command::new(&python)
            .arg(root().join("tuner/bench/fmpy_baseline.py"))
            .arg(&fmu_path)
            .args(["--evals", "6"])
            .output()
            .map_err(|e| {
                format!(
                    "{}: {e} (create it with scripts/test.sh, then `pip install scipy`)",
                    python.display()
                )
            })?;
        if !o.status.success() {
            return Err(format!(
                "{} failed: {}",
                python.display(),
                String::from_utf8_lossy(&o.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            ));
        }
        let v: serde_json::Value =
            serde_json::from_slice(o.stdout.trim_ascii()).expect("the baseline prints JSON");
        Ok((
            v["seconds_per_simulation"].as_f64().unwrap(),
            v["simulations"].clone(),
        ))
    };
    // The in-process simulation, the packaged FMU and the Python baseline in turn, three
    // rounds, so that drift of the machine affects them alike: the medians count, and each
    // ratio is the median of the rounds' ratios.
    let (mut rust, mut fmu_s, mut py) = (Vec::new(), Vec::new(), Vec::new());
    let (mut fmu_ratio, mut py_ratio) = (Vec::new(), Vec::new());
    let mut sims = serde_json::Value::Null;
    let mut skipped = None;
    let mut sim_t = 0.0;
    for _ in 0..3 {
        let (r, t) = per_sim(&Backend::InProcess, 40);
        sim_t = t;
        rust.push(r);
        if let Some(b) = &fmu {
            let (f, _) = per_sim(b, 40);
            fmu_s.push(f);
            fmu_ratio.push(f / r);
        }
        if skipped.is_none() {
            match baseline() {
                Ok((p, n)) => {
                    py.push(p);
                    py_ratio.push(p / r);
                    sims = n;
                }
                Err(e) => skipped = Some(e),
            }
        }
    }
    println!(
        "Fig. 4, one simulation ({sim_t:.1} s simulated), in-process: {:.2} ms (median of 3 rounds)",
        median(rust) * 1e3
    );
    if fmu.is_some() {
        println!(
            "Fig. 4, one simulation, packaged FMU through the fmi crate: {:.2} ms ({:.2}x in-process)",
            median(fmu_s) * 1e3,
            median(fmu_ratio)
        );
    }
    match skipped {
        None => {
            println!(
                "baseline, Python + fmpy + scipy Nelder-Mead, Fig. 4: {:.2} ms per simulation ({sims} simulations a round)",
                median(py) * 1e3
            );
            println!(
                "ratio baseline / in-process: {:.1}x per evaluated simulation",
                median(py_ratio)
            );
        }
        Some(e) => println!("baseline skipped: {e}"),
    }
}
