//! The post-read assembly every reader ends with: mass normalisation,
//! rotation of local components to global, unit conversion, and the
//! [`ModalModel`] with its [`ReadReport`].
//!
//! A reader gathers the modes as the file gives them ([`ModalData`] with the
//! shapes in the file's systems, scale and units) and says in a [`Post`] what
//! to do with them; [`assemble`] does it in place, one pass over the shapes.

use super::{IoError, MassNormalisation, ReadReport};
use crate::model::{ModalData, ModalModel};

/// A rotation taking local components to global ones: `g = R l`, `R[i][j]`
/// row i, column j.
pub(crate) type Rotation = [[f64; 3]; 3];

/// `r v`.
pub(crate) fn rotate(r: &Rotation, v: &[f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

/// The units of a file: file unit = SI unit x factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Units {
    /// Length factor.
    pub length: f64,
    /// Mass factor (force factor / length factor).
    pub mass: f64,
}

impl Units {
    /// SI: nothing to convert.
    pub(crate) const SI: Units = Units { length: 1.0, mass: 1.0 };
}

/// How the shapes of each mode are scaled to mass-normalise them, as decided
/// by [`mass_scale`].
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct MassScale {
    /// Factor per mode (1 for modes left as they were).
    pub scale: Vec<f64>,
    /// Per mode: a modal mass was stated (the shapes are mass-normalised
    /// once scaled, so their unit is known).
    pub known: Vec<bool>,
    /// Indices of the modes rescaled.
    pub rescaled: Vec<usize>,
    /// Indices of the modes with no modal mass.
    pub unknown: Vec<usize>,
    /// What the report says.
    pub normalisation: MassNormalisation,
}

/// Which modes are divided by sqrt(modal mass).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Rescale {
    /// Each mode whose modal mass is more than `tol` from 1 (UFF).
    EachBeyond(f64),
    /// Every mode with a modal mass, unless all are within `tol` of 1
    /// (Nastran, CalculiX: the run normalises all modes alike).
    AllUnlessWithin(f64),
}

/// The mass scaling of modes whose modal masses (`None`: not stated) are
/// `masses` (checked finite and positive by the reader). Any unknown mass
/// makes the normalisation [`MassNormalisation::Unknown`]; otherwise it is
/// `Rescaled` (with every mass) if a mode was rescaled, else `Stated`.
pub(crate) fn mass_scale(masses: &[Option<f64>], rule: Rescale) -> MassScale {
    let beyond = |m: f64, tol: f64| (m - 1.0).abs() > tol;
    let rescale_all = match rule {
        Rescale::EachBeyond(_) => false,
        Rescale::AllUnlessWithin(tol) => masses.iter().flatten().any(|&m| beyond(m, tol)),
    };
    let mut s = MassScale {
        scale: vec![1.0; masses.len()],
        known: masses.iter().map(Option::is_some).collect(),
        rescaled: Vec::new(),
        unknown: Vec::new(),
        normalisation: MassNormalisation::Stated,
    };
    for (j, m) in masses.iter().enumerate() {
        let Some(m) = *m else {
            s.unknown.push(j);
            continue;
        };
        let rescale = match rule {
            Rescale::EachBeyond(tol) => beyond(m, tol),
            Rescale::AllUnlessWithin(_) => rescale_all,
        };
        if rescale {
            s.scale[j] = 1.0 / m.sqrt();
            s.rescaled.push(j);
        }
    }
    s.normalisation = if !s.unknown.is_empty() {
        MassNormalisation::Unknown
    } else if s.rescaled.is_empty() {
        MassNormalisation::Stated
    } else {
        MassNormalisation::Rescaled {
            modal_masses: masses.iter().map(|m| m.unwrap_or(0.0)).collect(),
        }
    };
    s
}

/// What [`assemble`] does to the modes as read. The default does nothing.
#[derive(Clone, Debug, Default)]
pub(crate) struct Post {
    /// Factor per mode (mass normalisation); empty: 1 for every mode.
    pub scale: Vec<f64>,
    /// Per mode: the unit conversion applies (its modal mass is known);
    /// empty: every mode.
    pub known: Vec<bool>,
    /// Per node, the rotation of its components (each group of three DOFs:
    /// x y z, rx ry rz) to global; empty: none.
    pub rotations: Vec<Option<Rotation>>,
    /// Units of the coordinates and the mass-normalised shapes; `None`: SI.
    pub units: Option<Units>,
}

impl Post {
    /// Scaling from a [`mass_scale`], nothing else.
    pub(crate) fn scaled(mass: MassScale) -> Self {
        Self {
            scale: mass.scale,
            known: mass.known,
            ..Self::default()
        }
    }
}

/// The model from the modes as read and what to do with them: each node's
/// components rotated to global, then every value multiplied by its mode's
/// scale and (for a mode of known mass) the unit factor, sqrt(Mf) for
/// translations and Lf sqrt(Mf) for rotations; coordinates divided by Lf.
/// The DOFs of `data` must be translations x y z, then (optionally)
/// rotations rx ry rz, when rotations or units are given.
pub(crate) fn assemble(
    mut data: ModalData,
    post: Post,
    report: ReadReport,
) -> Result<(ModalModel, ReadReport), IoError> {
    let m = data.frequencies_hz.len();
    let units = post.units.unwrap_or(Units::SI);
    let known = |j: usize| post.known.get(j).copied().unwrap_or(true);
    let scale = |j: usize| post.scale.get(j).copied().unwrap_or(1.0);
    let trans: Vec<f64> = (0..m)
        .map(|j| scale(j) * if known(j) { units.mass.sqrt() } else { 1.0 })
        .collect();
    let rot: Vec<f64> = (0..m)
        .map(|j| {
            scale(j)
                * if known(j) {
                    units.length * units.mass.sqrt()
                } else {
                    1.0
                }
        })
        .collect();
    let identity = trans.iter().chain(&rot).all(|&f| f == 1.0);
    let nd = data.dofs.len();
    if m > 0 && nd > 0 && !(identity && post.rotations.iter().all(Option::is_none)) {
        transform(&mut data.shapes, nd, m, &post.rotations, &trans, &rot);
    }
    if let Some(c) = data.coordinates.as_mut().filter(|_| units.length != 1.0) {
        for p in c.iter_mut() {
            *p = p.map(|x| x / units.length);
        }
    }
    Ok((ModalModel::new(data)?, report))
}

/// Rotates and scales the (node, DOF, mode) array in place.
fn transform(shapes: &mut [f64], nd: usize, m: usize, rotations: &[Option<Rotation>], trans: &[f64], rot: &[f64]) {
    for (i, node) in shapes.chunks_exact_mut(nd * m).enumerate() {
        let r = rotations.get(i).and_then(Option::as_ref);
        for j in 0..m {
            let mut v = [0.0; 6];
            for (k, x) in v[..nd].iter_mut().enumerate() {
                *x = node[k * m + j];
            }
            if let Some(r) = r {
                for g in (0..nd).step_by(3) {
                    let w = rotate(r, &[v[g], v[g + 1], v[g + 2]]);
                    v[g..g + 3].copy_from_slice(&w);
                }
            }
            for (k, x) in v[..nd].iter().enumerate() {
                node[k * m + j] = x * if k < 3 { trans[j] } else { rot[j] };
            }
        }
    }
}

/// Notes the rigid-body modes (frequency below
/// [`RIGID_BODY_HZ`](crate::model::RIGID_BODY_HZ)) of `modes` (mode numbers)
/// with `freqs_hz` (Hz, same order).
pub(crate) fn note_rigid_body_modes(report: &mut ReadReport, modes: &[u32], freqs_hz: &[f64]) {
    let rigid: Vec<u32> = modes
        .iter()
        .zip(freqs_hz)
        .filter(|(_, f)| **f < crate::model::RIGID_BODY_HZ)
        .map(|(m, _)| *m)
        .collect();
    if !rigid.is_empty() {
        report.notes.push(format!("rigid-body modes (frequency 0): {rigid:?}"));
    }
}

/// Checks a generalised mass stated by an FE solver: finite and positive.
pub(crate) fn check_gen_mass(mode: u32, g: f64, line: usize) -> Result<(), IoError> {
    if g.is_finite() && g > 0.0 {
        Ok(())
    } else {
        Err(super::error::invalid(
            line,
            format!("mode {mode}: generalised mass {g} is not positive"),
        ))
    }
}

/// The note of readers whose format carries no damping.
pub(crate) const NO_DAMPING: &str = "damping not in the file: set to 0";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Dof;

    #[test]
    fn masses_rescale_by_rule() {
        let each = mass_scale(&[Some(1.0), Some(4.0), Some(1.0 + 1e-5)], Rescale::EachBeyond(1e-6));
        assert_eq!(each.scale, vec![1.0, 0.5, 1.0 / (1.0f64 + 1e-5).sqrt()]);
        assert_eq!(each.rescaled, vec![1, 2]);
        let all = mass_scale(&[Some(1.0), Some(4.0)], Rescale::AllUnlessWithin(1e-4));
        assert_eq!(all.scale, vec![1.0, 0.5]);
        assert_eq!(
            all.normalisation,
            MassNormalisation::Rescaled {
                modal_masses: vec![1.0, 4.0]
            }
        );
        let within = mass_scale(&[Some(1.0 + 1e-5), Some(1.0)], Rescale::AllUnlessWithin(1e-4));
        assert_eq!(within.scale, vec![1.0, 1.0]);
        assert_eq!(within.normalisation, MassNormalisation::Stated);
        let unknown = mass_scale(&[None, Some(4.0)], Rescale::EachBeyond(1e-6));
        assert_eq!(unknown.scale, vec![1.0, 0.5]);
        assert_eq!(unknown.normalisation, MassNormalisation::Unknown);
        assert_eq!(unknown.known, vec![false, true]);
    }

    #[test]
    fn rotation_scale_and_units_apply_in_one_pass() {
        // One node, x y z rx ry rz, two modes; a 90-degree turn about z.
        let data = ModalData {
            frequencies_hz: vec![1.0, 2.0],
            damping: vec![0.0],
            node_ids: vec![1],
            dofs: Dof::ALL.to_vec(),
            shapes: vec![1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            coordinates: Some(vec![[1000.0, 0.0, 0.0]]),
            mode_numbers: None,
        };
        let post = Post {
            scale: vec![0.5, 1.0],
            known: vec![true, false],
            rotations: vec![Some([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])],
            units: Some(Units {
                length: 1000.0,
                mass: 4.0,
            }),
        };
        let (m, _) = assemble(data, post, ReadReport::new(super::super::Format::Uff)).unwrap();
        assert_eq!(m.coordinates().unwrap()[0], [1.0, 0.0, 0.0]);
        // x of mode 1 (1.0) turns into y, times 0.5 x sqrt(4).
        assert_eq!(&m.shapes()[..4], &[0.0, 0.0, 1.0, 1.0]);
    }
}
