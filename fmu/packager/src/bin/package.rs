//! `cargo run --release -p fmu-packager --bin package [--beams N] [--out DIR] [--interface-table]`
//!
//! Writes the FMI 2.0 FMUs `DIR/KobukiNavigator.fmu` and `DIR/KobukiPlant.fmu`, their FMI
//! 3.0 twins in `DIR/fmi3/`, the co-simulation system folder `DIR/KobukiNavigation/` and
//! `DIR/KobukiNavigation.ssp` (default DIR: `target/fmu`) for N lidar beams (default 360).
//! `--interface-table` prints the navigator's interface as Markdown instead.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, ValueEnum};
use fmu_packager::Standard;
use fmu_packager::package::{self, write_fmu};

/// Package KobukiNavigator.fmu, KobukiPlant.fmu and the co-simulation system (an OSP
/// folder and an SSP archive).
#[derive(Parser, Debug)]
#[command(name = "package", version, about, long_about)]
struct Cli {
    /// Lidar beams of both FMUs (the RPLidar A2 driver gives 360 or 720).
    #[arg(long, value_name = "N", default_value_t = fmu_packager::DEFAULT_BEAMS, value_parser = parse_beams)]
    beams: usize,
    /// Output folder (default: the fmu folder of the cargo target folder, target/fmu).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print the navigator FMU's interface as a Markdown table and exit.
    #[arg(long, conflicts_with = "plant_interface_table")]
    interface_table: bool,
    /// Print the plant FMU's interface as a Markdown table and exit.
    #[arg(long)]
    plant_interface_table: bool,
    /// The FMI version of the printed interface table.
    #[arg(long, value_enum, value_name = "VERSION", default_value = "2")]
    fmi_version: FmiVersion,
}

/// `--fmi-version`.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum FmiVersion {
    /// FMI 2.0: an array as its elements.
    #[value(name = "2")]
    Fmi2,
    /// FMI 3.0: an array as one variable.
    #[value(name = "3")]
    Fmi3,
}

/// `--beams`: a positive integer.
fn parse_beams(v: &str) -> Result<usize, String> {
    v.parse()
        .ok()
        .filter(|n| *n >= 1)
        .ok_or_else(|| format!("--beams {v} is invalid: expected a positive integer"))
}

fn run(cli: Cli) -> Result<(), String> {
    let beams = cli.beams;
    let standard = match cli.fmi_version {
        FmiVersion::Fmi2 => Standard::Fmi2,
        FmiVersion::Fmi3 => Standard::Fmi3,
    };
    if cli.plant_interface_table {
        let desc = fmu_packager::adapters::plant::description(beams);
        print!("{}", package::interface_table(&desc, standard));
        return Ok(());
    }
    if cli.interface_table {
        let desc = fmu_packager::adapters::navigator::description(beams);
        print!("{}", package::interface_table(&desc, standard));
        return Ok(());
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate this executable: {e}"))?;
    let exe_dir = exe.parent().ok_or("executable has no folder")?;
    // The adapters' shared library: cargo builds it in deps/ as this binary's dependency,
    // and beside this executable when it is built on its own: take the newer.
    let name = format!(
        "{}fmu_adapters{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let library = [exe_dir.join(&name), exe_dir.join("deps").join(&name)]
        .into_iter()
        .filter(|p| p.is_file())
        .max_by_key(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok())
        .unwrap_or_else(|| exe_dir.join(&name));
    let out = cli
        .out
        .unwrap_or_else(|| exe_dir.parent().unwrap_or(exe_dir).join("fmu"));
    for standard in [Standard::Fmi2, Standard::Fmi3] {
        let nav = write_fmu(&out, standard, beams, &library).map_err(|e| e.to_string())?;
        let plant =
            package::write_plant_fmu(&out, standard, beams, &library).map_err(|e| e.to_string())?;
        println!("wrote {} ({beams} beams)", nav.display());
        println!("wrote {}", plant.display());
    }
    let system = package::write_system(&out, beams, &library).map_err(|e| e.to_string())?;
    println!(
        "wrote {} (OspSystemStructure.xml and both FMUs)",
        system.display()
    );
    let ssp = package::write_default_ssp(&out, beams).map_err(|e| e.to_string())?;
    println!(
        "wrote {} (SystemStructure.ssd, both FMUs, the goal and gains as parameters)",
        ssp.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
