//! The one byte codec of the navigator's memory: what [`crate::Navigator::save`] writes into
//! an FMU state and [`crate::Navigator::load`] reads back. Little-endian integers and the
//! bits of each `f64`, so that a restored memory continues bit for bit.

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

/// Appends values to a byte buffer.
pub struct Writer<'a>(pub &'a mut Vec<u8>);

impl Writer<'_> {
    /// One byte.
    pub fn u8(&mut self, v: u8) {
        self.0.push(v);
    }

    /// Four bytes, little-endian.
    pub fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    /// Eight bytes, little-endian.
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }

    /// The bits of `v`, little-endian.
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
}

/// Reads values back in the order they were written.
pub struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    /// A reader at the start of `bytes`.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    fn take<const N: usize>(&mut self) -> Result<[u8; N], MemoryError> {
        let end = self.at.checked_add(N).ok_or(MemoryError::Truncated)?;
        let s = self.bytes.get(self.at..end).ok_or(MemoryError::Truncated)?;
        self.at = end;
        let mut a = [0; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    /// One byte.
    pub fn u8(&mut self) -> Result<u8, MemoryError> {
        Ok(self.take::<1>()?[0])
    }

    /// Four bytes, little-endian.
    pub fn u32(&mut self) -> Result<u32, MemoryError> {
        Ok(u32::from_le_bytes(self.take()?))
    }

    /// Eight bytes, little-endian.
    pub fn u64(&mut self) -> Result<u64, MemoryError> {
        Ok(u64::from_le_bytes(self.take()?))
    }

    /// An `f64` from its bits.
    pub fn f64(&mut self) -> Result<f64, MemoryError> {
        Ok(f64::from_bits(self.u64()?))
    }

    /// A `u64` that must fit in a `u32`; `what` names it otherwise.
    pub fn u64_as_u32(&mut self, what: &'static str) -> Result<u32, MemoryError> {
        u32::try_from(self.u64()?).map_err(|_| MemoryError::Invalid(what))
    }

    /// Succeeds when every byte has been read.
    pub fn finish(self) -> Result<(), MemoryError> {
        match self.bytes.len() - self.at {
            0 => Ok(()),
            n => Err(MemoryError::Trailing(n)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_read_back_bit_for_bit_and_short_or_long_input_is_an_error() {
        let mut out = Vec::new();
        let mut w = Writer(&mut out);
        w.u8(7);
        w.u32(70_000);
        w.u64(u64::MAX);
        w.f64(-0.0);
        w.f64(f64::NAN);
        let mut r = Reader::new(&out);
        assert_eq!(r.u8(), Ok(7));
        assert_eq!(r.u32(), Ok(70_000));
        assert_eq!(r.u64(), Ok(u64::MAX));
        assert_eq!(r.f64().map(f64::to_bits), Ok((-0.0f64).to_bits()));
        assert_eq!(r.f64().map(f64::to_bits), Ok(f64::NAN.to_bits()));
        assert_eq!(r.finish(), Ok(()));
        let mut r = Reader::new(&out[..3]);
        r.u8().unwrap();
        assert_eq!(r.u32(), Err(MemoryError::Truncated));
        let mut r = Reader::new(&out);
        r.u8().unwrap();
        assert_eq!(r.finish(), Err(MemoryError::Trailing(out.len() - 1)));
    }
}
