//! The command line: commands, options, their defaults and value parsers (clap's derive
//! API). The range checks name the option, the value and the valid range.

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use navigator::Params;

/// Closed-loop simulation and gain tuning of the Kobuki APF + polar navigator.
///
/// Without a command: simulate the paper's Fig. 2 scenario in-process and print the result.
#[derive(Parser, Debug)]
#[command(name = "tuner", version, about, long_about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Cmd>,
}

#[derive(Subcommand, Debug)]
pub enum Cmd {
    /// Choose k_rho, k_alpha, k_beta, zeta, eta and q_star on the training set; write the
    /// tuned gains, a tuned FMU, the tuned system as an SSP archive, an SSP parameter set,
    /// a report and a checkpoint.
    Tune(TuneArgs),
    /// Score given gains on a scenario set, whole or one shard of it.
    Eval(EvalArgs),
    /// Join the JSON files of `eval --shard` into one result.
    Merge(MergeArgs),
    /// Closed-loop runs that write trajectory.csv, metrics.json and plot.svg per scenario.
    Simulate(SimulateArgs),
    /// Feed a recording's scans, odometry and goals back through the navigator at the
    /// recorded ticks; report where the commands differ from the recorded ones.
    Replay(ReplayArgs),
    /// Make a scenario from a recording: its scans, placed by its odometry, as obstacle
    /// circles on a grid, with the recording's start and goal.
    WorldFrom(WorldFromArgs),
}

/// Which navigator drives the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendName {
    /// The navigator library, in-process.
    #[value(alias = "inprocess")]
    InProcess,
    /// The packaged FMU through the `fmi` importer (needs the `fmu-backend` feature).
    Fmu,
    /// The packaged FMI 3.0 FMU through the `fmi` importer (needs the `fmu-backend`
    /// feature).
    Fmu3,
}

/// `--profile`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ProfileName {
    /// Exact ranges; odometry with encoder quantisation only.
    Ideal,
    /// The realistic Kobuki and RPLidar A2.
    Realistic,
}

impl ProfileName {
    /// The profile.
    pub fn profile(self) -> models::profile::Profile {
        match self {
            Self::Ideal => models::profile::Profile::Ideal,
            Self::Realistic => models::profile::Profile::Realistic,
        }
    }
}

/// Options shared by `tune` and `eval`.
#[derive(clap::Args, Debug)]
pub struct Common {
    /// Worker threads (default: one per core); results do not depend on it.
    #[arg(long, value_name = "N", value_parser = parse_threads)]
    pub threads: Option<usize>,
    /// Seed of the random numbers (tune: the search, default 1; eval: the plant's and
    /// the lidar's noise).
    #[arg(long, value_name = "S", value_parser = parse_seed)]
    pub seed: Option<u64>,
    /// The navigator that drives the plant.
    #[arg(long, value_enum, default_value = "in-process")]
    pub backend: BackendName,
    /// The robot: `ideal` (exact ranges and odometry) or `realistic` (lidar noise and
    /// dropped beams, odometry scale error, gyro bias, latency; see docs/src/plant.md). A
    /// scenario's own `profile` wins. Default: realistic for `tune`, ideal for `eval`.
    #[arg(long, value_enum, value_name = "PROFILE")]
    pub profile: Option<ProfileName>,
    /// Runs per scenario, each with its own seed of the profile's draws (seeds 1..=K, or
    /// from `--seed` for `eval`); J is taken over all runs. Default: 3 for `tune`, 1 for
    /// `eval`.
    #[arg(long, value_name = "K", value_parser = parse_seeds)]
    pub seeds: Option<usize>,
    /// The clearance floor (m): a run whose body comes closer to an obstacle is a near
    /// collision, counted by `eval` and charged by the cost's near-miss term (as a failure
    /// at a touch). Default 0.05.
    #[arg(long, value_name = "M", value_parser = parse_floor)]
    pub clearance_floor: Option<f64>,
    /// The navigator FMU for `--backend fmu` (default: <target>/fmu/KobukiNavigator.fmu)
    /// or `--backend fmu3` (default: <target>/fmu/fmi3/KobukiNavigator.fmu).
    #[arg(long, value_name = "PATH")]
    pub fmu: Option<PathBuf>,
    /// Override a navigator parameter by its FMU name in every run, after the scenario's
    /// own, e.g. --set apf.step_max=0.6 (not the six gains: they come from the search or
    /// --gains). `tune` writes the overrides into the tuned FMU and SSP beside the gains.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_set_not_gain)]
    pub overrides: Vec<(String, f64)>,
    /// Scenario TOML files, SDF worlds (BARN protocol), folders of them, or .list files.
    #[arg(value_name = "SCENARIOS")]
    pub inputs: Vec<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct TuneArgs {
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "target/tuned")]
    pub out: PathBuf,
    /// The argmin search.
    #[arg(long, value_name = "NAME", default_value = "nelder-mead", value_parser = parse_solver)]
    pub solver: tuner::search::Solver,
    /// Budget: at most this many evaluations of the training set (deterministic).
    #[arg(long, value_name = "N", default_value_t = 150, value_parser = parse_evals)]
    pub evals: usize,
    /// Budget: at most this much wall time, in seconds (where it stops then depends on the
    /// machine).
    #[arg(long, value_name = "S", value_parser = parse_time)]
    pub time: Option<f64>,
    /// Continue from DIR/checkpoint.jsonl (same solver, seed, backend and scenarios).
    #[arg(long)]
    pub resume: bool,
    /// Search a gain on [LO, HI] instead of its default interval (for k_alpha: the margin
    /// k_alpha - k_rho). Repeatable. `tune` names the gains that end within 1 % of a bound.
    #[arg(long = "bounds", value_name = "NAME=LO:HI", value_parser = parse_bounds)]
    pub bounds: Vec<(String, f64, f64)>,
    #[command(flatten)]
    pub common: Common,
}

#[derive(clap::Args, Debug)]
pub struct EvalArgs {
    /// The gains file to score (e.g. target/tuned/gains.json).
    #[arg(long, value_name = "FILE", required = true)]
    pub gains: PathBuf,
    /// Write every run's metrics, cost terms and the summary to this file.
    #[arg(long, value_name = "OUT")]
    pub json: Option<PathBuf>,
    /// Run only scenarios I, I+N, I+2N, ... of the expanded, sorted list.
    #[arg(long, value_name = "I/N", default_value = "0/1", value_parser = parse_shard)]
    pub shard: (usize, usize),
    #[command(flatten)]
    pub common: Common,
}

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The merged result.
    #[arg(long, value_name = "OUT", required = true)]
    pub json: PathBuf,
    /// The shard files written by `eval --shard I/N --json`.
    #[arg(value_name = "SHARD.json", required = true)]
    pub inputs: Vec<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// Scenario TOML files, SDF worlds, folders of them, or .list files.
    #[arg(value_name = "SCENARIO", required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output folder (one subfolder per scenario when there are several).
    #[arg(long, value_name = "DIR", default_value = "target/simulate")]
    pub out: PathBuf,
    /// Override a navigator parameter by its FMU name, e.g. --set escape.enabled=false.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_set)]
    pub overrides: Vec<(String, f64)>,
    /// The robot (a scenario's own `profile` wins).
    #[arg(long, value_enum, value_name = "PROFILE", default_value = "ideal")]
    pub profile: ProfileName,
    /// The seed of the profile's draws.
    #[arg(long, value_name = "S", default_value_t = 1, value_parser = parse_seed)]
    pub seed: u64,
    /// Also write the run as an MCAP recording with ROS 2 channels (/scan, /odom,
    /// /ground_truth, /goal_pose, /cmd_vel, /navigator/status, /navigator/markers), which
    /// Foxglove and ros2 bag open. One scenario only.
    #[arg(long, value_name = "FILE")]
    pub mcap: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// The MCAP recording (kobuki-navigator-node --record, or tuner simulate --mcap).
    #[arg(value_name = "FILE")]
    pub input: PathBuf,
    /// Which navigator replays it: in-process, or the FMU (fmu: FMI 2.0 only).
    #[arg(long, value_enum, default_value = "in-process")]
    pub backend: BackendName,
    /// The navigator FMU for `--backend fmu` (default: <target>/fmu/KobukiNavigator.fmu).
    #[arg(long, value_name = "PATH")]
    pub fmu: Option<PathBuf>,
    /// Replay with these six gains instead of the recorded ones (a what-if).
    #[arg(long, value_name = "FILE")]
    pub gains: Option<PathBuf>,
    /// Replay with a navigator parameter or node setting by name instead of the recorded
    /// one, e.g. --set escape.enabled=false or --set rate=10 (a what-if).
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_set_replay)]
    pub overrides: Vec<(String, f64)>,
    /// Where to write the replayed commands (default: FILE with `.replay.mcap` for its
    /// extension, beside it).
    #[arg(long, value_name = "OUT")]
    pub out: Option<PathBuf>,
    /// Exit with status 1 when a replayed command differs from the recorded one.
    #[arg(long)]
    pub check: bool,
}

#[derive(clap::Args, Debug)]
pub struct WorldFromArgs {
    /// The MCAP recording (kobuki-navigator-node --record, or tuner simulate --mcap).
    #[arg(value_name = "FILE")]
    pub input: PathBuf,
    /// The scenario to write; its world goes beside it as <stem>-world.toml (default:
    /// FILE's stem with -scenario.toml, beside it).
    #[arg(long, value_name = "SCENARIO.toml")]
    pub out: Option<PathBuf>,
    /// The grid's cell size; each obstacle circle has half this radius.
    #[arg(long, value_name = "M", default_value_t = 0.05, value_parser = parse_resolution)]
    pub resolution: f64,
    /// The returns a cell needs to be an obstacle (more ignores stray returns).
    #[arg(long, value_name = "N", default_value_t = 2, value_parser = parse_min_hits)]
    pub min_hits: usize,
    /// The scenario's position tolerance.
    #[arg(long, value_name = "M", default_value_t = 0.1, value_parser = parse_tolerance)]
    pub tolerance: f64,
    /// The scenario's time limit (default: twice the recording's duration, at least 60 s).
    #[arg(long, value_name = "S", value_parser = parse_time_limit)]
    pub time_limit: Option<f64>,
}

/// `--resolution`: (0, 1] m.
fn parse_resolution(v: &str) -> Result<f64, String> {
    positive_up_to(v, "--resolution", 1.0, "(0, 1] m")
}

/// `--min-hits`: 1 to 1000.
fn parse_min_hits(v: &str) -> Result<usize, String> {
    whole_in(v, "--min-hits", 1, 1000)
}

/// `--tolerance`: (0, 10] m.
fn parse_tolerance(v: &str) -> Result<f64, String> {
    positive_up_to(v, "--tolerance", 10.0, "(0, 10] m")
}

/// `--time-limit`: (0, 1e6] s.
fn parse_time_limit(v: &str) -> Result<f64, String> {
    positive_up_to(v, "--time-limit", 1e6, "(0, 1e6] s")
}

/// `--set` of `replay`: a navigator parameter ([`parse_set`]) or one of the node's settings.
fn parse_set_replay(text: &str) -> Result<(String, f64), String> {
    let (name, v) = text
        .split_once('=')
        .ok_or_else(|| format!("--set `{text}`: expected NAME=VALUE"))?;
    let name = name.trim();
    let Some(setting) = ros2_control_loop::settings::by_name(name) else {
        return parse_set(text);
    };
    setting
        .parse(v)
        .map(|x| (name.to_string(), x))
        .map_err(|e| format!("--set `{text}`: the node setting {e}"))
}

/// `--threads`: 1 to 1024.
fn parse_threads(v: &str) -> Result<usize, String> {
    whole_in(v, "--threads", 1, 1024)
}

/// `--seed`: any u64.
fn parse_seed(v: &str) -> Result<u64, String> {
    v.parse()
        .map_err(|_| format!("--seed {v} is invalid: expected an integer in [0, 2^64)"))
}

/// `--evals`: at least 1.
fn parse_evals(v: &str) -> Result<usize, String> {
    v.parse()
        .ok()
        .filter(|n| *n >= 1)
        .ok_or_else(|| format!("--evals {v} is invalid: valid range is >= 1"))
}

/// `--seeds`: a whole number in [1, 1000].
fn parse_seeds(v: &str) -> Result<usize, String> {
    whole_in(v, "--seeds", 1, 1000)
}

/// `--clearance-floor`: a distance in (0, 1] m.
fn parse_floor(v: &str) -> Result<f64, String> {
    positive_up_to(v, "--clearance-floor", 1.0, "(0, 1] m")
}

/// `v` as a number in (0, `max`] for `option`, or the error naming the option, the value
/// and `range`, the interval as the error shows it.
fn positive_up_to(v: &str, option: &str, max: f64, range: &str) -> Result<f64, String> {
    v.parse::<f64>()
        .ok()
        .filter(|x| x.is_finite() && *x > 0.0 && *x <= max)
        .ok_or_else(|| format!("{option} {v} is invalid: valid range is {range}"))
}

/// `v` as a whole number in [`lo`, `hi`] for `option`, or the error naming them.
fn whole_in(v: &str, option: &str, lo: usize, hi: usize) -> Result<usize, String> {
    v.parse()
        .ok()
        .filter(|n| (lo..=hi).contains(n))
        .ok_or_else(|| format!("{option} {v} is invalid: valid range is [{lo}, {hi}]"))
}

/// `--time`: a positive, finite number of seconds.
fn parse_time(v: &str) -> Result<f64, String> {
    v.parse::<f64>()
        .ok()
        .filter(|t| t.is_finite() && *t > 0.0)
        .ok_or_else(|| format!("--time {v} is invalid: valid range is > 0 s"))
}

/// `NAME=LO:HI` of `--bounds`.
fn parse_bounds(text: &str) -> Result<(String, f64, f64), String> {
    let bad = || format!("--bounds `{text}` is invalid: expected NAME=LO:HI, e.g. k_rho=0.2:2.5");
    let (name, range) = text.split_once('=').ok_or_else(bad)?;
    let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
    let num = |v: &str| v.trim().parse::<f64>().map_err(|_| bad());
    let (lo, hi) = (num(lo)?, num(hi)?);
    tuner::gains::Space::default().with_bound(name.trim(), lo, hi)?;
    Ok((name.trim().to_string(), lo, hi))
}

/// `--solver`: a search by its name.
fn parse_solver(v: &str) -> Result<tuner::search::Solver, tuner::search::SearchError> {
    tuner::search::Solver::from_name(v)
}

/// `NAME=VALUE`, with a navigator parameter name and a number (`true`/`false` for Booleans).
fn parse_set(text: &str) -> Result<(String, f64), String> {
    let (name, value) = text
        .split_once('=')
        .ok_or_else(|| format!("--set `{text}`: expected NAME=VALUE"))?;
    let v = match value.trim() {
        "true" => 1.0,
        "false" => 0.0,
        v => v
            .parse::<f64>()
            .map_err(|_| format!("--set `{text}`: `{v}` is not a number"))?,
    };
    let name = name.trim().to_string();
    Params::default()
        .set_by_name(&name, v)
        .map_err(|e| e.to_string())?;
    Ok((name, v))
}

/// `--set` of `tune` and `eval`: [`parse_set`], but not one of the six gains.
fn parse_set_not_gain(text: &str) -> Result<(String, f64), String> {
    let (name, v) = parse_set(text)?;
    if navigator::params::GAINS.contains(&name.as_str()) {
        return Err(format!(
            "--set `{text}`: `{name}` is one of the six gains, which come from the search (tune) or --gains (eval)"
        ));
    }
    Ok((name, v))
}

/// `I/N` with 0 ≤ I < N.
fn parse_shard(v: &str) -> Result<(usize, usize), String> {
    let bad = || format!("--shard {v} is invalid: expected I/N with 0 <= I < N");
    let (i, n) = v.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}
