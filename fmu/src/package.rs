//! Builds `KobukiNavigator.fmu` and `KobukiPlant.fmu`: `modelDescription.xml` from the
//! variable table, the adapters' shared library as `binaries/linux64/<modelIdentifier>.so`,
//! `resources/*.cfg`, and the documentation; and the OSP system folder.

use std::io::Write;
use std::path::{Path, PathBuf};

use fmi2_shell::variables::{Causality, Kind};
use fmi2_shell::{Description, xml};

use fmu_adapters::config::{Config, ConfigError};
use fmu_adapters::{MAX_BEAMS, navigator as model, plant};

/// What can go wrong while packaging.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    /// A beam count outside the supported range.
    #[error("--beams {0} is invalid: valid range is [1, {MAX_BEAMS}]")]
    Beams(usize),
    /// Bad start values.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// Something the SSP archive cannot hold.
    #[error("{0}")]
    Ssp(String),
    /// The shared library is missing.
    #[error("shared library {0} not found: build it with `cargo build --release -p fmu-adapters`")]
    MissingLibrary(PathBuf),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The zip archive could not be written.
    #[error("{path}: {source}")]
    Zip {
        /// The archive.
        path: PathBuf,
        /// The cause.
        source: zip::result::ZipError,
    },
}

/// The platform folder inside `binaries/` for the running platform.
pub fn platform_folder() -> &'static str {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86") => "linux32",
        ("macos", _) => "darwin64",
        ("windows", "x86_64") => "win64",
        // FMI 2.0 has no aarch64 folder; importers look in linux64 for it too.
        _ => "linux64",
    }
}

/// One file of an archive: its path inside the zip and its bytes.
pub type Entry = (String, Vec<u8>);

/// Writes a zip archive at `target` through a temporary name and a rename, so that a failed
/// run never leaves a half-written file.
pub fn write_archive(target: &Path, files: &[Entry]) -> Result<(), PackageError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackageError::Io { path, source }
    };
    let zerr = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackageError::Zip { path, source }
    };
    let tmp = target.with_extension("partial");
    {
        let file = std::fs::File::create(&tmp).map_err(io(&tmp))?;
        let mut z = zip::ZipWriter::new(file);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .unix_permissions(0o644);
        for (name, data) in files {
            z.start_file(name.as_str(), opts).map_err(zerr(&tmp))?;
            z.write_all(data).map_err(io(&tmp))?;
        }
        z.finish().map_err(zerr(&tmp))?;
    }
    std::fs::rename(&tmp, target).map_err(io(target))
}

fn fmu_entries(desc: &Description, library: &[u8], resources: Vec<Entry>) -> Vec<Entry> {
    let mut files = vec![
        (
            "modelDescription.xml".to_string(),
            desc.to_xml().into_bytes(),
        ),
        (
            format!(
                "binaries/{}/{}.so",
                platform_folder(),
                desc.model_identifier
            ),
            library.to_vec(),
        ),
        (
            "model.png".to_string(),
            crate::icon::png(if desc.model_identifier == model::MODEL_IDENTIFIER {
                [0, 150, 80]
            } else {
                [40, 110, 200]
            }),
        ),
        (
            "documentation/index.html".to_string(),
            interface_html(desc).into_bytes(),
        ),
        (
            "documentation/index.md".to_string(),
            interface_table(desc).into_bytes(),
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

/// Writes `<out_dir>/KobukiNavigator.fmu` for `beams` beams from the shared library at
/// `library`.
pub fn write_fmu(out_dir: &Path, beams: usize, library: &Path) -> Result<PathBuf, PackageError> {
    let lib = check(beams, library)?;
    write_navigator(out_dir, &Config::with_beams(beams), &lib)
}

/// Writes `<out_dir>/KobukiNavigator.fmu` with the configuration `cfg` (beams and parameter
/// start values), taking the shared library from the already packaged FMU at `base`. The
/// start values go into `modelDescription.xml` and into `resources/navigator.cfg`, which the
/// binary reads at `fmi2Instantiate`, so that both agree.
pub fn write_configured_fmu(
    base: &Path,
    out_dir: &Path,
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
    let name = format!(
        "binaries/{}/{}.so",
        platform_folder(),
        model::MODEL_IDENTIFIER
    );
    let mut lib = Vec::new();
    std::io::Read::read_to_end(&mut zip.by_name(&name).map_err(zerr)?, &mut lib).map_err(io)?;
    write_navigator(out_dir, cfg, &lib)
}

fn write_navigator(out_dir: &Path, cfg: &Config, lib: &[u8]) -> Result<PathBuf, PackageError> {
    if !(1..=MAX_BEAMS).contains(&cfg.beams) {
        return Err(PackageError::Beams(cfg.beams));
    }
    let desc = model::LAYOUT.configured(cfg)?;
    std::fs::create_dir_all(out_dir).map_err(|source| PackageError::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let target = out_dir.join(format!("{}.fmu", model::MODEL_IDENTIFIER));
    let resources = vec![(
        model::CONFIG_FILE.to_string(),
        cfg.text(model::MODEL_IDENTIFIER).into_bytes(),
    )];
    write_archive(&target, &fmu_entries(&desc, lib, resources))?;
    Ok(target)
}

/// The world shipped in the plant FMU's resources: the paper's Fig. 4 (two boxes).
pub const PLANT_WORLD: &str = models::PAPER_FIG4_WORLD;

/// Writes `<out_dir>/KobukiPlant.fmu` for `beams` beams, with the Fig. 4 world in its
/// resources.
pub fn write_plant_fmu(
    out_dir: &Path,
    beams: usize,
    library: &Path,
) -> Result<PathBuf, PackageError> {
    let lib = check(beams, library)?;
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
        &fmu_entries(&plant::description(beams), &lib, resources),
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
    let mut x = format!(
        r#"<?xml version="1.0" encoding="utf-8"?>
<!-- KobukiNavigation: the navigator drives the plant; the plant's odometry and lidar feed the
     navigator. Variables connect name to name. Set up for the paper's Fig. 4. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0.0</StartTime>
  <BaseStepSize>{step:?}</BaseStepSize>
  <Algorithm>fixedStep</Algorithm>
  <Simulators>
    <Simulator name="navigator" source="KobukiNavigator.fmu" stepSize="{step:?}">
      <InitialValues>
{}      </InitialValues>
    </Simulator>
    <Simulator name="plant" source="KobukiPlant.fmu" stepSize="{step:?}">
      <InitialValues>
{}      </InitialValues>
    </Simulator>
  </Simulators>
  <Connections>
"#,
        initial(["goal.x", "goal.y", "goal.theta"], fig4.goal),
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
    write_fmu(&dir, beams, library)?;
    write_plant_fmu(&dir, beams, library)?;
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

/// The interface as a Markdown table: name, causality, type, unit, start, description.
/// The README's interface section is this table for 360 beams, with the beams collapsed.
pub fn interface_table(desc: &Description) -> String {
    let mut s = String::from(
        "| Name | Causality | Variability | Type | Unit | Start | Description |\n|---|---|---|---|---|---|---|\n",
    );
    let mut beams = 0;
    for v in &desc.variables {
        if v.name.starts_with("lidar.range[") {
            beams += 1;
            if beams > 1 {
                continue;
            }
        }
        let (ty, unit, start) = match &v.kind {
            Kind::Real { unit, start, .. } => (
                "Real",
                unit.unwrap_or(""),
                start.map(fmt_real).unwrap_or_default(),
            ),
            Kind::Integer { start, .. } => (
                "Integer",
                "",
                start.map(|s| s.to_string()).unwrap_or_default(),
            ),
            Kind::Boolean { start, .. } => (
                "Boolean",
                "",
                start.map(|s| s.to_string()).unwrap_or_default(),
            ),
            Kind::String { start, .. } => ("String", "", start.clone().unwrap_or_default()),
        };
        let name = if v.name.starts_with("lidar.range[") {
            "lidar.range[1] … lidar.range[N]".to_string()
        } else {
            v.name.clone()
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

/// The interface as an HTML page, `documentation/index.html`: the entry point FMI 2.0 names
/// for an FMU's documentation. The same rows as [`interface_table`].
pub fn interface_html(desc: &Description) -> String {
    let title = xml::escape(&desc.model_name);
    let mut s = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{title}</title>\n<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:0.2em 0.5em;text-align:left;vertical-align:top}}code{{white-space:nowrap}}</style>\n</head>\n<body>\n<h1>{title}</h1>\n<p>{}</p>\n<p>FMI 2.0 Co-Simulation, <code>modelIdentifier</code> {}, version {}. SI units; angles in radians, counter-clockwise positive (ROS REP 103).</p>\n<table>\n",
        xml::escape(&desc.description),
        xml::escape(&desc.model_identifier),
        xml::escape(&desc.version),
    );
    for (k, line) in interface_table(desc).lines().enumerate() {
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

    #[test]
    fn readme_interface_table_matches_the_variable_table() {
        let readme =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
        let begin = "<!-- interface-table:begin -->\n";
        let start = readme.find(begin).expect("README has the table markers") + begin.len();
        let end = readme.find("<!-- interface-table:end -->").unwrap();
        assert_eq!(
            &readme[start..end],
            interface_table(&model::description(360)),
            "README's interface table is stale: regenerate it with `package --interface-table`"
        );
    }

    #[test]
    fn readme_plant_interface_table_matches_the_variable_table() {
        let readme =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
        let begin = "<!-- plant-interface-table:begin -->\n";
        let start = readme
            .find(begin)
            .expect("README has the plant table markers")
            + begin.len();
        let end = readme.find("<!-- plant-interface-table:end -->").unwrap();
        assert_eq!(
            &readme[start..end],
            interface_table(&plant::description(360))
        );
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
            write_fmu(&dir, 0, Path::new("/nonexistent")),
            Err(PackageError::Beams(0))
        ));
        let e = write_fmu(&dir, 360, Path::new("/nonexistent/libfmu.so")).unwrap_err();
        assert!(
            e.to_string().contains("cargo build --release -p fmu"),
            "{e}"
        );
    }
}
