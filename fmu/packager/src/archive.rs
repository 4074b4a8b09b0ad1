//! Zip archives written whole or not at all, and what can go wrong while packaging.

use std::io::Write;
use std::path::{Path, PathBuf};

use fmu_adapters::MAX_BEAMS;
use fmu_adapters::config::ConfigError;

/// What can go wrong while packaging.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    /// A beam count outside the supported range.
    #[error("--beams {0} is invalid: valid range is [1, {MAX_BEAMS}]")]
    Beams(usize),
    /// Bad start values.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Something the SSP archive cannot hold.
    #[error("{0}")]
    Ssp(String),
    /// The shared library is missing.
    #[error("shared library {0} not found: build it with `cargo build --release -p fmu-adapters`")]
    MissingLibrary(PathBuf),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The zip archive could not be written.
    #[error("{path}: {source}")]
    Zip {
        /// The archive.
        path: PathBuf,
        /// The cause.
        source: zip::result::ZipError,
    },
}

/// One file of an archive: its path inside the zip and its bytes.
pub type Entry = (String, Vec<u8>);

/// Writes a zip archive at `target` through a temporary name and a rename, so that a failed
/// run never leaves a half-written file.
pub fn write_archive(target: &Path, files: &[Entry]) -> Result<(), PackageError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackageError::Io { path, source }
    };
    let zerr = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackageError::Zip { path, source }
    };
    let tmp = target.with_extension("partial");
    {
        let file = std::fs::File::create(&tmp).map_err(io(&tmp))?;
        let mut z = zip::ZipWriter::new(file);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .unix_permissions(0o644);
        for (name, data) in files {
            z.start_file(name.as_str(), opts).map_err(zerr(&tmp))?;
            z.write_all(data).map_err(io(&tmp))?;
        }
        z.finish().map_err(zerr(&tmp))?;
    }
    std::fs::rename(&tmp, target).map_err(io(target))
}
