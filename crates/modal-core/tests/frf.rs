//! Exact FRFs against independent oracles, and the chirp-FFT estimate of the
//! thesis (ch. 5, appendix A) against the exact FRF.

use faer::linalg::solvers::Solve;
use faer::{c64, Mat, MatRef};
use modal_core::analysis::closed_loop::{closed_loop, ClosedLoop};
use modal_core::analysis::frf::{
    closed_loop_frf, closed_loop_resolvent, linspace, logspace, magnitude_db, plant_frf, unwrap_deg, ClosedLoopOutput,
    FrfError, LoopFrf, PlantInput, ResolventMethod, StateSpaceFrf,
};
use modal_core::analysis::spectral::{amplitude_spectrum, h1_estimate, WelchOptions, Window};
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
use modal_core::design::observer::luenberger;
use modal_core::design::place::PlaceOptions;
use modal_core::model::{Dof, ModalData, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
use std::f64::consts::{FRAC_1_SQRT_2, PI};

fn beam() -> ModalModel {
    simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap()
}

/// Thesis 5.2.2.1: disturbance node 6, displacement sensor node 10, actuator node 11.
fn plant_5221(model: &ModalModel) -> ModalPlant {
    ModalPlant::new(
        model,
        &PlantSpec {
            modes: None,
            actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
            disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
            sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
        },
    )
    .unwrap()
}

/// IMSC pole placement (zeta 1/sqrt 2) of mode 1 with a Luenberger observer
/// on all 6 modes at 5x: stable (tests/design.rs).
fn closed_loop_5221(plant: &ModalPlant) -> ClosedLoop {
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let design =
        ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(FRAC_1_SQRT_2)], Allocation::RequireExact).unwrap();
    let modes = [1, 2, 3, 4, 5, 6];
    let obs = luenberger(plant, 5.0, &PlaceOptions::default()).unwrap();
    let mut k = Mat::zeros(1, 12);
    k[(0, 0)] = design.k[(0, 0)];
    k[(0, 6)] = design.k[(0, 1)];
    closed_loop(plant, &modes, &k, Some(&obs.l)).unwrap()
}

/// C (jwI - A)^-1 B + D by a dense complex LU per frequency.
fn dense_resolvent(a: MatRef<f64>, b: MatRef<f64>, c: MatRef<f64>, d: MatRef<f64>, f_hz: f64) -> Mat<c64> {
    let n = a.nrows();
    let w = 2.0 * PI * f_hz;
    let m = Mat::<c64>::from_fn(n, n, |i, j| c64::new(-a[(i, j)], if i == j { w } else { 0.0 }));
    let rhs = Mat::<c64>::from_fn(n, b.ncols(), |i, j| c64::new(b[(i, j)], 0.0));
    let x = m.partial_piv_lu().solve(&rhs);
    Mat::from_fn(c.nrows(), b.ncols(), |i, j| {
        (0..n).map(|l| x[(l, j)] * c[(i, l)]).sum::<c64>() + d[(i, j)]
    })
}

fn rel(a: c64, b: c64) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn open_loop_modal_sum_equals_the_dense_resolvent() {
    let model = beam();
    let sensors = [
        Sensor::point("d10", 10, Dof::Y, Quantity::Displacement),
        Sensor::point("v7", 7, Dof::Y, Quantity::Velocity),
        Sensor::point("a14", 14, Dof::Y, Quantity::Acceleration),
    ];
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: None,
            actuators: &[
                LoadPattern::point("a11", 11, Dof::Y),
                LoadPattern::point("a14", 14, Dof::Y),
            ],
            disturbances: &[LoadPattern::point("w6", 6, Dof::Y)],
            sensors: &sensors,
        },
    )
    .unwrap();
    let ss = plant.matrices();
    let freqs = logspace(0.5, 2000.0, 97);
    let mut worst: f64 = 0.0;
    for (input, b, d) in [
        (PlantInput::Control, &ss.b, &ss.d),
        (PlantInput::Disturbance, &ss.b_w, &ss.d_w),
    ] {
        let frf = plant_frf(&plant, input, &freqs).unwrap();
        assert_eq!((frf.n_outputs(), frf.n_inputs()), (3, b.ncols()));
        for (k, &f) in freqs.iter().enumerate() {
            let dense = dense_resolvent(ss.a.as_ref(), b.as_ref(), ss.c.as_ref(), d.as_ref(), f);
            let ours = frf.at(k);
            for i in 0..3 {
                for j in 0..b.ncols() {
                    if dense[(i, j)].norm() > 0.0 {
                        worst = worst.max(rel(ours[(i, j)], dense[(i, j)]));
                    }
                }
            }
        }
    }
    assert!(worst < 1e-10, "worst relative difference {worst:e}");
}

#[test]
fn open_loop_matches_the_sdof_closed_form() {
    // One mode, 40 Hz, 3 % damping, unit shape at the only node.
    let (fn_hz, zeta) = (40.0, 0.03);
    let model = ModalModel::new(ModalData {
        frequencies_hz: vec![fn_hz],
        damping: vec![zeta],
        node_ids: vec![1],
        dofs: vec![Dof::Y],
        shapes: vec![0.8],
        coordinates: None,
        mode_numbers: None,
    })
    .unwrap();
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: None,
            actuators: &[LoadPattern::point("f", 1, Dof::Y)],
            disturbances: &[],
            sensors: &[Sensor::point("x", 1, Dof::Y, Quantity::Displacement)],
        },
    )
    .unwrap();
    let freqs = linspace(0.0, 200.0, 401);
    let frf = plant_frf(&plant, PlantInput::Control, &freqs).unwrap();
    let mag = frf.magnitude_db(0, 0);
    let phase = frf.phase_deg(0, 0, true);
    let wn = 2.0 * PI * fn_hz;
    for (k, &f) in freqs.iter().enumerate() {
        let w = 2.0 * PI * f;
        // |H| = phi^2 / sqrt((wn^2 - w^2)^2 + (2 zeta wn w)^2), phase -atan2(2 zeta wn w, wn^2 - w^2).
        let amp = 0.64 / ((wn * wn - w * w).powi(2) + (2.0 * zeta * wn * w).powi(2)).sqrt();
        let ph = -(2.0 * zeta * wn * w).atan2(wn * wn - w * w).to_degrees();
        assert!(
            (mag[k] - 20.0 * amp.log10()).abs() < 1e-10,
            "{f} Hz: {} vs {amp}",
            mag[k]
        );
        assert!((phase[k] - ph).abs() < 1e-9, "{f} Hz: {} vs {ph}", phase[k]);
    }
    // Resonance: |H| = phi^2 / (2 zeta wn^2), phase -90.
    let k = 80;
    assert_eq!(freqs[k], 40.0);
    assert!((frf.response(0, 0)[k].norm() - 0.64 / (2.0 * zeta * wn * wn)).abs() < 1e-15);
    assert!((phase[k] + 90.0).abs() < 1e-9);
}

#[test]
fn unwrap_removes_jumps() {
    let mut p = vec![170.0, -175.0, -160.0, 175.0];
    unwrap_deg(&mut p);
    assert_eq!(p, vec![170.0, 185.0, 200.0, 175.0]);
}

/// Pole-residue sum over every eigenvalue of the unbalanced A, no pairing:
/// an oracle written independently of the library's kernel.
fn pole_residue_oracle(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>, f_hz: f64) -> Mat<c64> {
    let n = a.nrows();
    let evd = a.eigen().unwrap();
    let v = evd.U().to_owned();
    let eye = Mat::<c64>::from_fn(n, n, |i, j| c64::new(if i == j { 1.0 } else { 0.0 }, 0.0));
    let w = v.partial_piv_lu().solve(&eye);
    let s = c64::new(0.0, 2.0 * PI * f_hz);
    Mat::from_fn(c.nrows(), b.ncols(), |i, j| {
        let mut h = c64::new(d[(i, j)], 0.0);
        for k in 0..n {
            let cv: c64 = (0..n).map(|l| v[(l, k)] * c[(i, l)]).sum();
            let wb: c64 = (0..n).map(|l| w[(k, l)] * b[(l, j)]).sum();
            h += cv * wb / (s - evd.S()[k]);
        }
        h
    })
}

#[test]
fn closed_loop_kernels_agree_with_independent_oracles() {
    let model = beam();
    let plant = plant_5221(&model);
    // Small case: true-state feedback on a 2-mode plant (4 states), and the
    // observer loop (24 states).
    let small = plant.subset(&[1, 2]).unwrap();
    let (ctrl, _) = small.split(&[1]).unwrap();
    let design = ImscDesign::optimal(&ctrl, &[1e-3], Allocation::RequireExact).unwrap();
    let cl_small = closed_loop(&small, &[1], &design.k, None).unwrap();
    let cl_big = closed_loop_5221(&plant);
    let freqs = logspace(1.0, 1000.0, 61);
    for (name, cl) in [("2-mode true-state", &cl_small), ("6-mode observer", &cl_big)] {
        for output in [ClosedLoopOutput::Sensors, ClosedLoopOutput::Actuators] {
            let c = match output {
                ClosedLoopOutput::Sensors => cl.c_y.clone(),
                ClosedLoopOutput::Actuators => cl.c_u.clone(),
            };
            let d = match output {
                ClosedLoopOutput::Sensors => cl.d_y.clone(),
                ClosedLoopOutput::Actuators => Mat::zeros(cl.c_u.nrows(), 1),
            };
            let eig = closed_loop_frf(cl, output, &freqs, ResolventMethod::Eigen).unwrap();
            let hes = closed_loop_frf(cl, output, &freqs, ResolventMethod::Hessenberg).unwrap();
            let (mut e_dense, mut h_dense, mut e_oracle) = (0.0f64, 0.0f64, 0.0f64);
            for (k, &f) in freqs.iter().enumerate() {
                let dense = dense_resolvent(cl.a.as_ref(), cl.b_w.as_ref(), c.as_ref(), d.as_ref(), f)[(0, 0)];
                let oracle = pole_residue_oracle(&cl.a, &cl.b_w, &c, &d, f)[(0, 0)];
                e_dense = e_dense.max(rel(eig.at(k)[(0, 0)], dense));
                h_dense = h_dense.max(rel(hes.at(k)[(0, 0)], dense));
                e_oracle = e_oracle.max(rel(oracle, dense));
            }
            println!("{name} {output:?}: eigen {e_dense:.1e}, hessenberg {h_dense:.1e}, oracle {e_oracle:.1e}");
            let dense = closed_loop_frf(cl, output, &freqs, ResolventMethod::DenseLu).unwrap();
            let auto = closed_loop_frf(cl, output, &freqs, ResolventMethod::Auto).unwrap();
            for (k, &f) in freqs.iter().enumerate() {
                let exact = dense_resolvent(cl.a.as_ref(), cl.b_w.as_ref(), c.as_ref(), d.as_ref(), f)[(0, 0)];
                assert!(
                    rel(dense.at(k)[(0, 0)], exact) < 1e-7,
                    "{name} {output:?} dense at {}",
                    f
                );
                assert!(rel(auto.at(k)[(0, 0)], exact) < 1e-6, "{name} {output:?} auto at {}", f);
            }
            if name.starts_with("2-mode") {
                // Small, well-conditioned case: every kernel and the oracle agree.
                assert!(
                    e_dense < 1e-10 && h_dense < 1e-10 && e_oracle < 1e-10,
                    "{name} {output:?}"
                );
            }
        }
    }
}

#[test]
fn auto_picks_an_accurate_kernel() {
    let model = beam();
    let plant = plant_5221(&model);
    let freqs = linspace(1.0, 1000.0, 1000);
    // The observer loop: eigenvectors too ill-conditioned, Hessenberg
    // reduction too inaccurate (entries from 1e-2 to 1e13): dense LU.
    let cl = closed_loop_5221(&plant);
    let mut r = closed_loop_resolvent(&cl, ClosedLoopOutput::Sensors, ResolventMethod::Auto).unwrap();
    assert_eq!(r.method(), ResolventMethod::Auto);
    let frf = r.eval(&freqs).unwrap();
    println!(
        "observer loop: max eigenvalue condition {:.3e}",
        r.max_condition().unwrap()
    );
    assert_eq!(r.method(), ResolventMethod::DenseLu);
    assert_eq!(frf.frequencies_hz().len(), 1000);
    assert!(r.max_real_part() < 0.0 && r.eigenvalues().len() == 24);
    // True-state feedback: well-conditioned, the eigen kernel passes its check.
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let design = ImscDesign::optimal(&ctrl, &[1e-3], Allocation::RequireExact).unwrap();
    let cl = closed_loop(&plant, &[1], &design.k, None).unwrap();
    let mut r = closed_loop_resolvent(&cl, ClosedLoopOutput::Sensors, ResolventMethod::Auto).unwrap();
    r.eval(&freqs).unwrap();
    println!(
        "true-state loop: condition {:.3e}, check error {:.2e}",
        r.max_condition().unwrap(),
        r.check_error().unwrap()
    );
    assert_eq!(r.method(), ResolventMethod::Eigen);
    assert!(r.check_error().unwrap() < 1e-6);
}

#[test]
fn non_normal_system_falls_back_to_hessenberg() {
    // A Jordan-like chain: eigenvalue -1 repeated 6 times with unit coupling
    // (perturbed so it is diagonalisable), badly conditioned eigenvectors.
    let n = 6;
    let a = Mat::from_fn(n, n, |i, j| {
        if i == j {
            -1.0 - 1e-7 * i as f64
        } else if j == i + 1 {
            1.0
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(n, 1, |i, _| if i == n - 1 { 1.0 } else { 0.0 });
    let c = Mat::from_fn(1, n, |_, j| if j == 0 { 1.0 } else { 0.0 });
    let d = Mat::zeros(1, 1);
    let mut r = StateSpaceFrf::new(a.as_ref(), b.as_ref(), c.as_ref(), d.as_ref(), ResolventMethod::Auto).unwrap();
    let freqs = [0.0, 0.1, 1.0];
    let frf = r.eval(&freqs).unwrap();
    assert_eq!(r.method(), ResolventMethod::Hessenberg);
    for (k, &f) in freqs.iter().enumerate() {
        let exact = dense_resolvent(a.as_ref(), b.as_ref(), c.as_ref(), d.as_ref(), f)[(0, 0)];
        assert!(rel(frf.at(k)[(0, 0)], exact) < 1e-12);
    }
}

#[test]
fn unstable_loops_give_no_frf() {
    let model = beam();
    let plant = plant_5221(&model);
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let design =
        ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(FRAC_1_SQRT_2)], Allocation::RequireExact).unwrap();
    // Observer on mode 1 alone at 5x: unstable through observation spillover.
    let obs = luenberger(&ctrl, 5.0, &PlaceOptions::default()).unwrap();
    let cl = closed_loop(&plant, &[1], &design.k, Some(&obs.l)).unwrap();
    assert!(!cl.is_stable(0.0));
    for method in [
        ResolventMethod::Auto,
        ResolventMethod::Eigen,
        ResolventMethod::Hessenberg,
    ] {
        let r = closed_loop_frf(&cl, ClosedLoopOutput::Sensors, &[10.0], method);
        assert!(
            matches!(r, Err(FrfError::Unstable { max_real_part }) if max_real_part > 20.0),
            "{r:?}"
        );
        let r = StateSpaceFrf::new(cl.a.as_ref(), cl.b_w.as_ref(), cl.c_y.as_ref(), cl.d_y.as_ref(), method);
        assert!(matches!(r, Err(FrfError::Unstable { .. })));
    }
}

/// Exact ZOH transition of one mode x = [eta, eta'], x' = [[0, 1], [-w^2, -2 z w]] x + [0; 1] u:
/// (Phi, Gamma) from the closed-form 2x2 exponential (underdamped).
fn zoh_mode(w: f64, z: f64, dt: f64) -> ([[f64; 2]; 2], [f64; 2]) {
    let sigma = z * w;
    let wd = w * (1.0 - z * z).sqrt();
    let (s, c) = (wd * dt).sin_cos();
    let e = (-sigma * dt).exp();
    let phi = [
        [e * (c + sigma / wd * s), e * s / wd],
        [-e * w * w / wd * s, e * (c - sigma / wd * s)],
    ];
    // Gamma = A^-1 (Phi - I) [0; 1], A^-1 = [[-2z/w, -1/w^2], [1, 0]].
    let gamma = [-2.0 * z / w * phi[0][1] - (phi[1][1] - 1.0) / (w * w), phi[0][1]];
    (phi, gamma)
}

/// Output of the modal plant (displacement sensor 0, disturbance 0) to the
/// sampled input `x`, held constant over each step (exact per-mode ZOH).
fn simulate(plant: &ModalPlant, x: &[f64], dt: f64) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    for r in 0..plant.n_modes() {
        let (phi, gamma) = zoh_mode(plant.omega()[r], plant.damping()[r], dt);
        let (bw, cs) = (plant.modal_disturbance()[(r, 0)], plant.modal_output()[(0, r)]);
        let (mut q, mut qd) = (0.0, 0.0);
        for (yk, &xk) in y.iter_mut().zip(x) {
            *yk += cs * q;
            let u = bw * xk;
            (q, qd) = (
                phi[0][0] * q + phi[0][1] * qd + gamma[0] * u,
                phi[1][0] * q + phi[1][1] * qd + gamma[1] * u,
            );
        }
    }
    y
}

#[test]
fn zoh_step_settles_to_the_static_deflection() {
    // The 2x2 exponential: a long unit step reaches the static modal sum.
    let model = beam();
    let plant = plant_5221(&model);
    let dt = 1e-3;
    let y = simulate(&plant, &vec![1.0; 20_000], dt);
    let h0 = plant_frf(&plant, PlantInput::Disturbance, &[0.0]).unwrap().at(0)[(0, 0)].re;
    assert!((y[19_999] / h0 - 1.0).abs() < 1e-6, "{} vs {h0}", y[19_999]);
}

/// Linear chirp f0 -> f1 over `sweep` seconds, then zeros for `tail` seconds.
fn chirp(f0: f64, f1: f64, sweep: f64, tail: f64, fs: f64) -> Vec<f64> {
    let n = ((sweep + tail) * fs) as usize;
    (0..n)
        .map(|k| {
            let t = k as f64 / fs;
            if t < sweep {
                (2.0 * PI * (f0 * t + 0.5 * (f1 - f0) / sweep * t * t)).sin()
            } else {
                0.0
            }
        })
        .collect()
}

/// Largest |dB error| of an estimate against the exact FRF on 3-97 Hz away
/// from the resonances (outside +-10 % of each natural frequency).
fn max_db_error(plant: &ModalPlant, freqs: &[f64], est_db: &[f64]) -> (f64, f64) {
    let fr: Vec<f64> = plant.omega().iter().map(|w| w / (2.0 * PI)).collect();
    let pick: Vec<usize> = (0..freqs.len())
        .filter(|&k| freqs[k] >= 3.0 && freqs[k] <= 97.0 && fr.iter().all(|&f| (freqs[k] / f - 1.0).abs() > 0.1))
        .collect();
    let sel: Vec<f64> = pick.iter().map(|&k| freqs[k]).collect();
    let exact = plant_frf(plant, PlantInput::Disturbance, &sel)
        .unwrap()
        .magnitude_db(0, 0);
    pick.iter()
        .zip(&exact)
        .map(|(&k, &e)| ((est_db[k] - e).abs(), freqs[k]))
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
}

#[test]
fn chirp_fft_estimate_matches_the_exact_frf_away_from_resonances() {
    let model = beam();
    let plant = plant_5221(&model);
    // Thesis: chirp 2-100 Hz; here over 20 s with a 10 s zero tail at 2 kHz
    // (the thesis: 100 s at 10 kHz), exact ZOH per mode.
    let fs = 2000.0;
    let x = chirp(2.0, 100.0, 20.0, 10.0, fs);
    let y = simulate(&plant, &x, 1.0 / fs);
    // One segment, rectangular window (the thesis's single FFT).
    let est = h1_estimate(&x, &y, fs, &WelchOptions::default()).unwrap();
    assert_eq!(est.n_segments, 1);
    let (err, at) = max_db_error(&plant, &est.frequencies_hz, &est.h1_db());
    println!("single FFT: max error {err:.4} dB at {at:.2} Hz");
    // Measured 0.0252 dB (at 83.10 Hz); 0.25 dB is about 10x (was 1 dB).
    assert!(err < 0.25, "single FFT: {err} dB at {at} Hz");
    // Welch: 4 s Hann segments, 50 % overlap.
    let opts = WelchOptions {
        segment_len: Some(8000),
        overlap: 0.5,
        window: Window::Hann,
        ..Default::default()
    };
    let welch = h1_estimate(&x, &y, fs, &opts).unwrap();
    assert!(welch.n_segments > 10);
    let (err_w, at_w) = max_db_error(&plant, &welch.frequencies_hz, &welch.h1_db());
    let coh_min = welch
        .frequencies_hz
        .iter()
        .zip(&welch.coherence)
        .filter(|(f, _)| (3.0..97.0).contains(*f))
        .fold(1.0f64, |m, (_, &c)| m.min(c));
    println!("Welch Hann: max error {err_w:.4} dB at {at_w:.2} Hz, min coherence 3-97 Hz {coh_min:.4}");
    assert!(err_w < 1.0, "Welch: {err_w} dB at {at_w} Hz");
    // The thesis's output amplitude spectrum: 2|fft(s, NFFT)|/L on a power-of-two grid.
    let amp = amplitude_spectrum(&y, fs).unwrap();
    assert_eq!(amp.frequencies_hz.len(), 65_536 / 2 + 1);
    let k23 = (23.09 / (fs / 65_536.0)) as usize;
    let k60 = (60.0 / (fs / 65_536.0)) as usize;
    assert!(amp.db()[k23] > amp.db()[k60] + 20.0, "mode 1 stands out");
}

#[test]
fn closed_loop_frf_to_actuators_and_magnitude() {
    let model = beam();
    let plant = plant_5221(&model);
    let cl = closed_loop_5221(&plant);
    let f = [0.0, plant.omega()[0] / (2.0 * PI)];
    let y = closed_loop_frf(&cl, ClosedLoopOutput::Sensors, &f, ResolventMethod::Auto).unwrap();
    let u = closed_loop_frf(&cl, ClosedLoopOutput::Actuators, &f, ResolventMethod::Auto).unwrap();
    let open = plant_frf(&plant, PlantInput::Disturbance, &f).unwrap();
    // At the mode-1 resonance the loop removes most of the response, and the
    // actuator works against the disturbance.
    assert!(y.at(1)[(0, 0)].norm() < 0.1 * open.at(1)[(0, 0)].norm());
    assert!(u.at(1)[(0, 0)].norm() > 0.1, "actuator force {:?} N/N", u.at(1)[(0, 0)]);
    assert_eq!(y.magnitude_db(0, 0)[1], magnitude_db(y.at(1)[(0, 0)]));
}

#[test]
fn structured_loop_frf_matches_the_dense_resolvent() {
    let model = beam();
    let plant = plant_5221(&model);
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let design =
        ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(FRAC_1_SQRT_2)], Allocation::RequireExact).unwrap();
    let obs = luenberger(&plant, 5.0, &PlaceOptions::default()).unwrap();
    let mut k6 = Mat::zeros(1, 12);
    k6[(0, 0)] = design.k[(0, 0)];
    k6[(0, 6)] = design.k[(0, 1)];
    let freqs = logspace(1.0, 1000.0, 41);
    let modes6 = [1, 2, 3, 4, 5, 6];
    // Bounds about 10x the measured worst of the four responses (both were
    // 1e-7): observer loop 6.0e-9, true-state loop 1.4e-13.
    for (name, modes, k, l, tol) in [
        ("observer on 6 modes", &modes6[..], &k6, Some(&obs.l), 6e-8),
        ("true-state mode 1", &modes6[..1], &design.k, None, 1.5e-12),
    ] {
        let cl = closed_loop(&plant, modes, k, l).unwrap();
        let lf = LoopFrf::new(&plant, modes, k, l, &cl).unwrap();
        let resp = lf.eval(&freqs).unwrap();
        // Control input v: B on the plant, B_o + L (D - D_o) = B_o on the observer (D = 0).
        let n = cl.a.nrows();
        let b_v = Mat::from_fn(n, 1, |i, _| {
            if i < 12 {
                plant.b()[(i, 0)]
            } else {
                plant.b()[(i - 12, 0)]
            }
        });
        let zero = Mat::zeros(1, 1);
        let one = Mat::from_fn(1, 1, |_, _| 1.0);
        let mut worst = [0.0f64; 4];
        for (kf, &f) in freqs.iter().enumerate() {
            let cases = [
                (&resp.y_w, cl.b_w.as_ref(), cl.c_y.as_ref(), cl.d_y.as_ref()),
                (&resp.y_v, b_v.as_ref(), cl.c_y.as_ref(), zero.as_ref()),
                (&resp.u_w, cl.b_w.as_ref(), cl.c_u.as_ref(), zero.as_ref()),
                (&resp.u_v, b_v.as_ref(), cl.c_u.as_ref(), one.as_ref()),
            ];
            for (c, (frf, b, cm, d)) in cases.into_iter().enumerate() {
                let b = if n == 12 { b.get(0..12, ..) } else { b };
                let dense = dense_resolvent(cl.a.as_ref(), b, cm, d, f)[(0, 0)];
                worst[c] = worst[c].max(rel(frf.at(kf)[(0, 0)], dense));
            }
        }
        println!(
            "{name}: y_w {:.1e} y_v {:.1e} u_w {:.1e} u_v {:.1e}",
            worst[0], worst[1], worst[2], worst[3]
        );
        assert!(worst.iter().all(|&e| e < tol), "{name}: {worst:?}");
    }
}

#[test]
fn structured_loop_frf_matches_the_dense_resolvent_mimo() {
    // Two sensors (a displacement and an accelerometer, so D != 0), two
    // actuators, two disturbances; IMSC optimal on modes 1 and 2.
    let model = beam();
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: None,
            actuators: &[
                LoadPattern::point("a14", 14, Dof::Y),
                LoadPattern::point("a5", 5, Dof::Y),
            ],
            disturbances: &[
                LoadPattern::point("w6", 6, Dof::Y),
                LoadPattern::point("w17", 17, Dof::Y),
            ],
            sensors: &[
                Sensor::point("d7", 7, Dof::Y, Quantity::Displacement),
                Sensor::point("acc14", 14, Dof::Y, Quantity::Acceleration),
            ],
        },
    )
    .unwrap();
    let (ctrl, _) = plant.split(&[1, 2]).unwrap();
    let design = ImscDesign::optimal(&ctrl, &[1e-3], Allocation::RequireExact).unwrap();
    let obs = luenberger(&plant, 3.0, &PlaceOptions::default()).unwrap();
    // The gain on the observer's modes 1 and 2 of 6.
    let mut k6 = Mat::zeros(2, 12);
    for i in 0..2 {
        for q in 0..2 {
            k6[(i, q)] = design.k[(i, q)];
            k6[(i, 6 + q)] = design.k[(i, 2 + q)];
        }
    }
    let all = [1, 2, 3, 4, 5, 6];
    let freqs = logspace(2.0, 500.0, 23);
    for (name, modes, k, l) in [
        ("observer", &all[..], &k6, Some(&obs.l)),
        ("true state", &all[..2], &design.k, None),
    ] {
        let cl = closed_loop(&plant, modes, k, l).unwrap();
        assert!(cl.is_stable(0.0), "{name}");
        let resp = LoopFrf::new(&plant, modes, k, l, &cl).unwrap().eval(&freqs).unwrap();
        // Control input v: plant B; observer B_o + L (D - D_o).
        let n = cl.a.nrows();
        let ss = plant.matrices();
        let b_v = match l {
            None => ss.b.clone(),
            Some(l) => {
                let mut b_v = Mat::zeros(n, 2);
                let lower = ss.b.clone() + l * (&ss.d - plant.subset(modes).unwrap().d());
                for i in 0..12 {
                    for j in 0..2 {
                        b_v[(i, j)] = ss.b[(i, j)];
                        b_v[(12 + i, j)] = lower[(i, j)];
                    }
                }
                b_v
            }
        };
        let eye2 = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 0.0 });
        let zero = Mat::zeros(2, 2);
        let d_yv = &ss.d * &eye2;
        let mut worst: f64 = 0.0;
        for (kf, &f) in freqs.iter().enumerate() {
            for (frf, b, c, d) in [
                (&resp.y_w, &cl.b_w, &cl.c_y, &cl.d_y),
                (&resp.y_v, &b_v, &cl.c_y, &d_yv),
                (&resp.u_w, &cl.b_w, &cl.c_u, &zero),
                (&resp.u_v, &b_v, &cl.c_u, &eye2),
            ] {
                let dense = dense_resolvent(cl.a.as_ref(), b.as_ref(), c.as_ref(), d.as_ref(), f);
                let scale = (0..2)
                    .flat_map(|i| (0..2).map(move |j| (i, j)))
                    .map(|(i, j)| dense[(i, j)].norm())
                    .fold(0.0, f64::max);
                for i in 0..2 {
                    for j in 0..2 {
                        worst = worst.max((frf.at(kf)[(i, j)] - dense[(i, j)]).norm() / scale);
                    }
                }
            }
        }
        println!("MIMO {name}: worst {worst:.1e}");
        // Measured 3.4e-13 (observer) and 8.3e-14 (true state); 3e-12 is
        // about 10x the larger (was 1e-7).
        assert!(worst < 3e-12, "MIMO {name}: {worst:e}");
    }
}
