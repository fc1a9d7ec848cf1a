//! Material and cross-section of a prismatic beam.

use crate::error::ArgumentError;

/// An isotropic linear-elastic material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Young's modulus E (Pa).
    pub youngs_modulus_pa: f64,
    /// Density rho (kg/m^3).
    pub density_kg_m3: f64,
    /// Poisson's ratio nu (dimensionless); gives G = E / (2 (1 + nu)).
    pub poisson_ratio: f64,
}

impl Material {
    /// The thesis's aluminium: E = 70 GPa, rho = 2700 kg/m^3, nu = 0.33.
    pub const ALUMINIUM: Material = Material {
        youngs_modulus_pa: 70e9,
        density_kg_m3: 2700.0,
        poisson_ratio: 0.33,
    };

    /// Shear modulus G = E / (2 (1 + nu)) (Pa).
    pub fn shear_modulus_pa(&self) -> f64 {
        self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))
    }
}

/// A solid rectangular cross-section, bending about the axis parallel to the
/// width (deflection along the height).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectangularSection {
    /// Width b (m), normal to the plane of bending.
    pub width_m: f64,
    /// Height h (m), in the plane of bending.
    pub height_m: f64,
}

impl RectangularSection {
    /// Area A = b h (m^2).
    pub fn area_m2(&self) -> f64 {
        self.width_m * self.height_m
    }

    /// Second moment of area I = b h^3 / 12 (m^4).
    pub fn second_moment_m4(&self) -> f64 {
        self.width_m * self.height_m.powi(3) / 12.0
    }
}

/// A straight prismatic beam along x, bending in the x-y plane
/// (deflection y, rotation rz).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Beam {
    /// Length L (m).
    pub length_m: f64,
    /// Cross-section.
    pub section: RectangularSection,
    /// Material.
    pub material: Material,
}

/// What is wrong with a beam definition or a request on it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StructureError {
    /// A parameter out of range (not finite and positive, too few elements
    /// or modes, more modes than degrees of freedom, a Poisson ratio outside
    /// (-1, 0.5)), named.
    #[error(transparent)]
    Argument(#[from] ArgumentError),
    /// The generalised eigenproblem failed.
    #[error(transparent)]
    Eigen(#[from] crate::linalg::GenEigenError),
    /// Building the modal model failed (should not happen for valid beams).
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
}

impl crate::error::Classify for StructureError {
    fn kind(&self) -> crate::error::ErrorKind {
        use crate::error::ErrorKind;
        match self {
            Self::Argument(_) => ErrorKind::Input,
            Self::Eigen(e) => crate::error::Classify::kind(e),
            Self::Model(e) => crate::error::Classify::kind(e),
        }
    }
}

pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, StructureError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ArgumentError::out_of_range(name, value, "finite and > 0").into())
    }
}

impl Beam {
    /// The thesis beam (ch. 2, 3, 5): aluminium, L = 1 m, b = 0.1 m,
    /// h = 0.01 m, so EI = 583.33 N m^2 and m = 2.7 kg/m.
    pub const THESIS: Beam = Beam {
        length_m: 1.0,
        section: RectangularSection {
            width_m: 0.1,
            height_m: 0.01,
        },
        material: Material::ALUMINIUM,
    };

    /// Bending stiffness EI (N m^2).
    pub fn bending_stiffness(&self) -> f64 {
        self.material.youngs_modulus_pa * self.section.second_moment_m4()
    }

    /// Mass per unit length rho A (kg/m).
    pub fn mass_per_length(&self) -> f64 {
        self.material.density_kg_m3 * self.section.area_m2()
    }

    pub(crate) fn validate(&self) -> Result<(), StructureError> {
        positive("length_m", self.length_m)?;
        positive("width_m", self.section.width_m)?;
        positive("height_m", self.section.height_m)?;
        positive("youngs_modulus_pa", self.material.youngs_modulus_pa)?;
        positive("density_kg_m3", self.material.density_kg_m3)?;
        let nu = self.material.poisson_ratio;
        if !(nu > -1.0 && nu < 0.5) {
            return Err(ArgumentError::out_of_range("poisson_ratio", nu, "in (-1, 0.5)").into());
        }
        Ok(())
    }
}
