//! `tuner tune`, `eval` and `merge` as a user runs them: every output is written and
//! consistent, shards merge into the whole, and bad input gets an error that names the file,
//! the line and the field, without touching earlier outputs.
//!
//! `tune` writes its tuned FMUs from the packaged ones, which `fmu_packager::packaged`
//! packages from this checkout first.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `tuner ARGS...`, with the packaged FMUs in place for the tuned ones it writes.
fn tuner(args: &[&str]) -> Output {
    fmu_packager::packaged::dir();
    Command::new(env!("CARGO_BIN_EXE_tuner"))
        .args(args)
        .output()
        .unwrap()
}

fn scenario(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(rel)
        .display()
        .to_string()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tuner-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `tuner eval --gains GAINS --json OUT EXTRA... SCENARIOS...`, which must succeed; its JSON.
fn eval_json(gains: &Path, out: &Path, extra: &[&str], scenarios: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "eval",
        "--gains",
        gains.to_str().unwrap(),
        "--json",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(scenarios);
    let o = tuner(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    json(out)
}

/// The navigator's default gains as a gains.json in `dir`.
fn defaults_json(dir: &Path) -> PathBuf {
    let g = dir.join("defaults.json");
    std::fs::write(
        &g,
        "{\"k_rho\": 0.5, \"k_alpha\": 1.5, \"k_beta\": -0.3, \"zeta\": 0.5, \"eta\": 0.5, \"q_star\": 1.0}\n",
    )
    .unwrap();
    g
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn tune_writes_every_output_and_they_agree() {
    let out = temp("tune");
    let o = tuner(&[
        "tune",
        "--evals",
        "8",
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
        &scenario("scenarios/paper-fig2.toml"),
        &scenario("scenarios/paper-fig4.toml"),
        &scenario("scenarios/hard/gnron.toml"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "gains.json",
        "KobukiNavigator.fmu",
        "gains.ssv",
        "report.json",
        "report.md",
        "convergence.svg",
        "checkpoint.jsonl",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let gains = json(&out.join("gains.json"));
    let report = json(&out.join("report.json"));
    assert_eq!(report["evaluations"], 8);
    let (before, after) = (
        report["cost_before"].as_f64().unwrap(),
        report["cost_after"].as_f64().unwrap(),
    );
    assert!(after <= before, "{after} > {before}");
    assert_eq!(report["gains_after"], gains);
    // One entry per scenario, in set order, each with its own runs: one per seed of the
    // default robot (realistic, seeds 1 to 3).
    assert_eq!(report["profile"], "realistic");
    assert_eq!(report["seeds"], serde_json::json!([1, 2, 3]));
    let per = report["scenarios"].as_array().unwrap();
    let names: Vec<&str> = per
        .iter()
        .map(|s| s["scenario"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["paper-fig2", "paper-fig4", "gnron"]);
    for (i, s) in per.iter().enumerate() {
        for side in ["before", "after"] {
            let runs = s[side].as_array().unwrap();
            let seeds: Vec<u64> = runs.iter().map(|r| r["seed"].as_u64().unwrap()).collect();
            assert_eq!(seeds, [1, 2, 3], "{side} of {}", names[i]);
            for r in runs {
                // Each entry holds its own scenario's runs, not another's seeds.
                assert_eq!(r["index"], i, "{side} of {}", names[i]);
                assert_eq!(r["metrics"]["scenario"], names[i], "{side} of {}", names[i]);
                assert!(r["metrics"]["time_s"].is_number() && r["cost"].is_number());
            }
        }
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("![convergence](convergence.svg)") && md.contains("after-"));
    assert!(md.contains("| paper-fig4 | reached "), "{md}");
    assert!(md.contains("/3, mean "), "{md}");

    // The SSP parameter set and the tuned FMU's start values equal gains.json.
    let ssv = std::fs::read_to_string(out.join("gains.ssv")).unwrap();
    let doc = roxmltree::Document::parse(&ssv).unwrap();
    let mut file = std::fs::File::open(out.join("KobukiNavigator.fmu")).unwrap();
    let mut zip = zip::ZipArchive::new(&mut file).unwrap();
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut xml)
        .unwrap();
    let mut cfg = String::new();
    zip.by_name("resources/navigator.cfg")
        .unwrap()
        .read_to_string(&mut cfg)
        .unwrap();
    let md_doc = roxmltree::Document::parse(&xml).unwrap();
    for name in ["k_rho", "k_alpha", "k_beta", "zeta", "eta", "q_star"] {
        let want = gains[name].as_f64().unwrap();
        let p = doc
            .descendants()
            .find(|n| n.has_tag_name("Parameter") && n.attribute("name") == Some(name))
            .unwrap();
        let v: f64 = p
            .children()
            .find(|n| n.has_tag_name("Real"))
            .unwrap()
            .attribute("value")
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(v.to_bits(), want.to_bits(), "ssv {name}");
        let sv = md_doc
            .descendants()
            .find(|n| n.has_tag_name("ScalarVariable") && n.attribute("name") == Some(name))
            .unwrap();
        let start: f64 = sv
            .children()
            .find(|n| n.has_tag_name("Real"))
            .unwrap()
            .attribute("start")
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(start.to_bits(), want.to_bits(), "modelDescription {name}");
        assert!(cfg.contains(&format!("start.{name} = ")), "{cfg}");
    }
    assert!(
        std::fs::read_dir(&out).unwrap().all(|e| !e
            .unwrap()
            .path()
            .to_string_lossy()
            .contains("partial")),
        "no temporary file is left"
    );

    // A failing run (a bad scenario) leaves the previous outputs as they were.
    let bad = out.join("bad.toml");
    std::fs::write(
        &bad,
        "start = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0]\ntime_limit_s = 10.0\n",
    )
    .unwrap();
    let before_bytes = std::fs::read(out.join("gains.json")).unwrap();
    let o = tuner(&[
        "tune",
        "--evals",
        "8",
        "--out",
        out.to_str().unwrap(),
        bad.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("bad.toml:2") && err.contains("goal"),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("gains.json")).unwrap(), before_bytes);

    // The tuned gains score on a held-out scenario through `eval`.
    let o = tuner(&[
        "eval",
        "--gains",
        out.join("gains.json").to_str().unwrap(),
        &scenario("worlds/barn/world_150.world"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("success rate"));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn eval_shards_merge_into_the_whole_batch() {
    let out = temp("shards");
    let g = out.join("gains.json");
    std::fs::write(
        &g,
        "{\"k_rho\": 0.6, \"k_alpha\": 1.6, \"k_beta\": -0.35, \"zeta\": 0.5, \"eta\": 0.6, \"q_star\": 1.1}\n",
    )
    .unwrap();
    let set = [
        scenario("scenarios/paper-fig2.toml"),
        scenario("scenarios/paper-fig4.toml"),
        scenario("scenarios/hard/gnron.toml"),
        scenario("worlds/barn/world_160.world"),
        scenario("worlds/barn/world_170.world"),
    ];
    let set: Vec<&str> = set.iter().map(String::as_str).collect();
    let run = |extra: &[&str], name: &str| {
        let path = out.join(name);
        eval_json(&g, &path, extra, &set);
        path
    };
    let whole = run(&[], "whole.json");
    let a = run(&["--shard", "0/2"], "a.json");
    let b = run(&["--shard", "1/2", "--threads", "1"], "b.json");
    assert_eq!(json(&a)["runs"].as_array().unwrap().len(), 3);
    assert_eq!(json(&b)["runs"].as_array().unwrap().len(), 2);
    let merged = out.join("merged.json");
    let o = tuner(&[
        "merge",
        "--json",
        merged.to_str().unwrap(),
        b.to_str().unwrap(),
        a.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (m, w) = (json(&merged), json(&whole));
    assert_eq!(m["runs"], w["runs"]);
    assert_eq!(m["summary"], w["summary"]);
    // A shard missing is an error naming what is missing.
    let o = tuner(&[
        "merge",
        "--json",
        merged.to_str().unwrap(),
        a.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("missing [1, 3]"),
        "{err}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_gains_files_and_options_get_clear_errors() {
    let out = temp("badgains");
    let g = out.join("gains.json");
    let fig2 = scenario("scenarios/paper-fig2.toml");
    for (text, want) in [
        (
            "{\n  \"k_rho\": 0.5,\n  \"k_alpha\": 1.5,\n  \"k_beta\": 0.3,\n  \"zeta\": 0.5,\n  \"eta\": 0.5,\n  \"q_star\": 1.0\n}\n",
            "gains.json:4: field `k_beta`",
        ),
        (
            "{\n  \"k_rho\": 0.5,\n  \"kalpha\": 1.5\n}\n",
            "gains.json:3:",
        ),
        ("not json", "gains.json:1:"),
    ] {
        std::fs::write(&g, text).unwrap();
        let o = tuner(&["eval", "--gains", g.to_str().unwrap(), &fig2]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{text}: {err}");
    }
    for (args, want) in [
        (
            vec![
                "eval",
                "--gains",
                g.to_str().unwrap(),
                "--shard",
                "2/2",
                &fig2,
            ],
            "--shard 2/2 is invalid",
        ),
        (
            vec!["tune", "--evals", "3", &fig2],
            "too small for nelder-mead",
        ),
        (
            vec!["tune", "--solver", "genetic", &fig2],
            "--solver `genetic` is invalid",
        ),
        (
            vec!["tune", "--threads", "0", &fig2],
            "--threads 0 is invalid",
        ),
        (
            vec![
                "eval",
                "--gains",
                g.to_str().unwrap(),
                "--set",
                "k_rho=1",
                &fig2,
            ],
            "`k_rho` is one of the six gains",
        ),
        (
            vec!["tune", "--set", "apf.step_max=-1", &fig2],
            "`apf.step_max` = -1 is invalid: valid range is > 0",
        ),
        (
            vec!["tune", "--resume", "--out", out.to_str().unwrap(), &fig2],
            "does not exist",
        ),
    ] {
        let o = tuner(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?}: {err}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn one_and_two_threads_write_identical_gains() {
    let set = [
        scenario("scenarios/paper-fig4.toml"),
        scenario("scenarios/hard/gnron.toml"),
        scenario("worlds/barn/world_50.world"),
    ];
    let mut gains = Vec::new();
    for threads in ["1", "2"] {
        let out = temp(&format!("threads{threads}"));
        let mut args = vec![
            "tune",
            "--evals",
            "9",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(set.iter().map(String::as_str));
        let o = tuner(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        gains.push(std::fs::read(out.join("gains.json")).unwrap());
        std::fs::remove_dir_all(&out).unwrap();
    }
    assert_eq!(gains[0], gains[1]);
}

/// `--set` changes every run of `eval` as `simulate --set` changes its run, and `tune`
/// scores with it, writes it into the tuned FMU and SSP parameter set, and refuses to
/// resume a checkpoint made without it.
#[test]
fn set_overrides_every_run_and_goes_into_the_tuned_outputs() {
    let out = temp("set");
    let fig4 = scenario("scenarios/paper-fig4.toml");
    let g = defaults_json(&out);
    let eval = |extra: &[&str], name: &str| {
        eval_json(&g, &out.join(name), extra, &[&fig4])["runs"][0]["metrics"].clone()
    };
    let plain = eval(&[], "plain.json");
    let set = eval(&["--set", "apf.step_max=0.25"], "set.json");
    let sim = out.join("sim");
    let o = tuner(&[
        "simulate",
        "--set",
        "apf.step_max=0.25",
        "--out",
        sim.to_str().unwrap(),
        &fig4,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let simulated = json(&sim.join("metrics.json"));
    assert_eq!(set["time_s"], simulated["time_s"]);
    assert_eq!(set["path_length_m"], simulated["path_length_m"]);
    assert!(
        set["time_s"].as_f64().unwrap() > plain["time_s"].as_f64().unwrap() + 1.0,
        "shorter middle-goal steps drive slower: {set} vs {plain}"
    );

    let tuned = out.join("tuned");
    let tune = |extra: &[&str]| {
        let mut args = vec![
            "tune",
            "--evals",
            "8",
            "--seeds",
            "1",
            "--out",
            tuned.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        args.push(&fig4);
        tuner(&args)
    };
    let o = tune(&["--set", "apf.step_max=0.25", "--set", "lidar.bridge=false"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut zip =
        zip::ZipArchive::new(std::fs::File::open(tuned.join("KobukiNavigator.fmu")).unwrap())
            .unwrap();
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut xml)
        .unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let start = |name: &str, kind: &str| {
        doc.descendants()
            .find(|n| n.has_tag_name("ScalarVariable") && n.attribute("name") == Some(name))
            .and_then(|sv| sv.children().find(|n| n.has_tag_name(kind)))
            .and_then(|n| n.attribute("start"))
            .map(str::to_string)
    };
    assert_eq!(start("apf.step_max", "Real").as_deref(), Some("0.25"));
    assert_eq!(start("lidar.bridge", "Boolean").as_deref(), Some("false"));
    let ssv = std::fs::read_to_string(tuned.join("gains.ssv")).unwrap();
    assert!(ssv.contains("name=\"apf.step_max\""), "{ssv}");
    // The checkpoint was made with the overrides: resuming without them is refused.
    let o = tune(&["--resume"]);
    assert!(!o.status.success());
    let o = tune(&[
        "--resume",
        "--set",
        "apf.step_max=0.25",
        "--set",
        "lidar.bridge=false",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bounds_narrow_the_search_and_the_gains_at_a_bound_are_named() {
    let out = temp("bounds");
    let fig2 = scenario("scenarios/paper-fig2.toml");
    let run = |bounds: &[&str], extra: &[&str]| {
        let mut args = vec![
            "tune",
            "--evals",
            "8",
            "--profile",
            "ideal",
            "--seeds",
            "1",
            "--out",
            out.to_str().unwrap(),
        ];
        for b in bounds {
            args.extend(["--bounds", b]);
        }
        args.extend(extra);
        args.push(&fig2);
        tuner(&args)
    };
    let o = run(&["k_rho=0.2:0.21", "q_star=0.5:0.6"], &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let g = json(&out.join("gains.json"));
    let k_rho = g["k_rho"].as_f64().unwrap();
    let q_star = g["q_star"].as_f64().unwrap();
    assert!((0.2..=0.21).contains(&k_rho), "k_rho {k_rho}");
    assert!((0.5..=0.6).contains(&q_star), "q_star {q_star}");
    // Fig. 2 wants speed: k_rho ends at the top of its narrow box, and tune says so.
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("at a bound: k_rho = ") && stdout.contains("--bounds k_rho=LO:HI"),
        "{stdout}"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("| `k_rho` | [0.2, 0.21] |"), "{md}");
    assert!(md.contains("| `k_alpha - k_rho` | [0.05, 4] |"), "{md}");
    // The box is part of the checkpoint's header: resuming with another box is refused.
    let o = run(&["k_rho=0.2:0.3"], &["--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("another run"), "{err}");
    // A box that holds invalid gains, or a name that is no gain, is refused naming it.
    for (bad, want) in [
        ("k_beta=-0.5:0.1", "--bounds k_beta=-0.5:0.1 is invalid"),
        ("k_rho=0.5:0.4", "--bounds k_rho=0.5:0.4 is invalid"),
        ("eta=0:1", "--bounds eta=0:1 is invalid"),
        ("speed=1:2", "--bounds `speed`: valid names are k_rho"),
        (
            "k_rho=1",
            "--bounds `k_rho=1` is invalid: expected NAME=LO:HI",
        ),
    ] {
        let o = run(&[bad], &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{bad}: {err}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// `--clearance-floor` moves the line of a near collision: the Fig. 4 run, which keeps
/// 0.37 m, is none at the default 0.05 m and one at 0.5 m, and the cost charges it; the
/// JSON records the floor; a floor outside (0, 1] m is refused.
#[test]
fn the_clearance_floor_counts_and_charges_the_runs_that_come_closer() {
    let out = temp("floor");
    let fig4 = scenario("scenarios/paper-fig4.toml");
    let g = defaults_json(&out);
    let plain = eval_json(&g, &out.join("plain.json"), &[], &[&fig4]);
    let high = eval_json(
        &g,
        &out.join("high.json"),
        &["--clearance-floor", "0.5"],
        &[&fig4],
    );
    let clearance = plain["runs"][0]["metrics"]["min_clearance_m"]
        .as_f64()
        .unwrap();
    assert!((0.05..0.5).contains(&clearance), "{clearance}");
    assert_eq!(plain["summary"]["near_collisions"], 0);
    assert_eq!(plain["summary"]["clearance_floor_m"], 0.05);
    assert_eq!(high["summary"]["near_collisions"], 1);
    assert_eq!(high["summary"]["clearance_floor_m"], 0.5);
    let near_miss = high["runs"][0]["terms"]["near_miss"].as_f64().unwrap();
    assert!(
        (near_miss - (0.5 - clearance) / 0.5).abs() < 1e-12,
        "{near_miss}"
    );
    let cost = |j: &serde_json::Value| j["runs"][0]["cost"].as_f64().unwrap();
    assert!((cost(&high) - cost(&plain) - 10.0 * near_miss).abs() < 1e-9);
    for bad in ["0", "1.5", "nan"] {
        let o = tuner(&[
            "eval",
            "--gains",
            g.to_str().unwrap(),
            "--clearance-floor",
            bad,
            &fig4,
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success()
                && err.contains(&format!(
                    "--clearance-floor {bad} is invalid: valid range is (0, 1] m"
                )),
            "{bad}: {err}"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}
