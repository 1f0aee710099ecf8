//! Reals as `mantissa × 2^exponent`, so long products of f64 factors never
//! overflow or underflow on the way (the "log2 domain" of the emission maths).

/// A real number `mantissa × 2^exponent` with `1 <= |mantissa| < 2`.
///
/// The mantissa is an f64 (53-bit precision, like the factors it comes from);
/// the exponent is an integral f64, so it spans far past f64's own ±1074
/// (it stays exact up to 2^53, which no authored f32 input can approach).
/// Zero is `±1 × 2^-inf` and infinity `±1 × 2^+inf`, so `0 × inf` and
/// `inf / inf` come out NaN by plain exponent arithmetic, as they should.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scaled {
    mantissa: f64,
    exponent: f64,
}

const NAN: Scaled = Scaled {
    mantissa: f64::NAN,
    exponent: f64::NAN,
};

/// 2^64, to lift f64 subnormals into the normal range before reading their bits.
const TWO_POW_64: f64 = 18_446_744_073_709_551_616.0;

impl Scaled {
    /// One, the neutral factor.
    pub const ONE: Scaled = Scaled {
        mantissa: 1.0,
        exponent: 0.0,
    };

    /// Splits an f64 exactly into mantissa and exponent (like C's `frexp`).
    pub fn from_f64(value: f64) -> Scaled {
        if value.is_nan() {
            return NAN;
        }
        let sign = 1.0f64.copysign(value);
        if value == 0.0 {
            return Scaled {
                mantissa: sign,
                exponent: f64::NEG_INFINITY,
            };
        }
        if value.is_infinite() {
            return Scaled {
                mantissa: sign,
                exponent: f64::INFINITY,
            };
        }
        let (magnitude, lift) = if value.abs() < f64::MIN_POSITIVE {
            (value.abs() * TWO_POW_64, 64.0)
        } else {
            (value.abs(), 0.0)
        };
        let bits = magnitude.to_bits();
        let biased = ((bits >> 52) & 0x7ff) as i64;
        let mantissa = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
        Scaled {
            mantissa: sign * mantissa,
            exponent: (biased - 1023) as f64 - lift,
        }
    }

    /// `2^log2` with the given sign (`sign` < 0 gives a negative value).
    /// Exact in the exponent; the mantissa `2^frac(log2)` has f64 accuracy.
    pub fn from_log2(log2: f64, sign: f64) -> Scaled {
        let sign = 1.0f64.copysign(sign);
        if log2.is_nan() {
            return NAN;
        }
        if log2.is_infinite() {
            return Scaled {
                mantissa: sign,
                exponent: log2,
            };
        }
        let whole = log2.floor();
        Scaled {
            mantissa: sign * (log2 - whole).exp2(),
            exponent: whole,
        }
        .normalized()
    }

    /// The value times `2^power` (exact).
    pub fn mul_pow2(self, power: f64) -> Scaled {
        Scaled {
            mantissa: self.mantissa,
            exponent: self.exponent + power,
        }
        .normalized()
    }

    /// The absolute value.
    pub fn abs(self) -> Scaled {
        Scaled {
            mantissa: self.mantissa.abs(),
            exponent: self.exponent,
        }
    }

    /// True for NaN.
    pub fn is_nan(self) -> bool {
        self.mantissa.is_nan() || self.exponent.is_nan()
    }

    /// True for a (signed) zero.
    pub fn is_zero(self) -> bool {
        self.exponent == f64::NEG_INFINITY
    }

    /// True for exactly [`Scaled::ONE`]. A product or quotient by it is the other
    /// operand bit for bit when that operand is a product or [`Scaled::from_f64`]'s (its
    /// mantissa times 1 is itself, its exponent never -0 so adding 0 keeps it, and it is
    /// normalized already): the emission skips such factors.
    pub fn is_one(self) -> bool {
        self.mantissa.to_bits() == 1.0f64.to_bits() && self.exponent.to_bits() == 0.0f64.to_bits()
    }

    /// True when the value is negative (including -0).
    pub fn is_negative(self) -> bool {
        self.mantissa.is_sign_negative()
    }

    /// `log2 |value|`: -inf for zero, +inf for infinity.
    pub fn log2_abs(self) -> f64 {
        if self.is_nan() {
            return f64::NAN;
        }
        // A power of two (a size factor of 1, most lights) needs no log2: log2(1) is +0,
        // added as it would be (it turns an exponent of -0 into +0).
        if self.mantissa.abs() == 1.0 {
            return self.exponent + 0.0;
        }
        self.exponent + self.mantissa.abs().log2()
    }

    /// The nearest f64 (correctly rounded, also into the subnormal range);
    /// ±inf past f64's range and ±0 below it.
    pub fn to_f64(self) -> f64 {
        if self.is_nan() {
            return f64::NAN;
        }
        if self.exponent > 1024.0 {
            return f64::INFINITY.copysign(self.mantissa);
        }
        if self.exponent < -1100.0 {
            return 0.0f64.copysign(self.mantissa);
        }
        // Two exact power-of-two steps so only the last one can round.
        let exponent = self.exponent as i32;
        let first = exponent.clamp(-1000, 1000);
        self.mantissa * normal_pow2(first) * normal_pow2(exponent - first)
    }

    /// Brings the mantissa back into `[1, 2)` after a product or quotient.
    fn normalized(self) -> Scaled {
        if self.is_nan() {
            return NAN;
        }
        if self.exponent.is_infinite() {
            return Scaled {
                mantissa: 1.0f64.copysign(self.mantissa),
                exponent: self.exponent,
            };
        }
        let magnitude = self.mantissa.abs();
        if (1.0..2.0).contains(&magnitude) {
            return self;
        }
        // A product of two mantissas is in [1, 4), a quotient in (1/2, 2):
        // re-split the mantissa exactly and carry its exponent over.
        let split = Scaled::from_f64(self.mantissa);
        Scaled {
            mantissa: split.mantissa,
            exponent: self.exponent + split.exponent,
        }
    }
}

/// 2^power for a power whose result is a normal f64 (-1022..=1023), built from its bits:
/// the same number as `2f64.powi(power)`, which is a libcall each evaluation made a dozen
/// times.
fn normal_pow2(power: i32) -> f64 {
    debug_assert!((-1022..=1023).contains(&power));
    f64::from_bits(((power + 1023) as u64) << 52)
}

impl std::ops::Mul for Scaled {
    type Output = Scaled;

    /// Product; NaN for `0 × inf`.
    fn mul(self, other: Scaled) -> Scaled {
        Scaled {
            mantissa: self.mantissa * other.mantissa,
            exponent: self.exponent + other.exponent,
        }
        .normalized()
    }
}

impl std::ops::Div for Scaled {
    type Output = Scaled;

    /// Quotient; NaN for `0 / 0` and `inf / inf`, infinite for `x / 0`.
    fn div(self, other: Scaled) -> Scaled {
        Scaled {
            mantissa: self.mantissa / other.mantissa,
            exponent: self.exponent - other.exponent,
        }
        .normalized()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_powers_of_two_are_powi() {
        for power in -1022..=1023 {
            assert_eq!(normal_pow2(power), 2f64.powi(power), "{power}");
        }
    }

    /// A power of two's log2 skips the log2 call and is the same number, bit for bit,
    /// signed zero included (an exponent of -0 comes from an authored exposure of -0).
    #[test]
    fn log2_of_a_power_of_two_is_the_computed_one() {
        let values = [1.0, 2.0, 0.5, -4.0, 5e-324, f64::MAX, 3.0, -0.75]
            .map(Scaled::from_f64)
            .into_iter()
            .chain([-0.0, -3.0, 2.5, 1e-300].map(|log2| Scaled::from_log2(log2, 1.0)));
        for value in values {
            let computed = value.exponent + value.mantissa.abs().log2();
            assert_eq!(value.log2_abs().to_bits(), computed.to_bits(), "{value:?}");
        }
    }

    fn same_bits(a: Scaled, b: Scaled) -> bool {
        a.mantissa.to_bits() == b.mantissa.to_bits() && a.exponent.to_bits() == b.exponent.to_bits()
    }

    /// What the emission skips: a factor of one, and an exposure of ±0 (2^±0), leave
    /// every value a product can hold as it was, bit for bit.
    #[test]
    fn factors_of_one_are_skipped_exactly() {
        let plain = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.75,
            3.5e38,
            -3.0e38,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -1e-310,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ]
        .map(Scaled::from_f64);
        let products = plain
            .iter()
            .flat_map(|&a| plain.iter().map(move |&b| a * b));
        assert!(Scaled::from_f64(1.0).is_one() && Scaled::ONE.is_one());
        assert!(!Scaled::from_log2(-0.0, 1.0).is_one() && !Scaled::from_f64(2.0).is_one());
        for value in plain.into_iter().chain(products) {
            assert!(same_bits(value * Scaled::ONE, value), "{value:?}");
            assert!(same_bits(value / Scaled::ONE, value), "{value:?}");
        }
        for value in plain {
            for zero in [0.0, -0.0] {
                let exposed = value * Scaled::from_log2(zero, 1.0);
                assert!(same_bits(exposed, value), "{value:?} at {zero}");
            }
        }
    }

    #[test]
    fn round_trips_every_f64_class() {
        for value in [
            1.0,
            -3.5,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -1e-310,
            0.1,
            1e300,
        ] {
            assert_eq!(Scaled::from_f64(value).to_f64(), value, "{value:e}");
        }
        assert_eq!(Scaled::from_f64(5e-324).log2_abs(), -1074.0);
        assert_eq!(Scaled::from_f64(0.0).log2_abs(), f64::NEG_INFINITY);
        assert!(Scaled::from_f64(-0.0).is_negative());
        assert_eq!(Scaled::from_f64(f64::INFINITY).log2_abs(), f64::INFINITY);
    }

    #[test]
    fn products_past_f64_range_stay_exact() {
        let huge = Scaled::from_f64(1e300);
        let product = huge * huge * huge;
        assert_eq!(product.to_f64(), f64::INFINITY);
        let back = product / huge / huge;
        assert_eq!(back.to_f64(), 1e300);
        let tiny = Scaled::from_f64(1e-300);
        assert_eq!((tiny * tiny * huge * huge).to_f64(), 1.0);
    }

    #[test]
    fn indeterminate_forms_are_nan_and_division_by_zero_is_infinite() {
        let zero = Scaled::from_f64(0.0);
        let inf = Scaled::from_f64(f64::INFINITY);
        assert!((zero * inf).is_nan());
        assert!((inf / inf).is_nan());
        assert!((zero / zero).is_nan());
        assert_eq!((Scaled::ONE / zero).to_f64(), f64::INFINITY);
        assert_eq!((Scaled::from_f64(-2.0) / zero).to_f64(), f64::NEG_INFINITY);
        assert!((Scaled::from_f64(f64::NAN) * Scaled::ONE).is_nan());
    }

    #[test]
    fn from_log2_keeps_huge_exponents() {
        let value = Scaled::from_log2(1000.5, 1.0);
        assert_eq!(value.log2_abs(), 1000.5);
        assert_eq!(Scaled::from_log2(-1074.0, -1.0).to_f64(), -5e-324);
        assert_eq!(Scaled::from_log2(f64::NEG_INFINITY, 1.0).to_f64(), 0.0);
        let far = Scaled::from_log2(1e30, 1.0);
        assert_eq!(far.log2_abs(), 1e30);
        assert_eq!(far.to_f64(), f64::INFINITY);
    }

    #[test]
    fn to_f64_rounds_once_into_subnormals() {
        // 1.5 × 2^-1074 is a tie between 1 and 2 ulps: ties to even gives 2.
        let value = Scaled::from_f64(1.5).mul_pow2(-1074.0);
        assert_eq!(value.to_f64(), 2.0 * 5e-324);
        assert_eq!(Scaled::from_f64(1.0).mul_pow2(-1076.0).to_f64(), 0.0);
    }
}
