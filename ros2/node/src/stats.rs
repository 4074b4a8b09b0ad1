//! What the control loop measures, and its summary when the node stops.

/// The most samples each statistic keeps (the first ones: about 14 h at 20 Hz).
const MAX_SAMPLES: usize = 1 << 20;

/// Keeps sample `x` in `v`, up to [`MAX_SAMPLES`].
pub(crate) fn record(v: &mut Vec<f64>, x: f64) {
    if v.len() < MAX_SAMPLES {
        v.push(x);
    }
}

/// What the loop measured, printed when the node stops.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Ticks run.
    pub ticks: u64,
    /// Each tick's cost from waking to the last publish (s).
    pub tick_s: Vec<f64>,
    /// Each `fmi2DoStep` call's cost (set inputs, step, get outputs) (s).
    pub step_s: Vec<f64>,
    /// With `--record`: each tick's cost of recording (encoding and queueing its messages),
    /// part of its tick cost (s).
    pub record_s: Vec<f64>,
    /// For each tick that used a new scan: its publication minus the scan's header stamp
    /// (s) (both on the system clock, so meaningful when the scan's producer shares it).
    pub scan_to_twist_s: Vec<f64>,
    /// Ticks that started more than one period late.
    pub late_ticks: u64,
    /// Messages that could not be deserialised.
    pub bad_messages: u64,
}

fn summary(xs: &[f64], scale: f64, unit: &str) -> String {
    if xs.is_empty() {
        return "none".into();
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize] * scale;
    let mean = v.iter().sum::<f64>() / v.len() as f64 * scale;
    format!(
        "mean {mean:.1} {unit}, median {:.1} {unit}, p99 {:.1} {unit}, max {:.1} {unit}",
        q(0.5),
        q(0.99),
        q(1.0)
    )
}

impl std::fmt::Display for Stats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ticks ({} late, {} undecodable messages); tick cost: {}; fmi2DoStep: {}; \
             scan stamp to Twist published: {}",
            self.ticks,
            self.late_ticks,
            self.bad_messages,
            summary(&self.tick_s, 1e6, "us"),
            summary(&self.step_s, 1e6, "us"),
            summary(&self.scan_to_twist_s, 1e3, "ms"),
        )?;
        if !self.record_s.is_empty() {
            write!(
                f,
                "; recording in the tick: {}",
                summary(&self.record_s, 1e6, "us")
            )?;
        }
        Ok(())
    }
}
