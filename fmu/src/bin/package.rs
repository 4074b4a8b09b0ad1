//! `cargo run --release -p fmu --bin package [--beams N] [--out DIR] [--interface-table]`
//!
//! Writes `DIR/KobukiNavigator.fmu`, `DIR/KobukiPlant.fmu` and the co-simulation system
//! folder `DIR/KobukiNavigation/` (default DIR: `target/fmu`) for N lidar beams (default
//! 360). `--interface-table` prints the navigator's interface as Markdown instead.

use std::path::PathBuf;
use std::process::ExitCode;

use fmu::package::{self, write_fmu};

fn usage() -> &'static str {
    "usage: package [--beams N] [--out DIR] [--interface-table | --plant-interface-table]\n  --beams N                lidar beams (default 360)\n  --out DIR                output folder (default: <target>/fmu)\n  --interface-table        print the navigator FMU's interface as a Markdown table and exit\n  --plant-interface-table  print the plant FMU's interface and exit"
}

fn run() -> Result<(), String> {
    let mut beams = fmu::DEFAULT_BEAMS;
    let mut out: Option<PathBuf> = None;
    let mut table = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--beams" => {
                let v = args.next().ok_or("--beams needs a value")?;
                beams = v
                    .parse()
                    .map_err(|_| format!("--beams {v} is invalid: expected a positive integer"))?;
            }
            "--out" => out = Some(args.next().ok_or("--out needs a value")?.into()),
            "--interface-table" => table = true,
            "--plant-interface-table" => {
                print!(
                    "{}",
                    package::interface_table(&models::plant_fmu::description(beams))
                );
                return Ok(());
            }
            "-h" | "--help" => {
                println!("{}", usage());
                return Ok(());
            }
            other => return Err(format!("unknown argument `{other}`\n{}", usage())),
        }
    }
    if table {
        print!("{}", package::interface_table(&fmu::description(beams)));
        return Ok(());
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate this executable: {e}"))?;
    let exe_dir = exe.parent().ok_or("executable has no folder")?;
    // cargo puts the shared library beside this executable, or only in deps/ when it was
    // built as a dependency of the binary alone: take the newer.
    let name = format!(
        "{}fmu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    let library = [exe_dir.join(&name), exe_dir.join("deps").join(&name)]
        .into_iter()
        .filter(|p| p.is_file())
        .max_by_key(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok())
        .unwrap_or_else(|| exe_dir.join(&name));
    let out = out.unwrap_or_else(|| exe_dir.parent().unwrap_or(exe_dir).join("fmu"));
    let nav = write_fmu(&out, beams, &library).map_err(|e| e.to_string())?;
    let plant = package::write_plant_fmu(&out, beams, &library).map_err(|e| e.to_string())?;
    let system = package::write_system(&out, beams, &library).map_err(|e| e.to_string())?;
    println!("wrote {} ({beams} beams)", nav.display());
    println!("wrote {}", plant.display());
    println!(
        "wrote {} (OspSystemStructure.xml and both FMUs)",
        system.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
