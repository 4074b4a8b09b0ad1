//! The outputs of a tuning run, each written atomically (a temporary file, then a rename):
//! an interrupted or failed run leaves the old file or a complete new one, never half of one.
//!
//! * `gains.json`: the six gains by their FMU parameter names;
//! * `KobukiNavigator.fmu`: the packaged FMU with those gains as start values;
//! * `gains.ssv`: the same gains as an SSP parameter set;
//! * `ros2_params.yaml`: the same gains as a ROS 2 parameter file for the node
//!   (`kobuki-navigator-node --ros-args --params-file ros2_params.yaml`);
//! * `report.json`: `cost_before`, `cost_after`, `evaluations`, the search, and every
//!   scenario's runs (one per seed) before and after;
//! * `report.md` with `convergence.svg`, a row per scenario over its seeds, and
//!   before/after trajectories of a few scenarios (the first seed's run).

use std::path::Path;

use models::scenario::Scenario;

use crate::batch::{failures, failures_text};
use crate::eval::{Backend, Evaluation, Robot, Run, run_one, run_params};
use crate::files::{FileError, io, write_atomic};
use crate::gains::{GainsFile, NAMES, unit};
use crate::search::{Outcome, Solver};
use crate::sim::SimOptions;

/// Why the outputs of a tuning run could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file.
    #[error(transparent)]
    File(#[from] FileError),
    /// The tuned FMU or the SSP archive.
    #[error(transparent)]
    Package(#[from] fmu_packager::package::PackageError),
    /// The tuned FMU's start values.
    #[error(transparent)]
    Config(#[from] fmu_packager::adapters::ConfigError),
    /// The plant FMU that the tuned SSP archive holds.
    #[error(
        "{source} (the plant FMU is packaged beside the navigator by `cargo run --release -p fmu-packager --bin package`)"
    )]
    PlantFmu {
        /// What failed.
        source: fmu_packager::package::PackageError,
    },
    /// A picture.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// The parameters of a run.
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    /// A showcase run.
    #[error("scenario {scenario}: {source}")]
    Scenario {
        /// The scenario.
        scenario: String,
        /// What failed.
        source: crate::sim::SimError,
    },
}

/// The SSP 1.0 parameter set (`.ssv`) of the gains, then `overrides`, by their FMU names.
pub fn ssv(
    g: &GainsFile,
    overrides: &[(String, f64)],
) -> Result<String, fmu_packager::package::PackageError> {
    let named = NAMES.iter().map(|n| n.to_string()).zip(g.values());
    let rows: Vec<_> = named
        .chain(overrides.iter().cloned())
        .map(|(name, v)| {
            let u = Some(unit(&name)).filter(|u| !u.is_empty());
            (name, v, u)
        })
        .collect();
    fmu_packager::ssp::parameter_set("KobukiNavigator tuned gains", &rows)
}

/// The node's name in `ros2_params.yaml`: the ROS 2 node's default name.
pub const ROS2_NODE_NAME: &str = "kobuki_navigator";

/// A ROS 2 parameter file (`node: ros__parameters: {name: value}`) of `params` by their FMU
/// names for the node [`ROS2_NODE_NAME`]: Reals as doubles (written to round-trip), Booleans
/// as `true`/`false`, choices as integers. Names with dots stay dotted keys, which ROS reads
/// as the same names.
pub fn ros2_params(params: &[(String, f64)]) -> String {
    use navigator::params::table::{Access, spec};
    let mut out = format!(
        "# The tuned navigator's parameters for kobuki-navigator-node:\n\
         #   kobuki-navigator-node --ros-args --params-file ros2_params.yaml\n\
         # A node renamed with `-r __node:=NAME` needs NAME as the key below.\n\
         {ROS2_NODE_NAME}:\n  ros__parameters:\n"
    );
    for (name, v) in params {
        let value = match spec(name).map(|s| s.access) {
            Some(Access::Boolean { .. }) => (*v != 0.0).to_string(),
            Some(Access::Choice { .. }) => format!("{}", *v as i64),
            _ => format!("{v:?}"),
        };
        let unit = unit(name);
        let comment = if unit.is_empty() {
            String::new()
        } else {
            format!("  # [{unit}]")
        };
        out.push_str(&format!("    {name}: {value}{comment}\n"));
    }
    out
}

/// Everything a tuning run produced.
pub struct Tuned<'a> {
    /// The training scenarios.
    pub scenarios: &'a [Scenario],
    /// The search settings.
    pub solver: Solver,
    /// The seed.
    pub seed: u64,
    /// The budget in evaluations.
    pub budget_evaluations: usize,
    /// The search's result.
    pub outcome: &'a Outcome,
    /// The defaults on the training set.
    pub before: &'a Evaluation,
    /// The tuned gains on the training set.
    pub after: &'a Evaluation,
    /// The backend used.
    pub backend: &'a Backend,
    /// The robot profile and the seeds every evaluation ran.
    pub robot: &'a Robot,
    /// The `--set` parameters of every run: the tuned FMU and SSP carry them too.
    pub overrides: &'a [(String, f64)],
    /// Wall time of the whole run (s).
    pub wall_s: f64,
    /// Threads of the rayon pool.
    pub threads: usize,
}

/// Scenarios drawn before and after in `report.md`: up to three, the ones whose mean cost
/// over the seeds changed most.
fn showcase(t: &Tuned<'_>) -> Vec<usize> {
    let change = |i| (t.before.mean_cost_of(i) - t.after.mean_cost_of(i)).abs();
    let mut idx: Vec<usize> = (0..t.scenarios.len()).collect();
    idx.sort_by(|&a, &b| change(b).total_cmp(&change(a)).then(a.cmp(&b)));
    idx.truncate(3);
    idx.sort();
    idx
}

/// One scenario's runs in a `report.md` cell: how many arrived, how the others ended, and
/// the mean time and cost over its seeds.
fn runs_cell(runs: &[Run]) -> String {
    let n = runs.len() as f64;
    let reached = runs.iter().filter(|r| r.metrics.success).count();
    let failed = failures(runs.iter().map(|r| &r.metrics));
    let failed = if failed.is_empty() {
        String::new()
    } else {
        format!(" ({})", failures_text(&failed))
    };
    let time_s = runs.iter().map(|r| r.metrics.time_s).sum::<f64>() / n;
    let cost = runs.iter().map(|r| r.cost).sum::<f64>() / n;
    format!(
        "reached {reached}/{}{failed}, mean {time_s:.1} s, mean cost {cost:.3}",
        runs.len()
    )
}

/// Writes every output into `dir`; `base_fmu` is the packaged navigator FMU whose binary the
/// tuned FMU reuses.
pub fn write_outputs(dir: &Path, base_fmu: &Path, t: &Tuned<'_>) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let g = t.outcome.gains();
    write_atomic(&dir.join("gains.json"), g.to_json().as_bytes())?;
    write_atomic(&dir.join("gains.ssv"), ssv(&g, t.overrides)?.as_bytes())?;
    let beams = SimOptions::default().lidar.beams;
    let mut starts = g.named();
    starts.extend(t.overrides.iter().cloned());
    write_atomic(
        &dir.join("ros2_params.yaml"),
        ros2_params(&starts).as_bytes(),
    )?;
    let cfg = fmu_packager::Config { beams, starts };
    let tuned = fmu_packager::package::write_configured_fmu(
        base_fmu,
        dir,
        fmu_packager::Standard::Fmi2,
        &cfg,
    )?;
    // Its FMI 3.0 twin, with the same gains, in `fmi3/`.
    fmu_packager::package::write_configured_fmu(base_fmu, dir, fmu_packager::Standard::Fmi3, &cfg)?;
    // The system with the tuned navigator and the plant packaged beside the base FMU.
    let plant_fmu = base_fmu.with_file_name(format!(
        "{}.fmu",
        fmu_packager::adapters::plant::MODEL_IDENTIFIER
    ));
    fmu_packager::package::write_ssp_from(
        (
            &fmu_packager::adapters::navigator::LAYOUT.configured(&cfg)?,
            &tuned,
        ),
        (
            &fmu_packager::adapters::plant::description(beams),
            &plant_fmu,
        ),
        dir,
        &fmu_packager::ssp::Setup::fig4(cfg.starts.clone()),
    )
    .map_err(|source| ReportError::PlantFmu { source })?;

    let costs: Vec<f64> = t.outcome.history.iter().map(|r| r.cost).collect();
    let conv = dir.join("convergence.svg");
    crate::plot::write_convergence(
        &dir.join("convergence.partial.svg"),
        &costs,
        &format!(
            "{} — {} evaluations, J {:.3} → {:.3}",
            t.solver.name(),
            costs.len(),
            t.before.cost,
            t.after.cost
        ),
    )?;
    std::fs::rename(dir.join("convergence.partial.svg"), &conv).map_err(io(&conv))?;

    // The pictures show the first seed's run of the robot the tune scored on.
    let opts = SimOptions {
        profile: t.robot.profile,
        seed: t.robot.seeds.first().copied().unwrap_or(1),
        ..SimOptions::default()
    };
    let defaults = GainsFile::defaults();
    let mut pictures = Vec::new();
    for i in showcase(t) {
        let s = &t.scenarios[i];
        let mut pair = Vec::new();
        for (tag, gains) in [("before", &defaults), ("after", &g)] {
            let (traj, m, _) = run_one(s, gains, &Backend::InProcess, &opts).map_err(|source| {
                ReportError::Scenario {
                    scenario: s.name.clone(),
                    source,
                }
            })?;
            if traj.samples.is_empty() {
                continue;
            }
            let name = format!("{tag}-{}.svg", s.name.replace(['/', ' '], "_"));
            let params = run_params(s, gains, &opts, beams)?;
            let tmp = dir.join(format!("{name}.partial.svg"));
            crate::plot::write_svg(&tmp, s, &params, &traj, &m)?;
            let target = dir.join(&name);
            std::fs::rename(&tmp, &target).map_err(io(&target))?;
            pair.push(name);
        }
        pictures.push((s.name.clone(), pair));
    }

    let per: Vec<serde_json::Value> = t
        .scenarios
        .iter()
        .enumerate()
        .map(|(i, s)| {
            serde_json::json!({
                "scenario": s.name,
                "before": t.before.runs_of(i),
                "after": t.after.runs_of(i),
            })
        })
        .collect();
    let report = serde_json::json!({
        "cost_before": t.before.cost,
        "cost_after": t.after.cost,
        "evaluations": t.outcome.history.len(),
        "replayed_from_checkpoint": t.outcome.replayed,
        "solver": t.solver.name(),
        "seed": t.seed,
        "budget_evaluations": t.budget_evaluations,
        "stop": t.outcome.stop,
        "backend": t.backend.name(),
        "threads": t.threads,
        "wall_s": t.wall_s,
        "profile": t.robot.profile.name(),
        "seeds": t.robot.seeds,
        "gains_before": defaults,
        "gains_after": g,
        "success_rate_before": t.before.success_rate(),
        "success_rate_after": t.after.success_rate(),
        "convergence": costs,
        "scenarios": per,
    });
    write_atomic(
        &dir.join("report.json"),
        serde_json::to_string_pretty(&report)
            .expect("plain values")
            .as_bytes(),
    )?;

    let mut md = String::new();
    md.push_str("# Tuning report\n\n");
    md.push_str(&format!(
        "{} over {} training scenarios, {} evaluations ({} from the checkpoint), seed {}, {} backend, {} threads, {:.0} s. Stop: {}.\n\n",
        t.solver.name(),
        t.scenarios.len(),
        t.outcome.history.len(),
        t.outcome.replayed,
        t.seed,
        t.backend.name(),
        t.threads,
        t.wall_s,
        t.outcome.stop
    ));
    md.push_str(&format!(
        "| | cost J | success rate |\n|---|---|---|\n| defaults | {:.4} | {:.3} |\n| tuned | {:.4} | {:.3} |\n\n",
        t.before.cost,
        t.before.success_rate(),
        t.after.cost,
        t.after.success_rate()
    ));
    md.push_str("| gain | default | tuned |\n|---|---|---|\n");
    for ((n, a), b) in NAMES.iter().zip(defaults.values()).zip(g.values()) {
        md.push_str(&format!("| `{n}` | {a:.4} | {b:.4} |\n"));
    }
    md.push_str("\n## The search box\n\n| coordinate | interval | tuned | at a bound |\n|---|---|---|---|\n");
    let near = t.outcome.space.near_bounds(&g, 0.01);
    let values = g.values();
    for (i, c) in t.outcome.space.0.iter().enumerate() {
        let x = if c.margin {
            values[i] - values[0]
        } else {
            values[i]
        };
        let at = near
            .iter()
            .find(|(n, _, _)| n.name == c.name)
            .map_or(String::new(), |(_, _, b)| format!("within 1 % of {b}"));
        md.push_str(&format!(
            "| `{}` | [{}, {}] | {x:.4} | {at} |\n",
            c.label(),
            c.lo,
            c.hi
        ));
    }
    if !near.is_empty() {
        md.push_str("\nA tuned gain at a bound of the box says that the optimum may lie beyond it: widen the interval with `tune --bounds NAME=LO:HI`.\n");
    }
    md.push_str(&format!(
        "\n![convergence](convergence.svg)\n\n## Per scenario\n\nThe {} robot, seeds {:?}.\n\n| scenario | defaults | tuned |\n|---|---|---|\n",
        t.robot.profile.name(),
        t.robot.seeds
    ));
    for (i, s) in t.scenarios.iter().enumerate() {
        md.push_str(&format!(
            "| {} | {} | {} |\n",
            s.name,
            runs_cell(t.before.runs_of(i)),
            runs_cell(t.after.runs_of(i))
        ));
    }
    md.push_str(&format!(
        "\n## Before and after\n\nThe scenarios whose mean cost changed most, seed {} of the {} robot.\n\n",
        opts.seed,
        t.robot.profile.name()
    ));
    for (name, pair) in &pictures {
        md.push_str(&format!("### {name}\n\n"));
        for p in pair {
            md.push_str(&format!("![{p}]({p})\n"));
        }
        md.push('\n');
    }
    Ok(write_atomic(&dir.join("report.md"), md.as_bytes())?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scenario_cell_counts_its_failed_runs_by_their_end() {
        use crate::batch::tests::{metrics, terms};
        let run = |end: &str| Run {
            index: 0,
            seed: 1,
            metrics: serde_json::from_value(metrics(0, end, Some(0.2))).expect("metrics"),
            terms: serde_json::from_value(terms()).expect("terms"),
            cost: 2.0,
            error: None,
        };
        let cell = runs_cell(&[
            run("reached"),
            run("arrived_off_goal"),
            run("timeout"),
            run("arrived_off_goal"),
        ]);
        assert_eq!(
            cell,
            "reached 1/4 (1 timeout, 2 arrived by odometry off the goal), mean 10.0 s, mean cost 2.000"
        );
        assert_eq!(
            runs_cell(&[run("reached")]),
            "reached 1/1, mean 10.0 s, mean cost 2.000"
        );
    }

    #[test]
    fn ros2_params_types_each_value_by_the_parameter_table_and_round_trips_reals() {
        let params = [
            ("k_rho".to_string(), 0.1 + 0.2),
            ("q_star".to_string(), 1.0),
            ("filter.enabled".to_string(), 0.0),
            ("apf.repulsion".to_string(), 1.0),
        ];
        let text = ros2_params(&params);
        let lines: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
        assert_eq!(lines[..2], ["kobuki_navigator:", "  ros__parameters:"]);
        assert_eq!(lines[2], "    k_rho: 0.30000000000000004  # [1/s]");
        assert!(
            lines[3].starts_with("    q_star: 1.0  # [m]"),
            "{}",
            lines[3]
        );
        assert_eq!(lines[4], "    filter.enabled: false");
        assert_eq!(lines[5], "    apf.repulsion: 1");
    }
}
