//! `cargo run --release -p tuner [-- COMMAND …]`
//!
//! * no command: the main job — the paper's Fig. 2 scenario, in-process, printed;
//! * `simulate <scenario.toml | world.sdf | folder>… [--out DIR]`: closed-loop runs that write
//!   `trajectory.csv`, `metrics.json` and `plot.svg` per scenario (a folder per scenario when
//!   there are several, plus `summary.json`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use models::scenario::Scenario;
use navigator::Params;
use rayon::prelude::*;
use tuner::metrics::{Metrics, trajectory_csv};
use tuner::sim::{SimOptions, scenario_params};
use tuner::{InProcess, plot, simulate};

const USAGE: &str = "usage:
  tuner                                     simulate the paper's Fig. 2 scenario and print the result
  tuner simulate <scenario.toml|world.sdf|folder>... [--out DIR] [--set NAME=VALUE]...
                                            closed-loop runs; writes trajectory.csv, metrics.json, plot.svg
                                            (default DIR: target/simulate); --set overrides a navigator
                                            parameter by its FMU name, e.g. --set escape.enabled=false";

/// The Fig. 2 scenario, built in, so that the main job needs no file.
const FIG2: &str = include_str!("../../models/scenarios/paper-fig2.toml");

fn main_job() -> Result<()> {
    let scenario = Scenario::from_toml(FIG2, Path::new("paper-fig2.toml"))?;
    let (traj, m, _) = run(&scenario, &[])?;
    println!("scenario: {} — {}", scenario.name, scenario.description);
    println!("  t [s]     x [m]     y [m]   theta [deg]   v [m/s]   omega [rad/s]  status");
    let every = (1.0 / scenario.control_period_s).round() as usize;
    for s in traj
        .samples
        .iter()
        .step_by(every)
        .chain(traj.samples.last())
    {
        println!(
            "{:7.2} {:9.3} {:9.3} {:13.1} {:9.3} {:15.3}  {}",
            s.t_s,
            s.pose.0,
            s.pose.1,
            s.pose.2.to_degrees(),
            s.control.v_m_s,
            s.control.omega_rad_s,
            s.control.status
        );
    }
    println!(
        "result: {} at t = {:.2} s; position error {:.4} m, heading error {:.4} rad, path {:.3} m",
        if m.success { "reached" } else { "NOT reached" },
        m.time_s,
        m.final_position_error_m,
        m.final_heading_error_rad,
        m.path_length_m
    );
    if !m.success {
        bail!("the robot did not reach the goal");
    }
    Ok(())
}

/// One in-process run: the trajectory, its metrics, and the navigator parameters used.
///
/// `overrides` (FMU parameter names and values) apply after the scenario's own parameters.
fn run(
    scenario: &Scenario,
    overrides: &[(String, f64)],
) -> Result<(tuner::Trajectory, Metrics, Params)> {
    let opts = SimOptions::default();
    let mut params = scenario_params(scenario, opts.lidar.beams, None)?;
    for (name, value) in overrides {
        params.set_by_name(name, *value)?;
    }
    params
        .validate()
        .with_context(|| format!("scenario {} with --set", scenario.name))?;
    let mut ctl = InProcess::new(params)?;
    let traj = simulate(scenario, &mut ctl, &opts)?;
    let m = Metrics::of(scenario, &traj);
    Ok((traj, m, params))
}

/// Writes `data` to `path` through a temporary file and a rename: never half-written.
fn write_atomic(path: &Path, data: &[u8]) -> Result<()> {
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, data).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Scenario files named on the command line; folders expand to their `.toml` and SDF
/// files, recursively, in sorted order.
fn expand(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut found = Vec::new();
            let mut stack = vec![p.clone()];
            while let Some(d) = stack.pop() {
                for entry in
                    std::fs::read_dir(&d).with_context(|| format!("reading {}", d.display()))?
                {
                    let e = entry?.path();
                    if e.is_dir() {
                        stack.push(e);
                    } else if matches!(
                        e.extension().and_then(|x| x.to_str()),
                        Some("toml" | "world" | "sdf")
                    ) {
                        found.push(e);
                    }
                }
            }
            found.sort();
            out.extend(found);
        } else if p.exists() {
            out.push(p.clone());
        } else {
            bail!("{}: no such file or folder", p.display());
        }
    }
    Ok(out)
}

/// `NAME=VALUE`, with a navigator parameter name and a number (`true`/`false` for Booleans).
fn parse_set(text: &str) -> Result<(String, f64)> {
    let (name, value) = text
        .split_once('=')
        .with_context(|| format!("--set `{text}`: expected NAME=VALUE"))?;
    let v = match value.trim() {
        "true" => 1.0,
        "false" => 0.0,
        v => v
            .parse::<f64>()
            .with_context(|| format!("--set `{text}`: `{v}` is not a number"))?,
    };
    let name = name.trim().to_string();
    Params::default().set_by_name(&name, v)?;
    Ok((name, v))
}

fn simulate_cmd(args: &[String]) -> Result<()> {
    let mut out = PathBuf::from("target/simulate");
    let mut inputs = Vec::new();
    let mut overrides = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = it.next().context("--out needs a folder")?.into(),
            "--set" => overrides.push(parse_set(it.next().context("--set needs NAME=VALUE")?)?),
            s if s.starts_with("--") => bail!("unknown option `{s}`\n{USAGE}"),
            s => inputs.push(PathBuf::from(s)),
        }
    }
    if inputs.is_empty() {
        bail!("simulate needs at least one scenario\n{USAGE}");
    }
    let files = expand(&inputs)?;
    // Load every scenario first, so that a bad file stops the batch before any run.
    let scenarios: Vec<Scenario> = files
        .iter()
        .map(|f| Scenario::load(f).map_err(anyhow::Error::from))
        .collect::<Result<_>>()?;
    let single = scenarios.len() == 1;
    // One output folder per scenario: a repeated name gets a numbered suffix.
    let mut seen = std::collections::HashMap::new();
    let folders: Vec<String> = scenarios
        .iter()
        .map(|s| {
            let n = seen.entry(s.name.clone()).or_insert(0usize);
            *n += 1;
            if *n == 1 {
                s.name.clone()
            } else {
                format!("{}-{}", s.name, n)
            }
        })
        .collect();
    let bar = ProgressBar::new(scenarios.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} scenarios {msg}")
            .expect("valid template"),
    );
    if single {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let results: Vec<Result<Metrics>> = scenarios
        .par_iter()
        .zip(&folders)
        .map(|(s, folder)| {
            let dir = if single {
                out.clone()
            } else {
                out.join(folder)
            };
            let r = (|| -> Result<Metrics> {
                std::fs::create_dir_all(&dir)
                    .with_context(|| format!("creating {}", dir.display()))?;
                let (traj, m, params) = run(s, &overrides)?;
                write_atomic(
                    &dir.join("trajectory.csv"),
                    trajectory_csv(&traj).as_bytes(),
                )?;
                write_atomic(
                    &dir.join("metrics.json"),
                    serde_json::to_string_pretty(&m)?.as_bytes(),
                )?;
                let svg = dir.join("plot.svg");
                plot::write_svg(&dir.join("plot.partial.svg"), s, &params, &traj, &m)
                    .map_err(anyhow::Error::msg)?;
                std::fs::rename(dir.join("plot.partial.svg"), &svg)?;
                Ok(m)
            })();
            bar.inc(1);
            r.with_context(|| format!("scenario {}", s.name))
        })
        .collect();
    bar.finish_and_clear();
    let mut all = Vec::new();
    for r in results {
        all.push(r?);
    }
    for m in &all {
        println!(
            "{:<28} {:<9} t = {:6.1} s  path {:6.2} m  min clearance {:6.3} m  final error {:.3} m{}",
            m.scenario,
            if m.success { "reached" } else { "FAILED" },
            m.time_s,
            m.path_length_m,
            m.min_clearance_m,
            m.final_position_error_m,
            m.barn_score
                .map(|b| format!("  BARN score {b:.3}"))
                .unwrap_or_default()
        );
    }
    if !single {
        let rate = all.iter().filter(|m| m.success).count() as f64 / all.len() as f64;
        let summary =
            serde_json::json!({ "scenarios": all.len(), "success_rate": rate, "runs": all });
        write_atomic(
            &out.join("summary.json"),
            serde_json::to_string_pretty(&summary)?.as_bytes(),
        )?;
        println!(
            "success rate {:.3} over {} scenarios; outputs in {}",
            rate,
            all.len(),
            out.display()
        );
    } else {
        println!("outputs in {}", out.display());
    }
    Ok(())
}

fn run_cli() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None => main_job(),
        Some("simulate") => simulate_cmd(&args[1..]),
        Some("-h" | "--help") => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => bail!("unknown command `{other}`\n{USAGE}"),
    }
}

fn main() -> ExitCode {
    match run_cli() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
