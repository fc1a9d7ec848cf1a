//! What the runtime-kernel bench and the jitter report share: the dense
//! test controller, the C reference of its step (FFI) and the HIL plant of
//! a beam at the bench sizes.

use core::num::NonZeroU32;
use modal_core::model::Dof;
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::runtime::{CurrentConfig, Float, Guard, ModalBlockConfig, ModalController, PlantStep};
use modal_core::sim::{hil_plant, HilMethod, SimError};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

/// The sample time of the HIL plant (s): 10 kHz.
pub const DT_S: f64 = 1e-4;

/// The test controller's matrices, row-major as the C reference reads them.
pub struct Matrices<T: Float, const NX: usize, const NY: usize, const NU: usize> {
    ad: [[T; NX]; NX],
    bd: [[T; NU]; NX],
    ld: [[T; NY]; NX],
    cd: [[T; NX]; NY],
    dd: [[T; NU]; NY],
    k: [[T; NX]; NU],
    u_min: [T; NU],
    u_max: [T; NU],
}

/// A stable, dense controller with deterministic entries.
pub fn matrices<T: Float, const NX: usize, const NY: usize, const NU: usize>() -> Matrices<T, NX, NY, NU> {
    let mut rng = crate::rng::XorShift64(0x9e3779b97f4a7c15);
    let mut r = move || rng.centred();
    let ad = core::array::from_fn(|i| {
        core::array::from_fn(|j| T::from_f64(if i == j { 0.9 } else { 0.1 * r() / NX as f64 }))
    });
    let bd = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(1e-3 * r())));
    // Scaled by 1/NX so that the loop (Ad - Bd K - Ld Cd) stays stable at every size: the
    // state stays finite and normal (no NaN or subnormal timing).
    let ld = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(0.1 * r() / NX as f64)));
    let cd = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(r())));
    let dd = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(0.0)));
    let k = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(r())));
    Matrices {
        ad,
        bd,
        ld,
        cd,
        dd,
        k,
        u_min: [T::from_f64(-10.0); NU],
        u_max: [T::from_f64(10.0); NU],
    }
}

/// The runtime's dense controller on [`matrices`].
pub fn controller<T: Float, const NX: usize, const NY: usize, const NU: usize>() -> ModalController<T, NX, NY, NU> {
    let m = matrices::<T, NX, NY, NU>();
    ModalController::new(m.ad, m.bd, m.ld, m.cd, m.dd, m.k).with_limits(m.u_min, m.u_max)
}

/// The current-estimator form on [`matrices`], with deterministic G (NU, NY)
/// and H (NU, NX) (timing only: any finite numbers run the same arithmetic).
pub fn current<T: Float, const NX: usize, const NY: usize, const NU: usize>() -> CurrentConfig<T, NX, NY, NU> {
    let m = matrices::<T, NX, NY, NU>();
    let mut rng = crate::rng::XorShift64(0x2545f4914f6cdd1d);
    let mut r = move || rng.centred();
    let g = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(r())));
    let h = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(r() / NX as f64)));
    CurrentConfig::new(m.ad, m.bd, m.ld, m.cd, m.dd, m.k, g, h).with_guard(Guard::new().with_limits(m.u_min, m.u_max))
}

/// The modal-structured form with `NM` stable 2x2 blocks (a rotation
/// scaled by 0.9 per mode) and the thin matrices of [`matrices`]' entries.
pub fn modal_blocks<T: Float, const NM: usize, const NY: usize, const NU: usize>() -> ModalBlockConfig<T, NM, NY, NU> {
    let mut rng = crate::rng::XorShift64(0x9e3779b97f4a7c15);
    let mut r = move || rng.centred();
    let blocks = core::array::from_fn(|i| {
        let (s, c) = (0.9 * (0.01 * (i + 1) as f64).sin(), 0.9 * (0.01 * (i + 1) as f64).cos());
        [T::from_f64(c), T::from_f64(s), T::from_f64(-s), T::from_f64(c)]
    });
    let nx = (2 * NM) as f64;
    let bd = core::array::from_fn(|_| core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(1e-3 * r()))));
    let ld = core::array::from_fn(|_| core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(0.1 * r() / nx))));
    let cd = core::array::from_fn(|_| core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(r()))));
    let dd = [[T::ZERO; NU]; NY];
    let k = core::array::from_fn(|_| core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(r()))));
    ModalBlockConfig::new(blocks, bd, ld, cd, dd, k)
        .with_guard(Guard::new().with_limits([T::from_f64(-10.0); NU], [T::from_f64(10.0); NU]))
}

/// The C reference step: (ad, bd, ld, cd, dd, k, u_min, u_max, x, y, u),
/// row-major matrices of the controller's sizes.
pub type CStep<T> = unsafe extern "C" fn(
    *const T,
    *const T,
    *const T,
    *const T,
    *const T,
    *const T,
    *const T,
    *const T,
    *mut T,
    *const T,
    *mut T,
);

/// The C functions `benches/build.rs` compiled from `benches/c/dense_step.c`:
/// `dense_step_{f64,f32}_{NX}_{NY}_{NU}_{o3,fast}`.
pub mod c {
    macro_rules! declare {
        ($($t:ty => $($name:ident),+;)+) => {
            extern "C" {
                $($(
                    #[doc = concat!("The C step `", stringify!($name), "`.")]
                    pub fn $name(
                        ad: *const $t, bd: *const $t, ld: *const $t, cd: *const $t, dd: *const $t,
                        k: *const $t, u_min: *const $t, u_max: *const $t, x: *mut $t, y: *const $t, u: *mut $t,
                    );
                )+)+
            }
        };
    }
    declare! {
        f64 => dense_step_f64_2_1_1_o3, dense_step_f64_2_1_1_fast, dense_step_f64_4_2_2_o3, dense_step_f64_4_2_2_fast,
            dense_step_f64_20_4_4_o3, dense_step_f64_20_4_4_fast, dense_step_f64_100_10_10_o3,
            dense_step_f64_100_10_10_fast;
        f32 => dense_step_f32_2_1_1_o3, dense_step_f32_2_1_1_fast, dense_step_f32_4_2_2_o3, dense_step_f32_4_2_2_fast,
            dense_step_f32_20_4_4_o3, dense_step_f32_20_4_4_fast, dense_step_f32_100_10_10_o3,
            dense_step_f32_100_10_10_fast;
    }
}

/// A C reference step bound to the test controller's matrices and its own state.
pub struct CReference<T: Float, const NX: usize, const NY: usize, const NU: usize> {
    m: Matrices<T, NX, NY, NU>,
    x: [T; NX],
    f: CStep<T>,
}

/// The C step `f` (compiled for these sizes) on [`matrices`], from x = 0.
pub fn c_reference<T: Float, const NX: usize, const NY: usize, const NU: usize>(
    f: CStep<T>,
) -> CReference<T, NX, NY, NU> {
    CReference {
        m: matrices(),
        x: [T::ZERO; NX],
        f,
    }
}

impl<T: Float, const NX: usize, const NY: usize, const NU: usize> CReference<T, NX, NY, NU> {
    /// One C step: reads `y`, writes `u`.
    #[inline]
    pub fn step(&mut self, y: &[T; NY], u: &mut [T; NU]) {
        let m = &self.m;
        // SAFETY: `f` was compiled for (NX, NY, NU) and reads/writes exactly
        // these row-major arrays; `x` and `u` are exclusive, the rest shared.
        unsafe {
            (self.f)(
                m.ad.as_ptr().cast(),
                m.bd.as_ptr().cast(),
                m.ld.as_ptr().cast(),
                m.cd.as_ptr().cast(),
                m.dd.as_ptr().cast(),
                m.k.as_ptr().cast(),
                m.u_min.as_ptr(),
                m.u_max.as_ptr(),
                self.x.as_mut_ptr(),
                y.as_ptr(),
                u.as_mut_ptr(),
            )
        }
    }
}

/// A simply supported beam of `NM` modes (2 % damping, 101 nodes) with `NU`
/// actuators and `NY` sensors (displacement, velocity, acceleration in
/// turn) at spread nodes.
pub fn beam_plant<const NM: usize, const NU: usize, const NY: usize>() -> ModalPlant {
    let opts = AnalyticBeamOptions {
        n_modes: NM,
        n_nodes: 101,
        damping: 0.02,
        ..AnalyticBeamOptions::default()
    };
    let beam = simply_supported_beam(&Beam::THESIS, &opts).expect("beam");
    let node = |k: usize, n: usize, off: u64| 2 + off + (k as u64 * 97) / n as u64;
    let act: Vec<_> = (0..NU)
        .map(|k| LoadPattern::point(format!("a{k}"), node(k, NU, 0), Dof::Y))
        .collect();
    let quantities = [Quantity::Displacement, Quantity::Velocity, Quantity::Acceleration];
    let sens: Vec<_> = (0..NY)
        .map(|k| Sensor::point(format!("s{k}"), node(k, NY, 1), Dof::Y, quantities[k % 3]))
        .collect();
    let spec = PlantSpec {
        modes: None,
        actuators: &act,
        disturbances: &[],
        sensors: &sens,
    };
    ModalPlant::new(&beam, &spec).expect("plant")
}

/// The HIL plant step of [`beam_plant`] at [`DT_S`], and its RK4 substeps:
/// with RK4, as many as its step limit on the fastest mode asks for
/// (the `substeps` of `method` when they are enough).
pub fn hil_plant_of<T: Float, const NM: usize, const NU: usize, const NY: usize>(
    method: HilMethod,
) -> (PlantStep<T, NM, NU, NY>, u32) {
    let plant = beam_plant::<NM, NU, NY>();
    match hil_plant(&plant, DT_S, method) {
        Ok(p) => (
            p,
            if let HilMethod::Rk4 { substeps } = method {
                substeps.get()
            } else {
                0
            },
        ),
        Err(SimError::StepTooLarge(limit)) => {
            let substeps = NonZeroU32::new((DT_S / limit.max_dt_s).ceil() as u32).expect("substeps");
            (
                hil_plant(&plant, DT_S, HilMethod::Rk4 { substeps }).expect("RK4 plant"),
                substeps.get(),
            )
        }
        Err(e) => panic!("HIL plant: {e}"),
    }
}
