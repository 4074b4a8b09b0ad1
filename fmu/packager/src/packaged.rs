//! The packaged FMUs for the workspace's own tests and benchmarks.
//!
//! [`dir`] packages the FMUs of this checkout once per process, with the same command a
//! user runs (`cargo run --release -p fmu-packager --bin package`), into `<target>/fmu`, and
//! returns that folder. So `cargo test --workspace` passes on a fresh clone by itself, and a
//! test never loads an FMU older than the code it tests. Processes that package at once
//! (nextest runs test binaries in parallel) take turns through a lock file beside the
//! folder; cargo's build of an up-to-date packager is a no-op.
//!
//! The packager builds in a target folder of its own, `<target>/packaging`: built alone, it
//! resolves its dependencies' features apart from the workspace's, and the adapters' library
//! (a `cdylib`, whose files cargo names without a hash) would otherwise overwrite the one
//! that the running `cargo test` links its later targets against.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// `<target>/fmu`, with both FMUs of both standards and the system folder packaged from
/// this checkout's code; packaged once per process. Panics with the packager's error when
/// packaging fails: it is for tests and benchmarks.
pub fn dir() -> &'static Path {
    static DIR: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    match DIR.get_or_init(package) {
        Ok(dir) => dir,
        Err(e) => panic!("packaging the FMUs for the tests failed: {e}"),
    }
}

/// The workspace's root: two folders above this crate's.
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The cargo target folder this process was built in: the nearest folder above the
/// executable that holds cargo's `CACHEDIR.TAG`, else `CARGO_TARGET_DIR`, else
/// `<workspace>/target`.
fn target_dir() -> PathBuf {
    std::env::current_exe()
        .ok()
        .and_then(|exe| {
            exe.ancestors()
                .find(|d| d.join("CACHEDIR.TAG").is_file())
                .map(Path::to_path_buf)
        })
        .or_else(|| std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from))
        .unwrap_or_else(|| workspace_root().join("target"))
}

fn package() -> Result<PathBuf, String> {
    let target = target_dir();
    let out = target.join("fmu");
    std::fs::create_dir_all(&target).map_err(|e| format!("{}: {e}", target.display()))?;
    let lock_path = target.join("fmu.lock");
    let lock =
        std::fs::File::create(&lock_path).map_err(|e| format!("{}: {e}", lock_path.display()))?;
    let _held = FileLock::exclusive(&lock).map_err(|e| format!("{}: {e}", lock_path.display()))?;
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let run = Command::new(&cargo)
        .args([
            "run",
            "--release",
            "-q",
            "-p",
            "fmu-packager",
            "--bin",
            "package",
            "--",
        ])
        .arg("--out")
        .arg(&out)
        .current_dir(workspace_root())
        .env("CARGO_TARGET_DIR", target.join("packaging"))
        .output()
        .map_err(|e| format!("cannot run {}: {e}", cargo.to_string_lossy()))?;
    if !run.status.success() {
        return Err(format!(
            "`cargo run --release -p fmu-packager --bin package -- --out {}` failed ({}):\n{}",
            out.display(),
            run.status,
            String::from_utf8_lossy(&run.stderr)
        ));
    }
    Ok(out)
}

/// An exclusive `flock` on an open file, released when dropped (and by the kernel when the
/// process ends, so a killed test leaves no stale lock).
struct FileLock<'a>(&'a std::fs::File);

impl<'a> FileLock<'a> {
    fn exclusive(file: &'a std::fs::File) -> std::io::Result<Self> {
        use std::os::fd::AsRawFd;
        // SAFETY: the descriptor is open for the borrow's lifetime; flock only reads it.
        if unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
        Ok(Self(file))
    }
}

impl Drop for FileLock<'_> {
    fn drop(&mut self) {
        use std::os::fd::AsRawFd;
        // SAFETY: as in `exclusive`.
        unsafe { libc::flock(self.0.as_raw_fd(), libc::LOCK_UN) };
    }
}
