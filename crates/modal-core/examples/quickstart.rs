//! Quick start: the thesis beam, one actuator and one sensor, IMSC on mode 1
//! and coupled LQR on modes 1 and 3, the closed loop with spillover, its
//! resonance reduction and a simulated impulse response.
//!
//! Run with `cargo run -p modal-core --example quickstart`.

use modal_core::analysis::{
    closed_loop::closed_loop, peak_reductions, settling_time, signal_stats, PeakSearch, SettlingReference,
};
use modal_core::design::{coupled_lqr, Allocation, ImscDesign, ImscTarget};
use modal_core::model::Dof;
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::sim::{simulate, Control, Integrator, Method, Recorder, Scenario, Signal, SimOptions};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The thesis beam (1 m aluminium, simply supported): 6 modes, 1 % damping,
    // nodes 1..=21 every 0.05 m.
    let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
    println!("natural frequencies (Hz): {:.3?}", beam.frequencies_hz());

    // Thesis 5.2.2.1: actuator at node 11, disturbance at node 6,
    // displacement sensor at node 10, all in y; every mode in the plant.
    let plant = ModalPlant::new(
        &beam,
        &PlantSpec {
            modes: None,
            actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
            disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
            sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
        },
    )?;
    println!("plant: {} modes, {} states", plant.n_modes(), plant.n_states());

    // IMSC pole placement: mode 1 to 70.7 % damping at its own frequency.
    let (mode1, _) = plant.split(&[1])?;
    let imsc = ImscDesign::pole_placement(&mode1, &[ImscTarget::Damping(0.707)], Allocation::RequireExact)?;
    println!(
        "IMSC gains: g = {:.3} 1/s^2, h = {:.3} 1/s",
        imsc.gains[0].g, imsc.gains[0].h
    );

    // The closed loop on all 6 modes (true-state feedback: spillover into
    // modes 2-6 included).
    let cl = closed_loop(&plant, &[1], &imsc.k, None)?;
    println!(
        "closed loop: stable = {}, max Re = {:.3} 1/s",
        cl.is_stable(0.0),
        cl.max_real_part
    );
    let peaks = peak_reductions(&plant, &cl, 0, 0, &PeakSearch::default())?
        .stable()
        .ok_or("unstable loop")?;
    for p in &peaks {
        println!(
            "mode {}: resonance {:.1} dB -> {:.1} dB (reduction {:+.2} dB)",
            p.mode, p.open_db, p.closed_db, p.reduction_db
        );
    }

    // Coupled LQR on modes 1 and 3 (energy weighting, R = 1e-4; mid-span is
    // a node of the even modes, so the actuator cannot reach mode 2).
    let (modes13, _) = plant.split(&[1, 3])?;
    let lqr = coupled_lqr(&modes13, &[1e-4])?;
    let cl13 = closed_loop(&plant, &[1, 3], &lqr.gain, None)?;
    let damping: Vec<String> = cl13
        .poles
        .iter()
        .map(|p| format!("{:.1} Hz {:.1} %", p.natural_frequency_hz, 100.0 * p.damping))
        .collect();
    println!(
        "coupled LQR on modes 1 and 3: stable = {}, poles {}",
        cl13.is_stable(0.0),
        damping.join(", ")
    );

    // A 1 mN s impulse at the disturbance, 0.5 s at 10 kHz (RK4), open and
    // closed loop.
    let impulse = [Signal::Impulse { area: 1e-3, t0: 0.0 }];
    let scenario = Scenario {
        disturbances: &impulse,
        ..Default::default()
    };
    let dt = 1e-4;
    let opts = SimOptions::new(dt, 5000, Integrator::RungeKutta(Method::Rk4));
    let mut open = Recorder::default();
    simulate(&plant, &[], &scenario, &opts, Control::Open, &mut open)?;
    let mut closed = Recorder::default();
    let control = Control::StateFeedback {
        modes: &[1],
        k: &imsc.k,
    };
    simulate(&plant, &[], &scenario, &opts, control, &mut closed)?;
    let mut rms = Vec::new();
    for (name, rec) in [("open loop", &open), ("IMSC", &closed)] {
        let s = signal_stats(&rec.y, dt)?;
        let settling = match settling_time(&rec.y, dt, 0.02, SettlingReference::Peak)? {
            Some(t) => format!("{t:.3} s"),
            None => "beyond 0.5 s".into(),
        };
        println!(
            "impulse, {name}: peak {:.3e} m, RMS {:.3e} m, 2 % settling {settling}",
            s.peak, s.rms
        );
        rms.push(s.rms);
    }
    println!("RMS ratio closed/open: {:.4}", rms[1] / rms[0]);
    Ok(())
}
