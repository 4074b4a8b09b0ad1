//! `tuner simulate` as a user runs it: CSV, metrics and a picture per scenario; the paper's
//! Figs. 2 and 4 reach their goals without collision; bad files get clear errors.

use std::path::Path;
use std::process::Command;

fn tuner() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tuner"))
}

#[test]
fn simulate_writes_csv_metrics_and_picture_for_the_paper_scenarios() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/scenarios");
    let out = std::env::temp_dir().join(format!("tuner-cli-{}", std::process::id()));
    let files: Vec<_> = (1..=4)
        .map(|k| root.join(format!("paper-fig{k}.toml")))
        .collect();
    let status = tuner()
        .arg("simulate")
        .args(&files)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    for k in 1..=4 {
        let dir = out.join(format!("paper-fig{k}"));
        let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
        assert!(csv.starts_with("t_s,x_m,y_m,theta_rad,") && csv.lines().count() > 10);
        let svg = std::fs::read_to_string(dir.join("plot.svg")).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("polyline"),
            "a path is drawn"
        );
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap())
                .unwrap();
        for key in [
            "success",
            "collision",
            "time_s",
            "path_length_m",
            "min_clearance_m",
            "final_position_error_m",
            "final_heading_error_rad",
        ] {
            assert!(m.get(key).is_some(), "metrics.json lacks {key}");
        }
        if k == 2 || k == 4 {
            assert_eq!(m["success"], true, "paper-fig{k}: {m}");
            assert_eq!(m["collision"], false, "paper-fig{k}");
        }
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scenarios"], 4);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn bad_scenario_files_get_clear_errors() {
    let dir = std::env::temp_dir().join(format!("tuner-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "start = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0, 0.0]\ntime_limit_s = 10.0\n[params]\nk_rho = -1.0\n").unwrap();
    let out = tuner()
        .arg("simulate")
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("k_rho") && err.contains("-1") && err.contains("> 0"),
        "{err}"
    );
    std::fs::write(&bad, "start = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0, 0.0]\ntime_limit_s = 10.0\nworld = \"missing.toml\"\n").unwrap();
    let out = tuner().arg("simulate").arg(&bad).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("bad.toml:4") && err.contains("`world`"),
        "{err}"
    );
    let out = tuner()
        .arg("simulate")
        .arg(dir.join("nope.toml"))
        .output()
        .unwrap();
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("no such file"));
    std::fs::remove_dir_all(&dir).unwrap();
}
