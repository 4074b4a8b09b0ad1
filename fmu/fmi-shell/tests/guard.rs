//! The shell's guarantees with a model built for the purpose: a panic becomes `fmi2Fatal`
//! and never unwinds into the caller; a Fatal instance refuses everything but freeing.

use std::ffi::{CString, c_char, c_void};
use std::path::Path;
use std::sync::Mutex;

use fmi_shell::types::{fmi2CallbackFunctions, fmi2Status};
use fmi_shell::variables::{RealRef, TableBuilder, Valid, Variability};
use fmi_shell::{Description, Error, Model, Report, Store, export};

/// Doubles its input; panics when the input is 13.
#[derive(Clone, Debug)]
struct Doubler {
    input: RealRef,
    output: RealRef,
}

impl Model for Doubler {
    const MODEL_IDENTIFIER: &'static str = "Doubler";

    fn instantiate(_: Option<&Path>) -> Result<(Self, Description), Error> {
        let mut t = TableBuilder::new();
        let input = t.real_input("u", None, 0.0, Valid::Any, "input");
        let _gain = t.real_parameter(
            "gain",
            None,
            2.0,
            Valid::Positive,
            Variability::Tunable,
            "gain",
        );
        let output = t.real_output("y", None, "output");
        Ok((
            Self { input, output },
            Description::new("Doubler", "Doubler", "", "1", None, t.finish()),
        ))
    }

    fn initialize(&mut self, _: &mut Store) -> Result<Report, Error> {
        Ok(Report::ok())
    }

    fn do_step(&mut self, s: &mut Store, _: f64, _: f64) -> Result<Report, Error> {
        let u = s.real(self.input);
        if u == 13.0 {
            panic!("unlucky input");
        }
        s.set_real(self.output, 2.0 * u);
        Ok(Report::ok())
    }

    fn reset(&mut self) {}
    fn save(&self, _: &mut Vec<u8>) {}
    fn load(&mut self, _: &[u8]) -> Result<(), Error> {
        Ok(())
    }
}

static MESSAGES: Mutex<Vec<(i32, String)>> = Mutex::new(Vec::new());

/// A logger with the variadic C ABI's register layout for one `char*` argument after the
/// format (x86_64 System V and AArch64 pass it like a fixed argument).
unsafe extern "C" fn logger(
    _: *mut c_void,
    _: *const c_char,
    status: fmi2Status,
    _: *const c_char,
    fmt: *const c_char,
    arg: *const c_char,
) {
    let fmt = unsafe { std::ffi::CStr::from_ptr(fmt) }
        .to_string_lossy()
        .into_owned();
    assert_eq!(fmt, "%s", "the shell always logs through \"%s\"");
    let msg = unsafe { std::ffi::CStr::from_ptr(arg) }
        .to_string_lossy()
        .into_owned();
    MESSAGES.lock().unwrap().push((status as i32, msg));
}

fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        // SAFETY: see `logger`; the shell calls it with exactly one variadic `char*`.
        logger: Some(unsafe {
            std::mem::transmute::<*const c_void, fmi_shell::types::fmi2CallbackLogger>(
                logger as *const c_void,
            )
        }),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

fn new_instance(cb: &fmi2CallbackFunctions) -> *mut c_void {
    let (_, d) = Doubler::instantiate(None).unwrap();
    let name = CString::new("guard").unwrap();
    let guid = CString::new(d.guid).unwrap();
    let c = unsafe {
        export::instantiate::<Doubler>(name.as_ptr(), 1, guid.as_ptr(), std::ptr::null(), cb, 0, 0)
    };
    assert!(!c.is_null());
    unsafe {
        assert_eq!(
            export::setup_experiment::<Doubler>(c, 0, 0.0, 0.0, 0, 0.0),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            export::enter_initialization_mode::<Doubler>(c),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            export::exit_initialization_mode::<Doubler>(c),
            fmi2Status::fmi2OK
        );
    }
    c
}

#[test]
fn a_panic_becomes_fatal_and_the_instance_refuses_further_calls() {
    let cb = callbacks();
    let c = new_instance(&cb);
    let (u, y) = ([0u32], [2u32]);
    unsafe {
        assert_eq!(
            export::set_real::<Doubler>(c, u.as_ptr(), 1, [4.0].as_ptr()),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            export::do_step::<Doubler>(c, 0.0, 0.1, 1),
            fmi2Status::fmi2OK
        );
        let mut out = [0.0];
        assert_eq!(
            export::get_real::<Doubler>(c, y.as_ptr(), 1, out.as_mut_ptr()),
            fmi2Status::fmi2OK
        );
        assert_eq!(out[0], 8.0);

        assert_eq!(
            export::set_real::<Doubler>(c, u.as_ptr(), 1, [13.0].as_ptr()),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            export::do_step::<Doubler>(c, 0.1, 0.1, 1),
            fmi2Status::fmi2Fatal
        );
        assert!(
            MESSAGES
                .lock()
                .unwrap()
                .iter()
                .any(|(s, m)| *s == 4 && m.contains("panic") && m.contains("unlucky input"))
        );
        assert_eq!(
            export::get_real::<Doubler>(c, y.as_ptr(), 1, out.as_mut_ptr()),
            fmi2Status::fmi2Error
        );
        assert_eq!(export::reset::<Doubler>(c), fmi2Status::fmi2Error);
        export::free_instance::<Doubler>(c);
    }
}

#[test]
fn percent_signs_in_messages_are_harmless_and_sets_are_all_or_nothing() {
    let cb = callbacks();
    let c = new_instance(&cb);
    unsafe {
        // gain (vr 1) must be > 0: the whole call is rejected, the valid first value too.
        let vrs = [0u32, 1];
        assert_eq!(
            export::set_real::<Doubler>(c, vrs.as_ptr(), 2, [5.0, -1.0].as_ptr()),
            fmi2Status::fmi2Error
        );
        let mut out = [9.0];
        assert_eq!(
            export::get_real::<Doubler>(c, vrs.as_ptr(), 1, out.as_mut_ptr()),
            fmi2Status::fmi2OK
        );
        assert_eq!(out[0], 0.0, "nothing was applied");
        let cat = CString::new("%s%n%d").unwrap();
        let cats = [cat.as_ptr()];
        assert_eq!(
            export::set_debug_logging::<Doubler>(c, 1, 1, cats.as_ptr()),
            fmi2Status::fmi2Error
        );
        assert!(
            MESSAGES
                .lock()
                .unwrap()
                .iter()
                .any(|(_, m)| m.contains("%s%n%d"))
        );
        export::free_instance::<Doubler>(c);
    }
}
