//! The navigator library in-process as a [`Navigator`]: the same steps as the FMU, without
//! loading one.

use std::f64::consts::TAU;

use navigator::interface::Inputs;
use navigator::{Navigator as Library, Params};

use crate::control::{Navigator, Step};
use crate::resample::Beams;

/// The navigator library with its parameters set by their FMU names.
#[derive(Clone, Debug)]
pub struct InProcess {
    nav: Library,
    beams: usize,
}

impl InProcess {
    /// A navigator with `params` (FMU names; Booleans as 0 or 1) over the defaults. The beam
    /// count is the one whose beams cover the full turn at `lidar.angle_increment`. An unknown
    /// name or a refused value is an error naming it.
    pub fn new(params: &[(String, f64)]) -> Result<Self, String> {
        let beams = match params
            .iter()
            .rev()
            .find(|(n, _)| n == "lidar.angle_increment")
        {
            Some((_, inc)) if *inc > 0.0 && inc.is_finite() => {
                (TAU / inc).round().max(1.0) as usize
            }
            _ => navigator::params::DEFAULT_BEAMS,
        };
        let mut p = Params::with_beams(beams);
        for (name, v) in params {
            p.set_by_name(name, *v)
                .map_err(|e| format!("parameter `{name}`: {e}"))?;
        }
        let mut nav = Library::new(p).map_err(|e| e.to_string())?;
        nav.reset();
        Ok(Self { nav, beams })
    }
}

impl Navigator for InProcess {
    fn beams(&self) -> Beams {
        let l = &self.nav.params().lidar;
        Beams {
            count: self.beams,
            angle_min_rad: l.angle_min_rad,
            angle_increment_rad: l.angle_increment_rad,
        }
    }

    fn step(&mut self, _t_s: f64, inputs: Inputs<'_>) -> Result<Step, String> {
        let out = inputs.step(&mut self.nav);
        Ok(Step::of(&self.nav, &out))
    }

    fn reset(&mut self) -> Result<(), String> {
        self.nav.reset();
        Ok(())
    }

    fn set_parameter(&mut self, name: &str, value: f64) -> Result<(), String> {
        let mut p = *self.nav.params();
        p.set_by_name(name, value)
            .map_err(|e| format!("parameter `{name}`: {e}"))?;
        self.nav.set_params(p).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_set_by_fmu_name_and_a_refused_one_names_itself() {
        let nav = InProcess::new(&[
            ("k_rho".into(), 0.7),
            ("lidar.angle_increment".into(), TAU / 720.0),
        ])
        .unwrap();
        assert_eq!(nav.nav.params().gains.k_rho, 0.7);
        assert_eq!(nav.beams().count, 720);
        let e = InProcess::new(&[("k_rho".into(), -1.0)]).unwrap_err();
        assert!(e.contains("k_rho"), "{e}");
        let e = InProcess::new(&[("no.such".into(), 1.0)]).unwrap_err();
        assert!(e.contains("no.such"), "{e}");
        let mut nav = nav;
        assert!(
            nav.set_parameter("k_rho", -1.0)
                .unwrap_err()
                .contains("k_rho")
        );
        assert_eq!(
            nav.nav.params().gains.k_rho,
            0.7,
            "a refused set keeps the value"
        );
    }
}
