//! Actuators, disturbances and sensors: weighted sets of (node, DOF).

use crate::error::{name_enum, ArgumentError};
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

impl PatternEntry {
    /// The rule for an entry's weight: finite and non-zero (a zero weight
    /// is an entry that does nothing, most likely a typo).
    pub fn check_weight(&self) -> Result<(), ArgumentError> {
        nonzero_finite("weight", self.weight)
    }
}

/// `value` of `arg` is finite and non-zero.
fn nonzero_finite(arg: &'static str, value: f64) -> Result<(), ArgumentError> {
    ArgumentError::check_finite(arg, &[value])?;
    if value == 0.0 {
        return Err(ArgumentError::out_of_range(arg, value, "non-zero"));
    }
    Ok(())
}

/// The rule for the names of one list of patterns (`arg`: "actuators",
/// "disturbances" or "sensors"): each name once, since results, reports
/// and the CLI's outputs are keyed by name.
pub fn check_unique_names<'a>(
    arg: &'static str,
    names: impl IntoIterator<Item = &'a str>,
) -> Result<(), ArgumentError> {
    let names: Vec<&str> = names.into_iter().collect();
    for (k, name) in names.iter().enumerate() {
        if names[..k].contains(name) {
            return Err(ArgumentError::out_of_range(
                arg,
                format!("two entries named {name:?}"),
                "a different name for each",
            ));
        }
    }
    Ok(())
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
    /// The rule for a sensor's gain: finite and non-zero (a zero gain
    /// reads nothing).
    pub fn check_gain(gain: f64) -> Result<(), ArgumentError> {
        nonzero_finite("gain", gain)
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_weights_and_gains_and_repeated_names_are_refused_by_name() {
        let e = PatternEntry {
            node: 3,
            dof: Dof::Y,
            weight: 0.0,
        };
        assert_eq!(e.check_weight().unwrap_err().arg(), "weight");
        assert!(PatternEntry { weight: -2.0, ..e }.check_weight().is_ok());
        assert_eq!(Sensor::check_gain(0.0).unwrap_err().arg(), "gain");
        assert_eq!(Sensor::check_gain(f64::NAN).unwrap_err().arg(), "gain");
        assert!(Sensor::check_gain(-1e3).is_ok());
        let err = check_unique_names("sensors", ["a", "b", "a"]).unwrap_err();
        assert_eq!(err.arg(), "sensors");
        assert!(err.to_string().contains("\"a\""), "{err}");
        assert!(check_unique_names("sensors", ["a", "b"]).is_ok());
    }
}
