//! The scalar type of the runtime.

use core::ops::{Add, Mul, Neg, Sub};

/// The floating-point scalars the runtime runs on (`f32`, `f64`): only
/// what the observer update needs, so it is available without `std`.
pub trait Float:
    Copy + PartialOrd + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self> + core::fmt::Debug
{
    /// 0.
    const ZERO: Self;
    /// The largest finite value (the default upper force limit).
    const MAX: Self;
    /// The most negative finite value (the default lower force limit).
    const LOWEST: Self;
    /// +inf (the default upper sensor bound).
    const INFINITY: Self;
    /// -inf (the default lower sensor bound).
    const NEG_INFINITY: Self;
    /// Rounds an `f64` to this type (exact for `f64`).
    fn from_f64(v: f64) -> Self;
    /// Widens to `f64` (exact).
    fn to_f64(self) -> f64;
    /// Neither NaN nor infinite.
    fn is_finite(self) -> bool;
}

macro_rules! float_impl {
    ($t:ident) => {
        impl Float for $t {
            const ZERO: Self = 0.0;
            const MAX: Self = $t::MAX;
            const LOWEST: Self = $t::MIN;
            const INFINITY: Self = $t::INFINITY;
            const NEG_INFINITY: Self = $t::NEG_INFINITY;
            #[inline(always)]
            fn from_f64(v: f64) -> Self {
                v as $t
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                $t::is_finite(self)
            }
        }
    };
}

float_impl!(f32);
float_impl!(f64);
