//! The exact discrete transition of one modal coordinate over a time step
//! (zero- and first-order hold), in closed form: what the exact simulation,
//! the discrete controllers and the sampled-loop robustness analysis share.

/// The exact discrete transition of one mode eta'' + 2 zeta omega eta' +
/// omega^2 eta = f over `dt`, state [eta, eta']:
/// x_(k+1) = phi x_k + gamma f_k + gamma2 (f_(k+1) - f_k)
/// (zero-order hold of f with `gamma`, first-order hold adds `gamma2`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeTransition {
    /// Row-major 2x2 exp(A_r dt).
    pub phi: [f64; 4],
    /// int_0^dt e^(A_r s) ds [0; 1] (per unit modal force).
    pub gamma: [f64; 2],
    /// int_0^dt e^(A_r (dt - s)) [0; 1] s / dt ds.
    pub gamma2: [f64; 2],
}

impl ModeTransition {
    /// Closed form for natural frequency `omega` (rad/s, >= 0) and damping
    /// `zeta` (>= 0), any of under-, critically or over-damped.
    pub fn new(omega: f64, zeta: f64, dt: f64) -> Self {
        let sigma = zeta * omega;
        let w2 = omega * omega;
        // s(t) = e^(-sigma t) sinh-or-sin(wd t) / wd, the impulse response;
        // s'(t) follows from the same pair of functions.
        let wd2 = w2 * (1.0 - zeta * zeta);
        let (sn, cs) = if wd2 > 0.0 {
            let wd = wd2.sqrt();
            ((wd * dt).sin() / wd, (wd * dt).cos())
        } else if wd2 < 0.0 {
            let wd = (-wd2).sqrt();
            ((wd * dt).sinh() / wd, (wd * dt).cosh())
        } else {
            (dt, 1.0)
        };
        let e = (-sigma * dt).exp();
        let s = e * sn; // s(dt)
        let sd = e * (cs - sigma * sn); // s'(dt)
        let phi11 = sd + 2.0 * sigma * s;
        let phi = [phi11, s, -w2 * s, sd];
        let gamma = if w2 > 0.0 {
            [(1.0 - phi11) / w2, s]
        } else {
            // Rigid-body mode (omega = 0, so sigma = 0).
            [0.5 * dt * dt, dt]
        };
        // Gamma2 = A^-1 (Gamma - dt B) / dt, A^-1 = [[-2 sigma, -1], [w2, 0]] / w2.
        let gamma2 = if w2 > 0.0 {
            let (g0, g1) = (gamma[0], gamma[1] - dt);
            [(-2.0 * sigma * g0 - g1) / (w2 * dt), g0 / dt]
        } else {
            [dt * dt / 6.0, 0.5 * dt]
        };
        Self { phi, gamma, gamma2 }
    }
}
