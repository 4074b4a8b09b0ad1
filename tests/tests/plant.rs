//! The packaged KobukiPlant.fmu through the `fmi` crate: it moves, senses its resources
//! world, saves and restores its state bit for bit, and names a bad world file.

use fmi::fmi2::instance::Common;
use fmi::traits::FmiStatus;
use tests::{Fmu, logged, step};

#[test]
fn the_plant_drives_senses_and_restores_its_state() {
    let fmu = Fmu::load_plant();
    let mut i = fmu.instance("plant");
    Common::setup_experiment(&mut i, None, 0.0, None).unwrap();
    fmu.set(
        &mut i,
        &[("start.x", 0.0), ("start.y", 0.0), ("start.theta", 0.0)],
    );
    Common::enter_initialization_mode(&mut i).unwrap();
    Common::exit_initialization_mode(&mut i).unwrap();
    // The Fig. 4 world: the first box's near edge is 1.3 m ahead and 0.5 m to the left;
    // straight ahead there is nothing within range: 0, the RPLidar SDK's invalid
    // measurement, so that every output is finite.
    assert_eq!(fmu.get(&mut i, "lidar.range[181]"), 0.0);
    assert!(fmu.get(&mut i, "clearance") > 0.3);
    fmu.set(&mut i, &[("wheel.left", 8.0), ("wheel.right", 8.0)]);
    let h = 0.05;
    for n in 0..20 {
        step(&mut i, n as f64 * h, h).unwrap();
    }
    let x = fmu.get(&mut i, "pose.x");
    assert!(
        x > 0.15 && x < 0.28,
        "0.28 m/s after the acceleration limits: x = {x}"
    );
    assert!(
        (fmu.get(&mut i, "odom.x") - x).abs() < 0.005,
        "encoder odometry tracks the truth"
    );
    assert!(!fmu.get_bool(&mut i, "collision"));

    let saved = i.get_fmu_state().unwrap();
    let bytes = i.serialize_fmu_state(&saved).unwrap();
    let outs = fmu.real_outputs();
    let run = |i: &mut fmi::fmi2::instance::InstanceCS| {
        let mut all = Vec::new();
        for n in 20..60 {
            fmu.set(
                i,
                &[("wheel.left", 6.0 + 0.1 * n as f64), ("wheel.right", 9.0)],
            );
            step(i, n as f64 * h, h).unwrap();
            let mut v = vec![0.0; outs.len()];
            i.get_real(&outs, &mut v).unwrap();
            all.extend(v.iter().map(|x| x.to_bits()));
        }
        all
    };
    let reference = run(&mut i);
    i.set_fmu_state(&saved).ok().unwrap();
    assert_eq!(run(&mut i), reference, "get/set state");
    let restored = i.deserialize_fmu_state(&bytes).unwrap();
    i.set_fmu_state(&restored).ok().unwrap();
    assert_eq!(run(&mut i), reference, "serialize/deserialize");

    // Into another instance that was never initialised: the restored parameters bring the
    // world (from resources) and the settings back.
    let mut j = fmu.instance("plant-restored");
    Common::setup_experiment(&mut j, None, 0.0, None).unwrap();
    let restored = j.deserialize_fmu_state(&bytes).unwrap();
    j.set_fmu_state(&restored).ok().unwrap();
    assert_eq!(run(&mut j), reference, "deserialized into a fresh instance");
}

#[test]
fn a_missing_world_file_is_an_error_naming_the_parameter() {
    let fmu = Fmu::load_plant();
    let mut i = fmu.instance("plant-bad");
    Common::setup_experiment(&mut i, None, 0.0, None).unwrap();
    let vr = fmu.r("world.file");
    i.set_string(
        &[vr],
        &[std::ffi::CString::new("/nonexistent/world.toml").unwrap()],
    )
    .unwrap();
    Common::enter_initialization_mode(&mut i).unwrap();
    assert!(Common::exit_initialization_mode(&mut i).is_err());
    assert!(logged(
        log::Level::Error,
        &["world.file", "/nonexistent/world.toml"]
    ));
}

/// A plant initialised at the origin of the Fig. 4 world with `lidar.no_return` set.
fn no_return_reading(value: f64) -> Result<f64, ()> {
    let fmu = Fmu::load_plant();
    let mut i = fmu.instance("plant-no-return");
    Common::setup_experiment(&mut i, None, 0.0, None).unwrap();
    fmu.set(&mut i, &[("lidar.no_return", value)]);
    Common::enter_initialization_mode(&mut i).unwrap();
    Common::exit_initialization_mode(&mut i).map_err(|_| ())?;
    Ok(fmu.get(&mut i, "lidar.range[181]"))
}

#[test]
fn lidar_no_return_asks_for_inf_and_rejects_a_value_that_reads_as_a_return() {
    assert_eq!(no_return_reading(f64::INFINITY), Ok(f64::INFINITY));
    assert_eq!(no_return_reading(13.0), Ok(13.0));
    assert_eq!(no_return_reading(1.0), Err(()));
    assert!(logged(
        log::Level::Error,
        &[
            "lidar.no_return",
            "= 1",
            "lidar.range_min = 0.15",
            "lidar.range_max = 12"
        ]
    ));
    assert_eq!(no_return_reading(f64::NAN), Err(()));
}

/// The realistic plant from its `profile` parameter: a wheel input reaches the wheels one
/// step later, the scan is noisy, and a state (the input in flight included) restores bit
/// for bit, into a fresh instance too.
#[test]
fn the_realistic_profile_delays_the_wheels_and_restores_bit_for_bit() {
    let fmu = Fmu::load_plant();
    let start = |name: &str, profile: i32| {
        let mut i = fmu.instance(name);
        Common::setup_experiment(&mut i, None, 0.0, None).unwrap();
        i.set_integer(&[fmu.r("profile"), fmu.r("seed")], &[profile, 4])
            .unwrap();
        Common::enter_initialization_mode(&mut i).unwrap();
        Common::exit_initialization_mode(&mut i).unwrap();
        i
    };
    let (mut ideal, mut real) = (start("ideal", 0), start("realistic", 1));
    let h = 0.05;
    for i in [&mut ideal, &mut real] {
        fmu.set(i, &[("wheel.left", 8.0), ("wheel.right", 8.0)]);
        step(i, 0.0, h).unwrap();
    }
    assert!(fmu.get(&mut ideal, "pose.x") > 0.0);
    assert_eq!(
        fmu.get(&mut real, "pose.x"),
        0.0,
        "the input is still in flight"
    );
    step(&mut real, h, h).unwrap();
    assert!(
        fmu.get(&mut real, "pose.x") > 0.0,
        "and arrives a step later"
    );
    // The box 1.3 m ahead-left: beams that see it read a little off, not exactly.
    let beams = fmu.beams();
    let scan = |i: &mut fmi::fmi2::instance::InstanceCS| {
        let vrs: Vec<u32> = (1..=beams)
            .map(|k| fmu.r(&format!("lidar.range[{k}]")))
            .collect();
        let mut v = vec![0.0; beams];
        i.get_real(&vrs, &mut v).unwrap();
        v
    };
    step(&mut ideal, h, h).unwrap();
    let (a, b) = (scan(&mut ideal), scan(&mut real));
    let returns = a.iter().filter(|r| **r > 0.0).count();
    assert!(returns > 20);
    let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert!(differ * 10 > returns * 9, "noise on nearly every return");

    let saved = real.get_fmu_state().unwrap();
    let bytes = real.serialize_fmu_state(&saved).unwrap();
    let outs = fmu.real_outputs();
    let run = |i: &mut fmi::fmi2::instance::InstanceCS| {
        let mut all = Vec::new();
        for n in 2..30 {
            fmu.set(
                i,
                &[("wheel.left", 6.0 + 0.2 * n as f64), ("wheel.right", 9.0)],
            );
            step(i, n as f64 * h, h).unwrap();
            let mut v = vec![0.0; outs.len()];
            i.get_real(&outs, &mut v).unwrap();
            all.extend(v.iter().map(|x| x.to_bits()));
        }
        all
    };
    let reference = run(&mut real);
    real.set_fmu_state(&saved).ok().unwrap();
    assert_eq!(run(&mut real), reference, "get/set state");
    let mut fresh = fmu.instance("fresh");
    Common::setup_experiment(&mut fresh, None, 0.0, None).unwrap();
    let restored = fresh.deserialize_fmu_state(&bytes).unwrap();
    fresh.set_fmu_state(&restored).ok().unwrap();
    assert_eq!(
        run(&mut fresh),
        reference,
        "deserialized into a fresh instance"
    );
}
