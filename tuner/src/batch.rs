//! The report `eval --json` writes and `merge` joins: every run of a scenario set (or of
//! one shard of it), with its scenario's index in the whole set and its file, and the
//! summary figures of those runs.
//!
//! Non-finite numbers are written as JSON `null` (an obstacle-free world's clearance is
//! infinite) and read back as NaN, which every summary figure ignores as it ignores
//! infinity.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Deserializer, Serialize};

use crate::cost::Terms;
use crate::eval::Run;
use crate::gains::GainsFile;
use crate::metrics::Metrics;
use crate::sim::End;

/// Reads a number that may have been written as `null`, as NaN.
pub fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// One run in a report.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// The scenario's position in the whole (unsharded) set.
    pub index: usize,
    /// The scenario's file.
    pub file: String,
    /// The run's seed (the robot profile's draws).
    pub seed: u64,
    /// The run's metrics.
    pub metrics: Metrics,
    /// The cost terms (see [`crate::cost`]).
    pub terms: Terms,
    /// The weighted cost.
    #[serde(deserialize_with = "nan_if_null")]
    pub cost: f64,
    /// A controller error that ended the run, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl RunRecord {
    /// The record of `run`, whose scenario stands at `index` of the whole set, in `file`.
    pub fn new(run: &Run, index: usize, file: &Path) -> Self {
        Self {
            index,
            file: file.display().to_string(),
            seed: run.seed,
            metrics: run.metrics.clone(),
            terms: run.terms,
            cost: run.cost,
            error: run.error.clone(),
        }
    }
}

/// The summary figures of a list of runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// How many runs.
    pub scenarios: usize,
    /// Successes / runs (0 without a run).
    pub success_rate: f64,
    /// How many runs have a BARN score.
    pub barn_runs: usize,
    /// Their mean BARN score.
    pub barn_score_mean: Option<f64>,
    /// The smallest body–obstacle distance of any run (m); `None` without an obstacle.
    pub min_clearance_m: Option<f64>,
    /// Runs whose smallest body–obstacle distance fell below `clearance_floor_m`,
    /// collisions included: near collisions, which the cost's near-miss term charges.
    #[serde(default)]
    pub near_collisions: usize,
    /// The clearance floor the runs were scored with (m).
    #[serde(default = "default_floor")]
    pub clearance_floor_m: f64,
    /// The set's cost J of the runs' costs ([`crate::cost::aggregate`]).
    #[serde(deserialize_with = "nan_if_null")]
    pub cost: f64,
    /// The failed runs, counted by how they ended.
    #[serde(default)]
    pub failures: BTreeMap<End, usize>,
}

fn default_floor() -> f64 {
    crate::cost::CLEARANCE_FLOOR_M
}

/// The failed runs among `runs`, counted by how they ended.
pub fn failures<'a>(runs: impl IntoIterator<Item = &'a Metrics>) -> BTreeMap<End, usize> {
    let mut by_end = BTreeMap::new();
    for m in runs.into_iter().filter(|m| !m.success) {
        *by_end.entry(m.end).or_default() += 1;
    }
    by_end
}

/// [`failures`] in words: "3 arrived by odometry off the goal, 1 timeout".
pub fn failures_text(failures: &BTreeMap<End, usize>) -> String {
    let each: Vec<String> = failures
        .iter()
        .map(|(end, n)| format!("{n} {}", end.describe()))
        .collect();
    each.join(", ")
}

impl Summary {
    /// The summary of `runs`, scored with the clearance floor `floor_m` (m).
    pub fn of(runs: &[RunRecord], floor_m: f64) -> Self {
        let n = runs.len();
        let ok = runs.iter().filter(|r| r.metrics.success).count();
        let barn: Vec<f64> = runs.iter().filter_map(|r| r.metrics.barn_score).collect();
        let clearance = runs
            .iter()
            .map(|r| r.metrics.min_clearance_m)
            .fold(f64::INFINITY, f64::min);
        let costs: Vec<f64> = runs.iter().map(|r| r.cost).collect();
        Self {
            scenarios: n,
            success_rate: if n == 0 { 0.0 } else { ok as f64 / n as f64 },
            barn_runs: barn.len(),
            barn_score_mean: (!barn.is_empty())
                .then(|| barn.iter().sum::<f64>() / barn.len() as f64),
            min_clearance_m: clearance.is_finite().then_some(clearance),
            near_collisions: runs
                .iter()
                .filter(|r| r.metrics.min_clearance_m < floor_m)
                .count(),
            clearance_floor_m: floor_m,
            cost: crate::cost::aggregate(&costs),
            failures: failures(runs.iter().map(|r| &r.metrics)),
        }
    }
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "success rate {:.3} over {} scenarios; mean BARN score {}; min clearance {}; {} near collisions (below {} m); cost J {:.4}",
            self.success_rate,
            self.scenarios,
            self.barn_score_mean
                .map(|b| format!("{b:.4} ({} BARN runs)", self.barn_runs))
                .unwrap_or_else(|| "n/a".into()),
            self.min_clearance_m
                .map(|c| format!("{c:.3} m"))
                .unwrap_or_else(|| "n/a".into()),
            self.near_collisions,
            self.clearance_floor_m,
            self.cost
        )?;
        if !self.failures.is_empty() {
            write!(f, "; failed: {}", failures_text(&self.failures))?;
        }
        Ok(())
    }
}

/// A report: `eval --json`'s of a set or shard, or `merge`'s of all shards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// The gains scored.
    pub gains: GainsFile,
    /// The backend that ran the navigator (not in a merged report).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub backend: Option<String>,
    /// The robot profile (not in a merged report).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<String>,
    /// The seeds of each scenario's runs (not in a merged report).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds: Option<Vec<u64>>,
    /// `I/N` for shard I of N, or `merged`.
    pub shard: String,
    /// The number of scenarios in the whole set.
    pub scenarios_total: usize,
    /// The summary of `runs`.
    pub summary: Summary,
    /// Every run, in scenario order.
    pub runs: Vec<RunRecord>,
}

/// Why shards do not merge. Each names the file.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// No shard at all.
    #[error("no shard to merge")]
    Empty,
    /// Shards of sets of different sizes.
    #[error("{path}: field `scenarios_total` = {found} differs from the other shards' {expected}")]
    Total {
        /// The shard file.
        path: String,
        /// Its total.
        found: usize,
        /// The first shard's.
        expected: usize,
    },
    /// Shards of different gains.
    #[error("{path}: field `gains` differs from the other shards'")]
    Gains {
        /// The shard file.
        path: String,
    },
    /// Shards scored with different clearance floors.
    #[error(
        "{path}: field `summary.clearance_floor_m` = {found} differs from the other shards' {expected}"
    )]
    Floor {
        /// The shard file.
        path: String,
        /// Its floor (m).
        found: f64,
        /// The first shard's (m).
        expected: f64,
    },
    /// Scenarios missing or repeated.
    #[error(
        "the shards do not cover scenarios 0..{total} exactly once (missing {missing:?}, found {found} runs)"
    )]
    Coverage {
        /// The whole set's size.
        total: usize,
        /// The indices no shard holds.
        missing: Vec<usize>,
        /// How many runs the shards hold.
        found: usize,
    },
}

impl EvalReport {
    /// Joins shard reports (each with its file, for the errors): they must share the gains
    /// and the set's size, and hold every scenario, each seed's run exactly once. The
    /// summary is computed anew from the joined runs.
    pub fn merge(shards: Vec<(String, EvalReport)>) -> Result<Self, MergeError> {
        let mut shards = shards.into_iter();
        let (_, first) = shards.next().ok_or(MergeError::Empty)?;
        let (gains, total) = (first.gains, first.scenarios_total);
        let floor = first.summary.clearance_floor_m;
        let mut runs = first.runs;
        for (path, s) in shards {
            if s.scenarios_total != total {
                return Err(MergeError::Total {
                    path,
                    found: s.scenarios_total,
                    expected: total,
                });
            }
            if s.gains != gains {
                return Err(MergeError::Gains { path });
            }
            if s.summary.clearance_floor_m != floor {
                return Err(MergeError::Floor {
                    path,
                    found: s.summary.clearance_floor_m,
                    expected: floor,
                });
            }
            runs.extend(s.runs);
        }
        runs.sort_by_key(|r| (r.index, r.seed));
        let mut indices: Vec<usize> = runs.iter().map(|r| r.index).collect();
        indices.dedup();
        let repeated = runs
            .windows(2)
            .any(|w| (w[0].index, w[0].seed) == (w[1].index, w[1].seed));
        if repeated || indices != (0..total).collect::<Vec<_>>() {
            return Err(MergeError::Coverage {
                total,
                missing: (0..total).filter(|i| !indices.contains(i)).collect(),
                found: runs.len(),
            });
        }
        Ok(Self {
            gains,
            backend: None,
            profile: None,
            seeds: None,
            shard: "merged".into(),
            scenarios_total: total,
            summary: Summary::of(&runs, floor),
            runs,
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A run's metrics as `eval --json` writes them, ending `end`; `clearance` `None` is
    /// JSON null (no obstacle).
    pub(crate) fn metrics(index: usize, end: &str, clearance: Option<f64>) -> serde_json::Value {
        serde_json::json!({
            "scenario": format!("s{index}"), "success": end == "reached", "collision": false,
            "end": end, "time_s": 10.0,
            "path_length_m": 3.0, "min_clearance_m": clearance,
            "final_position_error_m": 0.01, "final_heading_error_rad": 0.02,
            "mean_abs_accel_m_s2": 0.1, "mean_abs_angular_accel_rad_s2": 0.2,
            "stuck_time_s": 0.0, "final_status": 1, "barn_score": null,
        })
    }

    /// A run's cost terms as `eval --json` writes them.
    pub(crate) fn terms() -> serde_json::Value {
        serde_json::json!({
            "failure": 0.0, "collision": 0.0, "time": 1.0, "closeness": 0.0,
            "near_miss": 0.0, "smoothness": 0.1, "pose_error": 0.1,
        })
    }

    /// A run record as `eval --json` writes it; `clearance` `None` is JSON null (no obstacle).
    fn record(index: usize, seed: u64, success: bool, clearance: Option<f64>) -> RunRecord {
        let end = if success { "reached" } else { "timeout" };
        serde_json::from_value(serde_json::json!({
            "index": index, "file": format!("s{index}.toml"), "seed": seed,
            "metrics": metrics(index, end, clearance),
            "terms": terms(),
            "cost": 1.0 + index as f64,
        }))
        .expect("a record")
    }

    fn report(shard: &str, runs: Vec<RunRecord>) -> (String, EvalReport) {
        let doc = EvalReport {
            gains: GainsFile::defaults(),
            backend: Some("in-process".into()),
            profile: Some("ideal".into()),
            seeds: Some(vec![1, 2]),
            shard: shard.into(),
            scenarios_total: 2,
            summary: Summary::of(&runs, crate::cost::CLEARANCE_FLOOR_M),
            runs,
        };
        (format!("{}.json", shard.replace('/', "-")), doc)
    }

    #[test]
    fn shards_with_several_seeds_merge_into_the_whole_and_gaps_are_named() {
        let whole = vec![
            record(0, 1, true, Some(0.2)),
            record(0, 2, true, None),
            record(1, 1, false, Some(0.1)),
            record(1, 2, true, Some(0.3)),
        ];
        let a = report("0/2", whole[..2].to_vec());
        let b = report("1/2", whole[2..].to_vec());
        let merged = EvalReport::merge(vec![b.clone(), a.clone()]).unwrap();
        let json = |r: &[RunRecord]| serde_json::to_string(r).unwrap();
        assert_eq!(
            json(&merged.runs),
            json(&whole),
            "NaN is no number: compare the text"
        );
        assert_eq!(
            merged.summary,
            Summary::of(&whole, crate::cost::CLEARANCE_FLOOR_M)
        );
        assert_eq!(merged.summary.success_rate, 0.75);
        assert_eq!(
            merged.summary.min_clearance_m,
            Some(0.1),
            "null is no obstacle"
        );
        assert_eq!(merged.summary.near_collisions, 0);
        assert_eq!(
            merged.summary.failures,
            BTreeMap::from([(End::Timeout, 1)]),
            "the failed run, by how it ended"
        );
        assert_eq!(
            serde_json::to_value(&merged.summary).unwrap()["failures"],
            serde_json::json!({"timeout": 1})
        );
        assert!(
            merged.summary.to_string().ends_with("; failed: 1 timeout"),
            "{}",
            merged.summary
        );
        let mut close = whole.clone();
        close[2].metrics.min_clearance_m = 0.04;
        close[3].metrics.min_clearance_m = -0.01;
        assert_eq!(
            Summary::of(&close, crate::cost::CLEARANCE_FLOOR_M).near_collisions,
            2,
            "below 0.05 m, a touch too"
        );
        assert_eq!(
            Summary::of(&close, 0.03).near_collisions,
            1,
            "a floor of 0.03 m"
        );
        // Shards scored with other floors do not merge.
        let mut other = b.clone();
        other.1.summary.clearance_floor_m = 0.1;
        let e = EvalReport::merge(vec![a.clone(), other])
            .unwrap_err()
            .to_string();
        assert!(e.contains("clearance_floor_m` = 0.1"), "{e}");
        // Through JSON text and back, the merge is the same.
        let text = serde_json::to_string(&merged).unwrap();
        let back: EvalReport = serde_json::from_str(&text).unwrap();
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
        let e = EvalReport::merge(vec![a.clone()]).unwrap_err().to_string();
        assert!(e.contains("missing [1]"), "{e}");
        let e = EvalReport::merge(vec![a.clone(), a])
            .unwrap_err()
            .to_string();
        assert!(e.contains("exactly once"), "{e}");
    }
}
