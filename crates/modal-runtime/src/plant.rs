//! The modal plant as a real-time step, for hardware-in-the-loop benches:
//! the structure a real controller is run against, `no_std` and without
//! allocation.
//!
//! State: the modal displacements eta (sqrt(kg) m) and velocities eta'
//! (sqrt(kg) m/s) of `NM` modes; inputs u (`NU` forces, N or N m); outputs
//! y (`NY` sensor readings). Per sample of length dt (s), with u held:
//!
//! 1. f = B_L u                          (modal forces, B_L = Phi_u^T, (NM, NU))
//! 2. [eta_r; eta_r'] <- the update of mode r under f_r: the exact
//!    zero-order hold ([`ModeUpdate::Zoh`]) or fixed-step RK4
//!    ([`ModeUpdate::Rk4`])
//! 3. y = C_eta eta + C_v eta' + D u     (displacement, velocity and
//!    acceleration sensors; D is nonzero for acceleration)
//!
//! Every loop runs over modes or outputs with independent accumulators (the
//! matrices are kept transposed), so the compiler vectorises it without
//! reassociating a sum: the result does not depend on the build flags.
//! `modal_core::sim::hil_plant` builds one from a `ModalPlant` and checks
//! the RK4 step against the plant's fastest mode.

use super::Float;
use crate::controller::{check_matrices, NonFiniteMatrix};
use core::num::NonZeroU32;

/// How each mode advances over one sample: the mode
/// eta'' + 2 zeta omega eta' + omega^2 eta = f, with f held over the sample.
#[derive(Clone, Debug)]
pub enum ModeUpdate<T: Float, const NM: usize> {
    /// The exact zero-order hold: [eta; eta'] <- phi [eta; eta'] + gamma f.
    Zoh {
        /// Per mode, the row-major 2x2 exp(A_r dt).
        phi: [[T; 4]; NM],
        /// Per mode, int_0^dt exp(A_r s) ds [0; 1] (per unit modal force).
        gamma: [[T; 2]; NM],
    },
    /// Classic fourth-order Runge-Kutta, `substeps` steps of `h_s` (s) per
    /// sample (dt = substeps h_s). Stable for a mode while |R(h lambda)| <= 1
    /// at its poles lambda (RK4 reaches |h lambda| = 2 sqrt(2) on the
    /// imaginary axis); the runtime does not check it, the host
    /// constructor does.
    Rk4 {
        /// Per mode, omega^2 (1/s^2).
        omega2: [T; NM],
        /// Per mode, 2 zeta omega (1/s).
        two_zeta_omega: [T; NM],
        /// The RK4 step (s).
        h_s: T,
        /// RK4 steps per sample.
        substeps: NonZeroU32,
    },
}

/// The update, stored by coefficient across modes (structure of arrays).
#[derive(Clone, Debug)]
enum Kernel<T: Float, const NM: usize> {
    Zoh {
        /// phi11, phi12, phi21, phi22 of every mode.
        phi: [[T; NM]; 4],
        /// gamma1, gamma2 of every mode.
        gamma: [[T; NM]; 2],
    },
    Rk4 {
        omega2: [T; NM],
        two_zeta_omega: [T; NM],
        half_h: T,
        h: T,
        h_sixth: T,
        substeps: u32,
    },
}

/// The modal plant with compile-time sizes: `NM` modes (2 NM states),
/// `NU` inputs, `NY` outputs. See the [module docs](self) for one step.
#[derive(Clone, Debug)]
pub struct PlantStep<T: Float, const NM: usize, const NU: usize, const NY: usize> {
    kernel: Kernel<T, NM>,
    /// (NU, NM) B_L transposed.
    input_t: [[T; NM]; NU],
    /// (NM, NY) C_eta transposed.
    c_eta_t: [[T; NY]; NM],
    /// (NM, NY) C_v transposed.
    c_vel_t: [[T; NY]; NM],
    /// (NU, NY) D transposed.
    d_t: [[T; NY]; NU],
    eta: [T; NM],
    eta_dot: [T; NM],
    force: [T; NM],
}

fn transpose<T: Float, const R: usize, const C: usize>(m: &[[T; C]; R]) -> [[T; R]; C] {
    core::array::from_fn(|j| core::array::from_fn(|i| m[i][j]))
}

impl<T: Float, const NM: usize, const NU: usize, const NY: usize> PlantStep<T, NM, NU, NY> {
    /// A plant at rest from its update and matrices: `input` (NM, NU) the
    /// modal participation B_L of each input, `c_eta` and `c_vel` (NY, NM)
    /// the output matrix C = [C_eta, C_v] split at the displacement and
    /// velocity halves of the state, `d` (NY, NU) the feedthrough. Refuses a
    /// NaN or infinite entry, naming the matrix (`"phi"`, `"gamma"`,
    /// `"omega2"`, `"two_zeta_omega"`, `"h_s"`, `"B"`, `"C"` or `"D"`).
    pub fn new(
        update: ModeUpdate<T, NM>,
        input: [[T; NU]; NM],
        c_eta: [[T; NM]; NY],
        c_vel: [[T; NM]; NY],
        d: [[T; NU]; NY],
    ) -> Result<Self, NonFiniteMatrix> {
        let kernel = match update {
            ModeUpdate::Zoh { phi, gamma } => {
                check_matrices(&[("phi", phi.as_flattened()), ("gamma", gamma.as_flattened())])?;
                Kernel::Zoh {
                    phi: transpose(&phi),
                    gamma: transpose(&gamma),
                }
            }
            ModeUpdate::Rk4 {
                omega2,
                two_zeta_omega,
                h_s,
                substeps,
            } => {
                check_matrices(&[
                    ("omega2", &omega2[..]),
                    ("two_zeta_omega", &two_zeta_omega[..]),
                    ("h_s", &[h_s][..]),
                ])?;
                Kernel::Rk4 {
                    omega2,
                    two_zeta_omega,
                    half_h: T::from_f64(0.5 * h_s.to_f64()),
                    h: h_s,
                    h_sixth: T::from_f64(h_s.to_f64() / 6.0),
                    substeps: substeps.get(),
                }
            }
        };
        check_matrices(&[
            ("B", input.as_flattened()),
            ("C", c_eta.as_flattened()),
            ("C", c_vel.as_flattened()),
            ("D", d.as_flattened()),
        ])?;
        Ok(Self {
            kernel,
            input_t: transpose(&input),
            c_eta_t: transpose(&c_eta),
            c_vel_t: transpose(&c_vel),
            d_t: transpose(&d),
            eta: [T::ZERO; NM],
            eta_dot: [T::ZERO; NM],
            force: [T::ZERO; NM],
        })
    }

    /// The sensor readings at the current state with the force `u` in
    /// effect: y = C_eta eta + C_v eta' + D u.
    #[inline]
    pub fn output(&self, u: &[T; NU], y: &mut [T; NY]) {
        // Three sums in a fixed order, y = (C_eta eta + C_v eta') + D u: two
        // independent chains over the modes halve the latency of the sum.
        let (mut y_eta, mut y_vel) = ([T::ZERO; NY], [T::ZERO; NY]);
        for r in 0..NM {
            let (e, v) = (self.eta[r], self.eta_dot[r]);
            for i in 0..NY {
                y_eta[i] = y_eta[i] + self.c_eta_t[r][i] * e;
                y_vel[i] = y_vel[i] + self.c_vel_t[r][i] * v;
            }
        }
        for i in 0..NY {
            y[i] = y_eta[i] + y_vel[i];
        }
        for (col, &uj) in self.d_t.iter().zip(u) {
            for (yi, &c) in y.iter_mut().zip(col) {
                *yi = *yi + c * uj;
            }
        }
    }

    /// Advances the state by one sample with `u` held.
    #[inline]
    pub fn advance(&mut self, u: &[T; NU]) {
        let f = &mut self.force;
        *f = [T::ZERO; NM];
        for (row, &uj) in self.input_t.iter().zip(u) {
            for (fr, &b) in f.iter_mut().zip(row) {
                *fr = *fr + b * uj;
            }
        }
        let (p, v) = (&mut self.eta, &mut self.eta_dot);
        match &self.kernel {
            Kernel::Zoh { phi, gamma } => {
                for r in 0..NM {
                    let (pr, vr, fr) = (p[r], v[r], f[r]);
                    p[r] = phi[0][r] * pr + phi[1][r] * vr + gamma[0][r] * fr;
                    v[r] = phi[2][r] * pr + phi[3][r] * vr + gamma[1][r] * fr;
                }
            }
            Kernel::Rk4 {
                omega2,
                two_zeta_omega,
                half_h,
                h,
                h_sixth,
                substeps,
            } => {
                let two = T::from_f64(2.0);
                for _ in 0..*substeps {
                    for r in 0..NM {
                        let (w2, c, fr) = (omega2[r], two_zeta_omega[r], f[r]);
                        let acc = |p: T, v: T| fr - w2 * p - c * v;
                        let (p0, v0) = (p[r], v[r]);
                        let (k1p, k1v) = (v0, acc(p0, v0));
                        let (p1, v1) = (p0 + *half_h * k1p, v0 + *half_h * k1v);
                        let (k2p, k2v) = (v1, acc(p1, v1));
                        let (p2, v2) = (p0 + *half_h * k2p, v0 + *half_h * k2v);
                        let (k3p, k3v) = (v2, acc(p2, v2));
                        let (p3, v3) = (p0 + *h * k3p, v0 + *h * k3v);
                        let (k4p, k4v) = (v3, acc(p3, v3));
                        p[r] = p0 + *h_sixth * (k1p + two * (k2p + k3p) + k4p);
                        v[r] = v0 + *h_sixth * (k1v + two * (k2v + k3v) + k4v);
                    }
                }
            }
        }
    }

    /// One sample of the rig: applies `u` over the sample, then reads the
    /// sensors at its end with `u` still in effect (the controller's next
    /// measurement): x <- x(dt); y = C x + D u.
    #[inline]
    pub fn step(&mut self, u: &[T; NU], y: &mut [T; NY]) {
        self.advance(u);
        self.output(u, y);
    }

    /// The modal displacements eta (sqrt(kg) m).
    pub fn displacement(&self) -> &[T; NM] {
        &self.eta
    }

    /// The modal velocities eta' (sqrt(kg) m/s).
    pub fn velocity(&self) -> &[T; NM] {
        &self.eta_dot
    }

    /// Sets the state (e.g. an initial deflection).
    pub fn set_state(&mut self, eta: [T; NM], eta_dot: [T; NM]) {
        self.eta = eta;
        self.eta_dot = eta_dot;
    }

    /// Back to rest (zero state).
    pub fn reset(&mut self) {
        self.set_state([T::ZERO; NM], [T::ZERO; NM]);
    }
}
