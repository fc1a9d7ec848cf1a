//! The hardware-in-the-loop plant step (`sim::hil_plant`) against
//! independent references: the exact discretisation of the dense modal
//! state space by the matrix exponential (`sim::zoh`), and the RK4 step of a
//! linear system in closed form (its Taylor polynomials in h A).

mod common;

use common::rng::XorShift64;
use core::num::NonZeroU32;
use faer::Mat;
use modal_core::error::{ArgumentError, Classify, ErrorKind};
use modal_core::model::Dof;
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::runtime::PlantStep;
use modal_core::sim::{hil_plant, zoh, HilMethod, SimError};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

/// A beam of `n_modes` modes (101 nodes, `damping` on every mode) with
/// `n_act` actuators and `n_dist` disturbances at spread nodes and
/// `n_sens` sensors cycling displacement, velocity, acceleration.
fn beam_plant(n_modes: usize, damping: f64, n_act: usize, n_dist: usize, n_sens: usize) -> ModalPlant {
    let opts = AnalyticBeamOptions {
        n_modes,
        n_nodes: 101,
        damping,
        ..AnalyticBeamOptions::default()
    };
    let beam = simply_supported_beam(&Beam::THESIS, &opts).unwrap();
    let node = |k: usize, n: usize, off: u64| 2 + off + (k as u64 * 97) / n as u64;
    let act: Vec<_> = (0..n_act)
        .map(|k| LoadPattern::point(format!("a{k}"), node(k, n_act, 0), Dof::Y))
        .collect();
    let dist: Vec<_> = (0..n_dist)
        .map(|k| LoadPattern::point(format!("w{k}"), node(k, n_dist, 1), Dof::Y))
        .collect();
    let quantities = [Quantity::Displacement, Quantity::Velocity, Quantity::Acceleration];
    let sens: Vec<_> = (0..n_sens)
        .map(|k| Sensor::point(format!("s{k}"), node(k, n_sens, 2), Dof::Y, quantities[k % 3]))
        .collect();
    ModalPlant::new(
        &beam,
        &PlantSpec {
            modes: None,
            actuators: &act,
            disturbances: &dist,
            sensors: &sens,
        },
    )
    .unwrap()
}

/// The dense input matrix [B, B_w] and feedthrough [D, D_w].
fn dense_inputs(plant: &ModalPlant) -> (Mat<f64>, Mat<f64>) {
    let (b, bw, d, dw) = (plant.b(), plant.b_w(), plant.d(), plant.d_w());
    let na = b.ncols();
    let cat = |x: &Mat<f64>, y: &Mat<f64>| {
        Mat::from_fn(x.nrows(), na + y.ncols(), |i, j| {
            if j < na {
                x[(i, j)]
            } else {
                y[(i, j - na)]
            }
        })
    };
    (cat(&b, &bw), cat(&d, &dw))
}

/// Runs `rig` and the dense discrete system (ad, bd) side by side for
/// `n` samples of random inputs; returns max |y - y_ref| / max |y_ref| and
/// max |x - x_ref| / max |x_ref|. With `one_step`, the rig restarts from
/// the reference state every sample: the error of one step, without the
/// round-off both accumulate differently over the run.
fn compare<const NM: usize, const NU: usize, const NY: usize>(
    rig: &mut PlantStep<f64, NM, NU, NY>,
    plant: &ModalPlant,
    (ad, bd): (&Mat<f64>, &Mat<f64>),
    n: usize,
    one_step: bool,
) -> (f64, f64) {
    let (c, (_, d)) = (plant.c(), dense_inputs(plant));
    let mut rng = XorShift64(0x2545f4914f6cdd1d);
    let mut x = vec![0.0; 2 * NM];
    let (mut y, mut u) = ([0.0; NY], [0.0; NU]);
    let (mut ey, mut ymax, mut ex, mut xmax) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..n {
        u.iter_mut().for_each(|v| *v = rng.centred());
        if one_step {
            rig.set_state(core::array::from_fn(|r| x[r]), core::array::from_fn(|r| x[NM + r]));
        }
        rig.step(&u, &mut y);
        x = (0..2 * NM)
            .map(|i| {
                (0..2 * NM).map(|j| ad[(i, j)] * x[j]).sum::<f64>() + (0..NU).map(|j| bd[(i, j)] * u[j]).sum::<f64>()
            })
            .collect();
        for i in 0..NY {
            let r = (0..2 * NM).map(|j| c[(i, j)] * x[j]).sum::<f64>() + (0..NU).map(|j| d[(i, j)] * u[j]).sum::<f64>();
            ey = ey.max((y[i] - r).abs());
            ymax = ymax.max(r.abs());
        }
        for r in 0..NM {
            ex = ex
                .max((rig.displacement()[r] - x[r]).abs())
                .max((rig.velocity()[r] - x[NM + r]).abs());
            xmax = xmax.max(x[r].abs()).max(x[NM + r].abs());
        }
    }
    (ey / ymax, ex / xmax)
}

/// `sim::zoh` of the plant in the coordinates [omega eta; eta'], mapped
/// back: there A dt has entries of size omega dt (at most 41 below), where
/// the plain A dt spans 1e-4 to 1.7e7 and the squarings of the exponential
/// lose 1e-6 of the result. The same exact map, well conditioned.
fn scaled_zoh(plant: &ModalPlant, b: &Mat<f64>, dt: f64) -> (Mat<f64>, Mat<f64>) {
    let m = plant.n_modes();
    let s = |i: usize| if i < m { plant.omega()[i] } else { 1.0 };
    let a = plant.a();
    let a_s = Mat::from_fn(2 * m, 2 * m, |i, j| s(i) * a[(i, j)] / s(j));
    let b_s = Mat::from_fn(2 * m, b.ncols(), |i, j| s(i) * b[(i, j)]);
    let (ad, bd) = zoh(a_s.as_ref(), b_s.as_ref(), dt).unwrap();
    (
        Mat::from_fn(2 * m, 2 * m, |i, j| ad[(i, j)] * s(j) / s(i)),
        Mat::from_fn(2 * m, b.ncols(), |i, j| bd[(i, j)] / s(i)),
    )
}

#[test]
fn zoh_plant_step_matches_the_exact_discretisation() {
    // (50 modes, 8 actuators + 2 disturbances, 10 sensors of all three kinds) at 10 kHz:
    // the fastest mode has omega dt = 41, where only an exact hold is usable.
    let plant = beam_plant(50, 0.02, 8, 2, 10);
    let (b, d) = dense_inputs(&plant);
    assert!(d
        .col_iter()
        .flat_map(|c| c.iter().copied().collect::<Vec<_>>())
        .any(|v| v.abs() > 1e-3));
    let dt = 1e-4;
    let (ad, bd) = scaled_zoh(&plant, &b, dt);
    let mut rig = hil_plant::<f64, 50, 10, 10>(&plant, dt, HilMethod::Zoh).unwrap();
    let (ey, ex) = compare(&mut rig, &plant, (&ad, &bd), 3000, true);
    // One step: measured 1.5e-15 (outputs) and 6.0e-16 (states) of the peak.
    assert!(ey < 1e-12 && ex < 1e-12, "one step: outputs {ey:.2e}, states {ex:.2e}");
    // 3000 steps (0.3 s): measured 2.3e-14 and 6.8e-13 of the
    // peak, the round-off of two exact maps drifting apart on the slow, light modes.
    rig.reset();
    let (ey, ex) = compare(&mut rig, &plant, (&ad, &bd), 3000, false);
    assert!(
        ey < 1e-12 && ex < 1e-11,
        "3000 steps: outputs {ey:.2e}, states {ex:.2e}"
    );
    // A first reading before any force, and reset.
    let mut y0 = [1.0; 10];
    rig.reset();
    rig.output(&[0.0; 10], &mut y0);
    assert_eq!(y0, [0.0; 10]);
}

/// The RK4 step of x' = A x + B u with u held, over one step h:
/// x <- P x + Q u, P = sum_(k<=4) (hA)^k / k!, Q = h sum_(k<=3) (hA)^k / (k+1)! B.
fn rk4_map(a: &Mat<f64>, b: &Mat<f64>, h: f64) -> (Mat<f64>, Mat<f64>) {
    let n = a.nrows();
    let ha = a * faer::Scale(h);
    let mut term = Mat::<f64>::identity(n, n);
    let (mut p, mut q) = (Mat::<f64>::identity(n, n), Mat::<f64>::identity(n, n));
    for k in 1..=4 {
        term = &ha * &term * faer::Scale(1.0 / k as f64);
        p += &term;
        if k < 4 {
            q += &term * faer::Scale(1.0 / (k + 1) as f64);
        }
    }
    (p, &q * b * faer::Scale(h))
}

fn mat_pow(m: &Mat<f64>, k: usize) -> Mat<f64> {
    (0..k).fold(Mat::identity(m.nrows(), m.ncols()), |acc, _| &acc * m)
}

#[test]
fn rk4_plant_step_matches_the_closed_form_rk4_map_and_converges_at_order_4() {
    // The thesis beam's 6 modes (fastest 5.2e3 rad/s), 1 actuator + 1 disturbance, 3 sensors.
    let plant = beam_plant(6, 0.01, 1, 1, 3);
    let (b, _) = dense_inputs(&plant);
    let dt = 1e-4;
    let (ad, bd) = scaled_zoh(&plant, &b, dt);
    let mut errors = Vec::new();
    for substeps in [2u32, 4] {
        let h = dt / substeps as f64;
        let (p, q) = rk4_map(&plant.a(), &b, h);
        // substeps RK4 steps per sample: P^s and (P^(s-1) + .. + I) Q.
        let ps = mat_pow(&p, substeps as usize);
        let qs = (0..substeps as usize).fold(Mat::zeros(12, 2), |acc, k| acc + mat_pow(&p, k) * &q);
        let method = HilMethod::Rk4 {
            substeps: NonZeroU32::new(substeps).unwrap(),
        };
        let mut rig = hil_plant::<f64, 6, 2, 3>(&plant, dt, method).unwrap();
        let (ey, ex) = compare(&mut rig, &plant, (&ps, &qs), 2000, false);
        // Measured 1.0e-14 / 6.8e-14 (2 substeps) and 2.0e-14 / 1.1e-13 (4) of the peak.
        assert!(
            ey < 1e-12 && ex < 1e-12,
            "RK4 x{substeps}: outputs {ey:.2e}, states {ex:.2e}"
        );
        let mut rig = hil_plant::<f64, 6, 2, 3>(&plant, dt, method).unwrap();
        errors.push(compare(&mut rig, &plant, (&ad, &bd), 2000, false).1);
    }
    // Halving h divides RK4's error by 2^4 = 16: measured 15.9.
    let ratio = errors[0] / errors[1];
    assert!((12.0..20.0).contains(&ratio), "error ratio {ratio} ({errors:?})");
}

#[test]
fn rk4_step_past_the_fastest_mode_is_refused_naming_the_largest_stable_step() {
    // Undamped: RK4's stability interval on the imaginary axis is |h omega| <= 2 sqrt(2).
    let plant = beam_plant(6, 0.0, 1, 0, 1);
    let w_max = plant.omega()[5];
    let edge = 2.0 * 2f64.sqrt() / w_max;
    let rk4 = |s| HilMethod::Rk4 {
        substeps: NonZeroU32::new(s).unwrap(),
    };
    let err = hil_plant::<f64, 6, 1, 1>(&plant, 1.001 * edge, rk4(1)).unwrap_err();
    let SimError::StepTooLarge(limit) = &err else {
        panic!("{err}")
    };
    assert_eq!(err.kind(), ErrorKind::Input);
    assert!((limit.pole_im - w_max).abs() < 1e-9 * w_max && limit.pole_re == 0.0);
    assert!(
        (limit.max_dt_s - edge).abs() < 1e-6 * edge,
        "{} vs {edge}",
        limit.max_dt_s
    );
    assert!(err.to_string().contains("method Zoh"), "{err}");
    assert!(hil_plant::<f64, 6, 1, 1>(&plant, 0.999 * edge, rk4(1)).is_ok());
    // Substeps bring the step back under the limit; the exact hold has none.
    assert!(hil_plant::<f64, 6, 1, 1>(&plant, 1.9 * edge, rk4(2)).is_ok());
    assert!(hil_plant::<f64, 6, 1, 1>(&plant, 100.0 * edge, HilMethod::Zoh).is_ok());
    // Damped: the decaying poles' limit (Method::check_step's rule).
    let damped = beam_plant(6, 0.05, 1, 0, 1);
    let err = hil_plant::<f64, 6, 1, 1>(&damped, 1.05 * edge, rk4(1)).unwrap_err();
    assert!(matches!(err, SimError::StepTooLarge(ref l) if l.pole_re < 0.0), "{err}");
}

#[test]
fn bad_sample_time_and_sizes_are_refused_by_name() {
    let plant = beam_plant(6, 0.01, 1, 1, 3);
    for dt in [0.0, -1e-4, f64::NAN, f64::INFINITY] {
        let err = hil_plant::<f64, 6, 2, 3>(&plant, dt, HilMethod::Zoh).unwrap_err();
        assert!(matches!(&err, SimError::Argument(a) if a.arg() == "dt_s"), "{err}");
    }
    let err = hil_plant::<f64, 6, 1, 3>(&plant, 1e-4, HilMethod::Zoh).unwrap_err();
    let SimError::Argument(ArgumentError::Shape { arg, expected, found }) = &err else {
        panic!("{err}")
    };
    assert_eq!((arg.as_ref(), found.as_str()), ("plant", "(6, 2, 3)"));
    assert!(expected.contains("(6, 1, 3)"), "{expected}");
}

#[test]
fn f32_plant_step_follows_f64() {
    let plant = beam_plant(6, 0.01, 1, 1, 3);
    let mut r64 = hil_plant::<f64, 6, 2, 3>(&plant, 1e-4, HilMethod::Zoh).unwrap();
    let mut r32 = hil_plant::<f32, 6, 2, 3>(&plant, 1e-4, HilMethod::Zoh).unwrap();
    let (mut y64, mut y32, mut err, mut peak) = ([0.0; 3], [0.0f32; 3], 0.0f64, 0.0f64);
    for k in 0..2000 {
        let u = [(k as f64 * 0.01).sin(), 0.5];
        r64.step(&u, &mut y64);
        r32.step(&u.map(|v| v as f32), &mut y32);
        for i in 0..3 {
            err = err.max((y32[i] as f64 - y64[i]).abs());
            peak = peak.max(y64[i].abs());
        }
    }
    // Measured 3.4e-6 of the peak (f32 rounding over 2000 lightly damped steps).
    assert!(err < 3e-5 * peak, "{:.2e}", err / peak);
}
