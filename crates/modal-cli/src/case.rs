//! The case file (TOML): what to model, where the actuators, disturbances
//! and sensors are, which controllers to compare, how to simulate and what
//! to write.
//!
//! Unknown keys are errors. Every error names the file, the line and the
//! key, and says what was expected: syntax and type errors through the TOML
//! spans, errors found while building (unknown node, uncontrollable mode)
//! through [`Case::err`]. The schema is documented in `docs/cli.md`; the
//! built-in examples (`modalspace examples`) are complete case files.

use crate::error::CliError;
use modal_core::analysis::filters::{BandKind, Butterworth, FilterError};
use modal_core::analysis::robust::DistributionKind;
use modal_core::design::allocation::AllocationMethod;
use modal_core::design::force_limit::FamilyName;
use modal_core::design::imsc::KeptFrequency;
use modal_core::error::ArgumentError;
use modal_core::model::{Dof, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PatternEntry, PlantSpec, Quantity, Sensor};
use modal_core::sim::{ChirpKind, Method, Signal};
use modal_core::structures::{
    simply_supported_beam, AnalyticBeamOptions, Beam, BeamTheory, EndCondition, FeBeam, Material, RectangularSection,
};
use serde::{Deserialize, Deserializer};
use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;
use std::str::FromStr;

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
    /// Time simulation settings and runs.
    #[serde(default)]
    pub simulation: Option<SimulationSection>,
    /// Frequency response settings.
    #[serde(default)]
    pub frf: Option<FrfSection>,
    /// What `--out` writes.
    #[serde(default)]
    pub output: Option<OutputSection>,
    /// Model error for `modalspace robust` (and the warnings of `run`/`check`).
    #[serde(default)]
    pub robustness: Option<RobustnessSection>,
    /// Free-text notes carried into the summary.
    #[serde(default)]
    pub notes: Vec<String>,
    /// The file's name, for [`Case::message`].
    #[serde(skip)]
    origin: String,
    /// The line of every key and array element of the file ("model.n_modes",
    /// "actuators[1]", "control.observer.sensor_noise"), for
    /// [`Case::line_of_key`].
    #[serde(skip)]
    lines: HashMap<String, usize>,
    /// `--strict`: a model file the reader finds incomplete (fewer records
    /// than its own structure implies) is an error, not a warning.
    #[serde(skip)]
    pub strict: bool,
}

/// Time simulation: every run drives the open loop and each controller.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSection {
    /// Fixed step (s).
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    /// Duration (s).
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// Integrator: "ode1" .. "ode5", "ode8" (default "ode4").
    #[serde(default = "default_solver", deserialize_with = "de_solver")]
    pub solver: Method,
    /// The runs; none means one 1 N step on the first disturbance.
    #[serde(default)]
    pub runs: Vec<RunSpec>,
}

/// One simulated scenario: a signal on one disturbance input.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Name (file names, reports).
    pub name: String,
    /// Disturbance name (default: the first).
    #[serde(default)]
    pub disturbance: Option<String>,
    /// The signal.
    pub signal: SignalSpec,
}

/// A disturbance signal (forces in N, times in s, frequencies in Hz).
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "kebab-case")]
pub enum SignalSpec {
    /// `amplitude_n` from `t0_s` on.
    Step {
        /// Height (N).
        #[serde(default = "one")]
        amplitude_n: f64,
        /// Start (s).
        #[serde(default)]
        t0_s: f64,
    },
    /// A Dirac impulse of `area_ns` (N s) at `t0_s`.
    Impulse {
        /// Area (N s).
        #[serde(default = "one")]
        area_ns: f64,
        /// Time (s).
        #[serde(default)]
        t0_s: f64,
    },
    /// A sine.
    Sine {
        /// Amplitude (N).
        #[serde(default = "one")]
        amplitude_n: f64,
        /// Frequency (Hz).
        frequency_hz: f64,
        /// Phase (rad).
        #[serde(default)]
        phase_rad: f64,
    },
    /// A swept sine from f0_hz to f1_hz over `sweep_s` (default: the run).
    Chirp {
        /// Amplitude (N).
        #[serde(default = "one")]
        amplitude_n: f64,
        /// Start frequency (Hz).
        f0_hz: f64,
        /// End frequency (Hz).
        f1_hz: f64,
        /// Sweep duration (s); default the simulation duration.
        #[serde(default)]
        sweep_s: Option<f64>,
        /// "linear" (default) or "log".
        #[serde(default = "default_law", deserialize_with = "de_law")]
        law: ChirpKind,
    },
    /// Band-limited white noise (seeded, reproducible).
    Noise {
        /// Two-sided power spectral density (N^2 s).
        psd_n2s: f64,
        /// Hold time (s); default the simulation step.
        #[serde(default)]
        sample_time_s: Option<f64>,
        /// Seed.
        #[serde(default)]
        seed: u64,
    },
}

/// Frequency-response grid.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrfSection {
    /// Lowest frequency (Hz); default half the first mode's.
    #[serde(default)]
    pub f0_hz: Option<f64>,
    /// Highest frequency (Hz); default 1.5 times the last mode's.
    #[serde(default)]
    pub f1_hz: Option<f64>,
    /// Number of log-spaced points.
    #[serde(default = "default_points")]
    pub points: usize,
}

/// What `--out DIR` writes besides summary.json.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Time series as CSV (one file per run).
    #[serde(default = "yes")]
    pub csv: bool,
    /// Time series as NPZ (one file per run).
    #[serde(default = "yes")]
    pub npz: bool,
    /// Plots as SVG and PNG.
    #[serde(default = "yes")]
    pub plots: bool,
    /// Keep every `decimation`-th sample in the written time series.
    #[serde(default = "one_usize")]
    pub decimation: usize,
}

impl Default for OutputSection {
    fn default() -> Self {
        Self {
            csv: true,
            npz: true,
            plots: true,
            decimation: 1,
        }
    }
}

/// One kind of model error: a bound (uniform on [-bound, bound]) or a
/// table with a distribution.
#[derive(Clone, Debug)]
pub enum ErrorSpec {
    /// Uniform on [-bound, bound].
    Bound(f64),
    /// `{ bound = .., distribution = "uniform" | "normal", sigma = .. }`.
    Table(ErrorTable),
}

/// The table form of [`ErrorSpec`].
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErrorTable {
    /// Largest |error| (normal: default 3 sigma).
    #[serde(default)]
    pub bound: Option<f64>,
    /// "uniform" (default) or "normal".
    #[serde(default, deserialize_with = "de_distribution")]
    pub distribution: DistributionKind,
    /// Standard deviation of a normal distribution.
    #[serde(default)]
    pub sigma: Option<f64>,
}

impl<'de> Deserialize<'de> for ErrorSpec {
    /// A number or a table, the table read in place (not buffered as an
    /// untagged enum would), so its errors keep their line and key.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = ErrorSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a bound or a table { bound, distribution, sigma }")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<ErrorSpec, E> {
                Ok(ErrorSpec::Bound(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<ErrorSpec, E> {
                Ok(ErrorSpec::Bound(v as f64))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<ErrorSpec, A::Error> {
                ErrorTable::deserialize(serde::de::value::MapAccessDeserializer::new(map)).map(ErrorSpec::Table)
            }
        }
        d.deserialize_any(Visit)
    }
}

/// `[robustness]`: how far the structure may be from the model, and the
/// Monte-Carlo settings of `modalspace robust`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustnessSection {
    /// Relative natural-frequency error per mode.
    #[serde(default)]
    pub frequency: Option<ErrorSpec>,
    /// Relative damping-ratio error per mode.
    #[serde(default)]
    pub damping: Option<ErrorSpec>,
    /// Relative mode-shape error at the actuators, per (mode, actuator).
    #[serde(default)]
    pub actuator_shape: Option<ErrorSpec>,
    /// Relative mode-shape error at the sensors, per (sensor, mode).
    #[serde(default)]
    pub sensor_shape: Option<ErrorSpec>,
    /// Relative actuator gain error.
    #[serde(default)]
    pub actuator_gain: Option<ErrorSpec>,
    /// Relative sensor gain error.
    #[serde(default)]
    pub sensor_gain: Option<ErrorSpec>,
    /// Actuator delay (s).
    #[serde(default)]
    pub delay_s: Option<ErrorSpec>,
    /// Modes of the model file or beam to add to every structure beyond
    /// `model.n_modes` (the model is built again with this many modes).
    #[serde(default)]
    pub residual_modes: Option<usize>,
    /// Monte-Carlo samples (default 1000).
    #[serde(default)]
    pub samples: Option<usize>,
    /// Seed (default 0).
    #[serde(default)]
    pub seed: Option<u64>,
    /// Frequency scalings searched for the shift margins (default [0.5, 2.0]).
    #[serde(default)]
    pub shift_range: Option<[f64; 2]>,
    /// Sample time (s) of the runtime controller: the sampled loop's
    /// verdict, exact delay and delay margin join the analysis.
    #[serde(default)]
    pub sample_time_s: Option<f64>,
}

/// The model source and its parameters: one flat table so every key keeps
/// its line in error messages. Keys that do not apply to `source` are
/// errors too (checked in [`Case::build`]).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    /// "beam" (analytic simply supported), "fe-beam", "bracket" (the built-in
    /// CalculiX bracket) or "file".
    #[serde(deserialize_with = "de_source")]
    pub source: ModelSource,
    /// Model file (UFF, Nastran .pch/.f06, CalculiX .frd, NPZ, JSON, CSV),
    /// relative to the case file (`source = "file"`).
    #[serde(default)]
    pub path: Option<String>,
    /// Length (m).
    #[serde(default)]
    pub length_m: Option<f64>,
    /// Width (m).
    #[serde(default)]
    pub width_m: Option<f64>,
    /// Height (m).
    #[serde(default)]
    pub height_m: Option<f64>,
    /// Young's modulus (Pa).
    #[serde(default)]
    pub youngs_modulus_pa: Option<f64>,
    /// Density (kg/m^3).
    #[serde(default)]
    pub density_kg_m3: Option<f64>,
    /// Poisson's ratio.
    #[serde(default)]
    pub poisson_ratio: Option<f64>,
    /// Analytic beam: number of equally spaced nodes (ids 1..n).
    #[serde(default)]
    pub n_nodes: Option<usize>,
    /// Analytic beam: carry slopes (rz) beside deflections (y).
    #[serde(default)]
    pub rotations: Option<bool>,
    /// FE beam: number of elements (nodes 1..n+1).
    #[serde(default)]
    pub n_elements: Option<usize>,
    /// FE beam: "timoshenko" (default) or "euler-bernoulli".
    #[serde(default, deserialize_with = "de_theory")]
    pub theory: Option<BeamTheory>,
    /// FE beam: shear correction factor (Timoshenko).
    #[serde(default)]
    pub shear_factor: Option<f64>,
    /// FE beam: support at node 1: "pinned" (default), "clamped", "free".
    #[serde(default, deserialize_with = "de_left")]
    pub left: Option<EndCondition>,
    /// FE beam: support at the last node.
    #[serde(default, deserialize_with = "de_right")]
    pub right: Option<EndCondition>,
    /// Number of modes computed (beams) or kept (files, lowest first).
    #[serde(default)]
    pub n_modes: Option<usize>,
    /// Damping ratio of every mode, or one per mode (default 0.01).
    #[serde(default)]
    pub damping: Option<OneOrMany>,
}

/// Where the model comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelSource {
    /// The analytic simply supported beam.
    Beam,
    /// The finite-element beam.
    FeBeam,
    /// The built-in CalculiX bracket.
    Bracket,
    /// A model file (`path`).
    File,
}

impl ModelSource {
    /// The name and the keys of [model] the source accepts (besides `source`).
    fn entry(self) -> &'static (ModelSource, &'static str, &'static [&'static str]) {
        MODEL_KEYS
            .iter()
            .find(|e| e.0 == self)
            .expect("every source has its keys")
    }
}

impl FromStr for ModelSource {
    type Err = ArgumentError;

    fn from_str(s: &str) -> Result<Self, ArgumentError> {
        MODEL_KEYS.iter().find(|e| e.1 == s).map(|e| e.0).ok_or_else(|| {
            let names: Vec<&str> = MODEL_KEYS.iter().map(|e| e.1).collect();
            ArgumentError::unknown_name("source", s, &names)
        })
    }
}

/// Each source, its name and the keys of [model] it accepts (besides `source`).
const MODEL_KEYS: &[(ModelSource, &str, &[&str])] = &[
    (
        ModelSource::Beam,
        "beam",
        &[
            "length_m",
            "width_m",
            "height_m",
            "youngs_modulus_pa",
            "density_kg_m3",
            "poisson_ratio",
            "n_nodes",
            "rotations",
            "n_modes",
            "damping",
        ],
    ),
    (
        ModelSource::FeBeam,
        "fe-beam",
        &[
            "length_m",
            "width_m",
            "height_m",
            "youngs_modulus_pa",
            "density_kg_m3",
            "poisson_ratio",
            "n_elements",
            "theory",
            "shear_factor",
            "left",
            "right",
            "n_modes",
            "damping",
        ],
    ),
    (ModelSource::Bracket, "bracket", &["n_modes", "damping"]),
    (ModelSource::File, "file", &["path", "n_modes", "damping"]),
];

impl ModelSection {
    /// The keys given (besides `source`).
    fn given(&self) -> Vec<&'static str> {
        let present = [
            ("path", self.path.is_some()),
            ("length_m", self.length_m.is_some()),
            ("width_m", self.width_m.is_some()),
            ("height_m", self.height_m.is_some()),
            ("youngs_modulus_pa", self.youngs_modulus_pa.is_some()),
            ("density_kg_m3", self.density_kg_m3.is_some()),
            ("poisson_ratio", self.poisson_ratio.is_some()),
            ("n_nodes", self.n_nodes.is_some()),
            ("rotations", self.rotations.is_some()),
            ("n_elements", self.n_elements.is_some()),
            ("theory", self.theory.is_some()),
            ("shear_factor", self.shear_factor.is_some()),
            ("left", self.left.is_some()),
            ("right", self.right.is_some()),
            ("n_modes", self.n_modes.is_some()),
            ("damping", self.damping.is_some()),
        ];
        present.iter().filter(|(_, p)| *p).map(|(k, _)| *k).collect()
    }
}

/// A scalar or a list.
#[derive(Debug, Clone)]
pub enum OneOrMany {
    /// One value for all.
    One(f64),
    /// One value each.
    Many(Vec<f64>),
}

impl<'de> Deserialize<'de> for OneOrMany {
    /// A number or a list of numbers, read in place (not buffered as an
    /// untagged enum would), so that a wrong type says what it found.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = OneOrMany;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or a list of numbers")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<OneOrMany, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(OneOrMany::Many(v))
            }
        }
        d.deserialize_any(Visit)
    }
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
    #[serde(default, deserialize_with = "de_dof")]
    pub dof: Option<Dof>,
    /// Weighted entries [[node, "dof", weight], ...] instead of node/dof.
    #[serde(default)]
    pub entries: Option<Vec<(u64, String, f64)>>,
    /// Force limit |F| <= limit (N), actuators only: the simulated force
    /// saturates there.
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
    #[serde(default, deserialize_with = "de_dof")]
    pub dof: Option<Dof>,
    /// "displacement", "velocity" or "acceleration".
    #[serde(deserialize_with = "de_quantity")]
    pub quantity: Quantity,
    /// Gain (output per SI unit).
    #[serde(default = "one")]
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
    /// Butterworth prefilter on every sensor signal before the observer.
    #[serde(default)]
    pub prefilter: Option<PrefilterSpec>,
    /// "saturate" or "qp": also simulate each run with the sampled observer
    /// controller (Ts = dt_s) whose modal force demand is allocated to the
    /// limited actuators by pseudo-inverse plus saturation and by the
    /// box-constrained QP, reporting both.
    #[serde(default, deserialize_with = "de_allocation")]
    pub allocation: Option<AllocationMethod>,
}

/// `[control.prefilter]`: a Butterworth filter on each sensor reading
/// inside the loop (analog in continuous runs and the spillover analysis).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrefilterSpec {
    /// "lowpass" or "bandpass".
    #[serde(rename = "type", deserialize_with = "de_band")]
    pub kind: BandKind,
    /// Prototype order (band-pass: 2 order poles).
    #[serde(default = "default_prefilter_order")]
    pub order: usize,
    /// -3 dB frequency (Hz), or [low_hz, high_hz] for a band-pass.
    pub cutoff_hz: OneOrMany,
}

fn default_prefilter_order() -> usize {
    2
}

impl PrefilterSpec {
    /// The filter, or (key leaf, message).
    pub fn butterworth(&self) -> Result<Butterworth, (&'static str, String)> {
        let f = self.cutoff_hz.values();
        let filter = match (self.kind, f.as_slice()) {
            (BandKind::LowPass, [fc]) => Butterworth::lowpass(self.order, *fc),
            (BandKind::BandPass, [lo, hi]) => Butterworth::bandpass(self.order, *lo, *hi),
            (BandKind::LowPass, _) => return Err(("cutoff_hz", format!("expected one frequency (Hz), got {f:?}"))),
            (BandKind::BandPass, _) => return Err(("cutoff_hz", format!("expected [low_hz, high_hz], got {f:?}"))),
        };
        filter.validate(None).map_err(|e| {
            let FilterError::Argument(a) = &e;
            let leaf = if a.arg() == "order" { "order" } else { "cutoff_hz" };
            (leaf, e.to_string())
        })?;
        Ok(filter)
    }

    /// "lowpass order 2, 50 Hz" or "bandpass order 2, 40-90 Hz".
    pub fn label(&self) -> String {
        let f: Vec<String> = self.cutoff_hz.values().iter().map(|v| format!("{v}")).collect();
        format!("Butterworth {} order {}, {} Hz", self.kind, self.order, f.join("-"))
    }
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
        /// "natural" (default: keep the undamped frequency) or "damped"
        /// (thesis eq. 4.13).
        #[serde(default, deserialize_with = "de_keep")]
        keep: KeptFrequency,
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
    /// Coupled LQR on the controlled modal state with the energy weighting
    /// Q = 1/2 blockdiag(Omega^2, I) (J).
    CoupledLqr {
        /// R: one value for every actuator, or one per actuator (1/N^2 J).
        #[serde(default = "default_r")]
        r: OneOrMany,
    },
    /// The most aggressive design of `family` whose simulated peak force
    /// (true-state feedback, run `run`) stays within `limit_n` (bisection).
    ForceLimited {
        /// "imsc-optimal", "coupled-lqr" (search R in [r_min, r_max]) or
        /// "imsc-pole-placement" (search the damping in [damping_min, damping_max]).
        #[serde(deserialize_with = "de_family")]
        family: FamilyName,
        /// Peak force limit per actuator (N).
        limit_n: f64,
        /// The simulation run whose disturbance is used (default: the first).
        #[serde(default)]
        run: Option<String>,
        /// Most aggressive R searched.
        #[serde(default = "default_r_min")]
        r_min: f64,
        /// Least aggressive R searched.
        #[serde(default = "default_r_max")]
        r_max: f64,
        /// Least aggressive damping target searched.
        #[serde(default = "default_damping_min")]
        damping_min: f64,
        /// Most aggressive damping target searched.
        #[serde(default = "default_damping_max")]
        damping_max: f64,
    },
}

fn default_r_min() -> f64 {
    1e-9
}
fn default_r_max() -> f64 {
    1.0
}
fn default_damping_min() -> f64 {
    0.01
}
fn default_damping_max() -> f64 {
    0.99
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
    /// Steady-state Kalman filter on `modes`: process noise through the
    /// disturbance inputs (N^2 s), sensor noise (sensor unit^2 s).
    Kalman {
        /// Process noise intensity, one or one per disturbance.
        #[serde(default = "one_many")]
        process_noise: OneOrMany,
        /// Sensor noise intensity, one or one per sensor.
        sensor_noise: OneOrMany,
        /// Observed modes (must include the controlled ones).
        #[serde(default)]
        modes: Option<Vec<u32>>,
    },
}

fn default_dt() -> f64 {
    1e-4
}
fn default_duration() -> f64 {
    0.5
}
fn default_solver() -> Method {
    Method::Rk4
}
fn default_law() -> ChirpKind {
    ChirpKind::Linear
}
fn default_points() -> usize {
    2000
}
fn yes() -> bool {
    true
}
fn one() -> f64 {
    1.0
}
fn one_usize() -> usize {
    1
}
fn one_many() -> OneOrMany {
    OneOrMany::One(1.0)
}
fn default_target() -> OneOrMany {
    OneOrMany::One(std::f64::consts::FRAC_1_SQRT_2)
}
fn default_r() -> OneOrMany {
    OneOrMany::One(1e-3)
}
fn default_factor() -> f64 {
    5.0
}

/// Reads a string `key` as a `T` by its name (`FromStr`): an unknown name
/// is an error at the value's span naming `key` and the known names,
/// located by [`Case::parse`].
fn by_name<'de, D: Deserializer<'de>, T: FromStr<Err = ArgumentError>>(d: D, key: &'static str) -> Result<T, D::Error> {
    let s = String::deserialize(d)?;
    s.parse()
        .map_err(|e: ArgumentError| serde::de::Error::custom(e.with_arg(key)))
}

/// The `deserialize_with` functions of the named fields: `fn(d) -> R`
/// reading `key` as `T` ([`by_name`]), `R` being `T` or `Option<T>`.
macro_rules! named_fields {
    ($($f:ident($key:literal) -> $r:ty as $t:ty;)*) => {$(
        fn $f<'de, D: Deserializer<'de>>(d: D) -> Result<$r, D::Error> {
            by_name::<D, $t>(d, $key).map(Into::into)
        }
    )*};
}

named_fields! {
    de_solver("solver") -> Method as Method;
    de_law("law") -> ChirpKind as ChirpKind;
    de_distribution("distribution") -> DistributionKind as DistributionKind;
    de_source("source") -> ModelSource as ModelSource;
    de_theory("theory") -> Option<BeamTheory> as BeamTheory;
    de_left("left") -> Option<EndCondition> as EndCondition;
    de_right("right") -> Option<EndCondition> as EndCondition;
    de_dof("dof") -> Option<Dof> as Dof;
    de_quantity("quantity") -> Quantity as Quantity;
    de_allocation("allocation") -> Option<AllocationMethod> as AllocationMethod;
    de_band("type") -> BandKind as BandKind;
    de_keep("keep") -> KeptFrequency as KeptFrequency;
    de_family("family") -> FamilyName as FamilyName;
}

/// Where the keys of a parsed document are: the line of every key and
/// array element, and the byte span of every value with its key.
struct KeyIndex {
    /// "model.n_modes", "actuators[1]" .. -> line.
    lines: HashMap<String, usize>,
    /// (span of the value, its key).
    values: Vec<(Range<usize>, String)>,
    /// Byte offsets of the text's line ends, for [`KeyIndex::line_of`].
    newlines: Vec<usize>,
}

impl KeyIndex {
    /// An empty index of `text`.
    fn new(text: &str) -> Self {
        Self {
            lines: HashMap::new(),
            values: Vec::new(),
            newlines: text
                .bytes()
                .enumerate()
                .filter(|&(_, b)| b == b'\n')
                .map(|(i, _)| i)
                .collect(),
        }
    }

    /// 1-based line of byte offset `pos` (a binary search: a case of
    /// 100 000 values is indexed in linear time).
    fn line_of(&self, pos: usize) -> usize {
        self.newlines.partition_point(|&n| n < pos) + 1
    }

    /// Records `here` (its line at `key_start`) and everything under its
    /// `value`: `path.key` at the key's own line (for a `[table]` or
    /// `[[array]]` header, the header naming it), `path[i]` at the
    /// element's line (an `[[array]]` element's header). Inline tables,
    /// dotted keys and arrays nest to any depth.
    fn add(&mut self, here: String, key_start: usize, value: &toml::Spanned<toml::de::DeValue<'_>>) {
        let line = self.line_of(key_start);
        self.lines.insert(here.clone(), line);
        self.values.push((value.span(), here.clone()));
        match value.get_ref() {
            toml::de::DeValue::Table(table) => {
                for (key, v) in table.iter() {
                    self.add(format!("{here}.{}", key.get_ref()), key.span().start, v);
                }
            }
            toml::de::DeValue::Array(array) => {
                for (i, v) in array.iter().enumerate() {
                    self.add(format!("{here}[{i}]"), v.span().start, v);
                }
            }
            _ => {}
        }
    }

    /// The key whose value spans exactly `span` (the span toml gives a
    /// value of the wrong type), the innermost if several do.
    fn key_of_value(&self, span: &Range<usize>) -> Option<&str> {
        self.values
            .iter()
            .filter(|(s, _)| s == span)
            .max_by_key(|(_, key)| key.len())
            .map(|(_, key)| key.as_str())
    }

    /// The key of the wrong-typed value a message of a buffered table (a
    /// tagged enum, whose errors carry the table's span) names: the first
    /// leaf, under the innermost key whose value holds `pos`, whose text is
    /// the literal of "invalid type: string \"x\"" / "integer `1`" /
    /// "boolean `true`". The key and the value's span.
    fn typed_value(&self, text: &str, pos: usize, msg: &str) -> Option<(&str, &Range<usize>)> {
        let found = msg.strip_prefix("invalid type: ")?;
        let literal = if let Some(rest) = found.strip_prefix("string ") {
            rest.split_once(", expected")?.0.to_string()
        } else {
            let (_, rest) = found.split_once('`')?;
            rest.split_once('`')?.0.to_string()
        };
        let (_, under) = self
            .values
            .iter()
            .filter(|(span, _)| span.contains(&pos))
            .min_by_key(|(span, key)| (span.len(), key.len()))?;
        self.values
            .iter()
            .find(|(span, key)| {
                key.starts_with(under.as_str()) && key != under && text.get(span.clone()) == Some(&literal)
            })
            .map(|(span, key)| (key.as_str(), span))
    }

    /// The value of a bad name ([`by_name`]'s "`leaf`: unknown \"x\", ...")
    /// at byte `pos`: the first `leaf` value whose text is the name under
    /// the innermost key whose value holds `pos` (the name itself, or the
    /// table read as a tagged enum, whose span toml gives; for an
    /// `[[array]]`, the array, spanning its first header). The located
    /// message and the value's span.
    fn named_value(&self, text: &str, pos: usize, msg: &str) -> Option<(String, &Range<usize>)> {
        let (leaf, rest) = msg.strip_prefix('`')?.split_once("`: ")?;
        let (_, under) = self
            .values
            .iter()
            .filter(|(span, _)| span.contains(&pos))
            .min_by_key(|(span, key)| (span.len(), key.len()))?;
        let (span, key) = self.values.iter().find(|(span, key)| {
            key.starts_with(under.as_str())
                && key.rsplit(['.', '[']).next() == Some(leaf)
                && rest.starts_with(&format!("unknown {}", &text[span.clone()]))
        })?;
        Some((format!("{key}: {rest}"), span))
    }
}

impl Case {
    /// Parses a case file's text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, CliError> {
        let mut index = KeyIndex::new(text);
        // A bad name ([`by_name`]) is reported at its own line and key.
        let located = |index: &KeyIndex, e: toml::de::Error| {
            let mut line = e.span().map(|s| index.line_of(s.start));
            let mut msg = e.message().trim().to_string();
            if let Some((named, span)) = e.span().and_then(|s| index.named_value(text, s.start, &msg)) {
                line = Some(index.line_of(span.start));
                msg = named;
            } else if let Some(key) = e.span().and_then(|s| index.key_of_value(&s)) {
                // A type error: the key whose value it is, or in a buffered
                // table the leaf whose text the message quotes.
                match e.span().and_then(|s| index.typed_value(text, s.start, &msg)) {
                    Some((leaf, span)) => {
                        line = Some(index.line_of(span.start));
                        msg = format!("{leaf}: {msg}");
                    }
                    None => msg = format!("{key}: {msg}"),
                }
            }
            match line {
                Some(l) => CliError::Input(format!("{origin}:{l}: {msg}")),
                None => CliError::Input(format!("{origin}: {msg}")),
            }
        };
        // One parse: the spanned document gives the key lines, then is
        // deserialized into the case.
        let document = toml::de::DeTable::parse(text).map_err(|e| located(&index, e))?;
        for (key, value) in document.get_ref().iter() {
            index.add(key.get_ref().to_string(), key.span().start, value);
        }
        let mut case = Case::deserialize(toml::de::Deserializer::from(document)).map_err(|e| located(&index, e))?;
        case.origin = origin.to_string();
        case.lines = index.lines;
        case.validate()?;
        Ok(case)
    }

    /// Reads and parses a case file.
    pub fn read(path: &Path) -> Result<Self, CliError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| CliError::Input(format!("{}: cannot read the case file: {e}", path.display())))?;
        Self::parse(&text, &path.display().to_string())
    }

    /// The line of `key` (e.g. "actuators[0].node", "model.n_modes",
    /// "control.controllers[1]", "control.observer.sensor_noise") in the
    /// case text, from the TOML parser's spans: the key's own line when
    /// found (inline tables and dotted keys included), else the line of its
    /// nearest enclosing table or array element that is in the file.
    pub fn line_of_key(&self, key: &str) -> Option<usize> {
        let mut path = key;
        loop {
            if let Some(&line) = self.lines.get(path) {
                return Some(line);
            }
            // Drop the last `.key` or `[i]`.
            path = &path[..path.rfind(['.', '['])?];
        }
    }

    /// `msg` prefixed by the file, the line of `key` and the key.
    pub fn err(&self, key: &str, msg: impl std::fmt::Display) -> CliError {
        CliError::Input(self.message(key, msg))
    }

    /// A modal-core error about `key`, located like [`Case::err`]: bad input
    /// (exit 2) or a failed computation (exit 1) as its
    /// [`kind`](modal_core::error::Classify::kind) says.
    pub fn core_err(&self, key: &str, e: &impl modal_core::error::Classify) -> CliError {
        CliError::from_kind(e.kind(), self.message(key, e))
    }

    /// A modal-core error raised while building or running the case, `what`
    /// (e.g. "simulation step") before its message. Bad input (exit 2) is
    /// located like [`Case::err`] at the case key of the core argument the
    /// message names first ([`CORE_ARGS`]), else at `key`; a failed
    /// computation (exit 1) is `what: message`.
    pub fn run_err(&self, key: &str, what: &str, e: &impl modal_core::error::Classify) -> CliError {
        if e.kind() == modal_core::error::ErrorKind::Computation {
            return CliError::Computation(format!("{what}: {e}"));
        }
        let text = e.to_string();
        let named = text.strip_prefix('`').and_then(|r| r.split_once('`')).map(|(a, _)| a);
        let key = named
            .and_then(|a| CORE_ARGS.iter().find(|(core, _)| *core == a))
            .map_or(key, |(_, case_key)| *case_key);
        CliError::Input(self.message(key, format!("{what}: {text}")))
    }

    /// The located message of [`Case::err`].
    pub fn message(&self, key: &str, msg: impl std::fmt::Display) -> String {
        match self.line_of_key(key) {
            Some(l) => format!("{}:{l}: {key}: {msg}", self.origin),
            None => format!("{}: {key}: {msg}", self.origin),
        }
    }

    /// The output options (defaults when the section is absent).
    pub fn output(&self) -> OutputSection {
        self.output
            .as_ref()
            .map_or_else(OutputSection::default, |o| OutputSection {
                csv: o.csv,
                npz: o.npz,
                plots: o.plots,
                decimation: o.decimation,
            })
    }
}

impl SignalSpec {
    /// The simulator's signal; `duration_s` and `dt_s` are the run's.
    pub fn signal(&self, duration_s: f64, dt_s: f64) -> Result<Signal, String> {
        let pos = |v: f64, what: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(format!("{what}: expected a finite value > 0, got {v}"))
            }
        };
        Ok(match self {
            SignalSpec::Step { amplitude_n, t0_s } => Signal::Step {
                amplitude: *amplitude_n,
                t0: *t0_s,
            },
            SignalSpec::Impulse { area_ns, t0_s } => Signal::Impulse {
                area: *area_ns,
                t0: *t0_s,
            },
            SignalSpec::Sine {
                amplitude_n,
                frequency_hz,
                phase_rad,
            } => Signal::Sine {
                amplitude: *amplitude_n,
                frequency_hz: pos(*frequency_hz, "frequency_hz")?,
                phase_rad: *phase_rad,
                t0: 0.0,
            },
            SignalSpec::Chirp {
                amplitude_n,
                f0_hz,
                f1_hz,
                sweep_s,
                law,
            } => Signal::Chirp {
                amplitude: *amplitude_n,
                f0_hz: pos(*f0_hz, "f0_hz")?,
                f1_hz: pos(*f1_hz, "f1_hz")?,
                t1: pos(sweep_s.unwrap_or(duration_s), "sweep_s")?,
                kind: *law,
                t0: 0.0,
            },
            SignalSpec::Noise {
                psd_n2s,
                sample_time_s,
                seed,
            } => Signal::WhiteNoise {
                psd: pos(*psd_n2s, "psd_n2s")?,
                sample_time: pos(sample_time_s.unwrap_or(dt_s), "sample_time_s")?,
                seed: *seed,
            },
        })
    }
}

fn entries(
    node: Option<u64>,
    dof: &Option<Dof>,
    list: &Option<Vec<(u64, String, f64)>>,
) -> Result<Vec<PatternEntry>, (&'static str, String)> {
    match (node, dof, list) {
        (Some(node), Some(dof), None) => Ok(vec![PatternEntry {
            node,
            dof: *dof,
            weight: 1.0,
        }]),
        (None, None, Some(list)) => list
            .iter()
            .map(|(node, d, weight)| {
                Ok(PatternEntry {
                    node: *node,
                    dof: d.parse().map_err(|e: ArgumentError| ("entries", e.to_string()))?,
                    weight: *weight,
                })
            })
            .collect(),
        _ => Err((
            "node",
            "give either `node` and `dof`, or `entries = [[node, \"dof\", weight], ...]`".into(),
        )),
    }
}

/// The modal-core arguments the case sets under another name, with the
/// case key each comes from (see [`Case::run_err`]).
const CORE_ARGS: &[(&str, &str)] = &[
    ("n_steps", "simulation.dt_s"),
    ("dt", "simulation.dt_s"),
    ("dt_s", "simulation.dt_s"),
    ("duration_s", "simulation.duration_s"),
    ("n_elements", "model.n_elements"),
    ("n_modes", "model.n_modes"),
    ("n_nodes", "model.n_nodes"),
    ("freqs_hz", "frf.points"),
    ("frequencies_hz", "frf.points"),
    ("order", "control.prefilter.order"),
];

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
    /// Notes of the model reader (normalisation, conversions).
    pub model_notes: Vec<String>,
}

fn damped(mut model: ModalModel, damping: &OneOrMany) -> Result<ModalModel, String> {
    let z = damping.values();
    let modes = model.mode_numbers().to_vec();
    match z.len() {
        1 => model.set_damping_all(z[0]),
        n if n == modes.len() => modes.iter().zip(&z).try_for_each(|(&m, &v)| model.set_damping(m, v)),
        n => return Err(format!("expected 1 or {} values, got {n}", modes.len())),
    }
    .map_err(|e| e.to_string())?;
    Ok(model)
}

/// The built-in CalculiX bracket (`data/bracket.frd`/`.dat`, decks in
/// tests/fixtures/bracket): 1430 nodes,
/// U1-U3, 10 mass-normalised modes.
pub fn bracket_model() -> Result<(ModalModel, Vec<String>), String> {
    const FRD: &[u8] = include_bytes!("../data/bracket.frd");
    const DAT: &[u8] = include_bytes!("../data/bracket.dat");
    modal_core::io::calculix::read_frd_with_dat(FRD, DAT)
        .map(|r| (r.0, vec![]))
        .map_err(|e| e.to_string())
}

/// Reads a model file of any supported format. Errors name the file (and
/// the line or array the reader names). What the reader found incomplete
/// (fewer records than the file's own structure implies) is a note starting
/// "warning:", or with `strict` the error.
pub fn file_model(path: &Path, strict: bool) -> Result<(ModalModel, Vec<String>), String> {
    let at = |e: modal_core::io::IoError| format!("{}: {e}", path.display());
    let (model, report) = modal_core::io::read_model(path).map_err(at)?;
    let report = if strict { report.strict().map_err(at)? } else { report };
    let mut notes = vec![format!(
        "{}: {:?}, mass normalisation {:?}",
        path.display(),
        report.format,
        report.mass_normalisation
    )];
    notes.extend(
        report
            .incomplete
            .iter()
            .map(|w| format!("warning: {}: {w}", path.display())),
    );
    notes.extend(report.notes);
    Ok((model, notes))
}

impl Case {
    /// The model of the case and a description and reader notes.
    pub fn build_model(&self, base: &Path) -> Result<(ModalModel, String, Vec<String>), CliError> {
        self.build_model_with(base, None)
    }

    /// [`build_model`](Self::build_model) with `n_modes` in place of
    /// `model.n_modes` when given.
    fn build_model_with(
        &self,
        base: &Path,
        n_modes_override: Option<usize>,
    ) -> Result<(ModalModel, String, Vec<String>), CliError> {
        let m = &self.model;
        let (_, name, keys) = m.source.entry();
        if let Some(k) = m.given().into_iter().find(|k| !keys.contains(k)) {
            return Err(self.err(
                &format!("model.{k}"),
                format!("not a key of source = {name:?} (its keys: {})", keys.join(", ")),
            ));
        }
        let beam = || Beam {
            length_m: m.length_m.unwrap_or(1.0),
            section: RectangularSection {
                width_m: m.width_m.unwrap_or(0.1),
                height_m: m.height_m.unwrap_or(0.01),
            },
            material: Material {
                youngs_modulus_pa: m.youngs_modulus_pa.unwrap_or(70e9),
                density_kg_m3: m.density_kg_m3.unwrap_or(2700.0),
                poisson_ratio: m.poisson_ratio.unwrap_or(0.33),
            },
        };
        let n_modes = n_modes_override.or(m.n_modes).unwrap_or(6);
        let keep = n_modes_override.or(m.n_modes);
        let bad = |key: &str, e: String| self.err(&format!("model.{key}"), e);
        let (model, description, notes) = match m.source {
            ModelSource::Beam => {
                let n_nodes = m.n_nodes.unwrap_or(21);
                let opts = AnalyticBeamOptions {
                    n_modes,
                    n_nodes,
                    damping: 0.0,
                    rotations: m.rotations.unwrap_or(false),
                };
                let model =
                    simply_supported_beam(&beam(), &opts).map_err(|e| self.run_err("model.source", "beam", &e))?;
                (
                    model,
                    format!("analytic simply supported beam, {n_nodes} nodes"),
                    vec![],
                )
            }
            ModelSource::FeBeam => {
                let theory = match (m.theory.unwrap_or_default(), m.shear_factor) {
                    (BeamTheory::Timoshenko { .. }, Some(shear_factor)) => BeamTheory::Timoshenko { shear_factor },
                    (theory, _) => theory,
                };
                let n_elements = m.n_elements.unwrap_or(20);
                let fe = FeBeam {
                    beam: beam(),
                    n_elements,
                    theory,
                    left: m.left.unwrap_or(EndCondition::Pinned),
                    right: m.right.unwrap_or(EndCondition::Pinned),
                };
                let model = fe
                    .solve(n_modes, 0.0)
                    .map_err(|e| self.run_err("model.source", "FE beam", &e))?
                    .model;
                (model, format!("FE beam, {n_elements} elements"), vec![])
            }
            ModelSource::Bracket => {
                let (model, notes) = bracket_model().map_err(|e| bad("source", e))?;
                let model = match keep {
                    Some(n) => model.truncate(n).map_err(|e| bad("n_modes", e.to_string()))?,
                    None => model,
                };
                (model, "CalculiX bracket (built in), C3D20R".to_string(), notes)
            }
            ModelSource::File => {
                let Some(path) = &m.path else {
                    return Err(bad("source", "source = \"file\" needs `path`".into()));
                };
                let (model, notes) = file_model(&base.join(path), self.strict).map_err(|e| bad("path", e))?;
                let model = match keep {
                    Some(n) => model.truncate(n).map_err(|e| bad("n_modes", e.to_string()))?,
                    None => model,
                };
                (model, format!("file {path}"), notes)
            }
        };
        let model =
            damped(model, m.damping.as_ref().unwrap_or(&OneOrMany::One(0.01))).map_err(|e| bad("damping", e))?;
        Ok((model, description, notes))
    }

    /// Builds the model and the plant (every modelled mode). `base` is the
    /// case file's folder, for relative model paths.
    pub fn build(&self, base: &Path) -> Result<Built, CliError> {
        self.build_with(base, None)
    }

    /// [`build`](Self::build) with `n_modes` modes in place of
    /// `model.n_modes` (the residual modes of `[robustness]`).
    pub fn build_with(&self, base: &Path, n_modes: Option<usize>) -> Result<Built, CliError> {
        let (model, description, model_notes) = self.build_model_with(base, n_modes)?;
        let point_name = |name: &Option<String>, e: &[PatternEntry], prefix: &str| {
            name.clone()
                .unwrap_or_else(|| format!("{prefix}{}@{}", e[0].dof, e[0].node))
        };
        let mut actuators = Vec::new();
        let mut limits_n = Vec::new();
        for (k, a) in self.actuators.iter().enumerate() {
            let e = entries(a.node, &a.dof, &a.entries)
                .map_err(|(key, m)| self.err(&format!("actuators[{k}].{key}"), m))?;
            actuators.push(LoadPattern::new(point_name(&a.name, &e, ""), e));
            let limit = a.limit_n.unwrap_or(f64::INFINITY);
            if limit.is_nan() || limit <= 0.0 {
                return Err(self.err(&format!("actuators[{k}].limit_n"), format!("expected > 0, got {limit}")));
            }
            limits_n.push(limit);
        }
        let mut disturbances = Vec::new();
        for (k, a) in self.disturbances.iter().enumerate() {
            if a.limit_n.is_some() {
                return Err(self.err(
                    &format!("disturbances[{k}].limit_n"),
                    "force limits belong to actuators",
                ));
            }
            let e = entries(a.node, &a.dof, &a.entries)
                .map_err(|(key, m)| self.err(&format!("disturbances[{k}].{key}"), m))?;
            disturbances.push(LoadPattern::new(point_name(&a.name, &e, ""), e));
        }
        let mut sensors = Vec::new();
        for (k, s) in self.sensors.iter().enumerate() {
            let e =
                entries(s.node, &s.dof, &s.entries).map_err(|(key, m)| self.err(&format!("sensors[{k}].{key}"), m))?;
            let quantity = s.quantity;
            sensors.push(Sensor {
                name: point_name(&s.name, &e, &format!("{}:", quantity.as_str())),
                quantity,
                gain: s.gain,
                entries: e,
            });
        }
        // Unknown nodes and DOFs, named by their key.
        let check = |list: &[PatternEntry], key: String, single: bool| -> Result<(), CliError> {
            for e in list {
                if let Err(err) = model.mode_shape(e.node, e.dof) {
                    let k = if single {
                        format!("{key}.node")
                    } else {
                        format!("{key}.entries")
                    };
                    return Err(self.core_err(&k, &err));
                }
            }
            Ok(())
        };
        for (k, a) in self.actuators.iter().enumerate() {
            check(&actuators[k].entries, format!("actuators[{k}]"), a.node.is_some())?;
        }
        for (k, a) in self.disturbances.iter().enumerate() {
            check(&disturbances[k].entries, format!("disturbances[{k}]"), a.node.is_some())?;
        }
        for (k, s) in self.sensors.iter().enumerate() {
            check(&sensors[k].entries, format!("sensors[{k}]"), s.node.is_some())?;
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
        .map_err(|e| self.core_err("model", &e))?;
        Ok(Built {
            model,
            plant,
            limits_n,
            model_description: description,
            model_notes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_located_in_array_tables_and_sections() {
        let text = "[model]\nsource = \"beam\"\nn_modes = 6\n\n[[actuators]]\nnode = 1\ndof = \"y\"\n\n[[actuators]]\nnode = 2\ndof = \"y\"\n";
        let case = Case::parse(text, "t.toml").unwrap();
        assert_eq!(case.line_of_key("model.n_modes"), Some(3));
        assert_eq!(case.line_of_key("actuators[1].node"), Some(10));
        assert_eq!(case.line_of_key("actuators[0].dof"), Some(7));
        assert_eq!(case.line_of_key("actuators[1].limit_n"), Some(9));
        assert_eq!(case.line_of_key("actuators[1]"), Some(9));
        assert_eq!(case.line_of_key("control.modes"), None);
    }

    /// A case with inline tables, nested arrays of tables and an implicit
    /// table (`[simulation]`, named only by `[[simulation.runs]]`).
    const NESTED: &str = "\
[model]
source = \"beam\"
n_modes = 4

[control]
modes = [1, 2]
observer = { type = \"kalman\", sensor_noise = -1.0 }

[[control.controllers]]
type = \"imsc-optimal\"

[[control.controllers]]
type = \"coupled-lqr\"
r = [1.0, 2.0]

[[simulation.runs]]
name = \"hit\"
signal = { type = \"chirp\",
  f0_hz = 5.0, f1_hz = 50.0 }

[[disturbances]]
node = 2
dof = \"y\"

[[sensors]]
node = 3
dof = \"y\"
quantity = \"velocity\"
";

    #[test]
    fn keys_are_located_in_inline_tables_and_nested_arrays() {
        let case = Case::parse(NESTED, "t.toml").unwrap();
        // Inline table under [control]: the key's own line, not [control]'s.
        assert_eq!(case.line_of_key("control.observer.sensor_noise"), Some(7));
        assert_eq!(case.line_of_key("control.observer.type"), Some(7));
        assert_eq!(case.line_of_key("control.observer"), Some(7));
        // Array of tables nested in a table: each element at its header.
        assert_eq!(case.line_of_key("control.controllers[0]"), Some(9));
        assert_eq!(case.line_of_key("control.controllers[1]"), Some(12));
        assert_eq!(case.line_of_key("control.controllers[1].r"), Some(14));
        assert_eq!(case.line_of_key("control.controllers[1].r[1]"), Some(14));
        assert_eq!(case.line_of_key("control.controllers[0].type"), Some(10));
        // An inline table spanning lines: the leaf's own line.
        assert_eq!(case.line_of_key("simulation.runs[0].signal"), Some(18));
        assert_eq!(case.line_of_key("simulation.runs[0].signal.f0_hz"), Some(19));
        assert_eq!(case.line_of_key("simulation.runs[0].name"), Some(17));
        // Missing keys: the nearest enclosing table or element in the file.
        assert_eq!(case.line_of_key("control.prefilter"), Some(5));
        assert_eq!(case.line_of_key("control.prefilter.order"), Some(5));
        assert_eq!(case.line_of_key("control.observer.modes"), Some(7));
        assert_eq!(case.line_of_key("control.controllers[1].damping"), Some(12));
        assert_eq!(case.line_of_key("control.controllers[5]"), Some(9));
        assert_eq!(case.line_of_key("model.damping"), Some(1));
        assert_eq!(case.line_of_key("simulation.runs[0].signal.f9_hz"), Some(18));
        // The implicit [simulation] table: the header naming it.
        assert_eq!(case.line_of_key("simulation.solver"), Some(16));
        assert_eq!(case.line_of_key("frf.points"), None);
    }

    #[test]
    fn dotted_keys_are_located_at_their_line() {
        let text = "[model]\nsource = \"beam\"\nn_modes = 4\n\n[control]\nmodes = [1]\nobserver.type = \"kalman\"\nobserver.sensor_noise = 0.1\n\n[[sensors]]\nnode = 3\ndof = \"y\"\nquantity = \"velocity\"\n";
        let case = Case::parse(text, "t.toml").unwrap();
        assert_eq!(case.line_of_key("control.observer.sensor_noise"), Some(8));
        assert_eq!(case.line_of_key("control.observer.type"), Some(7));
        assert_eq!(case.line_of_key("control.observer"), Some(7));
        assert_eq!(case.line_of_key("control.observer.process_noise"), Some(7));
        assert_eq!(case.line_of_key("control.modes[0]"), Some(6));
    }

    #[test]
    fn core_argument_errors_are_located_at_the_case_key_they_come_from() {
        let text = "[model]\nsource = \"beam\"\n\n[[disturbances]]\nnode = 2\ndof = \"y\"\n\n[[sensors]]\nnode = 3\ndof = \"y\"\nquantity = \"velocity\"\n\n[simulation]\nduration_s = 1.0\ndt_s = 1e-9\n";
        let case = Case::parse(text, "t.toml").unwrap();
        // The core's `n_steps` is the case's dt_s (and duration_s).
        let e = ArgumentError::out_of_range("n_steps", 1e9, "at most 1e8 steps");
        match case.run_err("simulation", "simulation step", &e) {
            CliError::Input(m) => assert!(
                m.starts_with("t.toml:15: simulation.dt_s: simulation step: `n_steps` = 1000000000"),
                "{m}"
            ),
            other => panic!("{other:?}"),
        }
        // An argument the case does not rename: at the given key.
        let e = ArgumentError::non_finite("k");
        match case.run_err("control.controllers[0]", "imsc-optimal: closed loop", &e) {
            CliError::Input(m) => assert!(
                m.starts_with("t.toml: control.controllers[0]: imsc-optimal: closed loop: `k` contains NaN"),
                "{m}"
            ),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn syntax_and_schema_errors_keep_their_line() {
        let e = Case::parse("[model]\nsource = \"beam\"\nn_modes = = 4\n", "t.toml").unwrap_err();
        assert!(e.to_string().starts_with("t.toml:3: "), "{e}");
        let e = Case::parse("[model]\nsource = \"beam\"\nn_modez = 4\n", "t.toml").unwrap_err();
        assert!(e.to_string().starts_with("t.toml:3: unknown field `n_modez`"), "{e}");
    }
}
