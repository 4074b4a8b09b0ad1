//! `cargo run --release -p tuner [-- COMMAND …]`
//!
//! * no command: the paper's Fig. 2 scenario, in-process, printed;
//! * `tune`: choose the six gains on the training set (argmin, rayon), write them, a tuned
//!   FMU, the tuned SSP archive, an SSP parameter set and a report;
//! * `eval`: score given gains on any scenario set, whole or one shard of it;
//! * `merge`: join shard results into one;
//! * `simulate`: closed-loop runs that write `trajectory.csv`, `metrics.json` and `plot.svg`.
//!
//! The options are [`cli`]'s.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use models::profile::Profile;
use models::scenario::Scenario;
use navigator::Params;
use rayon::prelude::*;
use tuner::batch::{EvalReport, RunRecord, Summary};
use tuner::metrics::{Metrics, trajectory_csv};
use tuner::sim::SimOptions;
use tuner::{InProcess, plot, simulate};

mod cli;

use cli::{
    BackendName, Cli, Cmd, Common, EvalArgs, MergeArgs, ReplayArgs, SimulateArgs, TuneArgs,
    WorldFromArgs,
};

/// The Fig. 2 scenario, built in, so that the main job needs no file.
const FIG2: &str = models::PAPER_FIG2_SCENARIO;

fn main_job() -> Result<()> {
    let scenario = Scenario::from_toml(FIG2, Path::new("paper-fig2.toml"))?;
    let (traj, m, _) = run(&scenario, &[], &SimOptions::default(), None)?;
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
    opts: &SimOptions,
    mcap: Option<&Path>,
) -> Result<(tuner::Trajectory, Metrics, Params)> {
    let defaults = tuner::gains::GainsFile::defaults();
    let mut params = tuner::eval::run_params(scenario, &defaults, opts, opts.lidar.beams)?;
    for (name, value) in overrides {
        params.set_by_name(name, *value)?;
    }
    params.validate().context("with the --set values")?;
    let mut ctl = InProcess::new(params)?;
    let traj = match mcap {
        None => simulate(scenario, &mut ctl, opts)?,
        Some(path) => tuner::recording::simulate_recorded(path, scenario, &mut ctl, opts, &params)?,
    };
    let m = Metrics::of(scenario, &traj);
    Ok((traj, m, params))
}

fn write_atomic(path: &Path, data: &[u8]) -> Result<()> {
    Ok(tuner::files::write_atomic(path, data)?)
}

fn expand(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    Ok(tuner::files::expand(paths)?)
}

fn simulate_cmd(args: SimulateArgs) -> Result<()> {
    let SimulateArgs {
        inputs,
        out,
        overrides,
        profile,
        seed,
        mcap,
    } = args;
    let opts = SimOptions {
        profile: profile.profile(),
        seed,
        ..SimOptions::default()
    };
    let files = expand(&inputs)?;
    let scenarios = tuner::files::load_all(&files)?;
    let single = scenarios.len() == 1;
    if mcap.is_some() && !single {
        bail!(
            "--mcap FILE records one scenario; {} were given: simulate each on its own",
            scenarios.len()
        );
    }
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
                let (traj, m, params) = run(s, &overrides, &opts, mcap.as_deref())?;
                write_atomic(
                    &dir.join("trajectory.csv"),
                    trajectory_csv(&traj).as_bytes(),
                )?;
                write_atomic(
                    &dir.join("metrics.json"),
                    serde_json::to_string_pretty(&m)?.as_bytes(),
                )?;
                let svg = dir.join("plot.svg");
                plot::write_svg(&dir.join("plot.partial.svg"), s, &params, &traj, &m)?;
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
            "{:<28} {:<9} t = {:6.1} s  path {:6.2} m  min clearance {:6.3} m  final error {:.3} m{}{}",
            m.scenario,
            if m.success { "reached" } else { "FAILED" },
            m.time_s,
            m.path_length_m,
            m.min_clearance_m,
            m.final_position_error_m,
            m.barn_score
                .map(|b| format!("  BARN score {b:.3}"))
                .unwrap_or_default(),
            failure_reason(m)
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

/// The shipped scenario sets, beside this crate's sources.
fn set_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("sets")
        .join(name)
}

/// Where the packager put `KobukiNavigator.fmu`: `<target>/fmu`, beside this executable's
/// profile folder.
fn default_fmu() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|e| e.parent()?.parent().map(Path::to_path_buf))
        .unwrap_or_else(|| PathBuf::from("target"))
        .join("fmu")
        .join(format!("{}.fmu", navigator::interface::MODEL_IDENTIFIER))
}

impl Common {
    fn pool(&self) -> Result<rayon::ThreadPool> {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(n) = self.threads {
            b = b.num_threads(n);
        }
        b.build().context("starting the thread pool")
    }

    fn scenarios(&self, default_set: &str) -> Result<(Vec<PathBuf>, Vec<Scenario>)> {
        let inputs = if self.inputs.is_empty() {
            vec![set_file(default_set)]
        } else {
            self.inputs.clone()
        };
        let files = expand(&inputs)?;
        if files.is_empty() {
            bail!("no scenarios found in {inputs:?}");
        }
        let mut scenarios = tuner::files::load_all(&files)?;
        for s in &mut scenarios {
            s.params.extend(self.overrides.iter().cloned());
        }
        Ok((files, scenarios))
    }

    fn backend(&self) -> Result<tuner::eval::Backend> {
        let name = match self.backend {
            BackendName::InProcess => "in-process",
            BackendName::Fmu => "fmu",
            BackendName::Fmu3 => "fmu3",
        };
        Ok(tuner::eval::Backend::from_name(name, &self.fmu_path())?)
    }

    /// `--profile` and `--seeds`, or the command's defaults; the seeds count from `first`.
    fn robot(&self, profile: Profile, first: u64, seeds: usize) -> tuner::eval::Robot {
        tuner::eval::Robot::new(
            self.profile.map_or(profile, |p| p.profile()),
            first,
            self.seeds.unwrap_or(seeds),
        )
        .with_clearance_floor(
            self.clearance_floor
                .unwrap_or(tuner::cost::CLEARANCE_FLOOR_M),
        )
    }

    /// `--fmu`, or where the packager put the navigator FMU of the backend's FMI version.
    fn fmu_path(&self) -> PathBuf {
        self.fmu.clone().unwrap_or_else(|| {
            let fmi2 = default_fmu();
            match (self.backend, fmi2.parent(), fmi2.file_name()) {
                (BackendName::Fmu3, Some(dir), Some(name)) => dir.join("fmi3").join(name),
                _ => fmi2,
            }
        })
    }
}

fn tune_cmd(args: TuneArgs) -> Result<()> {
    use tuner::search::{self, Budget, Search};
    let started = std::time::Instant::now();
    let TuneArgs {
        out,
        solver,
        evals: evaluations,
        time: wall_s,
        resume,
        bounds,
        common,
    } = args;
    let seed = common.seed.unwrap_or(1);
    let mut space = tuner::gains::Space::default();
    for (name, lo, hi) in &bounds {
        space = space
            .with_bound(name, *lo, *hi)
            .map_err(anyhow::Error::msg)?;
    }
    let (files, scenarios) = common.scenarios("train.list")?;
    let backend = common.backend()?;
    let base_fmu = common.fmu_path();
    if !base_fmu.is_file() {
        bail!(
            "{}: the packaged FMU is needed for the tuned FMU: run `cargo run --release -p fmu-packager --bin package` first",
            base_fmu.display()
        );
    }
    let pool = common.pool()?;
    let threads = pool.current_num_threads();
    let opts = SimOptions::default();
    let robot = common.robot(Profile::Realistic, 1, 3);
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    let header = tuner::checkpoint::header(
        &solver.name(),
        seed,
        &names,
        backend.name(),
        &robot,
        &common.overrides,
        &space,
    );
    let checkpoint = out.join("checkpoint.jsonl");
    if resume && !checkpoint.is_file() {
        bail!("--resume: {} does not exist", checkpoint.display());
    }
    println!(
        "tuning on {} scenarios × {} seeds of the {} robot with {} ({} evaluations{}), {} backend, {threads} threads, seed {seed}",
        scenarios.len(),
        robot.seeds.len(),
        robot.profile.name(),
        solver.name(),
        evaluations,
        wall_s.map(|w| format!(" or {w} s")).unwrap_or_default(),
        backend.name()
    );
    pool.install(|| -> Result<()> {
        let before = tuner::eval::evaluate_on(
            &scenarios,
            &tuner::gains::GainsFile::defaults(),
            &backend,
            &opts,
            &robot,
        )?;
        println!(
            "defaults: cost J = {:.4}, success {:.3}",
            before.cost,
            before.success_rate()
        );
        let bar = ProgressBar::new(evaluations as u64);
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} evaluations {msg}")
                .expect("valid template"),
        );
        let bar2 = bar.clone();
        let eval = |g: &tuner::gains::GainsFile| {
            tuner::eval::evaluate_on(&scenarios, g, &backend, &opts, &robot).map(|e| e.cost)
        };
        let outcome = search::run(
            Search {
                solver,
                budget: Budget {
                    evaluations,
                    wall_s,
                },
                seed,
                checkpoint: Some((checkpoint.clone(), header)),
                resume,
                space,
                on_record: Box::new(move |_, best| {
                    bar2.inc(1);
                    bar2.set_message(format!("best J = {:.4}", best.cost));
                }),
            },
            &eval,
        )
        ?;
        bar.finish_and_clear();
        let after =
            tuner::eval::evaluate_on(&scenarios, &outcome.gains(), &backend, &opts, &robot)?;
        if after.cost.to_bits() != outcome.best.cost.to_bits() {
            bail!(
                "internal error: the best gains re-evaluate to J = {} instead of {}",
                after.cost,
                outcome.best.cost
            );
        }
        println!(
            "tuned:    cost J = {:.4}, success {:.3}, after {} evaluations ({} from the checkpoint; {})",
            after.cost,
            after.success_rate(),
            outcome.history.len(),
            outcome.replayed,
            outcome.stop
        );
        for (c, x, bound) in outcome.space.near_bounds(&outcome.gains(), 0.01) {
            println!(
                "at a bound: {} = {x:.4} is within 1 % of the search box's end {bound} ([{}, {}]); widen it with --bounds {}=LO:HI",
                c.label(),
                c.lo,
                c.hi,
                c.name
            );
        }
        tuner::report::write_outputs(
            &out,
            &base_fmu,
            &tuner::report::Tuned {
                scenarios: &scenarios,
                solver,
                seed,
                budget_evaluations: evaluations,
                outcome: &outcome,
                before: &before,
                after: &after,
                backend: &backend,
                wall_s: started.elapsed().as_secs_f64(),
                threads,
                robot: &robot,
                overrides: &common.overrides,
            },
        )
        ?;
        println!("{}", outcome.gains().to_json().trim_end());
        println!(
            "wrote gains.json, ros2_params.yaml, KobukiNavigator.fmu, KobukiNavigation.ssp, gains.ssv, report.json, report.md in {} ({:.0} s)",
            out.display(),
            started.elapsed().as_secs_f64()
        );
        Ok(())
    })
}

fn eval_cmd(args: EvalArgs) -> Result<()> {
    let EvalArgs {
        gains: gains_file,
        json,
        shard,
        common,
    } = args;
    let gains = tuner::gains::GainsFile::load(&gains_file)?;
    let (files, scenarios) = common.scenarios("eval.list")?;
    let total = scenarios.len();
    let picked: Vec<usize> = (0..total).filter(|i| i % shard.1 == shard.0).collect();
    let mine: Vec<Scenario> = picked.iter().map(|&i| scenarios[i].clone()).collect();
    let opts = SimOptions::default();
    let robot = common.robot(Profile::Ideal, common.seed.unwrap_or(1), 1);
    let backend = common.backend()?;
    let ev = common
        .pool()?
        .install(|| tuner::eval::evaluate_on(&mine, &gains, &backend, &opts, &robot))?;
    let runs: Vec<RunRecord> = ev
        .runs
        .iter()
        .map(|r| RunRecord::new(r, picked[r.index], &files[picked[r.index]]))
        .collect();
    for r in &ev.runs {
        let m = &r.metrics;
        let seed = if robot.seeds.len() > 1 {
            format!(" seed {:<3}", r.seed)
        } else {
            String::new()
        };
        println!(
            "{:<28}{seed} {:<9} t = {:6.1} s  min clearance {:6.3} m  final error {:.3} m  cost {:.3}{}{}",
            m.scenario,
            if m.success { "reached" } else { "FAILED" },
            m.time_s,
            m.min_clearance_m,
            m.final_position_error_m,
            r.cost,
            m.barn_score
                .map(|b| format!("  BARN score {b:.3}"))
                .unwrap_or_default(),
            failure_reason(m)
        );
    }
    let summary = Summary::of(&runs, robot.clearance_floor_m);
    println!("{summary}");
    if let Some(path) = json {
        let doc = EvalReport {
            gains,
            backend: Some(backend.name().to_string()),
            profile: Some(robot.profile.name().to_string()),
            seeds: Some(robot.seeds.clone()),
            shard: format!("{}/{}", shard.0, shard.1),
            scenarios_total: total,
            summary,
            runs,
        };
        write_atomic(&path, serde_json::to_string_pretty(&doc)?.as_bytes())?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn merge_cmd(args: MergeArgs) -> Result<()> {
    let MergeArgs { json, inputs } = args;
    let mut shards = Vec::new();
    for p in &inputs {
        let text =
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
        let doc: EvalReport = serde_json::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{}:{}:{}: {e}", p.display(), e.line(), e.column()))?;
        shards.push((p.display().to_string(), doc));
    }
    let merged = EvalReport::merge(shards)?;
    println!("{}", merged.summary);
    write_atomic(&json, serde_json::to_string_pretty(&merged)?.as_bytes())?;
    println!("wrote {}", json.display());
    Ok(())
}

fn run_cli(cli: Cli) -> Result<()> {
    match cli.command {
        None => main_job(),
        Some(Cmd::Simulate(a)) => simulate_cmd(a),
        Some(Cmd::Tune(a)) => tune_cmd(a),
        Some(Cmd::Eval(a)) => eval_cmd(a),
        Some(Cmd::Merge(a)) => merge_cmd(a),
        Some(Cmd::Replay(a)) => replay_cmd(a),
        Some(Cmd::WorldFrom(a)) => world_from_cmd(a),
    }
}

/// The file beside `input` named by its stem and `suffix`.
fn beside(input: &Path, suffix: &str) -> PathBuf {
    let stem = input
        .file_stem()
        .map_or_else(|| "recording".into(), |s| s.to_string_lossy().into_owned());
    input.with_file_name(format!("{stem}{suffix}"))
}

/// `tuner replay`: the report on stdout; with `--check`, an error when a command differs.
fn replay_cmd(args: ReplayArgs) -> Result<()> {
    let rec = ros2_bag::read(&args.input)?;
    let mut overrides = Vec::new();
    if let Some(g) = &args.gains {
        overrides.extend(tuner::gains::GainsFile::load(g)?.named());
    }
    overrides.extend(args.overrides.iter().cloned());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| beside(&args.input, ".replay.mcap"));
    if out == args.input {
        bail!("--out {} is the recording itself", out.display());
    }
    let report = match args.backend {
        BackendName::InProcess => {
            tuner::replay::replay(&rec, InProcess::from_names, &overrides, Some(&out))?
        }
        #[cfg(feature = "fmu-backend")]
        BackendName::Fmu => {
            let fmu = args.fmu.clone().unwrap_or_else(default_fmu);
            tuner::replay::replay(
                &rec,
                |p| {
                    ros2_control_loop::fmu::FmuNavigator::load(&fmu, "replay", p.to_vec())
                        .map_err(|e| format!("{e:#}"))
                },
                &overrides,
                Some(&out),
            )?
        }
        #[cfg(not(feature = "fmu-backend"))]
        BackendName::Fmu => return Err(tuner::sim::SimError::FmuBackendMissing.into()),
        BackendName::Fmu3 => bail!(
            "--backend fmu3: replay steps the FMI 2.0 FMU (--backend fmu) or the navigator in-process"
        ),
    };
    println!("{report}");
    println!("replayed commands in {}", out.display());
    if args.check && report.first.is_some() {
        bail!("--check: the replayed commands differ from the recorded ones");
    }
    Ok(())
}

/// `tuner world-from`: writes the scenario and its world, and says what went in.
fn world_from_cmd(args: WorldFromArgs) -> Result<()> {
    let rec = ros2_bag::read(&args.input)?;
    if let Some(why) = &rec.truncated {
        println!("truncated recording: {why}; using what is there");
    }
    let options = tuner::world_from::Options {
        resolution_m: args.resolution,
        min_hits: args.min_hits,
        position_tolerance_m: args.tolerance,
        time_limit_s: args.time_limit,
        ..Default::default()
    };
    let made = tuner::world_from::world_from(&rec, &options)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| beside(&args.input, "-scenario.toml"));
    let source = args.input.file_name().map_or_else(
        || "a recording".into(),
        |n| n.to_string_lossy().into_owned(),
    );
    made.write(&out, &source)?;
    println!(
        "{} scans, {} returns: {} obstacle circles of radius {} m ({} cells under the body's path left free); start ({:.3}, {:.3}), goal ({:.3}, {:.3})",
        made.scans,
        made.points,
        made.circles.len(),
        args.resolution / 2.0,
        made.carved,
        made.start.0,
        made.start.1,
        made.goal.0,
        made.goal.1
    );
    println!("scenario in {}", out.display());
    Ok(())
}

/// Why a failed run failed, for its line: empty for a success.
fn failure_reason(m: &Metrics) -> String {
    if m.success {
        String::new()
    } else {
        format!("  ({})", m.end.describe())
    }
}

fn main() -> ExitCode {
    // Like other Unix tools: `tuner simulate … | head` ends quietly when the reader stops.
    #[cfg(unix)]
    // SAFETY: restoring the default action of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // clap prints --help, --version and usage errors itself (exit 0, or 2 for an error).
    let cli = Cli::parse();
    match run_cli(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
