//! FMI 2.0: `KobukiNavigator.fmu` through the `fmi` crate's FMI 2.0 importer, with the scan
//! as one scalar input per beam (`lidar.range[1]` …).

use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use navigator_interface::ports::{LIDAR_RANGE, beam_name};

use crate::{Error, Kind, Standard, Variables, load_import, whole};

/// FMI 2.0 Co-Simulation.
#[derive(Clone, Copy, Debug)]
pub struct Fmi2;

impl Standard for Fmi2 {
    type Import = Fmi2Import;
    type Instance = InstanceCS;

    fn load(path: &Path) -> Result<Fmi2Import, Error> {
        load_import(path)
    }

    /// The beam count is the number of `lidar.range[i]` inputs.
    fn variables(import: &Fmi2Import) -> Result<Variables, Error> {
        let vars = || import.model_description().get_model_variables();
        let vr: std::collections::HashMap<String, u32> = vars()
            .map(|v| (v.name.clone(), v.value_reference))
            .collect();
        let booleans = vars()
            .filter(|v| matches!(v.elem, fmi::fmi2::schema::ScalarVariableElement::Boolean(_)))
            .map(|v| v.value_reference)
            .collect();
        let integers = vars()
            .filter(|v| matches!(v.elem, fmi::fmi2::schema::ScalarVariableElement::Integer(_)))
            .map(|v| v.value_reference)
            .collect();
        let prefix = format!("{}[", LIDAR_RANGE.name);
        let beams = vr.keys().filter(|k| k.starts_with(&prefix)).count();
        Ok(Variables {
            vr,
            booleans,
            integers,
            beams,
        })
    }

    fn scan_refs(vars: &Variables) -> Result<Vec<u32>, Error> {
        (1..=vars.beams).map(|k| vars.get(&beam_name(k))).collect()
    }

    fn instantiate(import: &Fmi2Import, name: &str, logging: bool) -> Result<InstanceCS, Error> {
        import
            .instantiate_cs(name, false, logging)
            .map_err(Error::fmi)
    }

    fn reset(inst: &mut InstanceCS) -> Result<(), Error> {
        Common::reset(inst).map(|_| ()).map_err(Error::fmi)
    }

    fn before_parameters(inst: &mut InstanceCS) -> Result<(), Error> {
        Common::setup_experiment(inst, None, 0.0, None)
            .map(|_| ())
            .map_err(Error::fmi)
    }

    fn set_parameter(inst: &mut InstanceCS, vr: u32, v: f64, kind: Kind) -> Result<(), String> {
        let set = match kind {
            Kind::Boolean => inst.set_boolean(&[vr], &[i32::from(v != 0.0)]),
            Kind::Integer => inst.set_integer(&[vr], &[whole(v)?]),
            Kind::Real => inst.set_real(&[vr], &[v]),
        };
        set.map(|_| ()).map_err(|e| e.to_string())
    }

    fn initialisation(inst: &mut InstanceCS) -> Result<(), Error> {
        Common::enter_initialization_mode(inst).map_err(Error::fmi)?;
        Common::exit_initialization_mode(inst).map_err(Error::fmi)?;
        Ok(())
    }

    fn set_reals(inst: &mut InstanceCS, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        inst.set_real(vrs, values).map(|_| ()).map_err(Error::fmi)
    }

    fn do_step(inst: &mut InstanceCS, t_s: f64, h_s: f64) -> Result<(), Error> {
        inst.do_step(t_s, h_s, true).map(|_| ()).map_err(Error::fmi)
    }

    fn get_reals(inst: &mut InstanceCS, vrs: &[u32], out: &mut [f64]) -> Result<(), Error> {
        inst.get_real(vrs, out).map(|_| ()).map_err(Error::fmi)
    }

    fn get_integers(inst: &mut InstanceCS, vrs: &[u32], out: &mut [i32]) -> Result<(), Error> {
        inst.get_integer(vrs, out).map(|_| ()).map_err(Error::fmi)
    }
}
