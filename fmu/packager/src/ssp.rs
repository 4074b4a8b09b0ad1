//! `KobukiNavigation.ssp`: the two-FMU system as an SSP 1.0 archive (System Structure and
//! Parameterization), for co-simulation tools that read SSP rather than OSP files.
//!
//! The archive holds `SystemStructure.ssd` (one system, the `navigator` and `plant`
//! components, their connectors with kind and type, every connection and a default
//! experiment), both FMUs under `resources/`, and `resources/KobukiNavigation.ssv`, the
//! parameter set bound at the system level: the goal, the plant's start pose and the
//! navigator's six gains, named `component.variable` as SSP prescribes for a binding on a
//! system.
//!
//! Only Real parameters are bound. OMSimulator 3.0's Python API fails on a String binding,
//! and fmpy's SSP simulation sets a Boolean binding from its text, so `"false"` would read
//! as true; the world therefore stays in the plant FMU's `resources/`.
//!
//! Connectors and their types come from the two variable tables, so they cannot drift from
//! the FMUs. The goal has no connector: it is an FMU input that nothing drives, and an SSP
//! connector of kind `input` is one a connection feeds. It is set by the binding before
//! initialisation, as SSP allows for FMI 2.0 inputs.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use fmi_shell::variables::{Causality, Kind};
use fmi_shell::{Description, xml::escape};
use navigator::interface::GOAL_INPUTS;

use crate::archive::{Entry, PackageError, write_archive};

/// The archive's name.
pub const SSP_FILE: &str = "KobukiNavigation.ssp";
/// The parameter set inside it.
pub const SSV_FILE: &str = "resources/KobukiNavigation.ssv";
/// The navigator component's name in the system.
pub const NAVIGATOR: &str = "navigator";
/// The plant component's name in the system.
pub const PLANT: &str = "plant";

/// The system's scenario and the navigator parameters bound in the parameter set.
#[derive(Clone, Debug, PartialEq)]
pub struct Setup {
    /// Goal pose in the world frame: x (m), y (m), heading (rad).
    pub goal: [f64; 3],
    /// The plant's start pose in the world frame: x (m), y (m), heading (rad).
    pub start: [f64; 3],
    /// Navigator parameters by FMU name (the gains), bound as `navigator.NAME`.
    pub navigator: Vec<(String, f64)>,
    /// Stop time of the default experiment (s).
    pub stop_time_s: f64,
    /// Communication step of the default experiment (s).
    pub step_size_s: f64,
}

impl Setup {
    /// The paper's Fig. 4, the world the plant FMU carries: start (0, 0, 0), goal (4, 0, 0),
    /// 30 s at 20 Hz, with the given navigator parameters.
    pub fn fig4(navigator: Vec<(String, f64)>) -> Self {
        Self {
            goal: [4.0, 0.0, 0.0],
            start: [0.0, 0.0, 0.0],
            navigator,
            stop_time_s: 30.0,
            step_size_s: 0.05,
        }
    }
}

/// The start values of the six gains in a navigator description.
pub fn default_gains(navigator: &Description) -> Vec<(String, f64)> {
    navigator::params::GAINS
        .iter()
        .filter_map(|name| {
            navigator
                .variables
                .iter()
                .find(|v| v.name == *name)
                .and_then(|v| match v.kind {
                    Kind::Real { start, .. } => start.map(|s| (name.to_string(), s)),
                    _ => None,
                })
        })
        .collect()
}

/// The system's connections, name to name: `(true, name)` from the plant's output to the
/// navigator's input of that name, `(false, name)` from the navigator's output to the
/// plant's input. Derived from the two variable tables, in the navigator's declaration
/// order; the OSP system structure uses the same list.
pub fn connections(navigator: &Description, plant: &Description) -> Vec<(bool, String)> {
    let has = |d: &Description, name: &str, c: Causality| {
        d.variables
            .iter()
            .any(|v| v.name == name && v.causality == c)
    };
    let mut links = Vec::new();
    for v in &navigator.variables {
        match v.causality {
            Causality::Input if has(plant, &v.name, Causality::Output) => {
                links.push((true, v.name.clone()))
            }
            Causality::Output if has(plant, &v.name, Causality::Input) => {
                links.push((false, v.name.clone()))
            }
            _ => {}
        }
    }
    links
}

/// Unit of a Real variable by name.
fn unit_of(desc: &Description, name: &str) -> Option<&'static str> {
    desc.variables
        .iter()
        .find(|v| v.name == name)
        .and_then(|v| match v.kind {
            Kind::Real { unit, .. } => unit,
            _ => None,
        })
}

/// `<ssc:Real unit="…"/>` or the other type elements, for a connector.
fn type_element(desc: &Description, name: &str) -> Result<String, PackageError> {
    let v = desc
        .variables
        .iter()
        .find(|v| v.name == name)
        .ok_or_else(|| {
            PackageError::Ssp(format!(
                "{}: no variable `{name}` for an SSP connector",
                desc.model_identifier
            ))
        })?;
    Ok(match &v.kind {
        Kind::Real { unit: Some(u), .. } => format!("<ssc:Real unit=\"{}\"/>", escape(u)),
        Kind::Real { unit: None, .. } => "<ssc:Real/>".into(),
        Kind::Integer { .. } => "<ssc:Integer/>".into(),
        Kind::Boolean { .. } => "<ssc:Boolean/>".into(),
        Kind::String { .. } => "<ssc:String/>".into(),
    })
}

/// The SI base-unit exponents of the units the system uses (`<ssc:BaseUnit …/>`).
fn base_unit(unit: &str) -> Option<&'static str> {
    Some(match unit {
        "m" => r#"m="1""#,
        "rad" => r#"rad="1""#,
        "s" => r#"s="1""#,
        "1/s" => r#"s="-1""#,
        "m/s" => r#"m="1" s="-1""#,
        "rad/s" => r#"rad="1" s="-1""#,
        "m3" => r#"m="3""#,
        _ => return None,
    })
}

fn units_block(units: &BTreeSet<&'static str>, prefix: &str, indent: &str) -> String {
    let mut s = format!("{indent}<{prefix}:Units>\n");
    for u in units {
        let base = base_unit(u).unwrap_or_default();
        s.push_str(&format!(
            "{indent}  <ssc:Unit name=\"{}\"><ssc:BaseUnit {base}/></ssc:Unit>\n",
            escape(u)
        ));
    }
    s.push_str(&format!("{indent}</{prefix}:Units>\n"));
    s
}

/// `SystemStructure.ssd` for the two descriptions.
pub fn system_structure(
    navigator: &Description,
    plant: &Description,
    setup: &Setup,
) -> Result<String, PackageError> {
    let links = connections(navigator, plant);
    let mut units = BTreeSet::new();
    let mut connector =
        |desc: &Description, name: &str, kind: &str| -> Result<String, PackageError> {
            if let Some(u) = unit_of(desc, name) {
                units.insert(u);
            }
            Ok(format!(
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\">{}</ssd:Connector>\n",
                escape(name),
                type_element(desc, name)?
            ))
        };
    let mut nav = String::new();
    let mut pl = String::new();
    for (to_navigator, name) in &links {
        let (nav_kind, plant_kind) = if *to_navigator {
            ("input", "output")
        } else {
            ("output", "input")
        };
        nav.push_str(&connector(navigator, name, nav_kind)?);
        pl.push_str(&connector(plant, name, plant_kind)?);
    }
    for (name, _) in &setup.navigator {
        nav.push_str(&connector(navigator, name, "parameter")?);
    }
    // The plant's truth, for results: not connected.
    for p in fmu_adapters::plant::PORTS.iter().filter(|p| p.is_truth()) {
        pl.push_str(&connector(plant, p.name, "output")?);
    }
    for name in ["start.x", "start.y", "start.theta"] {
        pl.push_str(&connector(plant, name, "parameter")?);
    }
    let component = |name: &str, desc: &Description, connectors: &str| {
        format!(
            "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\" description=\"{}\">\n        <ssd:Connectors>\n{connectors}        </ssd:Connectors>\n      </ssd:Component>\n",
            desc.model_identifier,
            escape(&desc.description)
        )
    };
    let mut x = String::from(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- KobukiNavigation: the navigator drives the plant; the plant's odometry and lidar feed the
     navigator. Variables connect name to name. The goal, the start pose and the gains are
     bound from resources/KobukiNavigation.ssv. -->
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="KobukiNavigation" generationTool="kobuki-apf package">
  <ssd:System name="KobukiNavigation" description="Kobuki APF + polar navigator in closed loop with the Kobuki plant and its RPLidar A2">
    <ssd:ParameterBindings>
"#,
    );
    x.push_str(&format!(
        "      <ssd:ParameterBinding source=\"{SSV_FILE}\"/>\n    </ssd:ParameterBindings>\n    <ssd:Elements>\n"
    ));
    x.push_str(&component(NAVIGATOR, navigator, &nav));
    x.push_str(&component(PLANT, plant, &pl));
    x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (to_navigator, name) in &links {
        let (from, to) = if *to_navigator {
            (PLANT, NAVIGATOR)
        } else {
            (NAVIGATOR, PLANT)
        };
        let n = escape(name);
        x.push_str(&format!(
            "      <ssd:Connection startElement=\"{from}\" startConnector=\"{n}\" endElement=\"{to}\" endConnector=\"{n}\"/>\n"
        ));
    }
    x.push_str("    </ssd:Connections>\n  </ssd:System>\n");
    x.push_str(&units_block(&units, "ssd", "  "));
    x.push_str(&format!(
        "  <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{:?}\"/>\n</ssd:SystemStructureDescription>\n",
        setup.stop_time_s
    ));
    Ok(x)
}

/// `resources/KobukiNavigation.ssv`: the goal, the start pose and the navigator parameters,
/// named `component.variable`.
pub fn parameter_values(
    navigator: &Description,
    plant: &Description,
    setup: &Setup,
) -> Result<String, PackageError> {
    let mut rows: Vec<(String, f64, Option<&'static str>)> = Vec::new();
    for (k, name) in GOAL_INPUTS.map(|p| p.name).iter().enumerate() {
        rows.push((
            format!("{NAVIGATOR}.{name}"),
            setup.goal[k],
            unit_of(navigator, name),
        ));
    }
    for (name, v) in &setup.navigator {
        type_element(navigator, name)?;
        rows.push((format!("{NAVIGATOR}.{name}"), *v, unit_of(navigator, name)));
    }
    for (k, name) in ["start.x", "start.y", "start.theta"].iter().enumerate() {
        rows.push((
            format!("{PLANT}.{name}"),
            setup.start[k],
            unit_of(plant, name),
        ));
    }
    parameter_set("KobukiNavigation", &rows)
}

/// An SSP 1.0 parameter set (`.ssv`) named `name`: one Real parameter per row (name,
/// value, unit), and the units it uses. A non-finite value is an error naming it.
pub fn parameter_set(
    name: &str,
    rows: &[(String, f64, Option<&'static str>)],
) -> Result<String, PackageError> {
    let mut units = BTreeSet::new();
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" version=\"1.0\" name=\"{}\">\n  <ssv:Parameters>\n",
        escape(name)
    );
    for (name, v, unit) in rows {
        if !v.is_finite() {
            return Err(PackageError::Ssp(format!(
                "SSP parameter `{name}` = {v} is invalid: valid range is finite"
            )));
        }
        let unit = match unit {
            Some(u) => {
                units.insert(*u);
                format!(" unit=\"{}\"", escape(u))
            }
            None => String::new(),
        };
        s.push_str(&format!(
            "    <ssv:Parameter name=\"{}\"><ssv:Real value=\"{v:?}\"{unit}/></ssv:Parameter>\n",
            escape(name)
        ));
    }
    s.push_str("  </ssv:Parameters>\n");
    s.push_str(&units_block(&units, "ssv", "  "));
    s.push_str("</ssv:ParameterSet>\n");
    Ok(s)
}

/// Writes `<out_dir>/KobukiNavigation.ssp` from the two packaged FMUs (their bytes and
/// descriptions) and the setup.
pub fn write_ssp(
    out_dir: &Path,
    navigator: (&Description, Vec<u8>),
    plant: (&Description, Vec<u8>),
    setup: &Setup,
) -> Result<PathBuf, PackageError> {
    std::fs::create_dir_all(out_dir).map_err(|source| PackageError::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let ssd = system_structure(navigator.0, plant.0, setup)?;
    let ssv = parameter_values(navigator.0, plant.0, setup)?;
    let files: Vec<Entry> = vec![
        ("SystemStructure.ssd".into(), ssd.into_bytes()),
        (SSV_FILE.into(), ssv.into_bytes()),
        (
            format!("resources/{}.fmu", navigator.0.model_identifier),
            navigator.1,
        ),
        (
            format!("resources/{}.fmu", plant.0.model_identifier),
            plant.1,
        ),
    ];
    let target = out_dir.join(SSP_FILE);
    write_archive(&target, &files)?;
    Ok(target)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn descriptions(beams: usize) -> (Description, Description) {
        (
            fmu_adapters::navigator::description(beams),
            fmu_adapters::plant::description(beams),
        )
    }

    #[test]
    fn every_navigator_input_but_the_goal_has_exactly_one_incoming_connection() {
        let (nav, plant) = descriptions(720);
        let setup = Setup::fig4(default_gains(&nav));
        let ssd = system_structure(&nav, &plant, &setup).unwrap();
        for v in nav
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
        {
            let into = format!(
                "endElement=\"navigator\" endConnector=\"{}\"",
                escape(&v.name)
            );
            let n = ssd.matches(&into).count();
            if v.name.starts_with("goal.") {
                assert_eq!(n, 0, "{}", v.name);
            } else {
                assert_eq!(n, 1, "{}", v.name);
            }
        }
        assert_eq!(ssd.matches("<ssd:Connection ").count(), 3 + 720 + 2);
        let ssv = parameter_values(&nav, &plant, &setup).unwrap();
        for name in [
            "navigator.goal.x",
            "navigator.k_rho",
            "navigator.q_star",
            "plant.start.theta",
        ] {
            assert!(ssv.contains(&format!("name=\"{name}\"")), "{name}");
        }
        assert!(!ssv.contains("<ssv:String") && !ssv.contains("<ssv:Boolean"));
    }

    #[test]
    fn the_default_gains_are_the_six_start_values() {
        let (nav, _) = descriptions(360);
        let g = default_gains(&nav);
        let names: Vec<&str> = g.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, navigator::params::GAINS);
        assert_eq!(g[0].1, navigator::Params::default().gains.k_rho);
    }

    #[test]
    fn a_non_finite_binding_is_an_error_naming_it() {
        let (nav, plant) = descriptions(360);
        let mut setup = Setup::fig4(default_gains(&nav));
        setup.goal[1] = f64::NAN;
        let e = parameter_values(&nav, &plant, &setup).unwrap_err();
        assert!(e.to_string().contains("navigator.goal.y"), "{e}");
    }
}
