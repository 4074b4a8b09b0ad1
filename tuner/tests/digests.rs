//! Behaviour pinned by digests: the trajectories and metrics of every shipped scenario and
//! BARN world (default gains, in-process), the `gains.json` of a 20-evaluation `tune`, and
//! the packaged `modelDescription.xml` files. A refactoring must leave every digest as it
//! is; `tuner/tests/digests.txt` holds the recorded values.
//!
//! A change that is meant to change behaviour records new digests, in a commit of its own:
//! `KOBUKI_RECORD_DIGESTS=1 cargo test --release -p tuner --test digests`.
//!
//! The FMUs' digests are of this checkout's, which `fmu_packager::packaged` packages first.

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

use rayon::prelude::*;
use tuner::eval::{Backend, run_one};
use tuner::files::{expand, load_all};
use tuner::gains::GainsFile;
use tuner::metrics::trajectory_csv;
use tuner::sim::SimOptions;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// FNV-1a, 64 bits: enough to tell any changed bit of these texts.
fn fnv(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// `kind name` → digest of everything this test pins.
fn digests() -> BTreeMap<String, String> {
    // `tune` below writes its tuned FMUs from the packaged ones.
    let fmus = fmu_packager::packaged::dir();
    let mut out = BTreeMap::new();
    let r = root();
    let files = expand(&[r.join("models/scenarios"), r.join("models/worlds/barn")]).unwrap();
    let scenarios = load_all(&files).unwrap();
    let opts = SimOptions::default();
    let gains = GainsFile::defaults();
    let runs: Vec<(String, String, String)> = files
        .par_iter()
        .zip(&scenarios)
        .map(|(f, s)| {
            let (traj, m, err) = run_one(s, &gains, &Backend::InProcess, &opts).unwrap();
            assert!(err.is_none(), "{}: {err:?}", f.display());
            let name = f.strip_prefix(&r).unwrap_or(f).display().to_string();
            (
                name,
                fnv(trajectory_csv(&traj).as_bytes()),
                fnv(serde_json::to_string(&m).unwrap().as_bytes()),
            )
        })
        .collect();
    for (name, traj, metrics) in runs {
        out.insert(format!("trajectory {name}"), traj);
        out.insert(format!("metrics {name}"), metrics);
    }

    let dir = std::env::temp_dir().join(format!("tuner-digests-{}", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_tuner"))
        .args(["tune", "--evals", "20", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out.insert(
        "tune-20 gains.json".into(),
        fnv(&std::fs::read(dir.join("gains.json")).unwrap()),
    );
    std::fs::remove_dir_all(&dir).unwrap();

    for fmu in [
        "KobukiNavigator",
        "KobukiPlant",
        "fmi3/KobukiNavigator",
        "fmi3/KobukiPlant",
    ] {
        let path = fmus.join(format!("{fmu}.fmu"));
        let file = std::fs::File::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut zip = zip::ZipArchive::new(file).unwrap();
        let mut xml = Vec::new();
        zip.by_name("modelDescription.xml")
            .unwrap()
            .read_to_end(&mut xml)
            .unwrap();
        out.insert(format!("modelDescription {fmu}"), fnv(&xml));
    }
    out
}

#[test]
fn behaviour_matches_the_recorded_digests() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/digests.txt");
    let now = digests();
    if std::env::var_os("KOBUKI_RECORD_DIGESTS").is_some() {
        let text: String = now.iter().map(|(k, v)| format!("{k} {v}\n")).collect();
        std::fs::write(&path, text).unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path).expect("tuner/tests/digests.txt");
    let recorded: BTreeMap<String, String> = text
        .lines()
        .filter_map(|l| {
            let (k, v) = l.rsplit_once(' ')?;
            Some((k.to_string(), v.to_string()))
        })
        .collect();
    let changed: Vec<&String> = recorded
        .keys()
        .chain(now.keys())
        .filter(|k| recorded.get(*k) != now.get(*k))
        .collect();
    assert!(
        changed.is_empty(),
        "{} digests differ from tuner/tests/digests.txt: {changed:?}",
        changed.len()
    );
    assert!(
        now.len() > 2 * 40,
        "every scenario and world: {}",
        now.len()
    );
}
