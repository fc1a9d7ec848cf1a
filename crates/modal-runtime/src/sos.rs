//! A cascade of second-order sections (biquads), direct form II
//! transposed: the sensor prefilter of the runtime (`no_std`, no heap).

use super::Float;

/// `S` second-order sections in series. Section s computes
/// y = b0 x + z0; z0 <- b1 x - a1 y + z1; z1 <- b2 x - a2 y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sos<T: Float, const S: usize> {
    /// [b0, b1, b2, a1, a2] per section (a0 = 1).
    coeffs: [[T; 5]; S],
    /// [z0, z1] per section.
    state: [[T; 2]; S],
}

impl<T: Float, const S: usize> Sos<T, S> {
    /// From rows [b0, b1, b2, a0, a1, a2] as `scipy.signal` writes them
    /// (`output='sos'`); each row is divided by its a0 (which must be
    /// non-zero).
    pub fn from_rows(rows: &[[f64; 6]; S]) -> Self {
        let coeffs = core::array::from_fn(|s| {
            let r = &rows[s];
            let a0 = r[3];
            [r[0] / a0, r[1] / a0, r[2] / a0, r[4] / a0, r[5] / a0].map(T::from_f64)
        });
        Self {
            coeffs,
            state: [[T::ZERO; 2]; S],
        }
    }

    /// One sample through every section.
    pub fn process(&mut self, x: T) -> T {
        let mut v = x;
        for (c, z) in self.coeffs.iter().zip(self.state.iter_mut()) {
            let y = c[0] * v + z[0];
            z[0] = c[1] * v - c[3] * y + z[1];
            z[1] = c[2] * v - c[4] * y;
            v = y;
        }
        v
    }

    /// Zero state.
    pub fn reset(&mut self) {
        self.state = [[T::ZERO; 2]; S];
    }
}
