//! The navigator's memory: what [`crate::Navigator::save`] writes into an FMU state and
//! [`crate::Navigator::load`] reads back, in the byte codec of every saved state
//! ([`state_codec`]), so that a restored memory continues bit for bit.

/// Why saved memory could not be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MemoryError {
    /// The bytes end before the memory does.
    #[error("navigator memory is truncated")]
    Truncated,
    /// Bytes are left over after the memory.
    #[error("navigator memory has {0} trailing bytes")]
    Trailing(usize),
    /// A value that no saved memory holds.
    #[error("navigator memory is invalid: {0}")]
    Invalid(&'static str),
}

pub use state_codec::{Reader, Writer};

impl From<state_codec::Truncated> for MemoryError {
    fn from(_: state_codec::Truncated) -> Self {
        MemoryError::Truncated
    }
}

/// What the navigator's memory reads beyond the codec's values.
pub trait ReadExt {
    /// A `u64` that must fit in a `u32`; `what` names it otherwise.
    fn u64_as_u32(&mut self, what: &'static str) -> Result<u32, MemoryError>;
    /// Succeeds when every byte has been read.
    fn finish(self) -> Result<(), MemoryError>;
}

impl ReadExt for Reader<'_> {
    fn u64_as_u32(&mut self, what: &'static str) -> Result<u32, MemoryError> {
        u32::try_from(self.u64()?).map_err(|_| MemoryError::Invalid(what))
    }

    fn finish(self) -> Result<(), MemoryError> {
        match self.remaining() {
            0 => Ok(()),
            n => Err(MemoryError::Trailing(n)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_long_and_out_of_range_memory_is_an_error() {
        let mut out = Vec::new();
        let mut w = Writer(&mut out);
        w.u8(7);
        w.u64(u64::from(u32::MAX) + 1);
        let mut r = Reader::new(&out);
        assert_eq!(r.u8(), Ok(7));
        assert_eq!(
            r.u64_as_u32("a count"),
            Err(MemoryError::Invalid("a count"))
        );
        assert_eq!(r.finish(), Ok(()));
        let mut r = Reader::new(&out[..3]);
        r.u8().unwrap();
        assert_eq!(
            r.u32().map_err(MemoryError::from),
            Err(MemoryError::Truncated)
        );
        let mut r = Reader::new(&out);
        r.u8().unwrap();
        assert_eq!(r.finish(), Err(MemoryError::Trailing(out.len() - 1)));
    }
}
