//! The outputs-only eigenbasis path (`simulate_outputs`) against the
//! Runge-Kutta path of `simulate` on the thesis 5.2.2.1 loop (6-mode beam,
//! mode 1 by IMSC pole placement to damping 1/sqrt(2), disturbance node 6,
//! sensor node 10, actuator node 11): continuous observer on mode 1 at 2x,
//! state feedback on the true states, and open loop; chirp, sine, step and
//! impulse inputs; decimation and initial states.

mod common;

use faer::Mat;
use modal_core::plant::ModalPlant;
use modal_core::sim::{
    simulate, simulate_outputs, simulate_outputs_into, Channels, Control, Integrator, Method, Recorder, Scenario,
    Signal, SimError, SimOptions,
};

fn setup() -> (ModalPlant, Mat<f64>, Mat<f64>) {
    common::mode1_loop(2.0)
}

fn control<'a>(which: usize, k: &'a Mat<f64>, l: &'a Mat<f64>) -> Control<'a> {
    match which {
        0 => Control::Observer { modes: &[1], k, l },
        1 => Control::StateFeedback { modes: &[1], k },
        _ => Control::Open,
    }
}

/// Sensor signal from `simulate` with `method` at `dt`, every `dec`-th step.
fn rk(plant: &ModalPlant, sc: &Scenario<'_>, which: usize, method: Method, dt: f64, n: usize, dec: usize) -> Vec<f64> {
    let (_, k, l) = setup();
    let mut opts = SimOptions::new(dt, n, Integrator::RungeKutta(method));
    opts.decimation = dec;
    let mut rec = Recorder::default();
    simulate(plant, &[], sc, &opts, control(which, &k, &l), &mut rec).unwrap();
    rec.sensor(0)
}

fn eigen(plant: &ModalPlant, sc: &Scenario<'_>, which: usize, dt: f64, n: usize, dec: usize) -> Vec<(usize, f64)> {
    let (_, k, l) = setup();
    let mut opts = SimOptions::new(dt, n, Integrator::Exact);
    opts.decimation = dec;
    let mut y = Vec::new();
    simulate_outputs(plant, sc, &opts, control(which, &k, &l), &mut |k, v| y.push((k, v[0]))).unwrap();
    y
}

fn max_err_over_peak(a: &[f64], reference: &[f64]) -> f64 {
    assert_eq!(a.len(), reference.len());
    let peak = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter().zip(reference).fold(0.0f64, |m, (x, r)| m.max((x - r).abs())) / peak
}

/// The thesis chirp over its first 4 s (2-5.9 Hz, through mode 1) and a
/// 50 Hz sine: the eigenbasis path at dt = 1e-4 agrees with ode8 at dt/2
/// (the reference of benches/sim_peers.py) better than RK4 at dt does.
#[test]
fn chirp_and_sine_match_ode8_for_every_linear_law() {
    let (plant, _, _) = setup();
    let dt = 1e-4;
    let n = 40_000;
    let chirp = [common::thesis_chirp()];
    let sine = [Signal::Sine {
        amplitude: 1.0,
        frequency_hz: 50.0,
        phase_rad: 0.0,
        t0: 0.001,
    }];
    for sig in [&chirp[..], &sine[..]] {
        let sc = Scenario {
            disturbances: sig,
            ..Default::default()
        };
        for which in 0..3 {
            let reference = rk(&plant, &sc, which, Method::DormandPrince8, dt / 2.0, 2 * n, 2);
            let rk4 = rk(&plant, &sc, which, Method::Rk4, dt, n, 1);
            let ours = eigen(&plant, &sc, which, dt, n, 1);
            assert_eq!(ours.len(), n);
            assert!(ours.iter().enumerate().all(|(i, &(k, _))| i == k));
            let y: Vec<f64> = ours.iter().map(|p| p.1).collect();
            let e_ours = max_err_over_peak(&y, &reference);
            let e_rk4 = max_err_over_peak(&rk4, &reference);
            println!("signal {:?} law {which}: eigen {e_ours:.2e}, rk4 {e_rk4:.2e}", sig[0]);
            // Measured: chirp 1.9e-13 to 2.0e-13, 50 Hz sine 5.0e-10 to
            // 9.6e-10 (largest); 1e-8 is about 10x that (was 1e-7).
            assert!(e_ours < 1e-8, "law {which}: {e_ours:e}");
            assert!(e_ours < e_rk4, "law {which}: eigen {e_ours:e} vs rk4 {e_rk4:e}");
        }
    }
}

/// Step and impulse inputs, an initial state and decimation: same samples
/// (indices and values) as the Runge-Kutta path within ode8's accuracy.
#[test]
fn step_impulse_initial_state_and_decimation() {
    let (plant, _, _) = setup();
    let dt = 2e-4;
    let n = 10_000;
    let x0: Vec<f64> = (0..plant.n_states()).map(|i| 1e-4 * ((i % 3) as f64 - 1.0)).collect();
    for sig in [
        Signal::Step {
            amplitude: 2.0,
            t0: 0.0,
        },
        Signal::Impulse { area: 0.01, t0: 0.05 },
    ] {
        let sigs = [sig];
        let sc = Scenario {
            disturbances: &sigs,
            x0: Some(&x0),
            x_hat0: None,
        };
        for which in 0..3 {
            // ode8 at dt/8: x0 excites mode 6 (omega dt = 1.4 at dt; ode8
            // at dt/4 is still 5e-9 off).
            let reference = rk(&plant, &sc, which, Method::DormandPrince8, dt / 8.0, 8 * n, 40);
            let ours = eigen(&plant, &sc, which, dt, n, 5);
            assert_eq!(ours.len(), n / 5);
            assert!(ours.iter().enumerate().all(|(i, &(k, _))| k == 5 * i));
            let y: Vec<f64> = ours.iter().map(|p| p.1).collect();
            let e = max_err_over_peak(&y, &reference);
            println!("{:?} law {which}: {e:.2e}", sigs[0]);
            // A step from t = 0 is exact under the hold; an impulse is
            // applied at the same sample: both limited by ode8's own error.
            assert!(e < 1e-12, "{:?} law {which}: {e:e}", sigs[0]);
        }
    }
}

#[test]
fn nonlinear_or_sampled_requests_are_refused() {
    let (plant, k, l) = setup();
    let sc = Scenario::default();
    let mut opts = SimOptions::new(1e-4, 10, Integrator::RungeKutta(Method::Rk4));
    let mut sink = |_: usize, _: &[f64]| {};
    let e = simulate_outputs(&plant, &sc, &opts, control(0, &k, &l), &mut sink).unwrap_err();
    assert!(
        matches!(&e, SimError::Unsupported { arg, .. } if arg == "integrator"),
        "{e}"
    );
    opts.integrator = Integrator::Exact;
    opts.limits = Some((vec![-1.0], vec![1.0]));
    let e = simulate_outputs(&plant, &sc, &opts, control(0, &k, &l), &mut sink).unwrap_err();
    assert!(
        matches!(&e, SimError::Unsupported { arg, .. } if arg == "options"),
        "{e}"
    );
    opts.limits = None;
    let bad_k = Mat::<f64>::zeros(1, 3);
    let e = simulate_outputs(&plant, &sc, &opts, control(1, &bad_k, &l), &mut sink).unwrap_err();
    assert!(matches!(e, SimError::ClosedLoop(_)), "{e}");
}

/// The buffer variant: sensors bit-equal to the closure variant, and the
/// forces, plant states, observer estimates and disturbances it records
/// against ode8 at dt/2 (x0 and x_hat0 set, decimation 3).
#[test]
fn buffers_with_forces_and_states_match_ode8() {
    let (plant, k, l) = setup();
    let (dt, n, dec) = (1e-4, 20_000, 3);
    let chirp = [common::thesis_chirp()];
    let x0: Vec<f64> = (0..plant.n_states()).map(|i| 1e-5 * ((i % 3) as f64 - 1.0)).collect();
    let xh0 = [2e-5, -1e-5];
    let sc = Scenario {
        disturbances: &chirp,
        x0: Some(&x0),
        x_hat0: Some(&xh0),
    };
    let mut opts = SimOptions::new(dt, n, Integrator::Exact);
    opts.decimation = dec;
    let n_rec = n.div_ceil(dec);
    let (nz, nu) = (plant.n_states(), 1);
    let width = 1 + nu + nz + 2;
    let channels = Channels {
        forces: true,
        states: true,
    };
    let mut rows = vec![0.0; n_rec * width];
    let mut w = vec![0.0; n_rec];
    simulate_outputs_into(&plant, &sc, &opts, control(0, &k, &l), channels, &mut rows, &mut w).unwrap();
    let mut y = Vec::new();
    simulate_outputs(&plant, &sc, &opts, control(0, &k, &l), &mut |_, v| y.push(v[0])).unwrap();
    assert_eq!(y.len(), n_rec);
    assert!(y
        .iter()
        .zip(rows.chunks_exact(width))
        .all(|(a, r)| a.to_bits() == r[0].to_bits()));
    // Wrong buffer sizes are refused before any work.
    let mut short = vec![0.0; n_rec * width - 1];
    let e = simulate_outputs_into(&plant, &sc, &opts, control(0, &k, &l), channels, &mut short, &mut w).unwrap_err();
    assert!(matches!(&e, SimError::Argument(a) if a.arg() == "rows"), "{e}");
    let mut ro = SimOptions::new(dt / 2.0, 2 * n, Integrator::RungeKutta(Method::DormandPrince8));
    ro.decimation = 2 * dec;
    let mut rec = Recorder::default();
    simulate(&plant, &[], &sc, &ro, control(0, &k, &l), &mut rec).unwrap();
    assert_eq!(rec.len(), n_rec);
    let col = |off: usize, m: usize| -> Vec<f64> {
        rows.chunks_exact(width)
            .flat_map(|r| r[off..off + m].to_vec())
            .collect()
    };
    // Bounds about 10x the measured errors (were 1e-9, and 1e-10 for w):
    // y 1.08e-12, u 1.22e-13, x 5.68e-12, x_hat 1.22e-13, w 2.09e-14.
    for (what, ours, reference, tol) in [
        ("y", col(0, 1), rec.y.clone(), 1e-11),
        ("u", col(1, nu), rec.u.clone(), 1.2e-12),
        ("x", col(1 + nu, nz), rec.x.clone(), 6e-11),
        ("x_hat", col(1 + nu + nz, 2), rec.x_hat.clone(), 1.2e-12),
        ("w", w.clone(), rec.w.clone(), 2e-13),
    ] {
        let e = max_err_over_peak(&ours, &reference);
        println!("{what}: {e:.2e}");
        assert!(e < tol, "{what}: {e:e}");
    }
}
