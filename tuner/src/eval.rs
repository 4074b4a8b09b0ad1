//! Scoring gains on a scenario set: every scenario in parallel (rayon), with the in-process
//! navigator or the packaged FMU. (The scenario paths and files: [`crate::files`].)

use std::path::Path;

use models::scenario::Scenario;
use navigator::Params;
use rayon::prelude::*;

use crate::cost::{self, Terms};
#[cfg(feature = "fmu-backend")]
use crate::fmu::{Fmu3Backend, FmuBackend};
use crate::gains::GainsFile;
use crate::metrics::Metrics;
use crate::sim::{End, InProcess, SimError, SimOptions, Trajectory, scenario_params, simulate};

/// Which navigator drives the plant.
#[derive(Debug)]
pub enum Backend {
    /// The navigator library, in-process (fast).
    InProcess,
    /// The packaged FMU through the `fmi` crate, one instance per thread (the
    /// `fmu-backend` feature).
    #[cfg(feature = "fmu-backend")]
    Fmu(Box<FmuBackend>),
    /// The packaged FMI 3.0 FMU through the `fmi` crate's FMI 3.0 importer, one instance
    /// per thread (the `fmu-backend` feature).
    #[cfg(feature = "fmu-backend")]
    Fmu3(Box<Fmu3Backend>),
}

impl Backend {
    /// The backend named on the command line: `in-process`, or `fmu` (FMI 2.0) or `fmu3`
    /// (FMI 3.0) with the FMU's path.
    ///
    /// `fmu` in a build without the `fmu-backend` feature is an error that says how to
    /// build with it.
    pub fn from_name(name: &str, fmu: &Path) -> Result<Self, SimError> {
        match name {
            "in-process" | "inprocess" => Ok(Self::InProcess),
            #[cfg(feature = "fmu-backend")]
            "fmu" => Ok(Self::Fmu(Box::new(FmuBackend::load(fmu)?))),
            #[cfg(feature = "fmu-backend")]
            "fmu3" => Ok(Self::Fmu3(Box::new(Fmu3Backend::load(fmu)?))),
            #[cfg(not(feature = "fmu-backend"))]
            "fmu" | "fmu3" => {
                let _ = fmu;
                Err(SimError::FmuBackendMissing)
            }
            other => Err(SimError::UnknownBackend(other.to_string())),
        }
    }

    /// The name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::InProcess => "in-process",
            #[cfg(feature = "fmu-backend")]
            Self::Fmu(_) => "fmu",
            #[cfg(feature = "fmu-backend")]
            Self::Fmu3(_) => "fmu3",
        }
    }
}

/// The robot an evaluation scores on: the profile of scenarios that name none, and the
/// run seeds (one run per scenario and seed).
#[derive(Clone, Debug, PartialEq)]
pub struct Robot {
    /// The profile.
    pub profile: models::profile::Profile,
    /// The run seeds.
    pub seeds: Vec<u64>,
    /// The clearance floor of the cost's near-miss term and of the near-collision count (m).
    pub clearance_floor_m: f64,
}

impl Robot {
    /// `profile` with the seeds `first`, `first + 1`, … (`count` of them), scored with the
    /// default clearance floor ([`cost::CLEARANCE_FLOOR_M`]).
    pub fn new(profile: models::profile::Profile, first: u64, count: usize) -> Self {
        Self {
            profile,
            seeds: (0..count as u64).map(|k| first + k).collect(),
            clearance_floor_m: cost::CLEARANCE_FLOOR_M,
        }
    }

    /// The same, scored with the clearance floor `floor_m` (m) (> 0).
    pub fn with_clearance_floor(self, floor_m: f64) -> Self {
        Self {
            clearance_floor_m: floor_m,
            ..self
        }
    }
}

/// One scenario's result.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Run {
    /// Position of the scenario in the set.
    pub index: usize,
    /// The run's seed (the robot profile's draws).
    pub seed: u64,
    /// The scenario's metrics.
    pub metrics: Metrics,
    /// The cost terms (see [`crate::cost`]).
    pub terms: Terms,
    /// The weighted cost.
    pub cost: f64,
    /// A controller error that ended the run (counted as a failure), if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// A scenario set's result.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Evaluation {
    /// The set's cost J.
    pub cost: f64,
    /// Per scenario in set order, and per seed within a scenario.
    pub runs: Vec<Run>,
}

impl Evaluation {
    /// Successes / runs.
    pub fn success_rate(&self) -> f64 {
        rate(self.runs.iter().map(|r| r.metrics.success))
    }

    /// The runs of the scenario at `index` in the set, one per seed, in seed order.
    pub fn runs_of(&self, index: usize) -> &[Run] {
        let start = self.runs.partition_point(|r| r.index < index);
        let end = self.runs.partition_point(|r| r.index <= index);
        &self.runs[start..end]
    }

    /// The mean cost of the scenario at `index` over its seeds (NaN without a run).
    pub fn mean_cost_of(&self, index: usize) -> f64 {
        let runs = self.runs_of(index);
        runs.iter().map(|r| r.cost).sum::<f64>() / runs.len() as f64
    }
}

fn rate(it: impl Iterator<Item = bool>) -> f64 {
    let (mut n, mut k) = (0usize, 0usize);
    for s in it {
        n += 1;
        k += usize::from(s);
    }
    if n == 0 { 0.0 } else { k as f64 / n as f64 }
}

/// The navigator parameters of a run: defaults, the gains, what the run's robot tells the
/// navigator ([`SimOptions::navigator_params`]), then the scenario's own parameters (a
/// scenario that fixes η, say, keeps it).
pub fn run_params(
    s: &Scenario,
    gains: &GainsFile,
    opts: &SimOptions,
    beams: usize,
) -> Result<Params, SimError> {
    let mut base = gains.apply(Params::with_beams(beams));
    for (name, value) in opts.navigator_params(s) {
        base.set_by_name(&name, value)?;
    }
    scenario_params(s, beams, Some(base))
}

/// The parameters an FMU backend sets, by name, in the order of [`run_params`].
#[cfg(feature = "fmu-backend")]
fn fmu_params(s: &Scenario, gains: &GainsFile, opts: &SimOptions) -> Vec<(String, f64)> {
    let mut params = gains.named();
    params.extend(opts.navigator_params(s));
    params.extend(s.params.iter().cloned());
    params
}

/// One closed-loop run: its trajectory and metrics, or the controller error that ended it.
pub fn run_one(
    s: &Scenario,
    gains: &GainsFile,
    backend: &Backend,
    opts: &SimOptions,
) -> Result<(Trajectory, Metrics, Option<String>), SimError> {
    let traj = match backend {
        Backend::InProcess => {
            let p = run_params(s, gains, opts, opts.lidar.beams)?;
            simulate(s, &mut InProcess::new(p)?, opts)
        }
        #[cfg(feature = "fmu-backend")]
        Backend::Fmu(f) => {
            // Checked here too, so that a bad parameter is an error, not a failed run.
            run_params(s, gains, opts, f.beams())?;
            let params = fmu_params(s, gains, opts);
            f.with_controller(&params, |c| simulate(s, c, opts))
        }
        #[cfg(feature = "fmu-backend")]
        Backend::Fmu3(f) => {
            run_params(s, gains, opts, f.beams())?;
            let params = fmu_params(s, gains, opts);
            f.with_controller(&params, |c| simulate(s, c, opts))
        }
    };
    match traj {
        Ok(t) => {
            let m = Metrics::of(s, &t);
            Ok((t, m, None))
        }
        Err(SimError::Controller(e)) => {
            let e = e.to_string();
            // A controller failure is a failed run, never a crash of the batch.
            let t = Trajectory {
                samples: Vec::new(),
                end: End::Diverged,
            };
            Ok((t, Metrics::failed(s), Some(e)))
        }
        Err(e) => Err(e),
    }
}

/// Scores `gains` on `scenarios`, one run each with `opts` (its profile and seed
/// included), in parallel; see [`evaluate_on`].
pub fn evaluate(
    scenarios: &[Scenario],
    gains: &GainsFile,
    backend: &Backend,
    opts: &SimOptions,
) -> Result<Evaluation, SimError> {
    let robot = Robot::new(opts.profile, opts.seed, 1);
    evaluate_on(scenarios, gains, backend, opts, &robot)
}

/// Scores `gains` on `scenarios` with `robot`: one run per scenario and seed, in
/// parallel, and J taken over all runs. The result does not depend on the thread count
/// (rayon keeps the order, and J is summed in order: scenario by scenario, seed by seed).
pub fn evaluate_on(
    scenarios: &[Scenario],
    gains: &GainsFile,
    backend: &Backend,
    opts: &SimOptions,
    robot: &Robot,
) -> Result<Evaluation, SimError> {
    let seeds = &robot.seeds;
    // Longest time limits first, one scenario per task, so that no thread idles at the end
    // of the batch; the results go back into set order, which alone the cost depends on.
    let mut order: Vec<(usize, usize)> = (0..scenarios.len())
        .flat_map(|i| (0..seeds.len()).map(move |k| (i, k)))
        .collect();
    order.sort_by(|&a, &b| {
        scenarios[b.0]
            .time_limit_s
            .total_cmp(&scenarios[a.0].time_limit_s)
            .then(a.cmp(&b))
    });
    let mut runs: Vec<(usize, Run)> = order
        .par_iter()
        .with_max_len(1)
        .map(|&(index, k)| {
            let s = &scenarios[index];
            let opts = SimOptions {
                seed: seeds[k],
                profile: robot.profile,
                ..*opts
            };
            let (t, metrics, error) = run_one(s, gains, backend, &opts)?;
            let terms = cost::terms(s, &t, &metrics, robot.clearance_floor_m);
            let run = Run {
                index,
                seed: seeds[k],
                cost: terms.cost(),
                metrics,
                terms,
                error,
            };
            Ok((k, run))
        })
        .collect::<Result<_, SimError>>()?;
    runs.sort_by_key(|(k, r)| (r.index, *k));
    let runs: Vec<Run> = runs.into_iter().map(|(_, r)| r).collect();
    let costs: Vec<f64> = runs.iter().map(|r| r.cost).collect();
    Ok(Evaluation {
        cost: cost::aggregate(&costs),
        runs,
    })
}
