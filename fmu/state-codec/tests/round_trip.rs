//! The codec's round trip as a property: any sequence of values written reads back, value
//! for value and bit for bit (every `f64`, NaNs and −0 among them), and any cut of the
//! bytes reads back the values before the cut, then says where it is short.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use state_codec::{Reader, Truncated, Writer};

/// One value of each kind the codec writes.
#[derive(Clone, Debug, PartialEq)]
enum Value {
    U8(u8),
    U32(u32),
    U64(u64),
    I32(i32),
    /// By its bits, so that NaN payloads compare.
    F64(u64),
    Bytes(Vec<u8>),
}

fn value() -> impl Strategy<Value = Value> {
    prop_oneof![
        any::<u8>().prop_map(Value::U8),
        any::<u32>().prop_map(Value::U32),
        any::<u64>().prop_map(Value::U64),
        any::<i32>().prop_map(Value::I32),
        any::<u64>().prop_map(Value::F64),
        any::<f64>().prop_map(|v| Value::F64(v.to_bits())),
        prop::collection::vec(any::<u8>(), 0..64).prop_map(Value::Bytes),
    ]
}

fn write(values: &[Value]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut w = Writer(&mut out);
    for v in values {
        match v {
            Value::U8(x) => w.u8(*x),
            Value::U32(x) => w.u32(*x),
            Value::U64(x) => w.u64(*x),
            Value::I32(x) => w.i32(*x),
            Value::F64(bits) => w.f64(f64::from_bits(*bits)),
            Value::Bytes(b) => w.bytes(b),
        }
    }
    out
}

/// Reads a value of `like`'s kind.
fn read(r: &mut Reader, like: &Value) -> Result<Value, Truncated> {
    Ok(match like {
        Value::U8(_) => Value::U8(r.u8()?),
        Value::U32(_) => Value::U32(r.u32()?),
        Value::U64(_) => Value::U64(r.u64()?),
        Value::I32(_) => Value::I32(r.i32()?),
        Value::F64(_) => Value::F64(r.f64()?.to_bits()),
        Value::Bytes(_) => Value::Bytes(r.bytes()?.to_vec()),
    })
}

proptest! {
    #![proptest_config(Config {
        cases: 2048,
        rng_seed: RngSeed::Fixed(0x0063_6f64_6563),
        failure_persistence: None,
        ..Config::default()
    })]

    #[test]
    fn every_sequence_reads_back_bit_for_bit(values in prop::collection::vec(value(), 0..40)) {
        let bytes = write(&values);
        let mut r = Reader::new(&bytes);
        for v in &values {
            prop_assert_eq!(&read(&mut r, v).unwrap(), v);
        }
        prop_assert_eq!(r.remaining(), 0);
    }

    #[test]
    fn a_cut_reads_what_lies_before_it_then_says_it_is_short(
        values in prop::collection::vec(value(), 1..20),
        cut in any::<prop::sample::Index>(),
    ) {
        let bytes = write(&values);
        let cut = cut.index(bytes.len());
        let mut r = Reader::new(&bytes[..cut]);
        let mut short = None;
        for v in &values {
            let at = cut - r.remaining();
            match read(&mut r, v) {
                Ok(got) => prop_assert_eq!(&got, v),
                Err(e) => {
                    // It stops within this value, short of bytes that the whole encoding has.
                    prop_assert!(at <= e.offset && e.offset <= cut, "{:?} from {}", e, at);
                    prop_assert!(e.needed > 0 && cut + e.needed <= bytes.len(), "{:?}", e);
                    short = Some(e);
                    break;
                }
            }
        }
        prop_assert!(short.is_some(), "a cut at {} of {} bytes read everything", cut, bytes.len());
    }
}
