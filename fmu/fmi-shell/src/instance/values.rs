//! Value access through the variable table: checked gets, and all-or-nothing sets that
//! honour each variable's causality and variability in the current phase.

use super::{Instance, Phase, mask};
use crate::types::fmi2Status;
use crate::variables::{self, Causality, Kind, Store, Variability};
use crate::{Error, Model};

impl<M: Model> Instance<M> {
    /// The variable `vr` when it is of type `requested` (by its FMI 2.0 name).
    pub(super) fn lookup(
        &self,
        vr: u32,
        requested: &'static str,
    ) -> Result<&variables::Variable, Error> {
        let v = variables::lookup(&self.desc.variables, vr)?;
        let same = matches!(
            (&v.kind, requested),
            (Kind::Real { .. }, "Real")
                | (Kind::Integer { .. }, "Integer")
                | (Kind::Boolean { .. }, "Boolean")
                | (Kind::String { .. }, "String")
        );
        if !same {
            let standard = self.standard();
            return Err(Error::WrongType {
                name: v.name.clone(),
                vr,
                actual: v.kind.type_name_in(standard),
                requested: variables::type_name_in(requested, standard),
            });
        }
        Ok(v)
    }

    /// Whether `v` may be set in the current state (FMI 2.0, section 4.2.4).
    pub(super) fn settable(&self, v: &variables::Variable) -> Result<(), Error> {
        let ok = match (v.causality, self.phase) {
            (Causality::Output, _) => false,
            (Causality::Parameter, Phase::Instantiated | Phase::InitializationMode) => true,
            (Causality::Parameter, Phase::StepComplete) => v.variability == Variability::Tunable,
            (
                Causality::Input,
                Phase::Instantiated | Phase::InitializationMode | Phase::StepComplete,
            ) => true,
            _ => false,
        };
        if ok {
            Ok(())
        } else {
            Err(Error::NotSettable {
                name: v.name.clone(),
                causality: v.causality.as_str(),
                variability: v.variability.as_str(),
                state: self.phase_name(),
            })
        }
    }

    /// Reads `vrs` of one type into `out`, checking the state and every reference.
    pub(super) fn get_values<T: Copy>(
        &self,
        function: &'static str,
        type_name: &'static str,
        vrs: &[u32],
        out: &mut [T],
        column: impl Fn(&Store) -> &Vec<T>,
    ) -> Result<fmi2Status, Error> {
        self.check(function, mask::GET)?;
        let col = column(&self.store);
        for (vr, o) in vrs.iter().zip(out.iter_mut()) {
            *o = col[self.lookup(*vr, type_name)?.kind.slot()];
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2GetReal`.
    pub fn get_real(&self, vrs: &[u32], out: &mut [f64]) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2GetReal", "fmi3GetFloat64");
        self.get_values(function, "Real", vrs, out, |s| &s.reals)
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&self, vrs: &[u32], out: &mut [i32]) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2GetInteger", "fmi3GetInt32");
        self.get_values(function, "Integer", vrs, out, |s| &s.integers)
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&self, vrs: &[u32], out: &mut [bool]) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2GetBoolean", "fmi3GetBoolean");
        self.get_values(function, "Boolean", vrs, out, |s| &s.booleans)
    }

    /// `fmi2GetString`: the values stay valid until the next call on this instance.
    pub fn get_string(&self, vrs: &[u32]) -> Result<Vec<&str>, Error> {
        self.check(self.f("fmi2GetString", "fmi3GetString"), mask::GET)?;
        vrs.iter()
            .map(|vr| Ok(self.store.strings[self.lookup(*vr, "String")?.kind.slot()].as_str()))
            .collect()
    }

    /// Writes `values` to `vrs` of one type. Every reference, the state, and every value
    /// (`invalid` returns the valid range of a rejected one) are checked before any value
    /// is written: a rejected call changes nothing.
    pub(super) fn set_values<T: Clone + ToString>(
        &mut self,
        function: &'static str,
        type_name: &'static str,
        vrs: &[u32],
        values: &[T],
        invalid: impl Fn(&Kind, &T) -> Option<String>,
        column: impl Fn(&mut Store) -> &mut Vec<T>,
    ) -> Result<fmi2Status, Error> {
        self.check(function, mask::SET)?;
        for (&vr, value) in vrs.iter().zip(values) {
            let v = self.lookup(vr, type_name)?;
            self.settable(v)?;
            if let Some(range) = invalid(&v.kind, value) {
                return Err(Error::OutOfRange {
                    name: v.name.clone(),
                    value: value.to_string(),
                    range,
                });
            }
        }
        let vars = &self.desc.variables;
        let col = column(&mut self.store);
        for (&vr, value) in vrs.iter().zip(values) {
            col[vars[vr as usize].kind.slot()] = value.clone();
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// `fmi2SetReal`, all or nothing; each value is checked against its variable's range.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<fmi2Status, Error> {
        let invalid = |k: &Kind, x: &f64| match k {
            Kind::Real { valid, .. } if !valid.accepts(*x) => Some(valid.describe()),
            _ => None,
        };
        let function = self.f("fmi2SetReal", "fmi3SetFloat64");
        self.set_values(function, "Real", vrs, values, invalid, |s| &mut s.reals)
    }

    /// `fmi2SetInteger`, all or nothing; each value is checked against `[min, max]`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<fmi2Status, Error> {
        let invalid = |k: &Kind, x: &i32| match k {
            Kind::Integer {
                range: Some((lo, hi)),
                ..
            } if !(lo..=hi).contains(&x) => Some(format!("[{lo}, {hi}]")),
            _ => None,
        };
        let function = self.f("fmi2SetInteger", "fmi3SetInt32");
        self.set_values(function, "Integer", vrs, values, invalid, |s| {
            &mut s.integers
        })
    }

    /// `fmi2SetBoolean`, all or nothing.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<fmi2Status, Error> {
        self.set_values(
            self.f("fmi2SetBoolean", "fmi3SetBoolean"),
            "Boolean",
            vrs,
            values,
            |_, _| None,
            |s| &mut s.booleans,
        )
    }

    /// `fmi2SetString`, all or nothing.
    pub fn set_string(&mut self, vrs: &[u32], values: &[String]) -> Result<fmi2Status, Error> {
        self.set_values(
            self.f("fmi2SetString", "fmi3SetString"),
            "String",
            vrs,
            values,
            |_, _| None,
            |s| &mut s.strings,
        )
    }
}
