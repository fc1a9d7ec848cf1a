//! Degree-of-freedom labels at a node.

use core::fmt;
use core::str::FromStr;

/// One nodal degree of freedom: a translation (m) along, or a rotation (rad)
/// about, a global axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Dof {
    /// Translation along x (m).
    X,
    /// Translation along y (m).
    Y,
    /// Translation along z (m).
    Z,
    /// Rotation about x (rad).
    Rx,
    /// Rotation about y (rad).
    Ry,
    /// Rotation about z (rad).
    Rz,
}

impl Dof {
    /// All six labels in the conventional order x, y, z, rx, ry, rz.
    pub const ALL: [Dof; 6] = [Dof::X, Dof::Y, Dof::Z, Dof::Rx, Dof::Ry, Dof::Rz];

    /// Lower-case label: `"x"`, `"y"`, `"z"`, `"rx"`, `"ry"`, `"rz"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Dof::X => "x",
            Dof::Y => "y",
            Dof::Z => "z",
            Dof::Rx => "rx",
            Dof::Ry => "ry",
            Dof::Rz => "rz",
        }
    }

    /// True for rotations (rx, ry, rz).
    pub fn is_rotation(self) -> bool {
        matches!(self, Dof::Rx | Dof::Ry | Dof::Rz)
    }

    /// Position 0..6 in [`Dof::ALL`] (the T1..R3 component order of FE files).
    pub fn component(self) -> usize {
        self as usize
    }
}

impl fmt::Display for Dof {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A label that is not one of x, y, z, rx, ry, rz.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParseDofError(pub String);

impl fmt::Display for ParseDofError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown DOF label {:?}: expected one of x, y, z, rx, ry, rz", self.0)
    }
}

impl core::error::Error for ParseDofError {}

impl FromStr for Dof {
    type Err = ParseDofError;

    /// Accepts `x y z rx ry rz` in any case, and the FE names `tx ty tz`
    /// and `t1 t2 t3 r1 r2 r3`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "x" | "tx" | "t1" => Ok(Dof::X),
            "y" | "ty" | "t2" => Ok(Dof::Y),
            "z" | "tz" | "t3" => Ok(Dof::Z),
            "rx" | "r1" => Ok(Dof::Rx),
            "ry" | "r2" => Ok(Dof::Ry),
            "rz" | "r3" => Ok(Dof::Rz),
            _ => Err(ParseDofError(s.to_string())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_prints_every_label() {
        for d in Dof::ALL {
            assert_eq!(d.as_str().parse::<Dof>().unwrap(), d);
            assert_eq!(d.as_str().to_uppercase().parse::<Dof>().unwrap(), d);
        }
        assert_eq!("T2".parse::<Dof>().unwrap(), Dof::Y);
        assert_eq!("r3".parse::<Dof>().unwrap(), Dof::Rz);
        assert!("w".parse::<Dof>().is_err());
        assert_eq!(Dof::Rz.component(), 5);
        assert!(Dof::Ry.is_rotation() && !Dof::Z.is_rotation());
    }
}
