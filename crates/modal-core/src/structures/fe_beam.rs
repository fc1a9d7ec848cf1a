//! Finite-element beam in bending (x-y plane): Euler-Bernoulli and Timoshenko
//! two-node elements with consistent mass, solved as K v = omega^2 M v.
//!
//! Each node carries a deflection y (m) and a rotation rz (rad). The
//! Timoshenko element uses interdependent (shear-locking-free) interpolation
//! (Przemieniecki 1968; Friedman and Kosmatka 1993): with
//! Phi = 12 EI / (kappa G A L_e^2) the stiffness is
//! EI / (L_e^3 (1 + Phi)) [[12, 6L, -12, 6L], [6L, (4+Phi)L^2, -6L, (2-Phi)L^2], ...]
//! and the consistent mass has a translational (rho A) and a rotary-inertia
//! (rho I) part. Phi = 0 without rotary inertia is the Euler-Bernoulli
//! element.

use super::beam::{Beam, StructureError};
use crate::error::{name_enum, ArgumentError};
use crate::linalg::gen_sym_eigen::gen_sym_eigen;
use crate::model::{Dof, ModalData, ModalModel};
use faer::Mat;

/// Beam theory of the elements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BeamTheory {
    /// Euler-Bernoulli: no shear deformation, no rotary inertia.
    EulerBernoulli,
    /// Timoshenko: shear deformation with the given shear correction factor
    /// kappa (5/6 for a rectangle), and rotary inertia.
    Timoshenko {
        /// Shear correction factor kappa (dimensionless).
        shear_factor: f64,
    },
}

/// Support condition at a beam end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EndCondition {
    /// Deflection fixed, rotation free.
    Pinned,
    /// Deflection and rotation fixed.
    Clamped,
    /// Nothing fixed.
    Free,
}

name_enum!(EndCondition, "end", {
    Pinned => "pinned",
    Clamped => "clamped",
    Free => "free",
});

impl Default for BeamTheory {
    /// Timoshenko with kappa = 5/6, a rectangle's.
    fn default() -> Self {
        BeamTheory::Timoshenko {
            shear_factor: 5.0 / 6.0,
        }
    }
}

impl BeamTheory {
    /// The canonical names, as `Display` writes them.
    pub const NAMES: &'static [&'static str] = &["timoshenko", "euler-bernoulli"];
}

impl core::str::FromStr for BeamTheory {
    type Err = ArgumentError;

    /// "timoshenko" (with kappa = 5/6, a rectangle's; set `shear_factor`
    /// for another) or "euler-bernoulli" (also "eb"; any case, `_` for `-`).
    fn from_str(s: &str) -> Result<Self, ArgumentError> {
        match s.trim().to_ascii_lowercase().replace('_', "-").as_str() {
            "timoshenko" => Ok(BeamTheory::default()),
            "euler-bernoulli" | "eb" => Ok(BeamTheory::EulerBernoulli),
            _ => Err(ArgumentError::unknown_name("theory", s, Self::NAMES)),
        }
    }
}

impl core::fmt::Display for BeamTheory {
    /// The name ("timoshenko", "euler-bernoulli"), not the shear factor.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            BeamTheory::Timoshenko { .. } => "timoshenko",
            BeamTheory::EulerBernoulli => "euler-bernoulli",
        })
    }
}

impl EndCondition {
    fn fixes(self) -> (bool, bool) {
        match self {
            EndCondition::Pinned => (true, false),
            EndCondition::Clamped => (true, true),
            EndCondition::Free => (false, false),
        }
    }
}

/// The most elements [`FeBeam`] takes: its K and M are dense, so memory
/// grows as (2 (n_elements + 1))^2 and the eigen solve as its cube (2000
/// elements: 4002 DOF, 128 MB per matrix).
pub const MAX_ELEMENTS: usize = 2000;

/// A finite-element beam model definition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeBeam {
    /// Geometry and material.
    pub beam: Beam,
    /// Number of equal elements; nodes are 1..=n_elements + 1 from x = 0.
    pub n_elements: usize,
    /// Element formulation.
    pub theory: BeamTheory,
    /// Support at x = 0 (node 1).
    pub left: EndCondition,
    /// Support at x = L (last node).
    pub right: EndCondition,
}

/// The solved FE beam: its modal model and the assembled matrices.
#[derive(Clone, Debug)]
pub struct FeBeamModes {
    /// Modes at every node, DOFs [y, rz], constrained DOFs exactly zero.
    pub model: ModalModel,
    /// Global stiffness matrix (N/m, N, N m), DOF order (y1, rz1, y2, rz2, ...),
    /// before supports are applied.
    pub stiffness: Mat<f64>,
    /// Global consistent mass matrix (kg, kg m, kg m^2), same DOF order.
    pub mass: Mat<f64>,
    /// Shapes as an (n_dof, n_modes) matrix in the global DOF order.
    pub phi: Mat<f64>,
}

impl FeBeamModes {
    /// max |Phi^T M Phi - I| over all entries: the mass-normalisation error.
    pub fn mass_normalisation_error(&self) -> f64 {
        let g = self.phi.transpose() * &self.mass * &self.phi;
        let mut e: f64 = 0.0;
        for j in 0..g.ncols() {
            for i in 0..g.nrows() {
                let id = if i == j { 1.0 } else { 0.0 };
                e = e.max((g[(i, j)] - id).abs());
            }
        }
        e
    }
}

/// Element stiffness and mass (4x4, DOFs y1, rz1, y2, rz2).
fn element_matrices(fe: &FeBeam, le: f64) -> ([[f64; 4]; 4], [[f64; 4]; 4]) {
    let ei = fe.beam.bending_stiffness();
    let rho_a = fe.beam.mass_per_length();
    let (phi, rho_i) = match fe.theory {
        BeamTheory::EulerBernoulli => (0.0, 0.0),
        BeamTheory::Timoshenko { shear_factor } => {
            let ga = shear_factor * fe.beam.material.shear_modulus_pa() * fe.beam.section.area_m2();
            (
                12.0 * ei / (ga * le * le),
                fe.beam.material.density_kg_m3 * fe.beam.section.second_moment_m4(),
            )
        }
    };
    let l = le;
    let l2 = l * l;
    let ks = ei / (l * l2 * (1.0 + phi));
    let k = [
        [12.0 * ks, 6.0 * l * ks, -12.0 * ks, 6.0 * l * ks],
        [
            6.0 * l * ks,
            (4.0 + phi) * l2 * ks,
            -6.0 * l * ks,
            (2.0 - phi) * l2 * ks,
        ],
        [-12.0 * ks, -6.0 * l * ks, 12.0 * ks, -6.0 * l * ks],
        [
            6.0 * l * ks,
            (2.0 - phi) * l2 * ks,
            -6.0 * l * ks,
            (4.0 + phi) * l2 * ks,
        ],
    ];
    let p2 = phi * phi;
    let d = (1.0 + phi) * (1.0 + phi);
    let mt = rho_a * l / d;
    let a = 13.0 / 35.0 + 7.0 * phi / 10.0 + p2 / 3.0;
    let b = (11.0 / 210.0 + 11.0 * phi / 120.0 + p2 / 24.0) * l;
    let c = 9.0 / 70.0 + 3.0 * phi / 10.0 + p2 / 6.0;
    let e = (13.0 / 420.0 + 3.0 * phi / 40.0 + p2 / 24.0) * l;
    let f = (1.0 / 105.0 + phi / 60.0 + p2 / 120.0) * l2;
    let g = (1.0 / 140.0 + phi / 60.0 + p2 / 120.0) * l2;
    let mtrans = [[a, b, c, -e], [b, f, e, -g], [c, e, a, -b], [-e, -g, -b, f]];
    let mr = rho_i / (d * l);
    let p = (0.1 - phi / 2.0) * l;
    let q = (2.0 / 15.0 + phi / 6.0 + p2 / 3.0) * l2;
    let s = (-1.0 / 30.0 - phi / 6.0 + p2 / 6.0) * l2;
    let mrot = [[1.2, p, -1.2, p], [p, q, -p, s], [-1.2, -p, 1.2, -p], [p, s, -p, q]];
    let mut m = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            m[i][j] = mt * mtrans[i][j] + mr * mrot[i][j];
        }
    }
    (k, m)
}

impl FeBeam {
    /// The thesis's FE beam: 20 Timoshenko elements (kappa = 5/6), pinned at
    /// both ends, on [`Beam::THESIS`].
    pub fn thesis() -> FeBeam {
        FeBeam {
            beam: Beam::THESIS,
            n_elements: 20,
            theory: BeamTheory::default(),
            left: EndCondition::Pinned,
            right: EndCondition::Pinned,
        }
    }

    /// Assembles K and M (DOF order y1, rz1, y2, rz2, ...) without supports.
    pub fn assemble(&self) -> Result<(Mat<f64>, Mat<f64>), StructureError> {
        self.beam.validate()?;
        if self.n_elements < 1 {
            return Err(ArgumentError::out_of_range("n_elements", self.n_elements, ">= 1").into());
        }
        if self.n_elements > MAX_ELEMENTS {
            let expected = format!(
                "<= {MAX_ELEMENTS}: K and M are dense (2 (n_elements + 1))^2 matrices and their eigen solve is O(n^3)"
            );
            return Err(ArgumentError::out_of_range("n_elements", self.n_elements, expected).into());
        }
        if let BeamTheory::Timoshenko { shear_factor } = self.theory {
            super::beam::positive("shear_factor", shear_factor)?;
        }
        let n = 2 * (self.n_elements + 1);
        // K, M, their free-DOF copies and the eigen solve's workspace.
        let dense = (n as u128) * (n as u128);
        crate::memory::check("n_elements", 8 * dense, "dense matrix entries", 8, "use fewer elements")?;
        let le = self.beam.length_m / self.n_elements as f64;
        let (ke, me) = element_matrices(self, le);
        let mut k = Mat::<f64>::zeros(n, n);
        let mut m = Mat::<f64>::zeros(n, n);
        for e in 0..self.n_elements {
            let o = 2 * e;
            for i in 0..4 {
                for j in 0..4 {
                    k[(o + i, o + j)] += ke[i][j];
                    m[(o + i, o + j)] += me[i][j];
                }
            }
        }
        Ok((k, m))
    }

    /// Solves for the lowest `n_modes` modes, mass-normalised, with the given
    /// damping ratio on every mode. Rigid-body modes of a free beam come out
    /// with frequency 0 (round-off below zero is clamped).
    pub fn solve(&self, n_modes: usize, damping: f64) -> Result<FeBeamModes, StructureError> {
        let (k, m) = self.assemble()?;
        let n = k.nrows();
        let n_nodes = self.n_elements + 1;
        let mut fixed = vec![false; n];
        let (ly, lr) = self.left.fixes();
        let (ry, rr) = self.right.fixes();
        fixed[0] = ly;
        fixed[1] = lr;
        fixed[n - 2] = ry;
        fixed[n - 1] = rr;
        let free: Vec<usize> = (0..n).filter(|&i| !fixed[i]).collect();
        let nf = free.len();
        if n_modes < 1 || n_modes > nf {
            let expected = format!("1 <= n_modes <= {nf} (the degrees of freedom)");
            return Err(ArgumentError::out_of_range("n_modes", n_modes, expected).into());
        }
        let kf = Mat::from_fn(nf, nf, |i, j| k[(free[i], free[j])]);
        let mf = Mat::from_fn(nf, nf, |i, j| m[(free[i], free[j])]);
        let (lambda, v) = gen_sym_eigen(kf.as_ref(), mf.as_ref())?;
        let mut phi = Mat::<f64>::zeros(n, n_modes);
        for (fi, &gi) in free.iter().enumerate() {
            for j in 0..n_modes {
                phi[(gi, j)] = v[(fi, j)];
            }
        }
        // Sign convention: the largest-magnitude deflection of each mode is positive.
        for j in 0..n_modes {
            let (mut best, mut val) = (0.0f64, 0.0);
            for i in (0..n).step_by(2) {
                if phi[(i, j)].abs() > best + 1e-12 * best.max(1.0) {
                    best = phi[(i, j)].abs();
                    val = phi[(i, j)];
                }
            }
            if val < 0.0 {
                for i in 0..n {
                    phi[(i, j)] = -phi[(i, j)];
                }
            }
        }
        let mut shapes = Vec::with_capacity(n * n_modes);
        for i in 0..n {
            shapes.extend((0..n_modes).map(|j| phi[(i, j)]));
        }
        let le = self.beam.length_m / self.n_elements as f64;
        let model = ModalModel::new(ModalData {
            frequencies_hz: lambda[..n_modes]
                .iter()
                .map(|&l| l.max(0.0).sqrt() / (2.0 * core::f64::consts::PI))
                .collect(),
            damping: vec![damping],
            node_ids: (1..=n_nodes as u64).collect(),
            dofs: vec![Dof::Y, Dof::Rz],
            shapes,
            coordinates: Some((0..n_nodes).map(|i| [i as f64 * le, 0.0, 0.0]).collect()),
            mode_numbers: None,
        })?;
        Ok(FeBeamModes {
            model,
            stiffness: k,
            mass: m,
            phi,
        })
    }
}
