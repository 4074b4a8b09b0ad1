//! The node's logger: its own lines and the FMU's messages to stderr, and the FMU's last
//! error on the calling thread kept (`ros2_control_loop::fmu::take_fmu_error`), so that a
//! refused parameter is answered with the FMU's own words.

/// The FMU instance's name; the `fmi` crate logs the FMU's messages under it as the target.
pub const INSTANCE: &str = "kobuki_navigator";

/// Logs to stderr: this node's lines and the FMU's messages from Info up, everything else
/// (DDS) from Warn up. An FMU error is also kept for
/// `ros2_control_loop::fmu::take_fmu_error`.
pub struct NodeLog;

impl log::Log for NodeLog {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.level() <= log::Level::Warn
            || (m.level() <= log::Level::Info
                && (m.target() == INSTANCE || m.target().starts_with("kobuki")))
    }

    fn log(&self, r: &log::Record<'_>) {
        if r.target() == INSTANCE && r.level() == log::Level::Error {
            ros2_control_loop::fmu::keep_fmu_error(r.args().to_string());
        }
        if self.enabled(r.metadata()) {
            eprintln!("[{} {}] {}", r.level(), r.target(), r.args());
        }
    }

    fn flush(&self) {}
}

/// Installs [`NodeLog`] as the process's logger (once; later calls do nothing).
pub fn install() {
    static LOG: NodeLog = NodeLog;
    if log::set_logger(&LOG).is_ok() {
        log::set_max_level(log::LevelFilter::Info);
    }
}
