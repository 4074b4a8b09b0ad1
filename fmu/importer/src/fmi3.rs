//! FMI 3.0: `KobukiNavigator.fmu` (the `fmi3/` twin) through the `fmi` crate's FMI 3.0
//! importer, with the scan as the one array variable `lidar.range`.

use std::path::Path;

use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS;
use fmi::fmi3::schema::{AbstractVariableTrait, ArrayableVariableTrait};
use fmi::fmi3::{CoSimulation, Common, GetSet};
use fmi::traits::FmiImport;
use navigator_interface::ports::LIDAR_RANGE;

use crate::{Error, Kind, Standard, Variables, load_import, whole};

/// FMI 3.0 Co-Simulation.
#[derive(Clone, Copy, Debug)]
pub struct Fmi3;

impl Standard for Fmi3 {
    type Import = Fmi3Import;
    type Instance = InstanceCS;

    fn load(path: &Path) -> Result<Fmi3Import, Error> {
        load_import(path)
    }

    /// The beam count is the dimension of `lidar.range`.
    fn variables(import: &Fmi3Import) -> Result<Variables, Error> {
        let vars = &import.model_description().model_variables;
        let vr = vars
            .iter_abstract()
            .map(|v| (v.name().to_string(), v.value_reference()))
            .collect();
        let booleans = vars.boolean().iter().map(|v| v.value_reference()).collect();
        let integers = vars.int32().iter().map(|v| v.value_reference()).collect();
        let scan = vars
            .float64()
            .into_iter()
            .find(|v| v.name() == LIDAR_RANGE.name)
            .ok_or_else(|| Error::Missing(LIDAR_RANGE.name.into()))?;
        let beams = scan
            .dimensions()
            .first()
            .and_then(|d| d.as_fixed())
            .ok_or_else(|| Error::Fmi(format!("`{}` has no fixed dimension", LIDAR_RANGE.name)))?
            as usize;
        Ok(Variables {
            vr,
            booleans,
            integers,
            beams,
        })
    }

    fn scan_refs(vars: &Variables) -> Result<Vec<u32>, Error> {
        Ok(vec![vars.get(LIDAR_RANGE.name)?])
    }

    fn instantiate(import: &Fmi3Import, name: &str, logging: bool) -> Result<InstanceCS, Error> {
        fmi::fmi3::Fmi3Model::instantiate_cs(import, name, false, logging, false, false, &[])
            .map_err(Error::fmi)
    }

    fn reset(inst: &mut InstanceCS) -> Result<(), Error> {
        inst.reset().map(|_| ()).map_err(Error::fmi)
    }

    fn before_parameters(_: &mut InstanceCS) -> Result<(), Error> {
        Ok(())
    }

    fn set_parameter(inst: &mut InstanceCS, vr: u32, v: f64, kind: Kind) -> Result<(), String> {
        let set = match kind {
            Kind::Boolean => inst.set_boolean(&[vr], &[v != 0.0]),
            Kind::Integer => inst.set_int32(&[vr], &[whole(v)?]),
            Kind::Real => inst.set_float64(&[vr], &[v]),
        };
        set.map(|_| ()).map_err(|e| e.to_string())
    }

    fn initialisation(inst: &mut InstanceCS) -> Result<(), Error> {
        inst.enter_initialization_mode(None, 0.0, None)
            .map_err(Error::fmi)?;
        inst.exit_initialization_mode().map_err(Error::fmi)?;
        Ok(())
    }

    fn set_reals(inst: &mut InstanceCS, vrs: &[u32], values: &[f64]) -> Result<(), Error> {
        inst.set_float64(vrs, values)
            .map(|_| ())
            .map_err(Error::fmi)
    }

    fn do_step(inst: &mut InstanceCS, t_s: f64, h_s: f64) -> Result<(), Error> {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        inst.do_step(
            t_s,
            h_s,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
        .map(|_| ())
        .map_err(Error::fmi)
    }

    fn get_reals(inst: &mut InstanceCS, vrs: &[u32], out: &mut [f64]) -> Result<(), Error> {
        inst.get_float64(vrs, out).map(|_| ()).map_err(Error::fmi)
    }

    fn get_integers(inst: &mut InstanceCS, vrs: &[u32], out: &mut [i32]) -> Result<(), Error> {
        inst.get_int32(vrs, out).map(|_| ()).map_err(Error::fmi)
    }
}
