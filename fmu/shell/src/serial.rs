//! The serialised FMU state: a versioned, checksummed byte format.
//!
//! ```text
//! magic   8 bytes  "FMI2SHST"
//! version u32      FORMAT_VERSION
//! guid    u32 length + UTF-8 bytes   (must match the instance's GUID)
//! body    shell state, store, model blob (see `Instance::serialize`)
//! check   u64      FNV-1a of everything before it
//! ```
//!
//! All integers and floats are little-endian. Truncated, corrupt, foreign or old-format
//! bytes are rejected with a message that says which check failed.

/// Leading magic bytes.
pub const MAGIC: &[u8; 8] = b"FMI2SHST";
/// The version of the byte format. Bump on any layout change, the models' memory included
/// (2: the navigator stores its tracked goal's heading as a unit complex number; 3: the
/// escape map stores each cell's evidence and its plan's cost field, and the plant its
/// wheel inputs in flight and its per-run odometry draws).
pub const FORMAT_VERSION: u32 = 3;

/// FNV-1a, 64 bit, with a chosen offset basis.
pub fn fnv1a64(bytes: &[u8], basis: u64) -> u64 {
    let mut h = basis;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The checksum over a serialised state.
pub fn checksum(bytes: &[u8]) -> u64 {
    fnv1a64(bytes, 0xcbf2_9ce4_8422_2325)
}

/// Appends little-endian values to a buffer.
#[derive(Debug, Default)]
pub struct Writer {
    /// The bytes so far.
    pub buf: Vec<u8>,
}

impl Writer {
    /// Appends a u8.
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    /// Appends a u32.
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// Appends a u64.
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// Appends an i32.
    pub fn i32(&mut self, v: i32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    /// Appends an f64, bit-exact.
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    /// Appends a length-prefixed byte string.
    pub fn bytes(&mut self, v: &[u8]) {
        self.u32(v.len() as u32);
        self.buf.extend_from_slice(v);
    }
}

/// Reads little-endian values, failing on truncation.
#[derive(Debug)]
pub struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

/// Truncated input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("state bytes are truncated at offset {offset} (needed {needed} more bytes)")]
pub struct Truncated {
    /// Where reading stopped.
    pub offset: usize,
    /// How many bytes were missing.
    pub needed: usize,
}

impl<'a> Reader<'a> {
    /// A reader over `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }
    /// Bytes not yet read.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }
    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], Truncated> {
        if self.remaining() < n {
            return Err(Truncated {
                offset: self.pos,
                needed: n - self.remaining(),
            });
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    /// A u8.
    pub fn u8(&mut self) -> Result<u8, Truncated> {
        Ok(self.take(1)?[0])
    }
    /// A u32.
    pub fn u32(&mut self) -> Result<u32, Truncated> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    /// A u64.
    pub fn u64(&mut self) -> Result<u64, Truncated> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    /// An i32.
    pub fn i32(&mut self) -> Result<i32, Truncated> {
        Ok(i32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    /// An f64.
    pub fn f64(&mut self) -> Result<f64, Truncated> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// A length-prefixed byte string.
    pub fn bytes(&mut self) -> Result<&'a [u8], Truncated> {
        let n = self.u32()? as usize;
        self.take(n)
    }
}
