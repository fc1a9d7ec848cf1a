//! Feature `nalgebra`: the controller and the plant step built from
//! `SMatrix` and stepped on `SVector` give the same bits as the array API.
#![cfg(feature = "nalgebra")]

use core::num::NonZeroU32;
use modal_runtime::{ControllerStep, Float, ModalController, ModeUpdate, PlantStep};
use nalgebra::{SMatrix, SVector};

/// Deterministic entries in [-0.5, 0.5) (xorshift64).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
    fn matrix<T: Float + nalgebra::Scalar, const R: usize, const C: usize>(&mut self, scale: f64) -> SMatrix<T, R, C> {
        SMatrix::from_fn(|_, _| T::from_f64(scale * self.next()))
    }
}

fn rows<T: Float + nalgebra::Scalar, const R: usize, const C: usize>(m: &SMatrix<T, R, C>) -> [[T; C]; R] {
    core::array::from_fn(|i| core::array::from_fn(|j| m[(i, j)]))
}

fn controller_bits<T: Float + nalgebra::Scalar>(bits: impl Fn(T) -> u64) {
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let ad = SMatrix::<T, 6, 6>::from_fn(|i, j| T::from_f64(if i == j { 0.9 } else { 0.0 }));
    let (bd, ld) = (rng.matrix::<T, 6, 2>(1e-2), rng.matrix::<T, 6, 3>(0.1));
    let (cd, dd, k) = (
        rng.matrix::<T, 3, 6>(1.0),
        rng.matrix::<T, 3, 2>(0.1),
        rng.matrix::<T, 2, 6>(1.0),
    );
    let mut from_na = ModalController::from_nalgebra(&ad, &bd, &ld, &cd, &dd, &k).unwrap();
    let mut from_arrays =
        ModalController::try_new(rows(&ad), rows(&bd), rows(&ld), rows(&cd), rows(&dd), rows(&k)).unwrap();
    let (lo, hi) = ([T::from_f64(-0.02); 2], [T::from_f64(0.02); 2]);
    from_na = from_na.with_limits(lo, hi);
    from_arrays = from_arrays.with_limits(lo, hi);
    let mut u = [T::ZERO; 2];
    let mut saturated = false;
    for _ in 0..500 {
        let y: SVector<T, 3> = rng.matrix(2.0);
        let u_na = from_na.step_vector(&y);
        from_arrays.step_arrays(&[y[0], y[1], y[2]], &mut u);
        assert_eq!(u_na.iter().map(|&v| bits(v)).collect::<Vec<_>>(), u.map(&bits).to_vec());
        saturated |= u.iter().any(|&v| v == hi[0] || v == lo[0]);
    }
    assert!(saturated, "the limits were never reached: the test would not see them");
    let estimate =
        |c: &ModalController<T, 6, 3, 2>| ControllerStep::estimate(c).iter().map(|&v| bits(v)).collect::<Vec<_>>();
    assert_eq!(estimate(&from_na), estimate(&from_arrays));
}

#[test]
fn controller_from_nalgebra_steps_bit_identical_to_arrays() {
    controller_bits::<f64>(f64::to_bits);
    controller_bits::<f32>(|v: f32| v.to_bits() as u64);
}

fn plant_bits<T: Float + nalgebra::Scalar>(update: ModeUpdate<T, 4>, bits: impl Fn(T) -> u64) {
    let mut rng = Rng(0x2545f4914f6cdd1d);
    let input = rng.matrix::<T, 4, 2>(1.0);
    let (c_eta, c_vel, d) = (
        rng.matrix::<T, 3, 4>(1.0),
        rng.matrix::<T, 3, 4>(1.0),
        rng.matrix::<T, 3, 2>(1.0),
    );
    let mut from_na = PlantStep::from_nalgebra(update.clone(), &input, &c_eta, &c_vel, &d).unwrap();
    let mut from_arrays = PlantStep::new(update, rows(&input), rows(&c_eta), rows(&c_vel), rows(&d)).unwrap();
    let mut y = [T::ZERO; 3];
    for _ in 0..500 {
        let u: SVector<T, 2> = rng.matrix(1.0);
        let y_na = from_na.step_vector(&u);
        from_arrays.step(&[u[0], u[1]], &mut y);
        assert_eq!(y_na.iter().map(|&v| bits(v)).collect::<Vec<_>>(), y.map(&bits).to_vec());
    }
    assert!(y.iter().any(|&v| v != T::ZERO));
}

/// Four lightly damped modes at 10 kHz (omega = 100 .. 400 rad/s).
const OMEGA: [f64; 4] = [100.0, 200.0, 300.0, 400.0];
const DT_S: f64 = 1e-4;

/// The undamped hold of each mode in closed form (enough for a bitwise comparison).
fn zoh<T: Float>() -> ModeUpdate<T, 4> {
    let t = T::from_f64;
    ModeUpdate::Zoh {
        phi: OMEGA.map(|w| {
            let (s, c) = (w * DT_S).sin_cos();
            [c, s / w, -w * s, c].map(t)
        }),
        gamma: OMEGA.map(|w| [(1.0 - (w * DT_S).cos()) / (w * w), (w * DT_S).sin() / w].map(t)),
    }
}

fn rk4<T: Float>() -> ModeUpdate<T, 4> {
    ModeUpdate::Rk4 {
        omega2: OMEGA.map(|w| T::from_f64(w * w)),
        two_zeta_omega: OMEGA.map(|w| T::from_f64(0.02 * w)),
        h_s: T::from_f64(DT_S / 2.0),
        substeps: NonZeroU32::new(2).unwrap(),
    }
}

#[test]
fn plant_from_nalgebra_steps_bit_identical_to_arrays() {
    plant_bits::<f64>(zoh(), f64::to_bits);
    plant_bits::<f64>(rk4(), f64::to_bits);
    plant_bits::<f32>(zoh(), |v: f32| v.to_bits() as u64);
    plant_bits::<f32>(rk4(), |v: f32| v.to_bits() as u64);
}
