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

pub use state_codec::{Reader, Truncated, Writer};

/// Leading magic bytes.
pub const MAGIC: &[u8; 8] = b"FMI2SHST";
/// The version of the byte format. Bump on any layout change, the models' memory included,
/// so that bytes of another layout are refused instead of misread.
pub const FORMAT_VERSION: u32 = 4;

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
