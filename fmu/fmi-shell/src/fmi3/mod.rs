//! FMI 3.0 Co-Simulation over the same [`Instance`] and variable table as FMI 2.0.
//!
//! * [`types`]: the C types of `fmi3PlatformTypes.h` and `fmi3FunctionTypes.h`.
//! * [`xml`]: the FMI 3.0 `modelDescription.xml` from the same [`Description`].
//! * [`export`]: the generic `extern "C"` layer, and [`export_fmi3!`](crate::export_fmi3),
//!   which emits every function of `fmi3Functions.h` for a binary's models.
//!
//! Value references are FMI 2.0's: a scalar keeps its own, an array variable takes its
//! first element's (the other elements have none in FMI 3.0), and the independent variable
//! `time` takes the first free one ([`xml::time_vr`]). A get or set resolves each value
//! reference to its elements here and hands them to the same [`Instance`] methods that
//! FMI 2.0 calls, so both standards check states, types and ranges alike, all or nothing.

pub mod export;
mod symbols;
pub mod types;
pub mod xml;

use crate::instance::{Instance, mask};
use crate::variables;
use crate::{Description, Error, Model, Standard};

/// What one FMI 3.0 value reference stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// The independent variable `time` (s).
    Time,
    /// `len` consecutive variables of the table from value reference `first`: an array,
    /// or a scalar (`len` 1).
    Elements {
        /// The first element's value reference.
        first: u32,
        /// The number of elements.
        len: u32,
    },
}

impl Target {
    /// The number of values it holds.
    pub fn len(self) -> usize {
        match self {
            Target::Time => 1,
            Target::Elements { len, .. } => len as usize,
        }
    }

    /// Never true: every target holds at least one value.
    pub fn is_empty(self) -> bool {
        false
    }
}

/// Resolves an FMI 3.0 value reference, or fails naming it.
pub fn resolve(d: &Description, function: &'static str, vr: u32) -> Result<Target, Error> {
    if vr == xml::time_vr(d) {
        return Ok(Target::Time);
    }
    let v = variables::lookup(&d.variables, vr)?;
    match v.element {
        None => Ok(Target::Elements { first: vr, len: 1 }),
        Some(e) if e.index == 0 => Ok(Target::Elements {
            first: vr,
            len: e.len,
        }),
        Some(e) => Err(Error::Argument {
            function,
            message: format!(
                "value reference {vr} is element {} of the array `{}`, which FMI 3.0 reaches only as a whole, through value reference {}",
                e.index + 1,
                v.array_name(),
                vr - e.index
            ),
        }),
    }
}

/// Resolves `vrs` and checks that they hold exactly `n_values` values.
fn resolve_all(
    d: &Description,
    function: &'static str,
    vrs: &[u32],
    n_values: usize,
) -> Result<Vec<Target>, Error> {
    let targets = vrs
        .iter()
        .map(|vr| resolve(d, function, *vr))
        .collect::<Result<Vec<_>, _>>()?;
    let total: usize = targets.iter().map(|t| t.len()).sum();
    if total != n_values {
        return Err(Error::Argument {
            function,
            message: format!(
                "nValues = {n_values} is invalid: the {} value references hold {total} values",
                vrs.len()
            ),
        });
    }
    Ok(targets)
}

/// The error for `time` in a call of another type than Float64 (`set` false), or in a
/// set (`function`).
fn time_error(
    d: &Description,
    function: &'static str,
    requested: &'static str,
    set: bool,
) -> Error {
    if set {
        Error::Argument {
            function,
            message: format!(
                "value reference {} is `time`, the independent variable: it cannot be set",
                xml::time_vr(d)
            ),
        }
    } else {
        Error::WrongType {
            name: "time".into(),
            vr: xml::time_vr(d),
            actual: "Float64",
            requested,
        }
    }
}

/// The table's value references of the elements of `targets`, in order; `time` is an
/// error (of a set, or of a type other than Float64).
fn elements(
    d: &Description,
    function: &'static str,
    targets: &[Target],
    requested: &'static str,
    set: bool,
) -> Result<Vec<u32>, Error> {
    let mut out = Vec::with_capacity(targets.iter().map(|t| t.len()).sum());
    for t in targets {
        match *t {
            Target::Time => return Err(time_error(d, function, requested, set)),
            Target::Elements { first, len } => out.extend(first..first + len),
        }
    }
    Ok(out)
}

/// When every one of `vrs` is a scalar of the table (no array, no `time`) and they hold
/// `n_values` values, the references themselves are the table's: no copy is needed. The
/// common case of a few scalars per call takes this path.
fn all_scalars(d: &Description, vrs: &[u32], n_values: usize) -> bool {
    vrs.len() == n_values
        && vrs.iter().all(|&vr| {
            vr != xml::time_vr(d)
                && d.variables
                    .get(vr as usize)
                    .is_some_and(|v| v.element.is_none())
        })
}

impl<M: Model> Instance<M> {
    /// `fmi3GetFloat64`: scalars, whole arrays and `time`.
    pub fn get_float64(&self, vrs: &[u32], out: &mut [f64]) -> Result<crate::fmi2Status, Error> {
        const F: &str = "fmi3GetFloat64";
        self.check(F, mask::GET)?;
        let d = self.description();
        if all_scalars(d, vrs, out.len()) {
            return self.get_real(vrs, out);
        }
        let targets = resolve_all(d, F, vrs, out.len())?;
        if !targets.contains(&Target::Time) {
            return self.get_real(&elements(d, F, &targets, "Float64", false)?, out);
        }
        let mut at = 0;
        for t in targets {
            let n = t.len();
            match t {
                Target::Time => out[at] = self.time_s(),
                Target::Elements { first, len } => {
                    let vrs: Vec<u32> = (first..first + len).collect();
                    self.get_real(&vrs, &mut out[at..at + n])?;
                }
            }
            at += n;
        }
        Ok(crate::fmi2Status::fmi2OK)
    }

    /// `fmi3SetFloat64`, all or nothing.
    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> Result<crate::fmi2Status, Error> {
        const F: &str = "fmi3SetFloat64";
        self.check(F, mask::SET)?;
        let d = self.description();
        if all_scalars(d, vrs, values.len()) {
            return self.set_real(vrs, values);
        }
        let targets = resolve_all(d, F, vrs, values.len())?;
        let vrs = elements(d, F, &targets, "Float64", true)?;
        self.set_real(&vrs, values)
    }

    /// The table's value references behind an FMI 3.0 get or set of a type other than
    /// Float64 (`requested`), checked for `n_values`.
    pub fn elements3(
        &self,
        function: &'static str,
        requested: &'static str,
        vrs: &[u32],
        n_values: usize,
        set: bool,
    ) -> Result<Vec<u32>, Error> {
        let d = self.description();
        let targets = resolve_all(d, function, vrs, n_values)?;
        elements(d, function, &targets, requested, set)
    }

    /// A get or set of a type that no variable of this FMU has (`Float32`, `Int8`,
    /// `Binary`, `Clock`…): `Ok` for no value references, else the first one is named, with
    /// its type when it exists.
    pub fn no_such_type(
        &self,
        function: &'static str,
        requested: &'static str,
        allowed: u32,
        vrs: &[u32],
    ) -> Result<crate::fmi2Status, Error> {
        self.check(function, allowed)?;
        let d = self.description();
        match vrs.first() {
            None => Ok(crate::fmi2Status::fmi2OK),
            Some(&vr) => Err(match resolve(d, function, vr)? {
                Target::Time => time_error(d, function, requested, false),
                Target::Elements { first, .. } => {
                    let v = &d.variables[first as usize];
                    Error::WrongType {
                        name: v.array_name().into(),
                        vr,
                        actual: v.kind.type_name_in(Standard::Fmi3),
                        requested,
                    }
                }
            }),
        }
    }
}
