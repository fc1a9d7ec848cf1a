//! Open loop: the modal pole-residue sum (module docs of [`super`]).

use super::{check_frequencies, Frf, FrfError};
use crate::plant::{ModalPlant, Quantity};
use faer::c64;
use std::f64::consts::PI;

/// Which plant input an open-loop FRF starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantInput {
    /// The actuators u (B = [0; Phi_a^T], D).
    Control,
    /// The disturbances w (B_w = [0; Phi_w^T], D_w).
    Disturbance,
}

/// Exact open-loop FRF (n_sensors, n_inputs) of `plant` from `input` to its
/// sensors at `freqs_hz` (Hz) by the modal sum (module docs). Sensor
/// quantities give m/N, m/s/N or m/s^2/N (per unit modal participation).
/// Undamped modes (zeta = 0) are allowed and give inf at their exact
/// resonance; negative damping is refused as unstable.
///
/// # Examples
///
/// From the disturbance to the sensor of the thesis beam (plant as in
/// [`ModalPlant::new`]): at 0 Hz the static compliance
/// sum_r phi_s,r phi_w,r / omega_r^2, and the largest peak at mode 1.
///
/// ```
/// # use modal_core::model::Dof;
/// # use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
/// # use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
/// # let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
/// # let plant = ModalPlant::new(&beam, &PlantSpec {
/// #     modes: None,
/// #     actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
/// #     disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
/// #     sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
/// # })?;
/// use modal_core::analysis::frf::{linspace, plant_frf, PlantInput};
///
/// let h0 = plant_frf(&plant, PlantInput::Disturbance, &[0.0])?.response(0, 0)[0];
/// let (phi_s, phi_w) = (beam.mode_shape(10, Dof::Y)?, beam.mode_shape(6, Dof::Y)?);
/// let stat: f64 = (0..6).map(|r| phi_s[r] * phi_w[r] / beam.omega()[r].powi(2)).sum();
/// assert!((h0.re / stat - 1.0).abs() < 1e-12 && h0.im.abs() < 1e-12 * stat.abs());
///
/// let f = linspace(5.0, 300.0, 2951); // 0.1 Hz apart
/// let db = plant_frf(&plant, PlantInput::Disturbance, &f)?.magnitude_db(0, 0);
/// let k = (0..f.len()).max_by(|&i, &j| db[i].total_cmp(&db[j])).unwrap();
/// assert!((f[k] - beam.frequencies_hz()[0]).abs() < 0.1, "peak at {} Hz", f[k]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn plant_frf(plant: &ModalPlant, input: PlantInput, freqs_hz: &[f64]) -> Result<Frf, FrfError> {
    let (omega, zeta) = (plant.omega(), plant.damping());
    if let Some(r) = zeta.iter().position(|&z| z < 0.0) {
        return Err(FrfError::Unstable {
            max_real_part: -zeta[r] * omega[r],
        });
    }
    let b = match input {
        PlantInput::Control => plant.modal_input(),
        PlantInput::Disturbance => plant.modal_disturbance(),
    };
    let phi_s = plant.modal_output();
    let (ns, ni, m) = (phi_s.nrows(), b.ncols(), plant.n_modes());
    check_frequencies(freqs_hz, ns, ni)?;
    // Residue products phi_s[i, r] b[r, j], (i, j, r) contiguous in r.
    let res: Vec<f64> = (0..ns)
        .flat_map(|i| (0..ni).flat_map(move |j| (0..m).map(move |r| phi_s[(i, r)] * b[(r, j)])))
        .collect();
    let mut data = Vec::with_capacity(freqs_hz.len() * ns * ni);
    let mut g = vec![c64::new(0.0, 0.0); m];
    for &f in freqs_hz {
        let w = 2.0 * PI * f;
        for r in 0..m {
            let den = c64::new(omega[r] * omega[r] - w * w, 2.0 * zeta[r] * omega[r] * w);
            if den == c64::new(0.0, 0.0) && w != 0.0 {
                return Err(FrfError::UndampedResonance {
                    frequency_hz: f,
                    mode: plant.mode_numbers()[r],
                });
            }
            g[r] = den.inv();
        }
        for i in 0..ns {
            let q = match plant.quantities()[i] {
                Quantity::Displacement => c64::new(1.0, 0.0),
                Quantity::Velocity => c64::new(0.0, w),
                Quantity::Acceleration => c64::new(-w * w, 0.0),
            };
            for j in 0..ni {
                let row = &res[(i * ni + j) * m..(i * ni + j + 1) * m];
                let h: c64 = row.iter().zip(&g).map(|(&p, &gr)| gr * p).sum();
                data.push(h * q);
            }
        }
    }
    Ok(Frf {
        frequencies_hz: freqs_hz.to_vec(),
        n_outputs: ns,
        n_inputs: ni,
        data,
    })
}
