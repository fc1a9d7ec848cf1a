//! The thesis-like 3-D "complex structure" (thesis 3.6-3.7, 5.3): a CalculiX
//! model of a three-panel aluminium bracket (tests/fixtures/bracket). The
//! modal response computed here from the frd modes (all 10, 2 % damping)
//! must reproduce CalculiX's own *MODAL DYNAMIC time histories at the two
//! sensor nodes, for a 1 N step and a 1 N 10 Hz sine, within about 10x the
//! measured error of each signal's peak (0.003 % for the step, 0.02 % for
//! the sine; see the tests).
//!
//! Two computations of ours: the project's state-space plant
//! ([`ModalPlant`], force at the load node as actuator, displacement
//! sensors) run by [`lsim`] (first-order hold, at CalculiX's 0.1 ms step),
//! and, per mode r with p_r = F phi_f,r, eta'' + 2 zeta w eta' + w^2 eta =
//! p_r u(t) from rest in closed form, y = sum_r phi_s,r eta_r. Both are
//! held to the same bound.

use faer::Mat;
use modal_core::io::calculix;
use modal_core::model::{Dof, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::sim::lsim::{lsim, LsimMethod, Lti};
use std::collections::HashMap;
use std::f64::consts::PI;
use std::io::Cursor;

const ZETA: f64 = 0.02;

fn fixture(name: &str) -> Vec<u8> {
    // The ccx results live in modal-cli (it embeds them); the decks in tests/fixtures/bracket.
    let dir = if name.starts_with("bracket.") {
        "crates/modal-cli/data"
    } else {
        "tests/fixtures/bracket"
    };
    let p = format!("{}/../../{dir}/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&p).unwrap_or_else(|e| panic!("{p}: {e}"))
}

fn model() -> ModalModel {
    let (mut m, _) =
        calculix::read_frd_with_dat(Cursor::new(fixture("bracket.frd")), Cursor::new(fixture("bracket.dat"))).unwrap();
    m.set_damping_all(ZETA).unwrap();
    m
}

/// Named node ids from named_nodes.txt.
fn named() -> HashMap<String, u64> {
    String::from_utf8(fixture("named_nodes.txt"))
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let mut t = l.split_whitespace();
            (t.next().unwrap().to_string(), t.next().unwrap().parse().unwrap())
        })
        .collect()
}

/// *NODE PRINT history of a .dat: (time, node, [ux, uy, uz]).
fn history(name: &str) -> Vec<(f64, u64, [f64; 3])> {
    let text = String::from_utf8(fixture(name)).unwrap();
    let mut out = Vec::new();
    let mut time = None;
    for l in text.lines() {
        if l.contains("displacements (vx,vy,vz) for set") {
            time = l.split_whitespace().last().and_then(|s| s.parse::<f64>().ok());
            continue;
        }
        let t: Vec<&str> = l.split_whitespace().collect();
        if let (Some(tm), 4) = (time, t.len()) {
            if let Ok(n) = t[0].parse::<u64>() {
                let v: Vec<f64> = t[1..].iter().map(|s| s.parse().unwrap()).collect();
                out.push((tm, n, [v[0], v[1], v[2]]));
            }
        }
    }
    out
}

enum Load {
    Step,
    Sine { hz: f64 },
}

/// Modal coordinate of one mode from rest under p * u(t).
fn eta(w: f64, z: f64, p: f64, load: &Load, t: f64) -> f64 {
    let wd = w * (1.0 - z * z).sqrt();
    let decay = (-z * w * t).exp();
    match load {
        Load::Step => p / (w * w) * (1.0 - decay * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())),
        Load::Sine { hz } => {
            let om = 2.0 * PI * hz;
            let d = (w * w - om * om).powi(2) + (2.0 * z * w * om).powi(2);
            let a = p * (w * w - om * om) / d;
            let b = -p * 2.0 * z * w * om / d;
            let c1 = -b;
            let c2 = (z * w * c1 - a * om) / wd;
            a * (om * t).sin() + b * (om * t).cos() + decay * (c1 * (wd * t).cos() + c2 * (wd * t).sin())
        }
    }
}

/// CalculiX's *MODAL DYNAMIC time step (s) in both decks.
const DT: f64 = 1e-4;

/// Displacements at `sensors` (columns) at t = k DT up to `t_end` (s) from
/// the project's plant and `lsim`.
fn plant_response(
    m: &ModalModel,
    (load_node, load_dof): (u64, Dof),
    load: &Load,
    sensors: &[(u64, Dof)],
    t_end: f64,
) -> Mat<f64> {
    let actuators = [LoadPattern::point("F", load_node, load_dof)];
    let sens: Vec<Sensor> = sensors
        .iter()
        .map(|&(n, d)| Sensor::point(format!("{n}{d}"), n, d, Quantity::Displacement))
        .collect();
    let spec = PlantSpec {
        modes: None,
        actuators: &actuators,
        disturbances: &[],
        sensors: &sens,
    };
    let p = ModalPlant::new(m, &spec).unwrap().matrices();
    let n_t = (t_end / DT).round() as usize + 1;
    let t: Vec<f64> = (0..n_t).map(|k| k as f64 * DT).collect();
    let u = Mat::from_fn(n_t, 1, |k, _| match load {
        Load::Step => 1.0,
        Load::Sine { hz } => (2.0 * PI * hz * t[k]).sin(),
    });
    let sys = Lti {
        a: p.a.as_ref(),
        b: p.b.as_ref(),
        c: p.c.as_ref(),
        d: p.d.as_ref(),
    };
    lsim(sys, u.as_ref(), &t, None, LsimMethod::Foh).unwrap().0
}

/// Max |ours - CalculiX| as % of the CalculiX peak, per sensor: first the
/// plant + lsim response, then the closed form.
fn compare(m: &ModalModel, load_node: u64, load_dof: Dof, load: Load, dat: &str, sensors: &[(u64, Dof)]) -> Vec<f64> {
    let phi_f = m.mode_shape(load_node, load_dof).unwrap();
    let h = history(dat);
    let t_end = h.iter().map(|r| r.0).fold(0.0, f64::max);
    let y_ss = plant_response(m, (load_node, load_dof), &load, sensors, t_end);
    let mut plant_err = Vec::new();
    let mut closed_err = Vec::new();
    for (s, &(node, dof)) in sensors.iter().enumerate() {
        let phi_s = m.mode_shape(node, dof).unwrap();
        let (mut e_ss, mut e_cf, mut peak, mut n) = (0.0f64, 0.0f64, 0.0f64, 0);
        for (t, _, u) in h.iter().filter(|r| r.1 == node) {
            let y: f64 = (0..m.n_modes())
                .map(|r| phi_s[r] * eta(m.omega()[r], m.damping()[r], phi_f[r], &load, *t))
                .sum();
            let k = (t / DT).round() as usize;
            assert!((k as f64 * DT - t).abs() < 1e-9, "output time {t} off the step grid");
            let fe = u[dof.component()];
            e_ss = e_ss.max((y_ss[(k, s)] - fe).abs());
            e_cf = e_cf.max((y - fe).abs());
            peak = peak.max(fe.abs());
            n += 1;
        }
        assert!(n >= 500, "sensor {node}: {n} samples");
        plant_err.push(100.0 * e_ss / peak);
        closed_err.push(100.0 * e_cf / peak);
    }
    plant_err.extend(closed_err);
    plant_err
}

#[test]
fn bracket_modes() {
    let m = model();
    assert_eq!((m.n_nodes(), m.n_modes()), (1430, 10));
    let f = m.frequencies_hz();
    assert!(
        (f[0] - 37.03705).abs() < 1e-4 && (f[9] - 1876.929).abs() < 1e-2,
        "{f:?}"
    );
    let names = named();
    for n in [
        "FREE_CORNER",
        "FLANGE_TIP",
        "UPRIGHT_MID",
        "BASE_MID",
        "BASE_TIP",
        "FLANGE_MID",
        "UPRIGHT_TOP",
    ] {
        assert!(m.node_index(names[n]).is_ok(), "{n}");
    }
    // Clamped edge x = 0 does not move.
    let c = m.coordinates().unwrap();
    let clamped = m.node_ids().iter().zip(c).filter(|(_, x)| x[0] == 0.0).count();
    assert!(clamped > 0);
    for (id, x) in m.node_ids().iter().zip(c) {
        if x[0] == 0.0 {
            assert!(m.mode_shape(*id, Dof::Z).unwrap().iter().all(|&v| v == 0.0));
        }
    }
}

#[test]
fn step_response_matches_calculix_modal_dynamic() {
    let m = model();
    let n = named();
    let e = compare(
        &m,
        n["FREE_CORNER"],
        Dof::Y,
        Load::Step,
        "bracket_step.dat",
        &[(n["FLANGE_TIP"], Dof::Y), (n["UPRIGHT_MID"], Dof::X)],
    );
    eprintln!(
        "step: max error of plant + lsim {:.5} % (FLANGE_TIP y), {:.5} % (UPRIGHT_MID x) of peak; closed form {:.5} %, {:.5} %",
        e[0], e[1], e[2], e[3]
    );
    // Measured: 0.00004 %, 0.00026 %, 0.00004 %, 0.00026 % of the peak
    // (largest 0.00026 %); the bound 0.003 % is about 10x that (was 0.5 %).
    assert!(e.iter().all(|&x| x < 0.003), "{e:?}");
}

#[test]
fn sine_response_matches_calculix_modal_dynamic() {
    let m = model();
    let n = named();
    let e = compare(
        &m,
        n["UPRIGHT_TOP"],
        Dof::X,
        Load::Sine { hz: 10.0 },
        "bracket_sine.dat",
        &[(n["FLANGE_TIP"], Dof::Y), (n["UPRIGHT_MID"], Dof::X)],
    );
    eprintln!(
        "10 Hz sine: max error of plant + lsim {:.5} % (FLANGE_TIP y), {:.5} % (UPRIGHT_MID x) of peak; closed form {:.5} %, {:.5} %",
        e[0], e[1], e[2], e[3]
    );
    // Measured: 0.00158 %, 0.00120 %, 0.00189 %, 0.00153 % of the peak
    // (largest 0.00189 %); the bound 0.02 % is about 10x that (was 0.5 %).
    assert!(e.iter().all(|&x| x < 0.02), "{e:?}");
}
