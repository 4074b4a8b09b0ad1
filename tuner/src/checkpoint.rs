//! The tuner's checkpoint file, `checkpoint.jsonl`: a header line that names the run
//! (solver, seed, backend, scenario set), then one line per finished evaluation with z and
//! its cost as IEEE-754 bit patterns, so that a resumed search takes them back exactly.

use std::collections::HashMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};

use crate::eval::Robot;
use crate::gains::Space;

/// Evaluations by the bits of z: the cost's bits.
pub type Known = HashMap<[u64; 6], u64>;

/// A checkpoint that cannot be read or written. Each names the file, and the line where
/// one is at fault.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Reading or writing failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The header names another run.
    #[error(
        "{path}:1: this checkpoint belongs to another run (solver, seed, backend or scenario set differ): found {found}, expected {expected}"
    )]
    ForeignRun {
        /// The file.
        path: PathBuf,
        /// Its header.
        found: String,
        /// This run's header.
        expected: String,
    },
    /// A line (not the last) that is no evaluation record.
    #[error("{path}:{line}: {source}")]
    Line {
        /// The file.
        path: PathBuf,
        /// The 1-based line.
        line: usize,
        /// What is wrong with it.
        source: serde_json::Error,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// One evaluation record.
#[derive(serde::Serialize, serde::Deserialize)]
struct Line {
    /// z as IEEE-754 bit patterns (exact).
    z: [u64; 6],
    /// The cost's bit pattern.
    cost: u64,
}

/// The header: what must match for `--resume`. `solver` is the search's command-line name,
/// `overrides` are the `--set` parameters of every run and `space` the searched box; without
/// overrides, with the default box and the default clearance floor the header has no `set`,
/// `bounds` or `clearance_floor_m` field, so checkpoints written without `--set`,
/// `--bounds` or `--clearance-floor` keep matching.
pub fn header(
    solver: &str,
    seed: u64,
    set: &[String],
    backend: &str,
    robot: &Robot,
    overrides: &[(String, f64)],
    space: &Space,
) -> String {
    let mut h = serde_json::json!({
        "kobuki_tuner_checkpoint": 1,
        "solver": solver,
        "seed": seed,
        "backend": backend,
        "profile": robot.profile.name(),
        "seeds": robot.seeds,
        "scenarios": set,
    });
    if !overrides.is_empty() {
        h["set"] = overrides
            .iter()
            .map(|(name, v)| serde_json::json!([name, v]))
            .collect();
    }
    if robot.clearance_floor_m != crate::cost::CLEARANCE_FLOOR_M {
        h["clearance_floor_m"] = robot.clearance_floor_m.into();
    }
    if !space.is_default() {
        h["bounds"] = space
            .0
            .iter()
            .map(|c| serde_json::json!([c.name, c.lo, c.hi]))
            .collect();
    }
    h.to_string()
}

/// Reads a checkpoint: its evaluations by z, after checking its header. A torn last line
/// (an interrupted write) is ignored.
pub fn read(path: &Path, header: &str) -> Result<Known, CheckpointError> {
    let f = std::fs::File::open(path).map_err(io(path))?;
    let mut lines = std::io::BufReader::new(f).lines();
    let first = lines
        .next()
        .transpose()
        .map_err(io(path))?
        .unwrap_or_default();
    if first.trim() != header {
        return Err(CheckpointError::ForeignRun {
            path: path.to_path_buf(),
            found: first,
            expected: header.to_string(),
        });
    }
    let mut known = HashMap::new();
    let all: Vec<String> = lines.collect::<Result<_, _>>().map_err(io(path))?;
    let n = all.len();
    for (i, line) in all.iter().enumerate() {
        match serde_json::from_str::<Line>(line) {
            Ok(l) => {
                known.insert(l.z, l.cost);
            }
            Err(_) if i + 1 == n => {} // torn last line
            Err(source) => {
                return Err(CheckpointError::Line {
                    path: path.to_path_buf(),
                    line: i + 2,
                    source,
                });
            }
        }
    }
    Ok(known)
}

/// A checkpoint open for appending.
#[derive(Debug)]
pub struct Writer {
    file: std::fs::File,
    path: PathBuf,
}

impl Writer {
    /// Writes the header and the `known` evaluations afresh (through a temporary file and a
    /// rename, so the file is always consistent), then opens it for appending.
    pub fn start(path: &Path, header: &str, known: &Known) -> Result<Self, CheckpointError> {
        let tmp = path.with_extension("partial");
        let mut f = std::fs::File::create(&tmp).map_err(io(&tmp))?;
        writeln!(f, "{header}").map_err(io(&tmp))?;
        let mut lines: Vec<_> = known.iter().collect();
        lines.sort();
        for (z, c) in lines {
            writeln!(f, "{}", record(*z, *c)).map_err(io(&tmp))?;
        }
        f.flush().map_err(io(&tmp))?;
        std::fs::rename(&tmp, path).map_err(io(path))?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(io(path))?;
        Ok(Self {
            file,
            path: path.to_path_buf(),
        })
    }

    /// Appends one evaluation and flushes it.
    pub fn append(&mut self, z: [u64; 6], cost: u64) -> Result<(), CheckpointError> {
        writeln!(self.file, "{}", record(z, cost))
            .and_then(|()| self.file.flush())
            .map_err(io(&self.path))
    }
}

fn record(z: [u64; 6], cost: u64) -> String {
    serde_json::to_string(&Line { z, cost }).expect("numbers serialise")
}
