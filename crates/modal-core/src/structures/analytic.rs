//! The analytic simply supported Euler-Bernoulli beam (thesis ch. 2).

use super::beam::{Beam, StructureError};
use crate::error::ArgumentError;
use crate::model::{Dof, ModalData, ModalModel};
use core::f64::consts::PI;

/// Options for sampling the analytic simply supported beam.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalyticBeamOptions {
    /// Number of modes.
    pub n_modes: usize,
    /// Number of equally spaced nodes from x = 0 to x = L, ids 1..=n_nodes
    /// (the thesis: 21 nodes, 0.05 m apart).
    pub n_nodes: usize,
    /// Damping ratio of every mode.
    pub damping: f64,
    /// Also carry the slope rz = d(phi)/dx (rad) at each node, beside y.
    pub rotations: bool,
}

impl Default for AnalyticBeamOptions {
    fn default() -> Self {
        Self {
            n_modes: 6,
            n_nodes: 21,
            damping: 0.01,
            rotations: false,
        }
    }
}

/// Natural frequency of mode r of a simply supported Euler-Bernoulli beam:
/// omega_r = (r pi)^2 sqrt(EI / (m L^4)) (rad/s).
pub fn simply_supported_omega(beam: &Beam, r: usize) -> f64 {
    let l = beam.length_m;
    let rp = r as f64 * PI;
    rp * rp * (beam.bending_stiffness() / (beam.mass_per_length() * l.powi(4))).sqrt()
}

/// Mass-normalised mode r at x (m): phi_r(x) = sqrt(2 / (m L)) sin(r pi x / L)
/// (1/sqrt(kg)).
pub fn simply_supported_phi(beam: &Beam, r: usize, x_m: f64) -> f64 {
    let l = beam.length_m;
    (2.0 / (beam.mass_per_length() * l)).sqrt() * (r as f64 * PI * x_m / l).sin()
}

/// The analytic modes of a simply supported beam sampled at equally spaced
/// nodes (ids 1..=n_nodes, x from 0 to L, coordinates set).
///
/// # Examples
///
/// The thesis beam: 1 m of 100 x 10 mm aluminium, 6 modes at 1 % damping on
/// 21 nodes; f_r = r^2 f_1.
///
/// ```
/// use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
///
/// let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
/// let f = beam.frequencies_hz();
/// assert_eq!((beam.n_modes(), beam.n_nodes()), (6, 21));
/// assert!((f[0] - 23.0885).abs() < 1e-3, "f1 = {}", f[0]);
/// assert!((f[1] / f[0] - 4.0).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn simply_supported_beam(beam: &Beam, opts: &AnalyticBeamOptions) -> Result<ModalModel, StructureError> {
    beam.validate()?;
    if opts.n_modes < 1 {
        return Err(ArgumentError::out_of_range("n_modes", opts.n_modes, ">= 1").into());
    }
    if opts.n_nodes < 2 {
        return Err(ArgumentError::out_of_range("n_nodes", opts.n_nodes, ">= 2").into());
    }
    // The shape table, and the model's copy of it.
    let values = (opts.n_nodes as u128) * (1 + opts.rotations as u128);
    let arg = if opts.n_modes as u128 >= values {
        "n_modes"
    } else {
        "n_nodes"
    };
    // Built here, then kept by the model: two copies of 8 B each.
    let table = values.saturating_mul(opts.n_modes as u128);
    crate::memory::check(
        arg,
        table,
        "mode-shape values, built and kept,",
        16,
        "ask for fewer modes or nodes",
    )?;
    let l = beam.length_m;
    let amp = (2.0 / (beam.mass_per_length() * l)).sqrt();
    let dofs = if opts.rotations {
        vec![Dof::Y, Dof::Rz]
    } else {
        vec![Dof::Y]
    };
    let m = opts.n_modes;
    let mut shapes = Vec::with_capacity(opts.n_nodes * dofs.len() * m);
    let mut coordinates = Vec::with_capacity(opts.n_nodes);
    for i in 0..opts.n_nodes {
        let x = l * i as f64 / (opts.n_nodes - 1) as f64;
        coordinates.push([x, 0.0, 0.0]);
        shapes.extend((1..=m).map(|r| simply_supported_phi(beam, r, x)));
        if opts.rotations {
            shapes.extend((1..=m).map(|r| {
                let k = r as f64 * PI / l;
                amp * k * (k * x).cos()
            }));
        }
    }
    Ok(ModalModel::new(ModalData {
        frequencies_hz: (1..=m).map(|r| simply_supported_omega(beam, r) / (2.0 * PI)).collect(),
        damping: vec![opts.damping],
        node_ids: (1..=opts.n_nodes as u64).collect(),
        dofs,
        shapes,
        coordinates: Some(coordinates),
        mode_numbers: None,
    })?)
}
