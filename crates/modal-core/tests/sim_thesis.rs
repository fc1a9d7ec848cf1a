//! Thesis 2.9-2.10 on the analytic simply supported beam: 5 modes, 5 %
//! damping, force at x = 0.3 m (node 7), response at x = 0.5 m (node 11)
//! (tests/fixtures/thesis-figures.md section 1).

use modal_core::model::{Dof, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::sim::{simulate, Control, Integrator, Method, OutputRow, Recorder, Scenario, Signal, SimOptions};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
use std::f64::consts::PI;

fn beam() -> ModalModel {
    simply_supported_beam(
        &Beam::THESIS,
        &AnalyticBeamOptions {
            n_modes: 5,
            damping: 0.05,
            ..Default::default()
        },
    )
    .unwrap()
}

fn plant(model: &ModalModel) -> ModalPlant {
    ModalPlant::new(
        model,
        &PlantSpec {
            modes: None,
            actuators: &[],
            disturbances: &[LoadPattern::point("force", 7, Dof::Y)],
            sensors: &[Sensor::point("x = 0.5 m", 11, Dof::Y, Quantity::Displacement)],
        },
    )
    .unwrap()
}

/// Response from rest of eta'' + 2 zeta w eta' + w^2 eta = f0 sin(W t)
/// (thesis eq. 2.49-2.52, A_r and B_r from eta(0) = eta'(0) = 0).
fn sdof_sine(w: f64, zeta: f64, f0: f64, big_w: f64, t: f64) -> f64 {
    let x = f0 / ((w * w - big_w * big_w).powi(2) + (2.0 * zeta * w * big_w).powi(2)).sqrt();
    let theta = (2.0 * zeta * w * big_w).atan2(w * w - big_w * big_w);
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let s = zeta * w;
    let b = x * theta.sin();
    let a = (s * b - x * big_w * theta.cos()) / wd;
    (-s * t).exp() * (a * (wd * t).sin() + b * (wd * t).cos()) + x * (big_w * t - theta).sin()
}

/// Largest deviation from the analytic modal solution, relative to its peak.
fn sine_error(method: Method, f_hz: f64) -> f64 {
    let model = beam();
    let p = plant(&model);
    let dt = 1e-4;
    let n = 3000;
    let mut rec = Recorder::default();
    let signals = [Signal::Sine {
        amplitude: 1.0,
        frequency_hz: f_hz,
        phase_rad: 0.0,
        t0: 0.0,
    }];
    // The extra output row at node 11 duplicates the sensor: both paths agree.
    let row = OutputRow::at(&model, &p, 11, Dof::Y, Quantity::Displacement).unwrap();
    simulate(
        &p,
        &[row],
        &Scenario {
            disturbances: &signals,
            ..Default::default()
        },
        &SimOptions::new(dt, n, Integrator::RungeKutta(method)),
        Control::Open,
        &mut rec,
    )
    .unwrap();
    let (phi_f, phi_s) = (
        model.mode_shape(7, Dof::Y).unwrap(),
        model.mode_shape(11, Dof::Y).unwrap(),
    );
    let big_w = 2.0 * PI * f_hz;
    let (mut peak, mut err) = (0.0f64, 0.0f64);
    for (k, (&t, &y)) in rec.t.iter().zip(&rec.y).enumerate() {
        let exact: f64 = (0..5)
            .map(|r| phi_s[r] * sdof_sine(model.omega()[r], 0.05, phi_f[r], big_w, t))
            .sum();
        assert_eq!(rec.extra[k].to_bits(), y.to_bits());
        peak = peak.max(exact.abs());
        err = err.max((y - exact).abs());
    }
    err / peak
}

#[test]
fn sine_response_matches_the_analytic_modal_solution() {
    for f in [10.0, 50.0] {
        let rk4 = sine_error(Method::Rk4, f);
        let ode8 = sine_error(Method::DormandPrince8, f);
        println!("{f} Hz: RK4 {rk4:.2e}, ode8 {ode8:.2e} (relative to peak)");
        assert!(rk4 < 1e-6, "RK4 at {f} Hz: {rk4:e}");
        // ode8 measured 5.2e-15 (10 Hz) and 1.15e-14 (50 Hz): 1e-13 is
        // about 10x the larger (was 1e-10). RK4 (measured 2.5e-8, 2.7e-7)
        // keeps its 1e-6, already within 4x.
        assert!(ode8 < 1e-13, "ode8 at {f} Hz: {ode8:e}");
    }
}

#[test]
fn step_settles_to_the_static_deflection() {
    let model = beam();
    let p = plant(&model);
    let dt = 1e-4;
    let mut rec = Recorder::default();
    let signals = [Signal::Step {
        amplitude: 1.0,
        t0: 0.0,
    }];
    let mut opts = SimOptions::new(dt, 30_000, Integrator::Exact);
    opts.decimation = 100;
    simulate(
        &p,
        &[],
        &Scenario {
            disturbances: &signals,
            ..Default::default()
        },
        &opts,
        Control::Open,
        &mut rec,
    )
    .unwrap();
    let last = *rec.y.last().unwrap();
    let (phi_f, phi_s) = (
        model.mode_shape(7, Dof::Y).unwrap(),
        model.mode_shape(11, Dof::Y).unwrap(),
    );
    let modal_static: f64 = (0..5).map(|r| phi_f[r] * phi_s[r] / model.omega()[r].powi(2)).sum();
    println!("settled {last:.6e}, modal static {modal_static:.6e}");
    assert!((last.abs() - 2.82849e-5).abs() < 5e-11, "{last:e}");
    assert!((last - modal_static).abs() < 1e-9 * modal_static.abs());
    // The analytic beam's static deflection is 0.003 % away (mode truncation).
    let (a, x, l, ei) = (0.3, 0.5, 1.0, Beam::THESIS.bending_stiffness());
    let exact = a * (l - x) * (x * x + a * a - 2.0 * l * x) / (6.0 * ei);
    assert!(((last.abs() - exact.abs()) / exact).abs() < 1e-4);
    // RK4 agrees with the exact transition.
    let mut rk = Recorder::default();
    opts.integrator = Integrator::RungeKutta(Method::Rk4);
    simulate(
        &p,
        &[],
        &Scenario {
            disturbances: &signals,
            ..Default::default()
        },
        &opts,
        Control::Open,
        &mut rk,
    )
    .unwrap();
    let dev = rk.y.iter().zip(&rec.y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(dev < 1e-5 * last.abs(), "{dev:e}");
}
