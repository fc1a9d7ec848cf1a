//! Actuators, disturbances and sensors: weighted sets of (node, DOF).

use crate::error::name_enum;
use crate::model::Dof;

/// One weighted entry of a pattern: `weight` at (node id, DOF).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatternEntry {
    /// User node id.
    pub node: u64,
    /// DOF at that node.
    pub dof: Dof,
    /// Weight (dimensionless): the load or reading at this DOF per unit of
    /// the pattern's input or output.
    pub weight: f64,
}

/// A load pattern: how one input (an actuator command or a disturbance, in N
/// or N m) spreads over the structure. A point force is one entry; a piezo
/// patch is a moment couple (two opposite rotation entries); a distributed
/// load is many entries.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadPattern {
    /// Name shown in reports.
    pub name: String,
    /// Weighted (node, DOF) entries.
    pub entries: Vec<PatternEntry>,
}

impl LoadPattern {
    /// A pattern from explicit entries.
    pub fn new(name: impl Into<String>, entries: Vec<PatternEntry>) -> Self {
        Self {
            name: name.into(),
            entries,
        }
    }

    /// A unit point force (N) or moment (N m) at (node, dof).
    pub fn point(name: impl Into<String>, node: u64, dof: Dof) -> Self {
        Self::new(name, vec![PatternEntry { node, dof, weight: 1.0 }])
    }

    /// A moment couple: +1 N m about `dof` at `node_a` and -1 N m at
    /// `node_b` (the load of a piezo patch between the two nodes).
    pub fn moment_couple(name: impl Into<String>, node_a: u64, node_b: u64, dof: Dof) -> Self {
        Self::new(
            name,
            vec![
                PatternEntry {
                    node: node_a,
                    dof,
                    weight: 1.0,
                },
                PatternEntry {
                    node: node_b,
                    dof,
                    weight: -1.0,
                },
            ],
        )
    }
}

/// What a sensor measures at its pattern.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Displacement (m or rad).
    Displacement,
    /// Velocity (m/s or rad/s).
    Velocity,
    /// Acceleration (m/s^2 or rad/s^2).
    Acceleration,
}

// `as_str` gives the lower-case name; parsing also accepts `disp`/`d`,
// `vel`/`v`, `acc`/`a`.
name_enum!(Quantity, "quantity", {
    Displacement => "displacement" | "disp" | "d",
    Velocity => "velocity" | "vel" | "v",
    Acceleration => "acceleration" | "acc" | "a",
});

/// A sensor: output = gain * (quantity of the weighted sum of its entries).
#[derive(Clone, Debug, PartialEq)]
pub struct Sensor {
    /// Name shown in reports.
    pub name: String,
    /// Measured quantity.
    pub quantity: Quantity,
    /// Gain (output units per m, m/s or m/s^2; 1 gives SI units).
    pub gain: f64,
    /// Weighted (node, DOF) entries; one entry for a point sensor.
    pub entries: Vec<PatternEntry>,
}

impl Sensor {
    /// A unit-gain point sensor at (node, dof).
    pub fn point(name: impl Into<String>, node: u64, dof: Dof, quantity: Quantity) -> Self {
        Self {
            name: name.into(),
            quantity,
            gain: 1.0,
            entries: vec![PatternEntry { node, dof, weight: 1.0 }],
        }
    }
}
