//! The FMI 3.0 layer's guarantees with a model built for the purpose: an array input is one
//! variable, reached by its first element's value reference; sets are all or nothing over
//! arrays and scalars; a panic becomes `fmi3Fatal`; messages go through
//! `fmi3LogMessageCallback`; an FMI 3.0 instance is no FMI 2.0 instance.

use std::ffi::{CString, c_char, c_void};
use std::path::Path;
use std::sync::Mutex;

use fmi_shell::fmi3::export as e3;
use fmi_shell::fmi3::types::fmi3Status;
use fmi_shell::types::fmi2Status;
use fmi_shell::variables::{RealRef, TableBuilder, Valid, Variability};
use fmi_shell::{Description, Error, Model, Report, Store, export};

/// y = gain · (u[1] + u[2] + u[3]); panics when the sum is 13.
#[derive(Clone, Debug)]
struct Summer {
    u: RealRef,
    gain: RealRef,
    y: RealRef,
}

impl Model for Summer {
    const MODEL_IDENTIFIER: &'static str = "Summer";

    fn instantiate(_: Option<&Path>) -> Result<(Self, Description), Error> {
        let mut t = TableBuilder::new();
        let u = t.real_input_array("u", 3, Some("m"), 0.0, Valid::Finite, "inputs [m]");
        let gain = t.real_parameter(
            "gain",
            None,
            2.0,
            Valid::Positive,
            Variability::Tunable,
            "gain",
        );
        let y = t.real_output("y", Some("m"), "output [m]");
        Ok((
            Self { u, gain, y },
            Description::new("Summer", "Summer", "", "1", None, t.finish()),
        ))
    }

    fn initialize(&mut self, _: &mut Store) -> Result<Report, Error> {
        Ok(Report::ok())
    }

    fn do_step(&mut self, s: &mut Store, _: f64, _: f64) -> Result<Report, Error> {
        let sum: f64 = s.real_slice(self.u, 3).iter().sum();
        if sum == 13.0 {
            panic!("unlucky sum");
        }
        s.set_real(self.y, s.real(self.gain) * sum);
        Ok(Report::ok())
    }

    fn reset(&mut self) {}
    fn save(&self, _: &mut Vec<u8>) {}
    fn load(&mut self, _: &[u8]) -> Result<(), Error> {
        Ok(())
    }
}

static MESSAGES: Mutex<Vec<(i32, String)>> = Mutex::new(Vec::new());

unsafe extern "C" fn log(_: *mut c_void, status: fmi3Status, _: *const c_char, msg: *const c_char) {
    let msg = unsafe { std::ffi::CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned();
    MESSAGES.lock().unwrap().push((status as i32, msg));
}

fn logged(needle: &str) -> bool {
    MESSAGES
        .lock()
        .unwrap()
        .iter()
        .any(|(_, m)| m.contains(needle))
}

const U: u32 = 0; // the array, by its first element
const GAIN: u32 = 3;
const Y: u32 = 4;
const TIME: u32 = 5; // the first free value reference

fn new_instance() -> *mut c_void {
    let (_, d) = Summer::instantiate(None).unwrap();
    let name = CString::new("fmi3").unwrap();
    let token = CString::new(d.guid).unwrap();
    let c = unsafe {
        e3::instantiate_co_simulation::<Summer>(
            name.as_ptr(),
            token.as_ptr(),
            std::ptr::null(),
            0,
            0,
            0,
            0,
            std::ptr::null(),
            0,
            std::ptr::null_mut(),
            Some(log),
            None,
        )
    };
    assert!(!c.is_null());
    unsafe {
        assert_eq!(
            e3::enter_initialization_mode::<Summer>(c, 0, 0.0, 0.0, 0, 0.0),
            fmi3Status::fmi3OK
        );
        assert_eq!(
            e3::exit_initialization_mode::<Summer>(c),
            fmi3Status::fmi3OK
        );
    }
    c
}

fn step(c: *mut c_void, t: f64) -> (fmi3Status, f64) {
    let (mut ev, mut term, mut early, mut last) = (1u8, 1u8, 1u8, -1.0);
    let s =
        unsafe { e3::do_step::<Summer>(c, t, 0.5, 1, &mut ev, &mut term, &mut early, &mut last) };
    if s == fmi3Status::fmi3OK {
        assert_eq!((ev, term, early), (0, 0, 0));
    }
    (s, last)
}

#[test]
fn arrays_are_one_variable_and_sets_are_all_or_nothing() {
    let c = new_instance();
    unsafe {
        let set = |vrs: &[u32], vals: &[f64]| {
            e3::set_float64::<Summer>(c, vrs.as_ptr(), vrs.len(), vals.as_ptr(), vals.len())
        };
        let get = |vrs: &[u32], n: usize| {
            let mut out = vec![f64::NAN; n];
            let s = e3::get_float64::<Summer>(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n);
            (s, out)
        };
        assert_eq!(set(&[U, GAIN], &[1.0, 2.0, 3.0, 0.5]), fmi3Status::fmi3OK);
        assert_eq!(step(c, 0.0), (fmi3Status::fmi3OK, 0.5));
        assert_eq!(
            get(&[U, Y, TIME], 5),
            (fmi3Status::fmi3OK, vec![1.0, 2.0, 3.0, 3.0, 0.5])
        );

        // A NaN in the array and a valid gain: neither is applied.
        assert_eq!(
            set(&[GAIN, U], &[4.0, 1.0, f64::NAN, 1.0]),
            fmi3Status::fmi3Error
        );
        assert!(logged(
            "variable `u[2]` = NaN is invalid: valid range is finite"
        ));
        assert_eq!(get(&[GAIN, U], 4).1, vec![0.5, 1.0, 2.0, 3.0]);

        assert_eq!(set(&[U], &[1.0, 2.0]), fmi3Status::fmi3Error);
        assert!(logged(
            "nValues = 2 is invalid: the 1 value references hold 3 values"
        ));
        assert_eq!(set(&[1], &[1.0]), fmi3Status::fmi3Error);
        assert!(logged("value reference 1 is element 2 of the array `u`"));
        assert_eq!(set(&[TIME], &[1.0]), fmi3Status::fmi3Error);
        assert!(logged("`time`, the independent variable: it cannot be set"));
        assert_eq!(set(&[99], &[1.0]), fmi3Status::fmi3Error);
        assert!(logged("unknown value reference 99"));
        let mut i = [0i32];
        assert_eq!(
            e3::get_int32::<Summer>(c, [Y].as_ptr(), 1, i.as_mut_ptr(), 1),
            fmi3Status::fmi3Error
        );
        assert!(logged("variable `y` (vr 4) is Float64, not Int32"));
        assert_eq!(
            e3::no_such_type::<Summer>(c, "fmi3GetUInt16", "UInt16", false, [U].as_ptr(), 1),
            fmi3Status::fmi3Error
        );
        assert!(logged("variable `u` (vr 0) is Float64, not UInt16"));
        assert_eq!(
            e3::no_such_type::<Summer>(c, "fmi3GetUInt16", "UInt16", false, std::ptr::null(), 0),
            fmi3Status::fmi3OK
        );

        // FMI 2.0's functions do not take an FMI 3.0 instance.
        let mut out = [0.0];
        assert_eq!(
            export::get_real::<Summer>(c, [Y].as_ptr(), 1, out.as_mut_ptr()),
            fmi2Status::fmi2Error
        );
        assert_eq!(step(c, 0.0).0, fmi3Status::fmi3Error, "the time is 0.5 now");
        assert!(logged(
            "fmi3DoStep: currentCommunicationPoint = 0 does not match the FMU's time 0.5"
        ));
        e3::free_instance::<Summer>(c);
    }
}

#[test]
fn a_panic_becomes_fatal_and_the_instance_refuses_further_calls() {
    let c = new_instance();
    unsafe {
        let u = [6.0, 6.0, 1.0];
        assert_eq!(
            e3::set_float64::<Summer>(c, [U].as_ptr(), 1, u.as_ptr(), 3),
            fmi3Status::fmi3OK
        );
        assert_eq!(step(c, 0.0).0, fmi3Status::fmi3Fatal);
        assert!(
            MESSAGES
                .lock()
                .unwrap()
                .iter()
                .any(|(s, m)| *s == fmi3Status::fmi3Fatal as i32
                    && m.contains("fmi3DoStep: internal error (panic): unlucky sum"))
        );
        let mut out = [0.0];
        assert_eq!(
            e3::get_float64::<Summer>(c, [Y].as_ptr(), 1, out.as_mut_ptr(), 1),
            fmi3Status::fmi3Error
        );
        assert_eq!(e3::reset::<Summer>(c), fmi3Status::fmi3Error);
        e3::free_instance::<Summer>(c);
    }
}

#[test]
fn instantiation_refuses_event_mode_and_foreign_tokens_with_a_reason() {
    let name = CString::new("refused").unwrap();
    let (_, d) = Summer::instantiate(None).unwrap();
    for (token, event_mode, needle) in [
        (
            d.guid.clone(),
            1,
            "eventModeUsed = true is not supported: Summer has no event mode",
        ),
        (
            "{other}".to_string(),
            0,
            "instantiationToken {other} does not match this binary's instantiation token",
        ),
    ] {
        let token = CString::new(token).unwrap();
        let c = unsafe {
            e3::instantiate_co_simulation::<Summer>(
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                0,
                0,
                event_mode,
                0,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                Some(log),
                None,
            )
        };
        assert!(c.is_null());
        assert!(logged(needle), "{needle}");
    }
}

#[test]
fn the_fmi3_description_declares_the_array_once_with_its_dimension() {
    let (_, d) = Summer::instantiate(None).unwrap();
    let x = d.to_fmi3_xml();
    assert!(x.contains(r#"<Float64 name="u" valueReference="0" description="inputs [m]" causality="input" variability="continuous" declaredType="Length" start="0.0 0.0 0.0"><Dimension start="3"/></Float64>"#), "{x}");
    assert!(!x.contains("u[2]"));
    assert!(x.contains(r#"<Float64 name="time" valueReference="5""#));
    assert!(x.contains(r#"<Float64Type name="Length" unit="m"/>"#));
    assert!(x.contains(r#"<Output valueReference="4" dependencies=""/>"#));
    assert!(x.contains(&format!(r#"instantiationToken="{}""#, d.guid)));
}
