//! Builds `KobukiNavigator.fmu`: `modelDescription.xml` from the variable table, the shared
//! library as `binaries/linux64/KobukiNavigator.so`, and `resources/navigator.cfg`.

use std::io::Write;
use std::path::{Path, PathBuf};

use fmi2_shell::variables::{Causality, Kind};
use fmi2_shell::{Description, xml};

use crate::model::{self, MAX_BEAMS};

/// What can go wrong while packaging.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    /// A beam count outside the supported range.
    #[error("--beams {0} is invalid: valid range is [1, {MAX_BEAMS}]")]
    Beams(usize),
    /// The shared library is missing.
    #[error("shared library {0} not found: build it with `cargo build --release -p fmu`")]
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

/// Writes `<out_dir>/KobukiNavigator.fmu` for `beams` beams from the shared library at
/// `library`. The archive is written to a temporary name and renamed, so a failed run
/// never leaves a half-written FMU.
pub fn write_fmu(out_dir: &Path, beams: usize, library: &Path) -> Result<PathBuf, PackageError> {
    if !(1..=MAX_BEAMS).contains(&beams) {
        return Err(PackageError::Beams(beams));
    }
    if !library.is_file() {
        return Err(PackageError::MissingLibrary(library.to_path_buf()));
    }
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackageError::Io { path, source }
    };
    std::fs::create_dir_all(out_dir).map_err(io(out_dir))?;
    let lib = std::fs::read(library).map_err(io(library))?;
    let desc = model::description(beams);
    let target = out_dir.join(format!("{}.fmu", model::MODEL_IDENTIFIER));
    let tmp = out_dir.join(format!(".{}.fmu.partial", model::MODEL_IDENTIFIER));
    let zerr = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackageError::Zip { path, source }
    };
    {
        let file = std::fs::File::create(&tmp).map_err(io(&tmp))?;
        let mut z = zip::ZipWriter::new(file);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .unix_permissions(0o644);
        let (xml_text, cfg, doc) = (
            desc.to_xml(),
            model::config_text(beams),
            interface_table(&desc),
        );
        let files: [(String, &[u8]); 4] = [
            ("modelDescription.xml".into(), xml_text.as_bytes()),
            (
                format!(
                    "binaries/{}/{}.so",
                    platform_folder(),
                    model::MODEL_IDENTIFIER
                ),
                &lib,
            ),
            (format!("resources/{}", model::CONFIG_FILE), cfg.as_bytes()),
            ("documentation/index.md".into(), doc.as_bytes()),
        ];
        for (name, data) in files.iter() {
            z.start_file(name.as_str(), opts).map_err(zerr(&tmp))?;
            z.write_all(data).map_err(io(&tmp))?;
        }
        z.finish().map_err(zerr(&tmp))?;
    }
    std::fs::rename(&tmp, &target).map_err(io(&target))?;
    Ok(target)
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
