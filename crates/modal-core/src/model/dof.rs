//! Degree-of-freedom labels at a node.

use crate::error::name_enum;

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

    /// True for rotations (rx, ry, rz).
    pub fn is_rotation(self) -> bool {
        matches!(self, Dof::Rx | Dof::Ry | Dof::Rz)
    }

    /// Position 0..6 in [`Dof::ALL`] (the T1..R3 component order of FE files).
    pub fn component(self) -> usize {
        self as usize
    }
}

// `as_str` gives the lower-case label ("x" .. "rz"); parsing accepts any
// case and the FE names `tx ty tz` and `t1 t2 t3 r1 r2 r3`.
name_enum!(Dof, "dof", {
    X => "x" | "tx" | "t1",
    Y => "y" | "ty" | "t2",
    Z => "z" | "tz" | "t3",
    Rx => "rx" | "r1",
    Ry => "ry" | "r2",
    Rz => "rz" | "r3",
});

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
        let e = "w".parse::<Dof>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "`dof`: unknown \"w\", expected \"x\", \"y\", \"z\", \"rx\", \"ry\" or \"rz\""
        );
        assert_eq!(Dof::Ry.to_string(), "ry");
        assert_eq!(Dof::Rz.component(), 5);
        assert!(Dof::Ry.is_rotation() && !Dof::Z.is_rotation());
    }
}
