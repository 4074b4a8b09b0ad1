//! The file system side of the tuner: scenario paths expanded from the command line
//! ([`expand`]), scenarios loaded ([`load_all`]), and outputs written whole or not at all
//! ([`write_atomic`]).

use std::path::{Path, PathBuf};

use models::scenario::{Scenario, ScenarioError};

/// A path that cannot be read, found or written. Each names the path, and the list line
/// that named it.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// Reading or writing failed, or a scenario or world file does not load.
    #[error(transparent)]
    File(#[from] ScenarioError),
    /// A path that does not exist.
    #[error("{0}: no such file or folder")]
    Missing(PathBuf),
    /// A `.list` line naming a path that does not exist.
    #[error("{list}:{line}: {entry}: no such file or folder")]
    MissingInList {
        /// The list.
        list: PathBuf,
        /// The 1-based line.
        line: usize,
        /// The path as written.
        entry: String,
    },
}

/// The error of reading or writing `path`.
pub fn io(path: &Path) -> impl FnOnce(std::io::Error) -> FileError + '_ {
    move |source| {
        FileError::File(ScenarioError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

/// Scenario files named on the command line: folders expand to their `.toml` and SDF
/// files, recursively, in sorted order; a `.list` file names one path per line (relative
/// to the list; `#` starts a comment).
pub fn expand(paths: &[PathBuf]) -> Result<Vec<PathBuf>, FileError> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut found = Vec::new();
            let mut stack = vec![p.clone()];
            while let Some(d) = stack.pop() {
                for entry in std::fs::read_dir(&d).map_err(io(&d))? {
                    let e = entry.map_err(io(&d))?.path();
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
        } else if p.extension().is_some_and(|x| x == "list") {
            let text = std::fs::read_to_string(p).map_err(io(p))?;
            let base = p.parent().unwrap_or(Path::new("."));
            for (n, line) in text.lines().enumerate() {
                let line = line.split('#').next().unwrap_or("").trim();
                if line.is_empty() {
                    continue;
                }
                let q = base.join(line);
                if !q.exists() {
                    return Err(FileError::MissingInList {
                        list: p.clone(),
                        line: n + 1,
                        entry: line.to_string(),
                    });
                }
                out.extend(expand(&[q])?);
            }
        } else if p.exists() {
            out.push(p.clone());
        } else {
            return Err(FileError::Missing(p.clone()));
        }
    }
    Ok(out)
}

/// Loads every scenario first, so that a bad file stops the batch before any run.
pub fn load_all(files: &[PathBuf]) -> Result<Vec<Scenario>, FileError> {
    files
        .iter()
        .map(|f| Scenario::load(f).map_err(FileError::from))
        .collect()
}

/// Writes `data` to `path` through `path.partial` and a rename, so that an interrupted or
/// failed write leaves the old file or a complete new one.
pub fn write_atomic(path: &Path, data: &[u8]) -> Result<(), FileError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, data).map_err(io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io(path))
}
