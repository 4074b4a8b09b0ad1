//! FMU states: snapshots in memory (get/set FMU state) and their serialised bytes, with
//! magic tags that tell instances and snapshots of different models and standards apart.

use super::{Instance, Phase, mask};
use crate::serial::{self, Reader, Writer};
use crate::types::fmi2Status;
use crate::variables::Store;
use crate::{Error, Model, Standard};

/// A saved FMU state (`fmi2FMUstate` points to one of these).
#[derive(Clone, Debug)]
pub struct Snapshot<M> {
    magic: u64,
    phase: Phase,
    time_s: f64,
    start_time_s: f64,
    stop_time_s: Option<f64>,
    store: Store,
    model: M,
}

const INSTANCE_MAGIC: [u64; 2] = [
    0x464d_4932_494e_5354, // "FMI2INST"
    0x464d_4933_494e_5354, // "FMI3INST"
];
const SNAPSHOT_MAGIC: u64 = 0x464d_4932_534e_4150; // "FMI2SNAP"

/// The tag at the start of every live instance of model `M` created through `standard`'s
/// functions; it differs between models and between standards, so that one binary
/// exporting several models through both standards can tell their instances apart.
pub fn instance_magic<M: Model>(standard: Standard) -> u64 {
    INSTANCE_MAGIC[standard as usize]
        ^ serial::fnv1a64(M::MODEL_IDENTIFIER.as_bytes(), 0xcbf2_9ce4_8422_2325)
}

impl<M: Model> Instance<M> {
    /// `fmi2GetFMUstate`.
    pub fn snapshot(&self) -> Result<Snapshot<M>, Error> {
        self.check(
            self.f("fmi2GetFMUstate", "fmi3GetFMUState"),
            mask::FMU_STATE,
        )?;
        Ok(Snapshot {
            magic: SNAPSHOT_MAGIC,
            phase: self.phase,
            time_s: self.time_s,
            start_time_s: self.start_time_s,
            stop_time_s: self.stop_time_s,
            store: self.store.clone(),
            model: self.model.clone(),
        })
    }

    /// `fmi2SetFMUstate`.
    pub fn restore(&mut self, s: &Snapshot<M>) -> Result<fmi2Status, Error> {
        let function = self.f("fmi2SetFMUstate", "fmi3SetFMUState");
        self.check(function, mask::FMU_STATE)?;
        if s.magic != SNAPSHOT_MAGIC {
            return Err(Error::Argument {
                function,
                message: "FMUstate is not a state of this FMU (freed or foreign)".into(),
            });
        }
        if s.store.reals.len() != self.store.reals.len() {
            return Err(Error::Argument {
                function,
                message: "FMUstate belongs to an FMU with another variable table".into(),
            });
        }
        let mut model = s.model.clone();
        model.after_restore(&s.store)?;
        self.phase = s.phase;
        self.time_s = s.time_s;
        self.start_time_s = s.start_time_s;
        self.stop_time_s = s.stop_time_s;
        self.store.clone_from(&s.store);
        self.model = model;
        Ok(fmi2Status::fmi2OK)
    }

    /// Checks that a pointer handed back by the importer holds a live snapshot.
    pub fn check_snapshot(s: &Snapshot<M>, function: &'static str) -> Result<(), Error> {
        if s.magic == SNAPSHOT_MAGIC {
            Ok(())
        } else {
            Err(Error::Argument {
                function,
                message: "FMUstate is not a state of this FMU (freed or foreign)".into(),
            })
        }
    }

    /// Marks a snapshot as freed, so that a second use is caught.
    pub fn invalidate_snapshot(s: &mut Snapshot<M>) {
        s.magic = 0;
    }

    /// `fmi2SerializeFMUstate`: the byte format of [`crate::serial`].
    pub fn serialize(&self, s: &Snapshot<M>) -> Result<Vec<u8>, Error> {
        let function = self.f("fmi2SerializeFMUstate", "fmi3SerializeFMUState");
        self.check(function, mask::FMU_STATE)?;
        Self::check_snapshot(s, function)?;
        let mut buf = serial::MAGIC.to_vec();
        let mut w = Writer(&mut buf);
        w.u32(serial::FORMAT_VERSION);
        w.bytes(self.desc.guid.as_bytes());
        w.u8(s.phase as u8);
        w.f64(s.time_s);
        w.f64(s.start_time_s);
        w.u8(u8::from(s.stop_time_s.is_some()));
        w.f64(s.stop_time_s.unwrap_or(0.0));
        w.u32(s.store.reals.len() as u32);
        s.store.reals.iter().for_each(|v| w.f64(*v));
        w.u32(s.store.integers.len() as u32);
        s.store.integers.iter().for_each(|v| w.i32(*v));
        w.u32(s.store.booleans.len() as u32);
        s.store.booleans.iter().for_each(|v| w.u8(u8::from(*v)));
        w.u32(s.store.strings.len() as u32);
        s.store.strings.iter().for_each(|v| w.bytes(v.as_bytes()));
        let mut blob = Vec::new();
        s.model.save(&mut blob);
        w.bytes(&blob);
        let sum = serial::checksum(w.0);
        w.u64(sum);
        Ok(buf)
    }

    /// `fmi2DeSerializeFMUstate`: checks magic, version, checksum, GUID and sizes.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, Error> {
        let function = self.f("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState");
        self.check(function, mask::FMU_STATE)?;
        let bad = |message: String| Error::Argument { function, message };
        if bytes.len() < serial::MAGIC.len() + 4 + 8 || &bytes[..8] != serial::MAGIC {
            return Err(bad(
                "bytes are not a serialised state of this shell (bad magic or too short)".into(),
            ));
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        let version = u32::from_le_bytes(body[8..12].try_into().expect("4 bytes"));
        if version != serial::FORMAT_VERSION {
            return Err(bad(format!(
                "state format version {version} is not supported (this FMU reads version {})",
                serial::FORMAT_VERSION
            )));
        }
        let sum = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
        if sum != serial::checksum(body) {
            return Err(bad(
                "state bytes are corrupt or truncated (checksum mismatch)".into(),
            ));
        }
        let trunc = |e: serial::Truncated| bad(e.to_string());
        let mut r = Reader::new(&body[12..]);
        let guid = r.bytes().map_err(trunc)?;
        if guid != self.desc.guid.as_bytes() {
            return Err(bad(format!(
                "state was saved by another FMU (GUID {}, expected {})",
                String::from_utf8_lossy(guid),
                self.desc.guid
            )));
        }
        let fsm = Phase::from_u8(r.u8().map_err(trunc)?)
            .ok_or_else(|| bad("invalid instance state byte".into()))?;
        let time_s = r.f64().map_err(trunc)?;
        let start_time_s = r.f64().map_err(trunc)?;
        let has_stop = r.u8().map_err(trunc)? != 0;
        let stop = r.f64().map_err(trunc)?;
        let mut store = self.store.clone();
        let count = |r: &mut Reader, expected: usize, what: &str| -> Result<(), Error> {
            let n = r.u32().map_err(trunc)? as usize;
            if n != expected {
                return Err(bad(format!(
                    "state has {n} {what} values, this FMU has {expected}"
                )));
            }
            Ok(())
        };
        count(&mut r, store.reals.len(), "Real")?;
        for v in &mut store.reals {
            *v = r.f64().map_err(trunc)?;
        }
        count(&mut r, store.integers.len(), "Integer")?;
        for v in &mut store.integers {
            *v = r.i32().map_err(trunc)?;
        }
        count(&mut r, store.booleans.len(), "Boolean")?;
        for v in &mut store.booleans {
            *v = r.u8().map_err(trunc)? != 0;
        }
        count(&mut r, store.strings.len(), "String")?;
        for v in &mut store.strings {
            let b = r.bytes().map_err(trunc)?;
            *v = String::from_utf8(b.to_vec())
                .map_err(|_| bad("a String value is not UTF-8".into()))?;
        }
        let blob = r.bytes().map_err(trunc)?;
        if r.remaining() != 0 {
            return Err(bad(format!("{} unexpected trailing bytes", r.remaining())));
        }
        let mut model = self.model.clone();
        model.load(blob).map_err(|e| match e {
            Error::Model(m) => bad(m.to_string()),
            other => other,
        })?;
        Ok(Snapshot {
            magic: SNAPSHOT_MAGIC,
            phase: fsm,
            time_s,
            start_time_s,
            stop_time_s: has_stop.then_some(stop),
            store,
            model,
        })
    }
}
