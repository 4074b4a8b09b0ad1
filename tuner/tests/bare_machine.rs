//! What each binary links, from its dependency tree:
//!
//! - the main job needs nothing but a Rust toolchain: the default trees of its binaries
//!   (`fmu-packager`, `tuner`) hold no crate that needs a system package. `fmi-sys` runs
//!   bindgen, which needs libclang; it belongs to the `fmu-backend` feature only;
//! - the ROS 2 node runs on a robot: it links the navigator FMU's importer and ROS 2, and
//!   nothing of the tuner, nor the navigator's solver and linear algebra.

use std::process::Command;

/// Crates that need a system package to build (libclang for bindgen).
const NEEDS_A_SYSTEM_PACKAGE: [&str; 3] = ["fmi-sys", "bindgen", "clang-sys"];

/// The standard output of `cargo ARGS` in this workspace; panics with cargo's error.
fn cargo(args: &[&str]) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The crate names in `cargo tree -p PACKAGE -e normal,build`, with a feature or the
/// defaults.
fn tree(package: &str, feature: Option<&str>) -> Vec<String> {
    let mut args = vec!["tree", "--locked", "-p", package, "-e", "normal,build"];
    args.extend(["--prefix", "none", "--format", "{p}"]);
    if let Some(f) = feature {
        args.extend(["--features", f]);
    }
    cargo(&args)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect()
}

/// The default tree.
fn default_tree(package: &str) -> Vec<String> {
    tree(package, None)
}

#[test]
fn the_main_jobs_default_trees_need_no_system_package() {
    for package in ["tuner", "fmu-packager"] {
        let tree = default_tree(package);
        assert!(
            tree.iter().any(|c| c == package),
            "cargo tree -p {package} lists {package} itself: {tree:?}"
        );
        let bad: Vec<&String> = tree
            .iter()
            .filter(|c| NEEDS_A_SYSTEM_PACKAGE.contains(&c.as_str()))
            .collect();
        assert!(
            bad.is_empty(),
            "the default tree of `{package}` holds {bad:?}, which need libclang: put them \
             behind a feature that the main job does not use"
        );
    }
}

#[test]
fn the_fmus_shared_library_links_no_packaging_code() {
    // The .so inside every FMU is fmu-adapters'; zip and clap belong to the packager.
    let tree = default_tree("fmu-adapters");
    for name in ["zip", "clap"] {
        assert!(
            !tree.iter().any(|c| c == name),
            "fmu-adapters depends on {name}: {tree:?}"
        );
    }
    assert!(default_tree("fmu-packager").iter().any(|c| c == "zip"));
}

#[test]
fn the_fmu_backend_feature_does_pull_the_importer() {
    // The guard above would pass vacuously if the names were wrong: with the feature on,
    // the same query finds the importer's bindgen.
    let tree = tree("tuner", Some("fmu-backend"));
    for name in NEEDS_A_SYSTEM_PACKAGE {
        assert!(
            tree.iter().any(|c| c == name),
            "{name} not in the fmu-backend tree"
        );
    }
}

#[test]
fn the_node_links_the_importer_and_ros_2_and_nothing_of_the_tuner() {
    let tree = default_tree("ros2-node");
    for needed in ["ros2-node", "fmu-importer", "fmi", "ros2-client", "clap"] {
        assert!(
            tree.iter().any(|c| c == needed),
            "the node's tree lacks {needed}: {tree:?}"
        );
    }
    // The navigator's solver and linear algebra too: the node reaches the FMU's interface
    // through navigator-interface, and the FMU runs the algorithm.
    for banned in [
        "tuner",
        "argmin",
        "plotters",
        "rayon",
        "indicatif",
        "navigator",
        "clarabel",
        "nalgebra",
    ] {
        assert!(
            !tree.iter().any(|c| c == banned),
            "the node's tree holds {banned}: a robot's binary links what it runs"
        );
    }
}

/// The workspace's layers, bottom first (docs/src/architecture.md).
const LAYERS: [&[&str]; 7] = [
    &["kobuki", "state-codec"],
    &["navigator-interface", "models", "fmi-shell"],
    &["navigator", "fmu-importer", "ros2-msgs"],
    &["fmu-adapters", "ros2-control-loop", "ros2-bag"],
    &["fmu-packager", "ros2-node"],
    &["tuner"],
    &["tests"],
];

#[test]
fn every_crate_depends_only_on_crates_of_lower_layers() {
    let meta = cargo(&["metadata", "--locked", "--format-version", "1", "--no-deps"]);
    let meta: serde_json::Value = serde_json::from_str(&meta).unwrap();
    let layer = |name: &str| LAYERS.iter().position(|l| l.contains(&name));
    let packages = meta["packages"].as_array().unwrap();
    assert_eq!(
        packages.len(),
        LAYERS.iter().map(|l| l.len()).sum::<usize>()
    );
    for p in packages {
        let name = p["name"].as_str().unwrap();
        let own = layer(name).unwrap_or_else(|| panic!("{name} is in no layer"));
        for d in p["dependencies"].as_array().unwrap() {
            let dep = d["name"].as_str().unwrap();
            let dev = d["kind"].as_str() == Some("dev");
            if let (Some(l), false) = (layer(dep), dev) {
                assert!(l < own, "{name} (layer {own}) depends on {dep} (layer {l})");
            }
        }
    }
}
