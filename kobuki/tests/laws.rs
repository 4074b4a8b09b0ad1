//! The angle wrap and the drive's kinematics as properties, for every finite input. Each
//! property runs a fixed number of cases from a fixed seed.

use std::f64::consts::PI;

use kobuki::angle::{wrap, wrap_positive};
use kobuki::base::{WHEEL_RADIUS_M, WHEEL_SEPARATION_M};
use kobuki::drive::{twist, wheel_speeds};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// Finite values across many magnitudes, both signs.
fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -10.0..10.0,
        -1e6..1e6,
        -1e15..1e15,
        any::<f64>().prop_filter("finite", |v| v.is_finite()),
    ]
}

/// True when `a − w` is a whole number of turns, to the rounding of `a`'s magnitude.
fn whole_turns(a: f64, w: f64) -> bool {
    let turns = (a - w) / (2.0 * PI);
    (turns - turns.round()).abs() <= 1e-9 + 4.0 * f64::EPSILON * a.abs() / (2.0 * PI)
}

proptest! {
    #![proptest_config(Config {
        cases: 4096,
        rng_seed: RngSeed::Fixed(0x6b6f_6275_6b69),
        failure_persistence: None,
        ..Config::default()
    })]

    /// The wrap lands in (−π, π], moves the angle by whole turns only, and leaves an angle
    /// already there unchanged.
    #[test]
    fn the_wrap_lands_in_the_half_open_interval(a in finite()) {
        let w = wrap(a);
        prop_assert!(w > -PI && w <= PI, "wrap({}) = {}", a, w);
        prop_assert!(whole_turns(a, w), "wrap({}) = {}", a, w);
        if a > -PI && a <= PI {
            prop_assert_eq!(w.to_bits(), a.to_bits());
        }
    }

    /// The positive wrap lands in [0, 2π), by whole turns.
    #[test]
    fn the_positive_wrap_lands_in_one_turn(a in finite()) {
        let w = wrap_positive(a);
        prop_assert!((0.0..2.0 * PI).contains(&w), "wrap_positive({}) = {}", a, w);
        prop_assert!(whole_turns(a, w), "wrap_positive({}) = {}", a, w);
    }

    /// The twist of the wheel speeds of a twist is that twist, to rounding.
    #[test]
    fn the_twist_of_its_wheel_speeds_is_the_twist(v in -2.0..2.0f64, omega in -10.0..10.0f64) {
        let (l, r) = wheel_speeds(WHEEL_RADIUS_M, WHEEL_SEPARATION_M, v, omega);
        let (v2, omega2) = twist(WHEEL_RADIUS_M, WHEEL_SEPARATION_M, l, r);
        prop_assert!((v2 - v).abs() <= 1e-12 && (omega2 - omega).abs() <= 1e-12, "({}, {}) -> ({}, {})", v, omega, v2, omega2);
    }
}
