//! The Rust firmware quick start: a controller exported by modal-core
//! (`modalspace export-controller CASE --lang rust`, or
//! `modal_core::export::rust_source`) stepped in the sample loop of the rig.
//! Here the "rig" is the runtime's HIL plant step of the thesis beam, so
//! the example runs anywhere: `cargo run -p modal-runtime --example firmware`.

use core::num::NonZeroU32;
use modal_runtime::{ModeUpdate, PlantStep};

/// The exported controller (thesis beam, mode 1, IMSC to damping 0.7, a
/// Luenberger observer at twice the plant's poles, 10 kHz, +-2 mN): the
/// numbers of `modal_core::export::rust_source`, as `modalspace
/// export-controller` prints them (a modal-core test checks they are).
// The export writes 17 significant digits: every f64 round-trips exactly.
#[allow(clippy::excessive_precision)]
mod exported {
    pub const AD: [[f64; 2]; 2] = [
        [9.9989478615121752e-1, 9.9981987464725864e-5],
        [-2.1041383219439447e0, 9.9960469931502627e-1],
    ];
    pub const BD: [[f64; 1]; 2] = [[4.3028232119604878e-9], [8.6050793860355997e-5]];
    pub const LD: [[f64; 1]; 2] = [[1.0835608322346956e-3], [7.4210137911492682e0]];
    pub const CD: [[f64; 2]; 1] = [[8.5006677652626828e-1, 0.0000000000000000e0]];
    pub const DD: [[f64; 1]; 1] = [[0.0000000000000000e0]];
    pub const K: [[f64; 2]; 1] = [[0.0000000000000000e0, 2.3260670586815991e2]];
    pub const U_MIN: [f64; 1] = [-2.0000000000000000e-3];
    pub const U_MAX: [f64; 1] = [2.0000000000000000e-3];
}

/// The rig's stand-in: the beam's 6 modes (1 % damping) from the actuator
/// at node 11 to the displacement sensor at node 10, RK4 at the sample
/// time (omega_6 dt = 0.52, inside RK4's 2 sqrt(2)).
fn rig() -> PlantStep<f32, 6, 1, 1> {
    let omega = [
        145.0695488,
        580.2781952,
        1305.625939,
        2321.112781,
        3626.738720,
        5222.503757,
    ];
    let phi_a = [0.8606629658, 0.0, -0.8606629658, 0.0, 0.8606629658, 0.0];
    let phi_s = [
        0.8500667765,
        0.2659594829,
        -0.7668563177,
        -0.5058849985,
        0.6085806195,
        0.6962909658,
    ];
    let update = ModeUpdate::Rk4 {
        omega2: omega.map(|w| (w * w) as f32),
        two_zeta_omega: omega.map(|w| (0.02 * w) as f32),
        h_s: 1e-4,
        substeps: NonZeroU32::MIN,
    };
    let input = phi_a.map(|v| [v as f32]);
    PlantStep::new(update, input, [phi_s.map(|v| v as f32)], [[0.0; 6]], [[0.0]]).expect("finite rig")
}

/// The exported matrices in the firmware's scalar type.
fn f32s<const R: usize, const C: usize>(m: &[[f64; C]; R]) -> [[f32; C]; R] {
    m.map(|row| row.map(|v| v as f32))
}

/// The rig knocked on mode 1 (a modal velocity of 2e-6 sqrt(kg) m/s).
fn knocked_rig() -> PlantStep<f32, 6, 1, 1> {
    let mut rig = rig();
    rig.set_state([0.0; 6], [2e-6, 0.0, 0.0, 0.0, 0.0, 0.0]);
    rig
}

/// The sensor reading (m) with the force `u` applied: the ADC.
fn read_sensors(rig: &PlantStep<f32, 6, 1, 1>, u: &[f32; 1]) -> [f32; 1] {
    let mut y = [0.0];
    rig.output(u, &mut y);
    y
}

/// Holds the force `u` (N) over one sample: the DAC.
fn write_forces(rig: &mut PlantStep<f32, 6, 1, 1>, u: &[f32; 1]) {
    rig.advance(u);
}

/// The sensor's RMS (m) over `n` samples after the knock, controlled.
fn controlled_rms(n: usize) -> f32 {
    let mut rig = knocked_rig();
    let mut sum_sq = 0.0f32;
    // README: firmware loop begin
    use exported::*;
    use modal_runtime::ModalController;

    let mut ctrl =
        ModalController::<f32, 2, 1, 1>::try_new(f32s(&AD), f32s(&BD), f32s(&LD), f32s(&CD), f32s(&DD), f32s(&K))
            .expect("finite matrices")
            .with_limits(U_MIN.map(|v| v as f32), U_MAX.map(|v| v as f32));
    let mut u = [0.0f32; 1];
    for _ in 0..n {
        let y = read_sensors(&rig, &u); // y_k, with u_(k-1) still applied
        ctrl.step_arrays(&y, &mut u); // u_k = clamp(-K x_hat, U_MIN, U_MAX); observer update
        write_forces(&mut rig, &u); // u_k held until the next sample
        sum_sq += y[0] * y[0];
    }
    // README: firmware loop end
    (sum_sq / n as f32).sqrt()
}

/// The same without control.
fn open_loop_rms(n: usize) -> f32 {
    let mut rig = knocked_rig();
    let sum_sq: f32 = (0..n)
        .map(|_| {
            let y = read_sensors(&rig, &[0.0]);
            write_forces(&mut rig, &[0.0]);
            y[0] * y[0]
        })
        .sum();
    (sum_sq / n as f32).sqrt()
}

fn main() {
    let n = 5000; // 0.5 s at 10 kHz
    let (open, closed) = (open_loop_rms(n), controlled_rms(n));
    println!("sensor RMS over 0.5 s after a knock on mode 1: open loop {open:.3e} m, controlled {closed:.3e} m");
    // Open loop the knock rings at 1 % damping; the loop damps mode 1 to about 70 %.
    // Measured 0.26 of the open loop's RMS (the observer starts from zero, and the
    // forces spill over into modes 3 and 5, which the sensor sees).
    assert!(
        closed < 0.5 * open,
        "the controller did not damp mode 1: {closed} vs {open}"
    );
}
