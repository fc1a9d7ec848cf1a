//! Generated Rust: a module depending on `modal_runtime` only.

use super::literal;
use crate::design::{ControllerForm, DesignError, DiscreteDesign};
use crate::runtime::FaultPolicy;
use core::fmt::Write;
use faer::Mat;

/// A Rust expression for `v` (`f64`): a literal, or `f64::INFINITY`.
fn number(v: f64) -> String {
    if v == f64::INFINITY {
        "f64::INFINITY".into()
    } else if v == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else {
        literal(v)
    }
}

/// Nested array literal of the row-major `values` with dimensions `dims`
/// (outermost first).
fn nested(values: &[f64], dims: &[usize]) -> String {
    match dims {
        [] | [_] => format!("[{}]", values.iter().map(|&v| number(v)).collect::<Vec<_>>().join(", ")),
        [n, rest @ ..] => {
            let step = values.len() / n.max(&1);
            let items: Vec<String> = (0..*n)
                .map(|i| nested(&values[i * step..(i + 1) * step], rest))
                .collect();
            format!("[\n{}\n]", items.join(",\n"))
        }
    }
}

/// `pub const NAME: TYPE = ...;` with TYPE `[..[f64; d_last] ..; d_0]`
/// written with the size names `names` (outermost first).
fn constant(out: &mut String, name: &str, values: &[f64], dims: &[usize], names: &[&str]) {
    let ty = names.iter().rev().fold("f64".to_string(), |t, n| format!("[{t}; {n}]"));
    let _ = writeln!(out, "pub const {name}: {ty} = {};", nested(values, dims));
}

fn row_major(m: &Mat<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

/// `CONST.map(..)` rounding every entry of a `depth`-dimensional array to `T`.
fn cast(name: &str, depth: usize) -> String {
    let inner = (1..depth).fold("T::from_f64".to_string(), |f, _| format!("|a| a.map({f})"));
    format!("{name}.map({inner})")
}

/// Rust source of `design` in `form`: a module body depending on
/// `modal_runtime` only (`no_std`). It holds the sizes (`NX` or `NM`,
/// `NY`, `NU`), `TS`, the matrices as `f64` consts (row-major; the modal
/// form's split by state half as [`ModalBlockConfig::new`](crate::runtime::ModalBlockConfig::new)
/// takes them), the limits, sensor ranges and `FAULT_POLICY`, and
/// `pub fn config<T: Float>()` building the runtime configuration
/// (`DenseConfig`, `ModalBlockConfig` or `CurrentConfig`) rounded to `T`;
/// the dense form also `pub fn controller<T: Float>() -> ModalController<..>`.
/// Errors as [`DiscreteDesign::form_config`].
pub fn rust_source(design: &DiscreteDesign, form: ControllerForm) -> Result<String, DesignError> {
    let (nx, ny, nu) = design.sizes();
    let nm = nx / 2;
    let mut s = String::new();
    let (ty, law) = match form {
        ControllerForm::DensePredictor => ("DenseConfig", "predictor form, dense Ad"),
        ControllerForm::ModalPredictor => ("ModalBlockConfig", "predictor form, Ad as 2x2 blocks per mode"),
        ControllerForm::CurrentEstimator => ("CurrentConfig", "current estimator: u = clamp(v - G y), v = -H x_bar"),
    };
    let extra = if form == ControllerForm::DensePredictor {
        ", ModalController"
    } else {
        ""
    };
    let _ = writeln!(
        s,
        "//! Discrete modal controller exported by modal-core: observer modes {:?}, sample time {} s.\n\
         //! {law}; see the modal_runtime crate docs for the step and its summation order.\n\
         use modal_runtime::{{FaultPolicy, Float, Guard, {ty}{extra}}};\n",
        design.modes,
        literal(design.ts)
    );
    let size = if form == ControllerForm::ModalPredictor {
        format!("/// Observer modes.\npub const NM: usize = {nm};")
    } else {
        format!("/// Observer states.\npub const NX: usize = {nx};")
    };
    let _ = writeln!(
        s,
        "{size}\n/// Measurements.\npub const NY: usize = {ny};\n/// Actuators.\npub const NU: usize = {nu};\n\
         /// Sample time (s).\npub const TS: f64 = {};",
        literal(design.ts)
    );
    let (bd, ld, cd, dd, k) = (
        row_major(&design.bd),
        row_major(&design.ld),
        row_major(&design.cd),
        row_major(&design.dd),
        row_major(&design.k),
    );
    let args = match form {
        ControllerForm::ModalPredictor => {
            let blocks: Vec<f64> = design.modal_blocks()?.into_iter().flatten().collect();
            constant(&mut s, "AD_BLOCKS", &blocks, &[nm, 4], &["NM", "4"]);
            constant(&mut s, "BD", &bd, &[2, nm, nu], &["2", "NM", "NU"]);
            constant(&mut s, "LD", &ld, &[2, nm, ny], &["2", "NM", "NY"]);
            constant(&mut s, "CD", &cd, &[ny, 2, nm], &["NY", "2", "NM"]);
            constant(&mut s, "DD", &dd, &[ny, nu], &["NY", "NU"]);
            constant(&mut s, "K", &k, &[nu, 2, nm], &["NU", "2", "NM"]);
            [("AD_BLOCKS", 2), ("BD", 3), ("LD", 3), ("CD", 3), ("DD", 2), ("K", 3)]
                .map(|(n, d)| cast(n, d))
                .join(", ")
        }
        _ => {
            constant(&mut s, "AD", &row_major(&design.ad), &[nx, nx], &["NX", "NX"]);
            constant(&mut s, "BD", &bd, &[nx, nu], &["NX", "NU"]);
            constant(&mut s, "LD", &ld, &[nx, ny], &["NX", "NY"]);
            constant(&mut s, "CD", &cd, &[ny, nx], &["NY", "NX"]);
            constant(&mut s, "DD", &dd, &[ny, nu], &["NY", "NU"]);
            constant(&mut s, "K", &k, &[nu, nx], &["NU", "NX"]);
            let mut names = vec!["AD", "BD", "LD", "CD", "DD", "K"];
            if form == ControllerForm::CurrentEstimator {
                let c = design.current_estimator()?;
                constant(&mut s, "G", &row_major(&c.g), &[nu, ny], &["NU", "NY"]);
                constant(&mut s, "H", &row_major(&c.h), &[nu, nx], &["NU", "NX"]);
                names.extend(["G", "H"]);
            }
            names.iter().map(|n| cast(n, 2)).collect::<Vec<_>>().join(", ")
        }
    };
    constant(&mut s, "U_MIN", &design.u_min, &[nu], &["NU"]);
    constant(&mut s, "U_MAX", &design.u_max, &[nu], &["NU"]);
    constant(&mut s, "Y_MIN", &design.y_min, &[ny], &["NY"]);
    constant(&mut s, "Y_MAX", &design.y_max, &[ny], &["NY"]);
    let policy = match design.fault_policy {
        FaultPolicy::HoldForce => "HoldForce",
        FaultPolicy::ZeroForce => "ZeroForce",
        FaultPolicy::Predict => "Predict",
    };
    let n0 = if form == ControllerForm::ModalPredictor {
        "NM"
    } else {
        "NX"
    };
    let _ = writeln!(
        s,
        "/// What a sample with a faulty measurement does.\npub const FAULT_POLICY: FaultPolicy = FaultPolicy::{policy};\n\n\
         /// Force limits, sensor ranges and fault policy, rounded to `T`.\n\
         pub fn guard<T: Float>() -> Guard<T, NY, NU> {{\n    \
         Guard::new()\n        .with_limits({}, {})\n        .with_sensor_range({}, {})\n        .with_policy(FAULT_POLICY)\n}}\n\n\
         /// The configuration, every entry rounded to `T`.\n\
         pub fn config<T: Float>() -> {ty}<T, {n0}, NY, NU> {{\n    {ty}::new({args}).with_guard(guard())\n}}",
        cast("U_MIN", 1),
        cast("U_MAX", 1),
        cast("Y_MIN", 1),
        cast("Y_MAX", 1),
    );
    if form == ControllerForm::DensePredictor {
        let _ = writeln!(
            s,
            "\n/// The configuration and a zero state in one object.\n\
             pub fn controller<T: Float>() -> ModalController<T, NX, NY, NU> {{\n    ModalController::from_config(config())\n}}"
        );
    }
    Ok(s)
}
