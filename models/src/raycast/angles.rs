//! The sweep's fast angle arithmetic: a fan's middle angle, approximations of atan2 and
//! asin with bounded error, integer floors and ceilings, and [`Fan`], the beams of a scan by
//! index.

/// The middle angle of the fan of `n` beams at `a0 + i·inc` (rad), wrapped into (−π, π],
/// and the whole turns (rad) taken off to wrap it. Shape angles are taken within π of the
/// middle, so that one conditional turn ([`near_angle`]) brings any atan2 result there; the
/// fan's first angle is turned by the same whole turns.
#[doc(hidden)] // shared with the benchmark's baseline sweep
#[inline]
pub fn fan_middle(a0: f64, inc: f64, n: usize) -> (f64, f64) {
    let (pi, tau) = (std::f64::consts::PI, std::f64::consts::TAU);
    let mid_raw = a0 + 0.5 * inc * (n as f64 - 1.0);
    let turns = tau * ((mid_raw + pi) / tau).floor();
    (mid_raw - turns, turns)
}

/// Defines, for one float type, the angle approximations of the sweep: `$near` (`a` (rad)
/// turned by at most one whole turn into (reference − π, reference + π]), `$atan2`
/// (atan2(y, x) within 2e-5 rad, plus the type's rounding: a minimax polynomial on [0, 1]
/// and octant folding) and `$asin` (an upper bound of asin(x) for x < 0.5, plus the type's
/// rounding). The sweep pads every interval by 1e-4 rad, more than these errors, so they
/// never drop a beam. Selects, not branches, so that a loop over many points vectorises.
macro_rules! angle_approximations {
    ($vis:vis $t:ident, $near:ident, $atan2:ident, $asin:ident) => {
        /// `a` (rad) turned by at most one whole turn into (reference − π, reference + π].
        #[doc(hidden)] // the f64 ones are shared with the benchmark's baseline sweep
        #[inline(always)]
        $vis fn $near(a: $t, reference: $t) -> $t {
            let (pi, tau) = (std::$t::consts::PI, std::$t::consts::TAU);
            let d = a - reference;
            let down = if d > pi { a - tau } else { a };
            if d <= -pi { a + tau } else { down }
        }

        /// atan2(y, x) within 2e-5 rad, plus rounding.
        #[doc(hidden)]
        #[inline(always)]
        $vis fn $atan2(y: $t, x: $t) -> $t {
            let (ax, ay) = (x.abs(), y.abs());
            let swap = ay > ax;
            let (num, den) = (if swap { ax } else { ay }, if swap { ay } else { ax });
            let t = num / den;
            let t2 = t * t;
            let a = t
                * (0.999_866
                    + t2 * (-0.330_299_5
                        + t2 * (0.180_141 + t2 * (-0.085_133 + t2 * 0.020_835_1))));
            let a = if swap { std::$t::consts::FRAC_PI_2 - a } else { a };
            let a = if x < 0.0 { std::$t::consts::PI - a } else { a };
            let a = if y < 0.0 { -a } else { a };
            if den == 0.0 { 0.0 } else { a }
        }

        /// An upper bound of asin(x) for x < 0.5, up to rounding.
        #[inline(always)]
        $vis fn $asin(x: $t) -> $t {
            // x + x³/6 + 3x⁵/40 + 5x⁷/112 + (rest ≤ 1.2e-3 at 0.5), padded.
            let x2 = x * x;
            x * (1.0 + x2 * (1.0 / 6.0 + x2 * (3.0 / 40.0 + x2 * (5.0 / 112.0 + x2 * 0.1))))
                + 1e-9
        }
    };
}
angle_approximations!(pub f64, near_angle, fast_atan2, asin_upper_small);
angle_approximations!(pub(super) f32, near_angle_f32, fast_atan2_f32, asin_upper_small_f32);

/// An upper bound of asin(x) for x in [0, 1], tight for small x.
#[doc(hidden)] // shared with the benchmark's baseline sweep
#[inline]
pub fn fast_asin_upper(x: f64) -> f64 {
    asin_upper_from_small(x, asin_upper_small(x))
}

/// [`fast_asin_upper`] of `x` given `small` = [`asin_upper_small`]`(x)`, which is the
/// bound for x < 0.5; libm's asin above.
#[inline(always)]
pub(super) fn asin_upper_from_small(x: f64, small: f64) -> f64 {
    if x < 0.5 { small } else { x.min(1.0).asin() }
}

/// ⌊x⌋ for |x| < 2⁶³ (an index). `ROUND` when the build has a rounding instruction (the
/// AVX2 build: SSE4.1's `roundsd`); without, `f64::floor` is a libm call on x86-64, and the
/// truncation is corrected instead. Both give the same integer.
#[inline(always)]
pub(super) fn floor_i64<const ROUND: bool>(x: f64) -> i64 {
    if ROUND {
        x.floor() as i64
    } else {
        let t = x as i64;
        t - i64::from((t as f64) > x)
    }
}

/// ⌈x⌉ for |x| < 2⁶³, as [`floor_i64`].
#[inline(always)]
pub(super) fn ceil_i64<const ROUND: bool>(x: f64) -> i64 {
    if ROUND {
        x.ceil() as i64
    } else {
        let t = x as i64;
        t + i64::from((t as f64) < x)
    }
}

/// (⌈lo⌉, ⌊hi⌋) of f32s below 2³¹ in size, as [`ceil_i64`] and [`floor_i64`] give them for
/// f64s.
#[inline(always)]
pub(super) fn ceil_floor_i32<const ROUND: bool>(lo: f32, hi: f32) -> (i32, i32) {
    if ROUND {
        (lo.ceil() as i32, hi.floor() as i32)
    } else {
        let (a, b) = (lo as i32, hi as i32);
        (
            a + i32::from((a as f32) < lo),
            b - i32::from((b as f32) > hi),
        )
    }
}

/// The beams of a scan: angles `a0 + i·inc`, i < n; `full` when they close the circle.
/// `ROUND`: the build has a rounding instruction ([`floor_i64`]).
pub(super) struct Fan<const ROUND: bool> {
    pub(super) a0: f64,
    /// 1 / the beam increment: beam indices by a product. Its rounding shifts an index bound by at most
    /// one beam at the interval's padded ends, which only adds or drops a beam that the
    /// shape cannot reach.
    pub(super) inv_inc: f64,
    pub(super) n: usize,
    pub(super) full: bool,
}

impl<const ROUND: bool> Fan<ROUND> {
    /// Tests `hit` on every beam whose angle lies in [lo, hi] (hi − lo < 2π), keeping the
    /// nearest hit per beam. The interval is widened by 1e-4 rad, more than the angle
    /// approximations' error, so a beam is never missed; extra beams only cost a test.
    #[inline]
    pub(super) fn visit(&self, lo: f64, hi: f64, out: &mut [f64], hit: impl Fn(usize) -> f64) {
        self.each(lo, hi, |i| {
            let t = hit(i);
            if t < out[i] {
                out[i] = t;
            }
            true
        });
    }

    /// True when every beam [`Fan::visit`] would test for [lo, hi] already holds a hit no
    /// farther than `limit` (m): then nothing at least `limit` away can change the scan there.
    #[inline]
    pub(super) fn hidden(&self, lo: f64, hi: f64, out: &[f64], limit: f64) -> bool {
        self.each(lo, hi, |i| out[i] <= limit)
    }

    /// Calls `f` on the beams of [lo, hi], padded as [`Fan::visit`] says, until it returns
    /// false; true when it never did.
    #[inline(always)]
    pub(super) fn each(&self, lo: f64, hi: f64, mut f: impl FnMut(usize) -> bool) -> bool {
        if !self.range(lo, hi, &mut f) {
            return false;
        }
        // A fan's angles are taken near its middle; an interval that crosses the opposite
        // direction also covers the fan's other end.
        self.full
            || (self.range(
                lo - std::f64::consts::TAU,
                hi - std::f64::consts::TAU,
                &mut f,
            ) && self.range(
                lo + std::f64::consts::TAU,
                hi + std::f64::consts::TAU,
                &mut f,
            ))
    }

    #[inline(always)]
    pub(super) fn range(&self, lo: f64, hi: f64, f: &mut impl FnMut(usize) -> bool) -> bool {
        let n = self.n as i64;
        // The beams whose angles lie in the padded interval, and no more.
        let first = ceil_i64::<ROUND>((lo - 1e-4 - self.a0) * self.inv_inc);
        let last = floor_i64::<ROUND>((hi + 1e-4 - self.a0) * self.inv_inc);
        if self.full {
            self.around(first, last, f)
        } else {
            for i in first.max(0)..=last.min(n - 1) {
                if !f(i as usize) {
                    return false;
                }
            }
            true
        }
    }

    /// Calls `f` on the beams `first..=last` of a full fan, the indices taken round the
    /// fan (at most its every beam once), until it returns false; true when it never did.
    #[inline(always)]
    pub(super) fn around(&self, first: i64, last: i64, f: &mut impl FnMut(usize) -> bool) -> bool {
        let n = self.n as i64;
        let count = (last - first).min(n - 1) + 1;
        // Angles lie within a turn or two of the fan: a few conditional turns, no integer
        // division.
        let mut i = first;
        while i < 0 {
            i += n;
        }
        while i >= n {
            i -= n;
        }
        let mut i = i as usize;
        for _ in 0..count {
            if !f(i) {
                return false;
            }
            i += 1;
            if i == self.n {
                i = 0;
            }
        }
        true
    }
}
