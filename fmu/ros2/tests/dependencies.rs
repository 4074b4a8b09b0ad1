//! The node runs on a robot: it links the navigator FMU's importer and ROS 2, not the
//! tuner. Its dependency tree (normal and build edges, default features) holds no search,
//! plotting, parallelism or progress-bar crate.

use std::process::Command;

/// The crate names in `cargo tree -p kobuki-ros2 -e normal,build`.
fn tree() -> Vec<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "tree",
            "--locked",
            "-p",
            "kobuki-ros2",
            "-e",
            "normal,build",
        ])
        .args(["--prefix", "none", "--format", "{p}"])
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo tree -p kobuki-ros2: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect()
}

#[test]
fn the_node_links_the_importer_and_ros_2_and_nothing_of_the_tuner() {
    let tree = tree();
    for needed in ["kobuki-ros2", "fmu-importer", "fmi", "ros2-client", "clap"] {
        assert!(
            tree.iter().any(|c| c == needed),
            "the node's tree lacks {needed}: {tree:?}"
        );
    }
    for banned in ["tuner", "argmin", "plotters", "rayon", "indicatif"] {
        assert!(
            !tree.iter().any(|c| c == banned),
            "the node's tree holds {banned}: a robot's binary links what it runs"
        );
    }
}
