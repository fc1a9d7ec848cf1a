//! The case file (TOML): what to model, where the actuators, disturbances
//! and sensors are, which controllers to compare, and how to simulate.
//!
//! Unknown keys are errors. Every error names the file, the line and the
//! key, and says what was expected. The schema is documented in
//! `docs/case-files.md`; the built-in examples (`modalspace examples`) are
//! complete case files.

use crate::error::CliError;
use modal_core::model::{Dof, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PatternEntry, PlantSpec, Quantity, Sensor};
use modal_core::structures::{
    simply_supported_beam, AnalyticBeamOptions, Beam, BeamTheory, EndCondition, FeBeam, Material, RectangularSection,
};
use serde::Deserialize;
use std::path::Path;

/// A whole case file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Title shown in reports.
    #[serde(default)]
    pub title: Option<String>,
    /// The structure and its modes.
    pub model: ModelSection,
    /// Control inputs.
    #[serde(default)]
    pub actuators: Vec<PatternSpec>,
    /// Disturbance inputs.
    #[serde(default)]
    pub disturbances: Vec<PatternSpec>,
    /// Measurements.
    #[serde(default)]
    pub sensors: Vec<SensorSpec>,
    /// Controlled modes, controllers and observer.
    #[serde(default)]
    pub control: Option<ControlSection>,
    /// Step-response simulation settings.
    #[serde(default)]
    pub simulation: Option<SimulationSection>,
    /// Free-text notes carried into the summary.
    #[serde(default)]
    pub notes: Vec<String>,
}

/// Step-response simulation: a 1 N step on the first disturbance.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSection {
    /// Fixed step (s).
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    /// Duration (s).
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// Integrator: "ode1" .. "ode5", "ode8".
    #[serde(default = "default_solver")]
    pub solver: String,
}

fn default_dt() -> f64 {
    1e-4
}
fn default_duration() -> f64 {
    0.5
}
fn default_solver() -> String {
    "ode4".into()
}

/// The model source.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "source", rename_all = "kebab-case")]
pub enum ModelSection {
    /// The analytic simply supported Euler-Bernoulli beam.
    Beam {
        #[serde(flatten)]
        beam: BeamParams,
        /// Number of equally spaced nodes (ids 1..n).
        #[serde(default = "default_nodes")]
        n_nodes: usize,
        /// Carry slopes (rz) beside deflections (y).
        #[serde(default)]
        rotations: bool,
        #[serde(flatten)]
        modes: ModeParams,
    },
    /// The FE beam in bending.
    FeBeam {
        #[serde(flatten)]
        beam: BeamParams,
        /// Number of elements (nodes 1..n+1).
        #[serde(default = "default_elements")]
        n_elements: usize,
        /// "timoshenko" or "euler-bernoulli".
        #[serde(default = "default_theory")]
        theory: String,
        /// Shear correction factor (Timoshenko).
        #[serde(default = "default_shear")]
        shear_factor: f64,
        /// Support at node 1: "pinned", "clamped", "free".
        #[serde(default = "default_end")]
        left: String,
        /// Support at the last node.
        #[serde(default = "default_end")]
        right: String,
        #[serde(flatten)]
        modes: ModeParams,
    },
}

/// Beam geometry and material (SI units).
#[derive(Debug, Deserialize)]
pub struct BeamParams {
    /// Length (m).
    #[serde(default = "default_length")]
    pub length_m: f64,
    /// Width (m).
    #[serde(default = "default_width")]
    pub width_m: f64,
    /// Height (m).
    #[serde(default = "default_height")]
    pub height_m: f64,
    /// Young's modulus (Pa).
    #[serde(default = "default_e")]
    pub youngs_modulus_pa: f64,
    /// Density (kg/m^3).
    #[serde(default = "default_rho")]
    pub density_kg_m3: f64,
    /// Poisson's ratio.
    #[serde(default = "default_nu")]
    pub poisson_ratio: f64,
}

/// Modes to keep and their damping.
#[derive(Debug, Deserialize)]
pub struct ModeParams {
    /// Number of modes computed / kept.
    #[serde(default = "default_modes")]
    pub n_modes: usize,
    /// Damping ratio of every mode, or one per mode.
    #[serde(default = "default_damping")]
    pub damping: OneOrMany,
}

/// A scalar or a list.
#[derive(Debug, Deserialize, Clone)]
#[serde(untagged)]
pub enum OneOrMany {
    /// One value for all.
    One(f64),
    /// One value each.
    Many(Vec<f64>),
}

impl OneOrMany {
    /// The values as a list.
    pub fn values(&self) -> Vec<f64> {
        match self {
            OneOrMany::One(v) => vec![*v],
            OneOrMany::Many(v) => v.clone(),
        }
    }
}

/// An actuator or disturbance: a point load or weighted entries.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatternSpec {
    /// Name (default: "dof@node").
    #[serde(default)]
    pub name: Option<String>,
    /// Node id of a point load.
    #[serde(default)]
    pub node: Option<u64>,
    /// DOF of a point load.
    #[serde(default)]
    pub dof: Option<String>,
    /// Weighted entries [[node, "dof", weight], ...] instead of node/dof.
    #[serde(default)]
    pub entries: Option<Vec<(u64, String, f64)>>,
    /// Force limit |F| <= limit (N), actuators only.
    #[serde(default)]
    pub limit_n: Option<f64>,
}

/// A sensor.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    /// Name (default: "quantity:dof@node").
    #[serde(default)]
    pub name: Option<String>,
    /// Node id.
    #[serde(default)]
    pub node: Option<u64>,
    /// DOF label.
    #[serde(default)]
    pub dof: Option<String>,
    /// "displacement", "velocity" or "acceleration".
    pub quantity: String,
    /// Gain (output per SI unit).
    #[serde(default = "default_gain")]
    pub gain: f64,
    /// Weighted entries instead of node/dof.
    #[serde(default)]
    pub entries: Option<Vec<(u64, String, f64)>>,
}

/// Controlled modes, controllers to compare, observer.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSection {
    /// Controlled mode numbers.
    pub modes: Vec<u32>,
    /// Controllers to compare with the open loop.
    #[serde(default)]
    pub controllers: Vec<ControllerSpec>,
    /// Observer; none means true-state feedback (a reference run).
    #[serde(default)]
    pub observer: Option<ObserverSpec>,
}

/// One controller design.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "kebab-case")]
pub enum ControllerSpec {
    /// IMSC pole placement.
    ImscPolePlacement {
        /// Target damping ratio (one, or one per controlled mode).
        #[serde(default = "default_target")]
        damping: OneOrMany,
        /// "natural" (keep undamped frequency) or "damped" (thesis eq. 4.13).
        #[serde(default = "default_keep")]
        keep: String,
    },
    /// IMSC steady-state optimal (Meirovitch).
    ImscOptimal {
        /// Control weight R; a list is a sweep (one design each).
        #[serde(default = "default_r")]
        r: OneOrMany,
    },
    /// Coupled pole placement on the controlled modal state.
    CoupledPolePlacement {
        /// Target damping ratio (one, or one per controlled mode).
        #[serde(default = "default_target")]
        damping: OneOrMany,
    },
}

/// The observer.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "kebab-case")]
pub enum ObserverSpec {
    /// Luenberger with poles `factor` times the plant's on `modes`
    /// (default: the controlled modes).
    Luenberger {
        /// Pole factor.
        #[serde(default = "default_factor")]
        factor: f64,
        /// Observed modes (must include the controlled ones).
        #[serde(default)]
        modes: Option<Vec<u32>>,
    },
}

fn default_nodes() -> usize {
    21
}
fn default_elements() -> usize {
    20
}
fn default_theory() -> String {
    "timoshenko".into()
}
fn default_shear() -> f64 {
    5.0 / 6.0
}
fn default_end() -> String {
    "pinned".into()
}
fn default_length() -> f64 {
    1.0
}
fn default_width() -> f64 {
    0.1
}
fn default_height() -> f64 {
    0.01
}
fn default_e() -> f64 {
    70e9
}
fn default_rho() -> f64 {
    2700.0
}
fn default_nu() -> f64 {
    0.33
}
fn default_modes() -> usize {
    6
}
fn default_damping() -> OneOrMany {
    OneOrMany::One(0.01)
}
fn default_gain() -> f64 {
    1.0
}
fn default_target() -> OneOrMany {
    OneOrMany::One(std::f64::consts::FRAC_1_SQRT_2)
}
fn default_keep() -> String {
    "natural".into()
}
fn default_r() -> OneOrMany {
    OneOrMany::One(1e-3)
}
fn default_factor() -> f64 {
    5.0
}

/// 1-based line of byte offset `pos` in `text`.
fn line_of(text: &str, pos: usize) -> usize {
    text[..pos.min(text.len())].bytes().filter(|&b| b == b'\n').count() + 1
}

impl Case {
    /// Parses a case file's text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, CliError> {
        toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| line_of(text, s.start));
            let msg = e.message().trim().to_string();
            match line {
                Some(l) => CliError::Input(format!("{origin}:{l}: {msg}")),
                None => CliError::Input(format!("{origin}: {msg}")),
            }
        })
    }

    /// Reads and parses a case file.
    pub fn read(path: &Path) -> Result<Self, CliError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::Input(format!("{}: cannot read the case file: {e}", path.display())))?;
        Self::parse(&text, &path.display().to_string())
    }
}

fn parse_dof(s: &str, what: &str) -> Result<Dof, CliError> {
    s.parse::<Dof>().map_err(|e| CliError::Input(format!("{what}: {e}")))
}

fn entries(
    node: Option<u64>,
    dof: &Option<String>,
    list: &Option<Vec<(u64, String, f64)>>,
    what: &str,
) -> Result<Vec<PatternEntry>, CliError> {
    match (node, dof, list) {
        (Some(node), Some(d), None) => Ok(vec![PatternEntry {
            node,
            dof: parse_dof(d, what)?,
            weight: 1.0,
        }]),
        (None, None, Some(list)) => list
            .iter()
            .map(|(node, d, weight)| {
                Ok(PatternEntry {
                    node: *node,
                    dof: parse_dof(d, what)?,
                    weight: *weight,
                })
            })
            .collect(),
        _ => Err(CliError::Input(format!(
            "{what}: give either `node` and `dof`, or `entries = [[node, \"dof\", weight], ...]`"
        ))),
    }
}

/// The built model and plant of a case.
pub struct Built {
    /// The modal model.
    pub model: ModalModel,
    /// The plant with every modelled mode.
    pub plant: ModalPlant,
    /// Actuator force limits (N), one per actuator (infinite = none).
    pub limits_n: Vec<f64>,
    /// Where the model came from, for reports.
    pub model_description: String,
}

fn beam_of(p: &BeamParams) -> Beam {
    Beam {
        length_m: p.length_m,
        section: RectangularSection {
            width_m: p.width_m,
            height_m: p.height_m,
        },
        material: Material {
            youngs_modulus_pa: p.youngs_modulus_pa,
            density_kg_m3: p.density_kg_m3,
            poisson_ratio: p.poisson_ratio,
        },
    }
}

fn end(s: &str, key: &str) -> Result<EndCondition, CliError> {
    match s {
        "pinned" => Ok(EndCondition::Pinned),
        "clamped" => Ok(EndCondition::Clamped),
        "free" => Ok(EndCondition::Free),
        _ => Err(CliError::Input(format!(
            "model.{key}: expected \"pinned\", \"clamped\" or \"free\", got {s:?}"
        ))),
    }
}

fn damped(mut model: ModalModel, damping: &OneOrMany) -> Result<ModalModel, CliError> {
    let z = damping.values();
    let modes = model.mode_numbers().to_vec();
    match z.len() {
        1 => model.set_damping_all(z[0]),
        n if n == modes.len() => modes.iter().zip(&z).try_for_each(|(&m, &v)| model.set_damping(m, v)),
        n => {
            return Err(CliError::Input(format!(
                "model.damping: expected 1 or {} values, got {n}",
                modes.len()
            )))
        }
    }
    .map_err(|e| CliError::Input(format!("model.damping: {e}")))?;
    Ok(model)
}

impl Case {
    /// Builds the model and the plant (every modelled mode). `_base` is the
    /// case file's folder, for relative model paths.
    pub fn build(&self, _base: &Path) -> Result<Built, CliError> {
        let (model, description) = match &self.model {
            ModelSection::Beam {
                beam,
                n_nodes,
                rotations,
                modes,
            } => {
                let opts = AnalyticBeamOptions {
                    n_modes: modes.n_modes,
                    n_nodes: *n_nodes,
                    damping: 0.0,
                    rotations: *rotations,
                };
                let m =
                    simply_supported_beam(&beam_of(beam), &opts).map_err(|e| CliError::Input(format!("model: {e}")))?;
                (
                    damped(m, &modes.damping)?,
                    format!("analytic simply supported beam, {n_nodes} nodes"),
                )
            }
            ModelSection::FeBeam {
                beam,
                n_elements,
                theory,
                shear_factor,
                left,
                right,
                modes,
            } => {
                let theory = match theory.as_str() {
                    "timoshenko" => BeamTheory::Timoshenko {
                        shear_factor: *shear_factor,
                    },
                    "euler-bernoulli" => BeamTheory::EulerBernoulli,
                    t => {
                        return Err(CliError::Input(format!(
                            "model.theory: expected \"timoshenko\" or \"euler-bernoulli\", got {t:?}"
                        )))
                    }
                };
                let fe = FeBeam {
                    beam: beam_of(beam),
                    n_elements: *n_elements,
                    theory,
                    left: end(left, "left")?,
                    right: end(right, "right")?,
                };
                let m = fe
                    .solve(modes.n_modes, 0.0)
                    .map_err(|e| CliError::Input(format!("model: {e}")))?
                    .model;
                (damped(m, &modes.damping)?, format!("FE beam, {n_elements} elements"))
            }
        };
        let point_name = |name: &Option<String>, e: &[PatternEntry], prefix: &str| {
            name.clone()
                .unwrap_or_else(|| format!("{prefix}{}@{}", e[0].dof, e[0].node))
        };
        let mut actuators = Vec::new();
        let mut limits_n = Vec::new();
        for (k, a) in self.actuators.iter().enumerate() {
            let e = entries(a.node, &a.dof, &a.entries, &format!("actuators[{k}]"))?;
            actuators.push(LoadPattern::new(point_name(&a.name, &e, ""), e));
            let limit = a.limit_n.unwrap_or(f64::INFINITY);
            if limit.is_nan() || limit <= 0.0 {
                return Err(CliError::Input(format!(
                    "actuators[{k}].limit_n: expected > 0, got {limit}"
                )));
            }
            limits_n.push(limit);
        }
        let mut disturbances = Vec::new();
        for (k, a) in self.disturbances.iter().enumerate() {
            if a.limit_n.is_some() {
                return Err(CliError::Input(format!(
                    "disturbances[{k}].limit_n: force limits belong to actuators"
                )));
            }
            let e = entries(a.node, &a.dof, &a.entries, &format!("disturbances[{k}]"))?;
            disturbances.push(LoadPattern::new(point_name(&a.name, &e, ""), e));
        }
        let mut sensors = Vec::new();
        for (k, s) in self.sensors.iter().enumerate() {
            let what = format!("sensors[{k}]");
            let e = entries(s.node, &s.dof, &s.entries, &what)?;
            let quantity: Quantity = s
                .quantity
                .parse()
                .map_err(|m| CliError::Input(format!("{what}.quantity: {m}")))?;
            sensors.push(Sensor {
                name: point_name(&s.name, &e, &format!("{}:", quantity.as_str())),
                quantity,
                gain: s.gain,
                entries: e,
            });
        }
        let plant = ModalPlant::new(
            &model,
            &PlantSpec {
                modes: None,
                actuators: &actuators,
                disturbances: &disturbances,
                sensors: &sensors,
            },
        )
        .map_err(|e| CliError::Input(e.to_string()))?;
        Ok(Built {
            model,
            plant,
            limits_n,
            model_description: description,
        })
    }
}
