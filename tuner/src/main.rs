//! `cargo run --release -p tuner [-- simulate]`: runs the paper's Fig. 2 scenario
//! in-process and prints the result.

use std::process::ExitCode;

use navigator::Params;
use tuner::{Task, simulate_open_space};

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        None | Some("simulate") => {}
        Some("-h" | "--help") => {
            println!(
                "usage: tuner [simulate]\n  simulate   run the paper's Fig. 2 scenario (polar law, open space) and print the result"
            );
            return Ok(());
        }
        Some(other) => return Err(format!("unknown command `{other}` (known: simulate)")),
    }
    let task = Task::paper_fig2();
    let out =
        simulate_open_space(Params::with_beams(360), 360, &task).map_err(|e| e.to_string())?;
    println!("scenario: paper Fig. 2, start (0, 0, 0) -> goal (3, 3, 90 deg), 20 Hz control");
    println!("  t [s]     x [m]     y [m]   theta [deg]   v [m/s]   omega [rad/s]  status");
    let every = (1.0 / task.control_period_s).round() as usize;
    for s in out.samples.iter().step_by(every) {
        println!(
            "{:7.2} {:9.3} {:9.3} {:13.1} {:9.3} {:15.3}  {:?}",
            s.t_s,
            s.pose.x,
            s.pose.y,
            s.pose.theta.to_degrees(),
            s.v_m_s,
            s.omega_rad_s,
            s.status
        );
    }
    println!(
        "result: {} at t = {:.2} s; final pose ({:.4}, {:.4}, {:.2} deg); position error {:.4} m, heading error {:.4} rad",
        if out.arrived {
            "arrived"
        } else {
            "NOT arrived"
        },
        out.time_s,
        out.final_pose.x,
        out.final_pose.y,
        out.final_pose.theta.to_degrees(),
        out.position_error_m,
        out.heading_error_rad
    );
    if out.arrived {
        Ok(())
    } else {
        Err("the robot did not arrive".into())
    }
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
