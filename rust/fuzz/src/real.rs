//! Numbers decoded from fuzz input. Raw bit patterns alone would almost never land near a valid
//! setting, so each number is either a special value, the field's nominal value scaled by a
//! power of ten (valid-looking, reaching far past validation), or any bit pattern at all.

use arbitrary::Arbitrary;

/// An `f64` for a field whose nominal value the caller supplies.
#[derive(Arbitrary, Debug, Clone, Copy, PartialEq)]
pub enum Real {
    /// The field's nominal value.
    Nominal,
    /// `±nominal · 10^(decades/8)`: up to 16 decades either way (1 when the nominal is 0).
    Scaled {
        /// Eighths of a decade.
        decades: i8,
        /// Whether to flip the sign.
        negative: bool,
    },
    /// 0.
    Zero,
    /// −0.
    NegativeZero,
    /// NaN.
    Nan,
    /// +∞.
    Infinity,
    /// −∞.
    NegativeInfinity,
    /// The largest finite value.
    Max,
    /// The most negative finite value.
    Min,
    /// The smallest positive normal value.
    MinPositive,
    /// The smallest positive subnormal value.
    Subnormal,
    /// Any bit pattern.
    Bits(u64),
}

impl Real {
    /// The value for a field whose nominal value is `nominal`.
    pub fn value(self, nominal: f64) -> f64 {
        match self {
            Real::Nominal => nominal,
            Real::Scaled { decades, negative } => {
                let base = if nominal == 0.0 { 1.0 } else { nominal };
                let v = base * 10f64.powf(f64::from(decades) / 8.0);
                if negative {
                    -v
                } else {
                    v
                }
            }
            Real::Zero => 0.0,
            Real::NegativeZero => -0.0,
            Real::Nan => f64::NAN,
            Real::Infinity => f64::INFINITY,
            Real::NegativeInfinity => f64::NEG_INFINITY,
            Real::Max => f64::MAX,
            Real::Min => f64::MIN,
            Real::MinPositive => f64::MIN_POSITIVE,
            Real::Subnormal => f64::from_bits(1),
            Real::Bits(b) => f64::from_bits(b),
        }
    }
}

/// An `f32` action entry: inside [−1, 1], or anything a caller could pass.
#[derive(Arbitrary, Debug, Clone, Copy, PartialEq)]
pub enum ActionValue {
    /// `steps/127`, clipped to [−1, 1] (so ±1 and 0 are reachable).
    Unit(i8),
    /// `±10^decades`: far outside the action space but finite (or overflowing to ±∞).
    Huge {
        /// Power of ten.
        decades: u8,
        /// Whether to flip the sign.
        negative: bool,
    },
    /// NaN.
    Nan,
    /// +∞.
    Infinity,
    /// −∞.
    NegativeInfinity,
    /// Any bit pattern.
    Bits(u32),
}

impl ActionValue {
    /// The action entry.
    pub fn value(self) -> f32 {
        match self {
            ActionValue::Unit(steps) => (f32::from(steps) / 127.0).clamp(-1.0, 1.0),
            ActionValue::Huge { decades, negative } => {
                let v = 10f32.powi(i32::from(decades % 48));
                if negative {
                    -v
                } else {
                    v
                }
            }
            ActionValue::Nan => f32::NAN,
            ActionValue::Infinity => f32::INFINITY,
            ActionValue::NegativeInfinity => f32::NEG_INFINITY,
            ActionValue::Bits(b) => f32::from_bits(b),
        }
    }
}
