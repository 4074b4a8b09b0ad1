//! Every bad input gets its stated answer, and nothing crashes the test process.

use std::ffi::{CString, c_char, c_int, c_void};

use fmi::fmi2::Fmi2Res;
use fmi::fmi2::instance::Common;
use fmi::traits::FmiImport;
use log::Level;
use tests::{Fmu, logged, step};

#[test]
fn non_finite_odometry_or_goal_is_a_safe_stop_with_a_warning() {
    let fmu = Fmu::load();
    let mut i = fmu.ready("nan-odom", &[]);
    fmu.set(&mut i, &[("goal.x", 3.0)]);
    for k in 0..10 {
        step(&mut i, k as f64 * 0.05, 0.05).unwrap();
    }
    assert!(fmu.get(&mut i, "wheel.left") > 0.0);
    for (k, (name, value)) in [
        ("odom.x", f64::NAN),
        ("odom.theta", f64::INFINITY),
        ("goal.y", f64::NEG_INFINITY),
    ]
    .into_iter()
    .enumerate()
    {
        fmu.set(
            &mut i,
            &[("odom.x", 0.0), ("odom.theta", 0.0), ("goal.y", 0.0)],
        );
        fmu.set(&mut i, &[(name, value)]);
        let r = step(&mut i, (10 + k) as f64 * 0.05, 0.05).unwrap();
        assert!(matches!(r, Fmi2Res::Warning), "{name}");
        assert_eq!(fmu.get(&mut i, "wheel.left"), 0.0);
        assert_eq!(fmu.get(&mut i, "wheel.right"), 0.0);
        assert_eq!(fmu.get_int(&mut i, "status.code"), 3);
        assert!(
            logged(Level::Warn, &[name, &value.to_string(), "safe stop"]),
            "warning for {name}"
        );
    }
    // Valid input again: driving resumes.
    fmu.set(
        &mut i,
        &[("odom.x", 0.0), ("odom.theta", 0.0), ("goal.y", 0.0)],
    );
    assert!(matches!(step(&mut i, 0.65, 0.05).unwrap(), Fmi2Res::OK));
    assert_eq!(fmu.get_int(&mut i, "status.code"), 0);
}

#[test]
fn inputs_so_large_that_the_arithmetic_overflows_still_give_finite_outputs() {
    let fmu = Fmu::load();
    let mut i = fmu.ready("huge", &[]);
    fmu.set(&mut i, &[("odom.x", -1e308), ("goal.x", 1e308)]);
    let r = step(&mut i, 0.0, 0.05).unwrap();
    assert!(matches!(r, Fmi2Res::Warning));
    let outs = fmu.real_outputs();
    let mut v = vec![f64::NAN; outs.len()];
    i.get_real(&outs, &mut v).unwrap();
    assert!(v.iter().all(|x| x.is_finite()), "{v:?}");
    assert_eq!(fmu.get(&mut i, "wheel.left"), 0.0);
    assert_eq!(fmu.get_int(&mut i, "status.code"), 3);
    assert!(logged(Level::Warn, &["overflows", "safe stop"]));
}

#[test]
fn invalid_parameters_are_errors_that_name_variable_value_and_range() {
    let fmu = Fmu::load();
    let mut i = fmu.instance("bad-params");
    Common::setup_experiment(&mut i, None, 0.0, None).unwrap();
    for (name, value, range) in [
        ("k_rho", -1.0, "> 0"),
        ("k_rho", 0.0, "> 0"),
        ("q_star", 0.0, "> 0"),
        ("k_beta", 0.3, "< 0"),
        ("limit.accel", -0.5, "> 0"),
        ("limit.wheel_max", f64::NAN, "> 0"),
        ("robot.wheel_radius", -0.035, "> 0"),
    ] {
        assert!(
            i.set_real(&[fmu.r(name)], &[value]).is_err(),
            "{name} = {value} accepted"
        );
        assert!(
            logged(Level::Error, &[name, &value.to_string(), range]),
            "log for {name}"
        );
    }
    // Rejected sets changed nothing.
    Common::enter_initialization_mode(&mut i).unwrap();
    assert_eq!(fmu.get(&mut i, "k_rho"), 0.5);
    // A cross-parameter rule is checked when the parameters are applied.
    fmu.set(&mut i, &[("k_alpha", 0.4)]);
    assert!(Common::exit_initialization_mode(&mut i).is_err());
    assert!(logged(Level::Error, &["k_alpha", "0.4", "k_rho"]));
    fmu.set(&mut i, &[("k_alpha", 1.5)]);
    Common::exit_initialization_mode(&mut i).unwrap();
    // Tunable parameters during the run: the step that applies a bad set fails, and the run
    // goes on once it is corrected.
    step(&mut i, 0.0, 0.05).unwrap();
    fmu.set(&mut i, &[("k_alpha", 0.1)]);
    assert!(step(&mut i, 0.05, 0.05).is_err());
    fmu.set(&mut i, &[("k_alpha", 2.0)]);
    step(&mut i, 0.05, 0.05).unwrap();
    // Fixed parameters cannot change after initialisation; outputs never.
    assert!(i.set_real(&[fmu.r("robot.radius")], &[0.2]).is_err());
    assert!(logged(
        Level::Error,
        &["robot.radius", "fixed", "StepComplete"]
    ));
    assert!(i.set_real(&[fmu.r("wheel.left")], &[1.0]).is_err());
    // Unknown references and wrong types.
    assert!(i.set_real(&[999_999], &[1.0]).is_err());
    assert!(logged(Level::Error, &["unknown value reference 999999"]));
    assert!(i.set_real(&[fmu.r("status.code")], &[1.0]).is_err());
}

#[test]
fn bad_lidar_values_are_no_returns() {
    let fmu = Fmu::load();
    let mut i = fmu.ready("bad-lidar", &[]);
    fmu.set(&mut i, &[("goal.x", 3.0)]);
    let n = fmu.beams();
    let bad = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        -0.5,
        0.0,
        0.1,
        12.5,
        1e300,
    ];
    let ranges: Vec<f64> = (0..n).map(|k| bad[k % bad.len()]).collect();
    fmu.set_scan(&mut i, &ranges);
    assert!(matches!(step(&mut i, 0.0, 0.05).unwrap(), Fmi2Res::OK));
    assert_eq!(fmu.get(&mut i, "obstacle.distance"), 12.0);
    assert_eq!(fmu.get(&mut i, "apf.repulsive.x"), 0.0);
    assert_eq!(fmu.get(&mut i, "apf.repulsive.y"), 0.0);
    assert_eq!(fmu.get_int(&mut i, "obstacle.clusters"), 0);
}

#[test]
fn bad_steps_and_call_order_are_errors() {
    let fmu = Fmu::load();
    let mut i = fmu.instance("order");
    assert!(
        step(&mut i, 0.0, 0.05).is_err(),
        "doStep before initialisation"
    );
    assert!(logged(
        Level::Error,
        &["Illegal call sequence", "fmi2DoStep", "Instantiated"]
    ));
    assert!(Common::exit_initialization_mode(&mut i).is_err());
    Common::setup_experiment(&mut i, None, 0.0, Some(1.0)).unwrap();
    Common::enter_initialization_mode(&mut i).unwrap();
    Common::exit_initialization_mode(&mut i).unwrap();
    for h in [0.0, -0.05, f64::NAN, f64::INFINITY] {
        assert!(step(&mut i, 0.0, h).is_err(), "h = {h}");
    }
    assert!(logged(
        Level::Error,
        &["communicationStepSize = -0.05", "> 0"]
    ));
    assert!(
        step(&mut i, 0.1, 0.05).is_err(),
        "communication point ahead of the FMU's time"
    );
    assert!(logged(
        Level::Error,
        &["currentCommunicationPoint = 0.1", "time 0"]
    ));
    step(&mut i, 0.0, 0.05).unwrap();
    assert!(step(&mut i, 0.0, 0.05).is_err(), "the same point twice");
    step(&mut i, 0.05, 0.1).unwrap(); // variable step size
    assert!(step(&mut i, 0.15, 1.0).is_err(), "past the stop time");
    Common::terminate(&mut i).unwrap();
    assert!(step(&mut i, 0.15, 0.05).is_err(), "doStep after terminate");
}

type Logger = *const c_void;

#[repr(C)]
struct Callbacks {
    logger: Logger,
    allocate: *const c_void,
    free: *const c_void,
    step_finished: *const c_void,
    env: *mut c_void,
}

type Instantiate = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const Callbacks,
    c_int,
    c_int,
) -> *mut c_void;
type SetReal = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64) -> c_int;
type DoStep = unsafe extern "C" fn(*mut c_void, f64, f64, c_int) -> c_int;
type Simple = unsafe extern "C" fn(*mut c_void) -> c_int;
type Setup = unsafe extern "C" fn(*mut c_void, c_int, f64, f64, c_int, f64) -> c_int;
type GetState = unsafe extern "C" fn(*mut c_void, *mut *mut c_void) -> c_int;
type Serialize = unsafe extern "C" fn(*mut c_void, *mut c_void, *mut c_char, usize) -> c_int;
type Size = unsafe extern "C" fn(*mut c_void, *mut c_void, *mut usize) -> c_int;
type Free = unsafe extern "C" fn(*mut c_void);

const ERROR: c_int = 3;

#[test]
fn null_pointers_wrong_lengths_and_bad_instantiation_through_the_c_api() {
    let fmu = Fmu::load();
    let lib = unsafe { libloading::Library::new(fmu.library_path()) }.unwrap();
    let sym = |n: &[u8]| n.to_vec();
    unsafe {
        let instantiate: libloading::Symbol<Instantiate> =
            lib.get(&sym(b"fmi2Instantiate")).unwrap();
        let set_real: libloading::Symbol<SetReal> = lib.get(b"fmi2SetReal").unwrap();
        let do_step: libloading::Symbol<DoStep> = lib.get(b"fmi2DoStep").unwrap();
        let enter: libloading::Symbol<Simple> = lib.get(b"fmi2EnterInitializationMode").unwrap();
        let exit: libloading::Symbol<Simple> = lib.get(b"fmi2ExitInitializationMode").unwrap();
        let setup: libloading::Symbol<Setup> = lib.get(b"fmi2SetupExperiment").unwrap();
        let get_state: libloading::Symbol<GetState> = lib.get(b"fmi2GetFMUstate").unwrap();
        let size: libloading::Symbol<Size> = lib.get(b"fmi2SerializedFMUstateSize").unwrap();
        let serialize: libloading::Symbol<Serialize> = lib.get(b"fmi2SerializeFMUstate").unwrap();
        let free: libloading::Symbol<Free> = lib.get(b"fmi2FreeInstance").unwrap();

        let callbacks = Callbacks {
            logger: fmi::fmi2::binding::logger::callback_logger_handler as *const c_void,
            allocate: std::ptr::null(),
            free: std::ptr::null(),
            step_finished: std::ptr::null(),
            env: std::ptr::null_mut(),
        };
        let name = CString::new("raw").unwrap();
        let guid = CString::new(fmu.import.model_description().guid.clone()).unwrap();
        let res = CString::new(fmu.import.canonical_resource_path_string()).unwrap();
        let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();

        assert!(
            instantiate(
                name.as_ptr(),
                1,
                wrong.as_ptr(),
                res.as_ptr(),
                &callbacks,
                0,
                0
            )
            .is_null(),
            "wrong GUID"
        );
        assert!(logged(Level::Error, &["fmuGUID", "does not match"]));
        assert!(
            instantiate(
                name.as_ptr(),
                0,
                guid.as_ptr(),
                res.as_ptr(),
                &callbacks,
                0,
                0
            )
            .is_null(),
            "ModelExchange"
        );
        assert!(logged(Level::Error, &["Co-Simulation FMU only"]));
        assert!(
            instantiate(
                name.as_ptr(),
                7,
                guid.as_ptr(),
                res.as_ptr(),
                &callbacks,
                0,
                0
            )
            .is_null(),
            "unknown fmuType"
        );
        assert!(
            instantiate(
                name.as_ptr(),
                1,
                guid.as_ptr(),
                res.as_ptr(),
                std::ptr::null(),
                0,
                0
            )
            .is_null(),
            "NULL callbacks"
        );
        assert!(
            instantiate(
                name.as_ptr(),
                1,
                std::ptr::null(),
                res.as_ptr(),
                &callbacks,
                0,
                0
            )
            .is_null(),
            "NULL GUID"
        );
        let bad_uri = CString::new("http://example.invalid/resources").unwrap();
        assert!(
            instantiate(
                name.as_ptr(),
                1,
                guid.as_ptr(),
                bad_uri.as_ptr(),
                &callbacks,
                0,
                0
            )
            .is_null(),
            "non-file URI"
        );

        let c = instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            res.as_ptr(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(enter(c), 0);
        assert_eq!(exit(c), 0);
        let vr = [fmu.r("goal.x")];
        let val = [1.0];
        assert_eq!(
            set_real(c, std::ptr::null(), 1, val.as_ptr()),
            ERROR,
            "NULL vr"
        );
        assert_eq!(
            set_real(c, vr.as_ptr(), 1, std::ptr::null()),
            ERROR,
            "NULL value"
        );
        assert!(logged(Level::Error, &["fmi2SetReal", "`value` is NULL"]));
        assert_eq!(
            set_real(c, std::ptr::null(), 0, std::ptr::null()),
            0,
            "zero values may be NULL"
        );
        assert_eq!(
            set_real(c, vr.as_ptr(), usize::MAX, val.as_ptr()),
            ERROR,
            "absurd length"
        );
        assert!(logged(Level::Error, &["length", "valid range"]));
        assert_eq!(
            set_real(std::ptr::null_mut(), vr.as_ptr(), 1, val.as_ptr()),
            ERROR,
            "NULL instance"
        );
        assert_eq!(do_step(std::ptr::null_mut(), 0.0, 0.05, 1), ERROR);
        assert_eq!(
            get_state(c, std::ptr::null_mut()),
            ERROR,
            "NULL state pointer"
        );
        let mut s: *mut c_void = std::ptr::null_mut();
        assert_eq!(get_state(c, &mut s), 0);
        let mut n = 0usize;
        assert_eq!(size(c, s, &mut n), 0);
        assert!(n > 0);
        let mut buf = vec![0 as c_char; n];
        assert_eq!(
            serialize(c, s, buf.as_mut_ptr(), n - 1),
            ERROR,
            "wrong buffer length"
        );
        assert!(logged(Level::Error, &["size =", "exactly"]));
        assert_eq!(serialize(c, s, buf.as_mut_ptr(), n), 0);
        assert_eq!(size(c, s, std::ptr::null_mut()), ERROR);
        assert_eq!(
            do_step(c, 0.0, 0.05, 1),
            0,
            "the instance survived all of it"
        );
        free(c);
        free(std::ptr::null_mut());
    }
}
