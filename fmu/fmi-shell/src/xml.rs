//! `modelDescription.xml` from a [`Description`].

use std::fmt::Write;

use crate::Description;
use crate::variables::{Causality, Kind};

/// Escapes text for an XML attribute.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// The SI base-unit exponents of the units this shell knows (`m`, `s`, `rad`).
pub(crate) fn base_unit(unit: &str) -> Option<&'static str> {
    Some(match unit {
        "m" => r#"m="1""#,
        "s" => r#"s="1""#,
        "rad" => r#"rad="1""#,
        "m/s" => r#"m="1" s="-1""#,
        "rad/s" => r#"s="-1" rad="1""#,
        "m/s2" => r#"m="1" s="-2""#,
        "rad/s2" => r#"s="-2" rad="1""#,
        "1/s" => r#"s="-1""#,
        "m3" => r#"m="3""#,
        "s2/m2" => r#"m="-2" s="2""#,
        "s2/rad2" => r#"s="2" rad="-2""#,
        _ => return None,
    })
}

/// Formats a Real so that it reads back bit-identically (`{:?}` is shortest round-trip).
pub(crate) fn real(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else if v.is_nan() {
        "NaN".into()
    } else if v > 0.0 {
        "INF".into()
    } else {
        "-INF".into()
    }
}

/// The `min` and `max` attributes of a Real or an Integer (none for the other types).
pub(crate) fn bounds(k: &Kind) -> String {
    match k {
        Kind::Real { valid, .. } => {
            let (lo, hi) = valid.bounds();
            let mut out = String::new();
            if let Some(lo) = lo {
                let _ = write!(out, r#" min="{}""#, real(lo));
            }
            if let Some(hi) = hi {
                let _ = write!(out, r#" max="{}""#, real(hi));
            }
            out
        }
        Kind::Integer {
            range: Some((lo, hi)),
            ..
        } => format!(r#" min="{lo}" max="{hi}""#),
        _ => String::new(),
    }
}

/// A Real, Integer or Boolean start value as the XML writes it; `None` without one, and for
/// a String (whose text each standard writes its own way).
pub(crate) fn start_text(k: &Kind) -> Option<String> {
    match k {
        Kind::Real { start, .. } => start.map(real),
        Kind::Integer { start, .. } => start.map(|s| s.to_string()),
        Kind::Boolean { start, .. } => start.map(|s| s.to_string()),
        Kind::String { .. } => None,
    }
}

/// The whole `modelDescription.xml`.
pub fn model_description(d: &Description) -> String {
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" version="{}" generationTool="{}" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        escape(&d.model_name),
        escape(&d.guid),
        escape(&d.description),
        escape(&d.version),
        escape(&d.generation_tool),
    );
    let _ = writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        escape(&d.model_identifier)
    );
    shared_elements(w, d, &[], |_| ());
    let _ = writeln!(w, "  <ModelVariables>");
    for (i, v) in d.variables.iter().enumerate() {
        let _ = writeln!(w, "    <!-- index {} -->", i + 1);
        let initial = match v.causality {
            Causality::Parameter => r#" initial="exact""#,
            _ => "",
        };
        let _ = write!(
            w,
            r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{}" variability="{}"{initial}>"#,
            escape(&v.name),
            v.vr,
            escape(&v.description),
            v.causality.as_str(),
            v.variability.as_str(),
        );
        let _ = write!(w, "<{}", v.kind.type_name());
        if let Kind::Real { unit: Some(u), .. } = &v.kind {
            let _ = write!(w, r#" unit="{}""#, escape(u));
        }
        w.push_str(&bounds(&v.kind));
        let start = match &v.kind {
            Kind::String { start, .. } => start.as_deref().map(escape),
            k => start_text(k),
        };
        if let Some(s) = start {
            let _ = write!(w, r#" start="{s}""#);
        }
        let _ = write!(w, "/>");
        let _ = writeln!(w, "</ScalarVariable>");
    }
    let _ = writeln!(w, "  </ModelVariables>");
    let _ = writeln!(w, "  <ModelStructure>");
    let outputs: Vec<usize> = d
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    if !outputs.is_empty() {
        // Outputs change only in fmi2DoStep: no direct feedthrough from any input.
        let _ = writeln!(w, "    <Outputs>");
        for i in &outputs {
            let _ = writeln!(w, r#"      <Unknown index="{i}" dependencies=""/>"#);
        }
        let _ = writeln!(w, "    </Outputs>");
        let _ = writeln!(w, "    <InitialUnknowns>");
        for i in &outputs {
            let _ = writeln!(w, r#"      <Unknown index="{i}"/>"#);
        }
        let _ = writeln!(w, "    </InitialUnknowns>");
    }
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

/// The units of the Real variables and `extra`, sorted, each once.
pub(crate) fn units<'a>(d: &'a Description, extra: &[&'static str]) -> Vec<&'a str> {
    let mut units: Vec<&str> = d
        .variables
        .iter()
        .filter_map(|v| match v.kind {
            Kind::Real { unit, .. } => unit,
            _ => None,
        })
        .chain(extra.iter().copied())
        .collect();
    units.sort_unstable();
    units.dedup();
    units
}

/// `<UnitDefinitions>`, `<LogCategories>` and `<DefaultExperiment>`, which FMI 2.0 and
/// FMI 3.0 write alike, with `between` (FMI 3.0's `<TypeDefinitions>`) after the units.
/// `extra` names units beyond those of the variables (FMI 3.0's `time` is in `s`).
pub(crate) fn shared_elements(
    w: &mut String,
    d: &Description,
    extra: &[&'static str],
    between: impl FnOnce(&mut String),
) {
    let units = units(d, extra);
    if !units.is_empty() {
        let _ = writeln!(w, "  <UnitDefinitions>");
        for u in units {
            match base_unit(u) {
                Some(b) => {
                    let _ = writeln!(
                        w,
                        r#"    <Unit name="{}"><BaseUnit {b}/></Unit>"#,
                        escape(u)
                    );
                }
                None => {
                    let _ = writeln!(w, r#"    <Unit name="{}"/>"#, escape(u));
                }
            }
        }
        let _ = writeln!(w, "  </UnitDefinitions>");
    }
    between(w);
    let _ = writeln!(w, "  <LogCategories>");
    for (name, text) in crate::LOG_CATEGORIES {
        let _ = writeln!(
            w,
            r#"    <Category name="{name}" description="{}"/>"#,
            escape(text)
        );
    }
    let _ = writeln!(w, "  </LogCategories>");
    if let Some(e) = &d.default_experiment {
        let _ = writeln!(
            w,
            r#"  <DefaultExperiment startTime="{}" stopTime="{}" stepSize="{}"/>"#,
            real(e.start_time_s),
            real(e.stop_time_s),
            real(e.step_size_s)
        );
    }
}
