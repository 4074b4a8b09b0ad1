//! The FMI 3.0 `modelDescription.xml` from the same [`Description`] as FMI 2.0's: the same
//! names, value references, units, ranges and start values. An array of the table is one
//! variable, with a `<Dimension>` of fixed size and the value reference of its first
//! element; `time` is the independent variable FMI 3.0 requires.
//!
//! A Float64 carries its unit through a declared type (`<Float64Type name="Length"
//! unit="m"/>`, `declaredType="Length"`), which FMI 3.0 allows as well as a `unit`
//! attribute on the variable: the `fmi` crate's importer (fmi-schema 0.8) reads the former
//! and rejects the latter, fmpy reads both.

use std::fmt::Write;

use crate::Description;
use crate::variables::{Causality, Kind, Variable};
use crate::xml::{bounds, escape, shared_elements, start_text, units};

/// The declared type that carries `unit`: a quantity's name where there is one.
pub fn declared_type(unit: &str) -> String {
    let quantity = match unit {
        "m" => "Length",
        "s" => "Time",
        "rad" => "Angle",
        "m/s" => "Velocity",
        "rad/s" => "AngularVelocity",
        "m/s2" => "Acceleration",
        "rad/s2" => "AngularAcceleration",
        "1/s" => "Rate",
        other => {
            let name: String = other
                .replace('/', "_per_")
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '_' {
                        c
                    } else {
                        '_'
                    }
                })
                .collect();
            return format!("Float64_{name}");
        }
    };
    quantity.to_string()
}

/// The value reference of the independent variable `time`: the first one after the table.
pub fn time_vr(d: &Description) -> u32 {
    d.variables.len() as u32
}

/// The variables as FMI 3.0 declares them: each scalar, and each array once, by its first
/// element (the others follow it in the table).
pub fn declared(d: &Description) -> impl Iterator<Item = &Variable> {
    d.variables
        .iter()
        .filter(|v| v.element.is_none_or(|e| e.index == 0))
}

/// The elements of the array (or the scalar) declared by `first`.
pub fn members<'a>(d: &'a Description, first: &Variable) -> &'a [Variable] {
    let n = first.element.map_or(1, |e| e.len as usize);
    &d.variables[first.vr as usize..first.vr as usize + n]
}

/// The FMI 3.0 type element's name of a variable.
fn type_element(k: &Kind) -> &'static str {
    match k {
        Kind::Real { .. } => "Float64",
        Kind::Integer { .. } => "Int32",
        Kind::Boolean { .. } => "Boolean",
        Kind::String { .. } => "String",
    }
}

/// The whole FMI 3.0 `modelDescription.xml`.
pub fn model_description(d: &Description) -> String {
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" instantiationToken="{}" description="{}" version="{}" generationTool="{}" variableNamingConvention="structured">"#,
        escape(&d.model_name),
        escape(&d.guid),
        escape(&d.description),
        escape(&d.version),
        escape(&d.generation_tool),
    );
    let _ = writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>"#,
        escape(&d.model_identifier)
    );
    shared_elements(w, d, &["s"], |w| {
        let _ = writeln!(w, "  <TypeDefinitions>");
        for u in units(d, &["s"]) {
            let _ = writeln!(
                w,
                r#"    <Float64Type name="{}" unit="{}"/>"#,
                escape(&declared_type(u)),
                escape(u)
            );
        }
        let _ = writeln!(w, "  </TypeDefinitions>");
    });
    let _ = writeln!(w, "  <ModelVariables>");
    let _ = writeln!(
        w,
        r#"    <Float64 name="time" valueReference="{}" description="Simulation time [s]" causality="independent" variability="continuous" declaredType="{}"/>"#,
        time_vr(d),
        declared_type("s")
    );
    for v in declared(d) {
        write_variable(w, d, v);
    }
    let _ = writeln!(w, "  </ModelVariables>");
    let _ = writeln!(w, "  <ModelStructure>");
    let outputs: Vec<u32> = declared(d)
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.vr)
        .collect();
    // Outputs change only in fmi3DoStep: no direct feedthrough from any input.
    for vr in &outputs {
        let _ = writeln!(w, r#"    <Output valueReference="{vr}" dependencies=""/>"#);
    }
    for vr in &outputs {
        let _ = writeln!(w, r#"    <InitialUnknown valueReference="{vr}"/>"#);
    }
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

/// One variable element: a scalar, or an array with its `<Dimension>` and one start value
/// per element.
fn write_variable(w: &mut String, d: &Description, v: &Variable) {
    let elements = members(d, v);
    let initial = match v.causality {
        Causality::Parameter => r#" initial="exact""#,
        _ => "",
    };
    let ty = type_element(&v.kind);
    let _ = write!(
        w,
        r#"    <{ty} name="{}" valueReference="{}" description="{}" causality="{}" variability="{}"{initial}"#,
        escape(v.array_name()),
        v.vr,
        escape(&v.description),
        v.causality.as_str(),
        v.variability.as_str(),
    );
    if let Kind::Real { unit: Some(u), .. } = &v.kind {
        let _ = write!(w, r#" declaredType="{}""#, escape(&declared_type(u)));
    }
    w.push_str(&bounds(&v.kind));
    // An array's start lists every element's.
    let start: Option<Vec<String>> = elements.iter().map(|e| start_text(&e.kind)).collect();
    if let Some(s) = start {
        let _ = write!(w, r#" start="{}""#, s.join(" "));
    }
    let string_start = match &v.kind {
        Kind::String { start, .. } => start.clone(),
        _ => None,
    };
    let dimension = v.element.map(|e| e.len);
    if dimension.is_none() && string_start.is_none() {
        let _ = writeln!(w, "/>");
        return;
    }
    let _ = write!(w, ">");
    // The schema's order: the dimensions, then a String's start.
    if let Some(n) = dimension {
        let _ = write!(w, r#"<Dimension start="{n}"/>"#);
    }
    if let Some(s) = string_start {
        let _ = write!(w, r#"<Start value="{}"/>"#, escape(&s));
    }
    let _ = writeln!(w, "</{ty}>");
}
