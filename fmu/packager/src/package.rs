//! Builds `KobukiNavigator.fmu` and `KobukiPlant.fmu`, as FMI 2.0 and as FMI 3.0 FMUs:
//! `modelDescription.xml` from the variable table, the adapters' shared library (which
//! exports both standards' functions) as `binaries/<platform>/<modelIdentifier>.so`,
//! `resources/*.cfg`, and the documentation; and the OSP system folder.

use std::path::{Path, PathBuf};

use fmi_shell::variables::{Causality, Kind};
use fmi_shell::{Description, Standard, xml};

pub use crate::archive::{Entry, PackageError, write_archive};
use fmu_adapters::config::Config;
use fmu_adapters::{MAX_BEAMS, navigator as model, plant};
use navigator::interface::GOAL_INPUTS;

/// The platform folder inside `binaries/` for the running platform in `standard`: FMI
/// 2.0's `linux64`, FMI 3.0's platform tuple `x86_64-linux`.
pub fn platform_folder(standard: Standard) -> String {
    use std::env::consts::{ARCH, OS};
    match standard {
        Standard::Fmi2 => match (OS, ARCH) {
            ("linux", "x86") => "linux32",
            ("macos", _) => "darwin64",
            ("windows", "x86_64") => "win64",
            // FMI 2.0 has no aarch64 folder; importers look in linux64 for it too.
            _ => "linux64",
        }
        .into(),
        Standard::Fmi3 => {
            let os = match OS {
                "macos" => "darwin",
                os => os,
            };
            format!("{ARCH}-{os}")
        }
    }
}

/// The folder an FMU of `standard` goes to inside the output folder: FMI 2.0's at its top,
/// FMI 3.0's in `fmi3/`.
pub fn standard_dir(out_dir: &Path, standard: Standard) -> PathBuf {
    match standard {
        Standard::Fmi2 => out_dir.to_path_buf(),
        Standard::Fmi3 => out_dir.join("fmi3"),
    }
}

/// The path of the shared library inside an FMU of `standard`.
fn library_entry(standard: Standard, model_identifier: &str) -> String {
    format!(
        "binaries/{}/{model_identifier}{}",
        platform_folder(standard),
        std::env::consts::DLL_SUFFIX
    )
}

fn fmu_entries(
    desc: &Description,
    standard: Standard,
    library: &[u8],
    resources: Vec<Entry>,
) -> Vec<Entry> {
    let (xml, icon) = match standard {
        Standard::Fmi2 => (desc.to_xml(), "model.png"),
        Standard::Fmi3 => (desc.to_fmi3_xml(), "terminalsAndIcons/icon.png"),
    };
    let mut files = vec![
        ("modelDescription.xml".to_string(), xml.into_bytes()),
        (
            library_entry(standard, &desc.model_identifier),
            library.to_vec(),
        ),
        (
            icon.to_string(),
            crate::icon::png(if desc.model_identifier == model::MODEL_IDENTIFIER {
                [0, 150, 80]
            } else {
                [40, 110, 200]
            }),
        ),
        (
            "documentation/index.html".to_string(),
            interface_html(desc, standard).into_bytes(),
        ),
        (
            "documentation/index.md".to_string(),
            interface_table(desc, standard).into_bytes(),
        ),
    ];
    files.extend(
        resources
            .into_iter()
            .map(|(n, d)| (format!("resources/{n}"), d)),
    );
    files
}

fn check(beams: usize, library: &Path) -> Result<Vec<u8>, PackageError> {
    if !(1..=MAX_BEAMS).contains(&beams) {
        return Err(PackageError::Beams(beams));
    }
    if !library.is_file() {
        return Err(PackageError::MissingLibrary(library.to_path_buf()));
    }
    std::fs::read(library).map_err(|source| PackageError::Io {
        path: library.to_path_buf(),
        source,
    })
}

/// Writes `KobukiNavigator.fmu` of `standard` for `beams` beams from the shared library at
/// `library`, into [`standard_dir`]`(out_dir, standard)`.
pub fn write_fmu(
    out_dir: &Path,
    standard: Standard,
    beams: usize,
    library: &Path,
) -> Result<PathBuf, PackageError> {
    let lib = check(beams, library)?;
    write_navigator(out_dir, standard, &Config::with_beams(beams), &lib)
}

/// Writes `KobukiNavigator.fmu` of `standard` with the configuration `cfg` (beams and
/// parameter start values) into [`standard_dir`]`(out_dir, standard)`, taking the shared
/// library from the already packaged FMI 2.0 FMU at `base` (the same library serves both
/// standards). The start values go into `modelDescription.xml` and into
/// `resources/navigator.cfg`, which the binary reads at instantiation, so that both agree.
pub fn write_configured_fmu(
    base: &Path,
    out_dir: &Path,
    standard: Standard,
    cfg: &Config,
) -> Result<PathBuf, PackageError> {
    let io = |source| PackageError::Io {
        path: base.to_path_buf(),
        source,
    };
    let zerr = |source| PackageError::Zip {
        path: base.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(base).map_err(io)?;
    let mut zip = zip::ZipArchive::new(file).map_err(zerr)?;
    let name = library_entry(Standard::Fmi2, model::MODEL_IDENTIFIER);
    let mut lib = Vec::new();
    std::io::Read::read_to_end(&mut zip.by_name(&name).map_err(zerr)?, &mut lib).map_err(io)?;
    write_navigator(out_dir, standard, cfg, &lib)
}

fn write_navigator(
    out_dir: &Path,
    standard: Standard,
    cfg: &Config,
    lib: &[u8],
) -> Result<PathBuf, PackageError> {
    if !(1..=MAX_BEAMS).contains(&cfg.beams) {
        return Err(PackageError::Beams(cfg.beams));
    }
    let desc = model::LAYOUT.configured(cfg)?;
    let out_dir = &standard_dir(out_dir, standard);
    std::fs::create_dir_all(out_dir).map_err(|source| PackageError::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let target = out_dir.join(format!("{}.fmu", model::MODEL_IDENTIFIER));
    let resources = vec![(
        model::CONFIG_FILE.to_string(),
        cfg.text(model::MODEL_IDENTIFIER).into_bytes(),
    )];
    write_archive(&target, &fmu_entries(&desc, standard, lib, resources))?;
    Ok(target)
}

/// The world shipped in the plant FMU's resources: the paper's Fig. 4 (two boxes).
pub const PLANT_WORLD: &str = models::PAPER_FIG4_WORLD;

/// Writes `KobukiPlant.fmu` of `standard` for `beams` beams, with the Fig. 4 world in its
/// resources, into [`standard_dir`]`(out_dir, standard)`.
pub fn write_plant_fmu(
    out_dir: &Path,
    standard: Standard,
    beams: usize,
    library: &Path,
) -> Result<PathBuf, PackageError> {
    let lib = check(beams, library)?;
    let out_dir = &standard_dir(out_dir, standard);
    std::fs::create_dir_all(out_dir).map_err(|source| PackageError::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let target = out_dir.join(format!("{}.fmu", plant::MODEL_IDENTIFIER));
    let resources = vec![
        (
            plant::CONFIG_FILE.to_string(),
            Config::with_beams(beams)
                .text(plant::MODEL_IDENTIFIER)
                .into_bytes(),
        ),
        (
            plant::WORLD_FILE.to_string(),
            PLANT_WORLD.as_bytes().to_vec(),
        ),
    ];
    write_archive(
        &target,
        &fmu_entries(&plant::description(beams), standard, &lib, resources),
    )?;
    Ok(target)
}

/// The OSP system structure connecting plant and navigator name to name, set up for the
/// paper's Fig. 4 (start (0, 0, 0), goal (4, 0, 0)).
pub fn osp_system_structure(beams: usize) -> String {
    let fig4 = crate::ssp::Setup::fig4(Vec::new());
    let initial = |names: [&str; 3], values: [f64; 3]| {
        names
            .iter()
            .zip(values)
            .map(|(n, v)| {
                format!(
                    "        <InitialValue variable=\"{n}\"><Real value=\"{v:?}\"/></InitialValue>\n"
                )
            })
            .collect::<String>()
    };
    let step = fig4.step_size_s;
    let (nav_id, plant_id) = (model::MODEL_IDENTIFIER, plant::MODEL_IDENTIFIER);
    let mut x = format!(
        r#"<?xml version="1.0" encoding="utf-8"?>
<!-- KobukiNavigation: the navigator drives the plant; the plant's odometry and lidar feed the
     navigator. Variables connect name to name. Set up for the paper's Fig. 4. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>{step:?}</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="navigator" source="{nav_id}.fmu" stepSize="{step:?}">
      <InitialValues>
{}      </InitialValues>
    </Simulator>
    <Simulator name="plant" source="{plant_id}.fmu" stepSize="{step:?}">
      <InitialValues>
{}      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
"#,
        initial(GOAL_INPUTS.map(|p| p.name), fig4.goal),
        initial(["start.x", "start.y", "start.theta"], fig4.start),
    );
    let mut connect = |from: &str, to: &str, name: &str| {
        x.push_str(&format!(
            "    <VariableConnection><Variable simulator=\"{from}\" name=\"{name}\"/><Variable simulator=\"{to}\" name=\"{name}\"/></VariableConnection>\n"
        ));
    };
    let (navigator, plant) = (model::description(beams), plant::description(beams));
    for (to_navigator, name) in crate::ssp::connections(&navigator, &plant) {
        if to_navigator {
            connect("plant", "navigator", &name);
        } else {
            connect("navigator", "plant", &name);
        }
    }
    x.push_str("  </Connections>\n</OspSystemStructure>\n");
    x
}

/// Writes the system folder `<out_dir>/KobukiNavigation/`: both FMUs and
/// `OspSystemStructure.xml`, ready for libcosim (`cosim run`, libcosimpy).
pub fn write_system(out_dir: &Path, beams: usize, library: &Path) -> Result<PathBuf, PackageError> {
    let dir = out_dir.join("KobukiNavigation");
    write_fmu(&dir, Standard::Fmi2, beams, library)?;
    write_plant_fmu(&dir, Standard::Fmi2, beams, library)?;
    let xml = dir.join("OspSystemStructure.xml");
    let tmp = dir.join("OspSystemStructure.xml.partial");
    std::fs::write(&tmp, osp_system_structure(beams)).map_err(|source| PackageError::Io {
        path: tmp.clone(),
        source,
    })?;
    std::fs::rename(&tmp, &xml).map_err(|source| PackageError::Io {
        path: xml.clone(),
        source,
    })?;
    Ok(dir)
}

/// Writes `<out_dir>/KobukiNavigation.ssp` from the FMUs already packaged in `out_dir`, set
/// up for the paper's Fig. 4 with the navigator FMU's own gains.
pub fn write_default_ssp(out_dir: &Path, beams: usize) -> Result<PathBuf, PackageError> {
    let navigator = model::description(beams);
    let plant = plant::description(beams);
    let setup = crate::ssp::Setup::fig4(crate::ssp::default_gains(&navigator));
    let fmu = |d: &Description| out_dir.join(format!("{}.fmu", d.model_identifier));
    write_ssp_from(
        (&navigator, &fmu(&navigator)),
        (&plant, &fmu(&plant)),
        out_dir,
        &setup,
    )
}

/// Writes `<out_dir>/KobukiNavigation.ssp` from two packaged FMUs, each given by its
/// description and its path.
pub fn write_ssp_from(
    navigator: (&Description, &Path),
    plant: (&Description, &Path),
    out_dir: &Path,
    setup: &crate::ssp::Setup,
) -> Result<PathBuf, PackageError> {
    let read = |path: &Path| {
        std::fs::read(path).map_err(|source| PackageError::Io {
            path: path.to_path_buf(),
            source,
        })
    };
    crate::ssp::write_ssp(
        out_dir,
        (navigator.0, read(navigator.1)?),
        (plant.0, read(plant.1)?),
        setup,
    )
}

/// The interface of `standard` as a Markdown table: name, causality, variability, type,
/// unit, start, description. FMI 2.0 collapses an array's element rows into one
/// (`lidar.range[1] … lidar.range[360]`); FMI 3.0 declares the array as one variable of
/// type `Float64[360]`, and adds the independent variable `time`. The guide's interface
/// sections are these tables for 360 beams.
pub fn interface_table(desc: &Description, standard: Standard) -> String {
    let mut s = String::from(
        "| Name | Causality | Variability | Type | Unit | Start | Description |\n|---|---|---|---|---|---|---|\n",
    );
    if standard == Standard::Fmi3 {
        s.push_str(
            "| `time` | independent | continuous | Float64 | s |  | Simulation time [s] |\n",
        );
    }
    for v in &desc.variables {
        if v.element.is_some_and(|e| e.index > 0) {
            continue;
        }
        let (ty, unit, start) = match &v.kind {
            Kind::Real { unit, start, .. } => (
                v.kind.type_name_in(standard),
                unit.unwrap_or(""),
                start.map(fmt_real).unwrap_or_default(),
            ),
            Kind::Integer { start, .. } => (
                v.kind.type_name_in(standard),
                "",
                start.map(|s| s.to_string()).unwrap_or_default(),
            ),
            Kind::Boolean { start, .. } => (
                v.kind.type_name_in(standard),
                "",
                start.map(|s| s.to_string()).unwrap_or_default(),
            ),
            Kind::String { start, .. } => (
                v.kind.type_name_in(standard),
                "",
                start.clone().unwrap_or_default(),
            ),
        };
        let (name, ty) = match (v.element, standard) {
            (None, _) => (v.name.clone(), ty.to_string()),
            (Some(e), Standard::Fmi2) => (
                format!("{0}[1] … {0}[{1}]", v.array_name(), e.len),
                ty.to_string(),
            ),
            (Some(e), Standard::Fmi3) => (v.array_name().to_string(), format!("{ty}[{}]", e.len)),
        };
        let causality = match v.causality {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
        };
        s.push_str(&format!(
            "| `{name}` | {causality} | {} | {ty} | {unit} | {start} | {} |\n",
            v.variability.as_str(),
            xml::escape(&v.description).replace('|', "\\|")
        ));
    }
    s
}

/// The interface as an HTML page, `documentation/index.html`: the entry point FMI names
/// for an FMU's documentation. The same rows as [`interface_table`].
pub fn interface_html(desc: &Description, standard: Standard) -> String {
    let title = xml::escape(&desc.model_name);
    let mut s = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:0.2em 0.5em;text-align:left;vertical-align:top}}code{{white-space:nowrap}}</style>\n</head>\n<body>\n<h1>{title}</h1>\n<p>{}</p>\n<p>FMI {} Co-Simulation, <code>modelIdentifier</code> {}, version {}. SI units; angles in radians, counter-clockwise positive (ROS REP 103).</p>\n<table>\n",
        xml::escape(&desc.description),
        standard.pick("2.0", "3.0"),
        xml::escape(&desc.model_identifier),
        xml::escape(&desc.version),
    );
    for (k, line) in interface_table(desc, standard).lines().enumerate() {
        if k == 1 {
            continue; // the Markdown separator row
        }
        let cells: Vec<&str> = line.trim_matches('|').split(" | ").map(str::trim).collect();
        let tag = if k == 0 { "th" } else { "td" };
        s.push_str("<tr>");
        for c in cells {
            // The Markdown cells are already XML-escaped; `code` spans and `\|` map back.
            let c = c.replace("\\|", "|");
            let c = match c.strip_prefix('`').and_then(|c| c.strip_suffix('`')) {
                Some(inner) => format!("<code>{inner}</code>"),
                None => c,
            };
            s.push_str(&format!("<{tag}>{c}</{tag}>"));
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</table>\n</body>\n</html>\n");
    s
}

fn fmt_real(v: f64) -> String {
    if (v - std::f64::consts::PI).abs() < 1e-15 {
        "π".into()
    } else if (v + std::f64::consts::PI).abs() < 1e-15 {
        "−π".into()
    } else if v.fract() != 0.0 && format!("{v}").len() > 8 {
        format!("{v:.6}")
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The generated table between `<!-- NAME:begin -->` and `<!-- NAME:end -->` in the
    /// guide's interfaces page.
    fn guide_table(name: &str) -> String {
        let page = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/src/interfaces.md");
        let text = std::fs::read_to_string(page).unwrap();
        let begin = format!("<!-- {name}:begin -->\n");
        let start = text
            .find(&begin)
            .unwrap_or_else(|| panic!("{page} has no `{name}` markers"))
            + begin.len();
        let end = text.find(&format!("<!-- {name}:end -->")).unwrap();
        text[start..end].to_string()
    }

    #[test]
    fn the_guides_interface_tables_match_the_variable_tables() {
        for (name, desc, standard, flags) in [
            (
                "interface-table",
                model::description(360),
                Standard::Fmi2,
                "--interface-table",
            ),
            (
                "plant-interface-table",
                plant::description(360),
                Standard::Fmi2,
                "--plant-interface-table",
            ),
            (
                "fmi3-interface-table",
                model::description(360),
                Standard::Fmi3,
                "--interface-table --fmi-version 3",
            ),
        ] {
            assert_eq!(
                guide_table(name),
                interface_table(&desc, standard),
                "docs/src/interfaces.md: the table `{name}` is stale: regenerate it with `package {flags}`"
            );
        }
        let fmi3 = guide_table("fmi3-interface-table");
        assert!(fmi3.contains("| `lidar.range` | input | continuous | Float64[360] | m |"));
        assert!(!fmi3.contains("lidar.range[2]"));
    }

    #[test]
    fn system_structure_connects_every_beam_name_to_name() {
        let x = osp_system_structure(720);
        assert_eq!(x.matches("<VariableConnection>").count(), 3 + 720 + 2);
        assert!(x.contains(r#"<Variable simulator="plant" name="lidar.range[720]"/><Variable simulator="navigator" name="lidar.range[720]"/>"#));
    }

    #[test]
    fn packaging_rejects_bad_beam_counts_and_missing_libraries() {
        let dir = std::env::temp_dir().join("kobuki-package-test");
        assert!(matches!(
            write_fmu(&dir, Standard::Fmi2, 0, Path::new("/nonexistent")),
            Err(PackageError::Beams(0))
        ));
        let e = write_fmu(
            &dir,
            Standard::Fmi3,
            360,
            Path::new("/nonexistent/libfmu.so"),
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("cargo build --release -p fmu-adapters"),
            "{e}"
        );
    }
}
