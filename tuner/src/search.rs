//! The searches over the six gains, through argmin: Nelder–Mead (the default), particle
//! swarm, and a seeded multi-start of Nelder–Mead.
//!
//! The searches run on the transformed space of [`crate::gains`], so every candidate is a
//! stable gain set. The budget is a number of evaluations (deterministic) and, optionally,
//! a wall time (not deterministic: where it stops depends on the machine). Every
//! evaluation is appended to a checkpoint file as it completes; `--resume` replays the
//! search, taking the costs of evaluations already in the checkpoint instead of running
//! them again. Because the searches are deterministic, the replay follows the same path and
//! nothing is lost.
//!
//! Determinism: candidate sets (a swarm's generation) are evaluated in parallel with rayon
//! but recorded in candidate order; each evaluation runs its scenarios in parallel and sums
//! them in scenario order; random numbers come from seeded generators only. The result is
//! bitwise identical for any thread count.

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::checkpoint::{self, CheckpointError, Known};
use crate::gains::{GainsFile, Space};
use crate::sim::SimError;

/// Why a search could not run or finish.
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    /// An unknown solver name.
    #[error("--solver `{name}` is invalid: valid values are {valid}")]
    UnknownSolver {
        /// The name given.
        name: String,
        /// The valid names.
        valid: String,
    },
    /// Fewer evaluations than the solver needs to start.
    #[error(
        "the budget of {evaluations} evaluations is too small for {solver}: valid range is >= {least}"
    )]
    BudgetTooSmall {
        /// The budget given.
        evaluations: usize,
        /// The solver's name.
        solver: String,
        /// What it needs.
        least: usize,
    },
    /// The checkpoint.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// An evaluation failed.
    #[error(transparent)]
    Eval(SimError),
    /// The search itself failed.
    #[error("the search failed: {0}")]
    Failed(String),
}

/// Which search; its command-line name is clap's kebab-case of the variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Solver {
    /// Nelder–Mead from the defaults (initial simplex: steps of 1 in each coordinate).
    NelderMead,
    /// Particle swarm over z ∈ [−4, 4]⁶, 12 particles, seeded.
    #[value(alias = "pso")]
    ParticleSwarm,
    /// Nelder–Mead from 4 starts (the defaults, then 3 seeded random points in [−2.5, 2.5]⁶),
    /// a quarter of the budget each.
    MultiStart,
}

impl Solver {
    /// From the command-line name (or an alias).
    pub fn from_name(s: &str) -> Result<Self, SearchError> {
        <Self as clap::ValueEnum>::from_str(s, false).map_err(|_| SearchError::UnknownSolver {
            name: s.to_string(),
            valid: Self::names().join(", "),
        })
    }

    /// The command-line name.
    pub fn name(self) -> String {
        clap::ValueEnum::to_possible_value(&self)
            .expect("no variant is skipped")
            .get_name()
            .to_owned()
    }

    /// Every command-line name, in declaration order.
    pub fn names() -> Vec<String> {
        <Self as clap::ValueEnum>::value_variants()
            .iter()
            .map(|s| s.name())
            .collect()
    }

    /// The fewest evaluations the search needs to start: Nelder–Mead evaluates its whole
    /// initial simplex before its first step.
    fn least_evaluations(self) -> usize {
        match self {
            Solver::NelderMead => SIMPLEX,
            Solver::ParticleSwarm => 1,
            Solver::MultiStart => 4 * SIMPLEX,
        }
    }
}

/// How much a search may spend.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// Cost evaluations (each one runs the whole scenario set).
    pub evaluations: usize,
    /// Wall time (s), if limited.
    pub wall_s: Option<f64>,
}

/// One evaluated candidate.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Record {
    /// 0-based evaluation number.
    pub index: usize,
    /// The point in the search space.
    pub z: [f64; 6],
    /// The set's cost J.
    pub cost: f64,
}

/// What a search found.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Every evaluation, in order.
    pub history: Vec<Record>,
    /// The best evaluation (lowest cost; the earliest among equals).
    pub best: Record,
    /// How many evaluations came from the checkpoint instead of being run.
    pub replayed: usize,
    /// Why the search stopped.
    pub stop: String,
    /// The space searched.
    pub space: Space,
}

impl Outcome {
    /// The best gains.
    pub fn gains(&self) -> GainsFile {
        self.space.from_z(&self.best.z)
    }
}

/// Points in a Nelder–Mead simplex over six coordinates.
const SIMPLEX: usize = 7;

/// The budget is spent: the search stops (not an error).
#[derive(Debug, thiserror::Error)]
#[error("budget spent")]
struct BudgetSpent;

/// Everything the objective keeps between calls.
struct Ledger<'a> {
    history: Vec<Record>,
    /// Costs from the checkpoint, by z's bits.
    known: Known,
    replayed: usize,
    /// The first evaluation error.
    error: Option<SimError>,
    /// The budget ran out (evaluations or wall time).
    spent: bool,
    /// Evaluations allowed in total for the current phase.
    limit: usize,
    checkpoint: Option<checkpoint::Writer>,
    started: Instant,
    on_record: OnRecord<'a>,
}

/// The argmin problem: z ↦ J(gains(z)).
struct Objective<'a, 'b> {
    eval: &'a Eval<'a>,
    space: Space,
    ledger: &'a Mutex<Ledger<'b>>,
    wall_s: Option<f64>,
}

fn bits(z: &[f64]) -> [u64; 6] {
    let mut b = [0u64; 6];
    for (o, v) in b.iter_mut().zip(z) {
        *o = v.to_bits();
    }
    b
}

impl Objective<'_, '_> {
    fn batch(&self, zs: &[&Vec<f64>]) -> Result<Vec<f64>, argmin::core::Error> {
        let (take, known): (usize, Vec<Option<f64>>) = {
            let l = self.ledger.lock().expect("ledger");
            let left = l.limit.saturating_sub(l.history.len());
            let late = self
                .wall_s
                .is_some_and(|w| l.started.elapsed().as_secs_f64() >= w);
            let take = if late { 0 } else { left.min(zs.len()) };
            let known = zs[..take]
                .iter()
                .map(|z| l.known.get(&bits(z)).map(|c| f64::from_bits(*c)))
                .collect();
            (take, known)
        };
        if take == 0 {
            self.ledger.lock().expect("ledger").spent = true;
            return Err(BudgetSpent.into());
        }
        let costs: Vec<f64> = zs[..take]
            .par_iter()
            .zip(&known)
            .map(|(z, k)| match k {
                Some(c) => Ok(*c),
                None => (self.eval)(&self.space.from_z(z)),
            })
            .collect::<Result<_, SimError>>()
            .map_err(|e| {
                let message = e.to_string();
                if let Ok(mut l) = self.ledger.lock() {
                    l.error.get_or_insert(e);
                }
                argmin::core::Error::msg(message)
            })?;
        let mut l = self.ledger.lock().expect("ledger");
        for ((z, c), k) in zs[..take].iter().zip(&costs).zip(&known) {
            let mut zz = [0.0; 6];
            zz.copy_from_slice(z);
            let r = Record {
                index: l.history.len(),
                z: zz,
                cost: *c,
            };
            if k.is_some() {
                l.replayed += 1;
            } else if let Some(f) = l.checkpoint.as_mut() {
                f.append(bits(z), c.to_bits())
                    .map_err(|e| argmin::core::Error::msg(format!("checkpoint: {e}")))?;
            }
            l.history.push(r);
            let best = *best_of(&l.history).expect("not empty");
            (l.on_record)(&r, &best);
        }
        if take < zs.len() {
            l.spent = true;
            return Err(BudgetSpent.into());
        }
        Ok(costs)
    }
}

impl CostFunction for Objective<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, z: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok(self.batch(&[z])?[0])
    }

    /// A swarm's generation at once, in parallel with rayon, recorded in order.
    fn bulk_cost<P>(&self, zs: &[P]) -> Result<Vec<f64>, argmin::core::Error>
    where
        P: std::borrow::Borrow<Vec<f64>> + argmin::core::SyncAlias,
    {
        let refs: Vec<&Vec<f64>> = zs.iter().map(|p| p.borrow()).collect();
        self.batch(&refs)
    }
}

fn best_of(h: &[Record]) -> Option<&Record> {
    h.iter().reduce(|a, b| if b.cost < a.cost { b } else { a })
}

/// The cost of a gain set: the scenario set's J, or the error that stopped a run.
pub type Eval<'a> = dyn Fn(&GainsFile) -> Result<f64, SimError> + Sync + 'a;

/// Called after every evaluation with it and the best so far (e.g. a progress bar).
pub type OnRecord<'a> = Box<dyn FnMut(&Record, &Record) + Send + 'a>;

/// Settings of one search.
pub struct Search<'a> {
    /// Which search.
    pub solver: Solver,
    /// Its budget.
    pub budget: Budget,
    /// Seed of every random choice.
    pub seed: u64,
    /// The checkpoint file and its header, if any.
    pub checkpoint: Option<(PathBuf, String)>,
    /// Continue from the checkpoint instead of starting it afresh.
    pub resume: bool,
    /// Called after every evaluation with it and the best so far.
    pub on_record: OnRecord<'a>,
    /// The space to search.
    pub space: Space,
}

/// Runs the search with `eval` as the cost of a gain set.
pub fn run(search: Search<'_>, eval: &Eval<'_>) -> Result<Outcome, SearchError> {
    let Search {
        solver,
        budget,
        seed,
        checkpoint,
        resume,
        on_record,
        space,
    } = search;
    let least = solver.least_evaluations();
    if budget.evaluations < least {
        return Err(SearchError::BudgetTooSmall {
            evaluations: budget.evaluations,
            solver: solver.name(),
            least,
        });
    }
    let mut known = Known::new();
    let mut file = None;
    if let Some((path, header)) = &checkpoint {
        if resume && path.is_file() {
            known = checkpoint::read(path, header)?;
        }
        // Rewrite the header and the known lines, then append: a fresh, consistent file.
        file = Some(checkpoint::Writer::start(path, header, &known)?);
    }
    let ledger = Mutex::new(Ledger {
        history: Vec::new(),
        known,
        replayed: 0,
        error: None,
        spent: false,
        limit: budget.evaluations,
        checkpoint: file,
        started: Instant::now(),
        on_record,
    });
    let objective = || Objective {
        eval,
        space,
        ledger: &ledger,
        wall_s: budget.wall_s,
    };
    let z0 = space.to_z(&GainsFile::defaults()).to_vec();
    let mut stops = Vec::new();
    match solver {
        Solver::NelderMead => stops.push(nelder_mead(objective(), &z0)?),
        Solver::ParticleSwarm => {
            let lo = vec![-4.0; 6];
            let hi = vec![4.0; 6];
            let pso = ParticleSwarm::new((lo, hi), 12)
                .with_rng_generator(<rand_xoshiro::Xoshiro256PlusPlus as rand_xoshiro::rand_core::SeedableRng>::seed_from_u64(seed));
            let r = Executor::new(objective(), pso)
                .configure(|s| s.max_iters(1_000_000))
                .run();
            stops.push(stop_reason(
                r.map(|r| r.state().get_termination_status().to_string()),
                &ledger,
            )?);
        }
        Solver::MultiStart => {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let starts: Vec<Vec<f64>> = (0..4)
                .map(|k| {
                    if k == 0 {
                        z0.clone()
                    } else {
                        (0..6).map(|_| rng.gen_range(-2.5..2.5)).collect()
                    }
                })
                .collect();
            let each = budget.evaluations / starts.len();
            for (k, z) in starts.iter().enumerate() {
                {
                    let mut l = ledger.lock().expect("ledger");
                    l.limit = if k + 1 == starts.len() {
                        budget.evaluations
                    } else {
                        (each * (k + 1)).max(l.history.len() + SIMPLEX)
                    };
                }
                stops.push(nelder_mead(objective(), z)?);
            }
        }
    }
    let l = ledger.into_inner().expect("ledger");
    let best = *best_of(&l.history)
        .ok_or_else(|| SearchError::Failed("the search evaluated nothing".into()))?;
    Ok(Outcome {
        history: l.history,
        best,
        replayed: l.replayed,
        stop: stops.join("; "),
        space,
    })
}

fn nelder_mead(objective: Objective<'_, '_>, z0: &[f64]) -> Result<String, SearchError> {
    let mut simplex = vec![z0.to_vec()];
    for i in 0..z0.len() {
        let mut z = z0.to_vec();
        z[i] += 1.0;
        simplex.push(z);
    }
    let nm = NelderMead::new(simplex)
        .with_sd_tolerance(1e-4)
        .map_err(|e| SearchError::Failed(e.to_string()))?;
    let ledger = objective.ledger;
    // argmin's Nelder–Mead unwraps the costs of its initial simplex: an evaluation error
    // there panics. Catch it and report the error itself.
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        Executor::new(objective, nm)
            .configure(|s| s.max_iters(1_000_000))
            .run()
    }));
    match r {
        Ok(r) => stop_reason(
            r.map(|r| r.state().get_termination_status().to_string()),
            ledger,
        ),
        Err(_) => {
            let mut l = ledger
                .lock()
                .map_err(|_| SearchError::Failed("its state is poisoned".into()))?;
            match l.error.take() {
                Some(e) => Err(SearchError::Eval(e)),
                // The wall time ran out inside the initial simplex.
                None if l.spent => Ok("budget spent".into()),
                None => Err(SearchError::Failed(
                    "while evaluating its initial simplex".into(),
                )),
            }
        }
    }
}

/// Why a solver stopped: the budget, its own criterion, or the error that stopped it (an
/// evaluation's, when one failed).
fn stop_reason(
    r: Result<String, argmin::core::Error>,
    ledger: &Mutex<Ledger<'_>>,
) -> Result<String, SearchError> {
    match r {
        Ok(s) => Ok(s),
        Err(e) if e.downcast_ref::<BudgetSpent>().is_some() => Ok("budget spent".into()),
        Err(e) => match ledger.lock().ok().and_then(|mut l| l.error.take()) {
            Some(eval) => Err(SearchError::Eval(eval)),
            None => Err(SearchError::Failed(e.to_string())),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solver_names_round_trip_and_unknown_names_list_the_valid_ones() {
        assert_eq!(
            Solver::names(),
            ["nelder-mead", "particle-swarm", "multi-start"]
        );
        for s in [
            Solver::NelderMead,
            Solver::ParticleSwarm,
            Solver::MultiStart,
        ] {
            assert_eq!(Solver::from_name(&s.name()).unwrap(), s);
        }
        assert_eq!(Solver::from_name("pso").unwrap(), Solver::ParticleSwarm);
        let e = Solver::from_name("genetic").unwrap_err().to_string();
        assert_eq!(
            e,
            "--solver `genetic` is invalid: valid values are nelder-mead, particle-swarm, multi-start"
        );
    }
}
