//! The full lifecycle of the packaged FMU through the `fmi` crate, its interface, and a
//! closed loop to the paper's Fig. 2 goal.

use fmi::fmi2::instance::Common;
use fmi::traits::FmiImport;
use tests::{Fmu, step};

/// Every name of the interface contract (SPEC: "FMU interface").
const SPEC_NAMES: &[&str] = &[
    "odom.x",
    "odom.y",
    "odom.theta",
    "goal.x",
    "goal.y",
    "goal.theta",
    "lidar.range[1]",
    "lidar.range[360]",
    "wheel.left",
    "wheel.right",
    "cmd.v",
    "cmd.omega",
    "polar.v",
    "polar.omega",
    "polar.rho",
    "polar.alpha",
    "polar.beta",
    "mid.x",
    "mid.y",
    "mid.theta",
    "apf.force.x",
    "apf.force.y",
    "apf.attractive.x",
    "apf.attractive.y",
    "apf.repulsive.x",
    "apf.repulsive.y",
    "obstacle.distance",
    "status.code",
    "filter.active",
    "k_rho",
    "k_alpha",
    "k_beta",
    "zeta",
    "eta",
    "q_star",
    "robot.wheel_radius",
    "robot.wheel_separation",
    "robot.radius",
    "limit.v_max",
    "limit.omega_max",
    "limit.wheel_max",
    "limit.accel",
    "limit.alpha",
    "lidar.angle_min",
    "lidar.angle_increment",
    "lidar.range_min",
    "lidar.range_max",
    "lidar.mount.x",
    "lidar.mount.y",
    "lidar.mount.yaw",
    "goal.tolerance",
    "goal.heading_tolerance",
    "filter.enabled",
];

#[test]
fn carries_every_interface_name_and_capability() {
    let fmu = Fmu::load();
    for n in SPEC_NAMES {
        fmu.r(n);
    }
    assert_eq!(fmu.beams(), 360);
    let md = fmu.import.model_description();
    assert_eq!(md.fmi_version, "2.0");
    let xml =
        std::fs::read_to_string(fmu.import.archive_path().join("modelDescription.xml")).unwrap();
    for flag in [
        r#"modelIdentifier="KobukiNavigator""#,
        r#"canHandleVariableCommunicationStepSize="true""#,
        r#"canGetAndSetFMUstate="true""#,
        r#"canSerializeFMUstate="true""#,
        r#"canBeInstantiatedOnlyOncePerProcess="false""#,
    ] {
        assert!(xml.contains(flag), "missing {flag}");
    }
    // Inputs start at 0 (no return), never at an infinite value.
    assert!(xml.contains(r#"name="lidar.range[1]""#));
    assert!(!xml.contains("INF"));
}

#[test]
fn full_lifecycle_with_defaults() {
    let fmu = Fmu::load();
    let mut i = fmu.instance("lifecycle");
    assert_eq!(Common::get_version(&i), "2.0");
    Common::setup_experiment(&mut i, None, 0.0, Some(10.0)).unwrap();
    Common::enter_initialization_mode(&mut i).unwrap();
    assert_eq!(fmu.get(&mut i, "k_rho"), 0.5);
    assert_eq!(fmu.get(&mut i, "q_star"), 1.0);
    assert!(fmu.get_bool(&mut i, "filter.enabled"));
    Common::exit_initialization_mode(&mut i).unwrap();
    assert_eq!(fmu.get(&mut i, "obstacle.distance"), 12.0);
    fmu.set(&mut i, &[("goal.x", 2.0), ("goal.y", 0.0)]);
    let h = 0.05;
    for n in 0..20 {
        step(&mut i, n as f64 * h, h).unwrap();
    }
    // Straight ahead: equal wheel speeds, accelerating at the limit 0.5 m/s².
    let (l, r) = (
        fmu.get(&mut i, "wheel.left"),
        fmu.get(&mut i, "wheel.right"),
    );
    assert!((l - r).abs() < 1e-12 && l > 0.0);
    assert!(
        (fmu.get(&mut i, "cmd.v") - 0.3).abs() < 1e-12,
        "v after 1 s = min(k_rho*apf.step_max, accel*t) = min(0.5*0.6, 0.5*1)"
    );
    assert_eq!(fmu.get_int(&mut i, "status.code"), 0);
    assert!(Common::terminate(&mut i).is_ok());
    // After terminate, outputs stay readable.
    assert!(fmu.get(&mut i, "cmd.v") > 0.0);
    Common::reset(&mut i).unwrap();
    Common::setup_experiment(&mut i, None, 0.0, None).unwrap();
    Common::enter_initialization_mode(&mut i).unwrap();
    Common::exit_initialization_mode(&mut i).unwrap();
    assert_eq!(fmu.get(&mut i, "cmd.v"), 0.0, "reset forgets the run");
}

#[test]
fn closed_loop_reaches_the_paper_fig2_pose() {
    let fmu = Fmu::load();
    let mut i = fmu.ready("fig2", &[]);
    let mut robot = models::DiffDrive::new(0.0, 0.0, 0.0);
    let goal = (3.0, 3.0, std::f64::consts::FRAC_PI_2);
    fmu.set(
        &mut i,
        &[
            ("goal.x", goal.0),
            ("goal.y", goal.1),
            ("goal.theta", goal.2),
        ],
    );
    let inf = vec![f64::INFINITY; 360];
    fmu.set_scan(&mut i, &inf);
    let h = 0.05;
    let wheel_max = fmu.get(&mut i, "limit.wheel_max");
    let mut arrived = None;
    for n in 0..600 {
        fmu.set(
            &mut i,
            &[
                ("odom.x", robot.x),
                ("odom.y", robot.y),
                ("odom.theta", robot.theta),
            ],
        );
        step(&mut i, n as f64 * h, h).unwrap();
        let (l, r) = (
            fmu.get(&mut i, "wheel.left"),
            fmu.get(&mut i, "wheel.right"),
        );
        assert!(l.abs() <= wheel_max + 1e-9 && r.abs() <= wheel_max + 1e-9);
        if fmu.get_int(&mut i, "status.code") == 1 {
            arrived = Some(n as f64 * h);
            break;
        }
        robot.advance(l, r, h);
    }
    let t = arrived.expect("arrives within 30 s");
    let e = (
        (robot.x - goal.0).hypot(robot.y - goal.1),
        (robot.theta - goal.2).abs(),
    );
    assert!(e.0 < 0.05 && e.1 < 0.1, "t = {t}, errors {e:?}");
}
