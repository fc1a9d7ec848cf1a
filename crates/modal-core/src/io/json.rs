//! JSON form of the project's modal model: the NPZ fields as one object.
//!
//! ```json
//! {
//!   "format": "modalspace-modal-model", "version": 1,
//!   "node_ids": [1, 2],
//!   "coords": [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
//!   "freqs_hz": [10.0, 25.0],
//!   "damping": [0.01, 0.02],
//!   "dofs": ["x", "y", "z"],
//!   "mode_numbers": [1, 2],
//!   "shapes": [[[0.1, 0.2], [0.0, 0.0], [0.3, -0.1]],
//!              [[0.2, 0.1], [0.0, 0.0], [0.5, 0.4]]]
//! }
//! ```
//!
//! - `shapes[i][k][j]`: node i, DOF k, mode j, mass-normalised (1/sqrt(kg));
//!   the nesting of `numpy.ndarray.tolist()` of the NPZ `shapes`.
//! - `coords` (m) and `mode_numbers` are optional (absent or `null`);
//!   `damping` holds one value per mode, or one for all; `format` and
//!   `version` are optional but checked when present. Unknown fields are
//!   errors (a misspelt `mode_number` must not pass unnoticed).
//! - Frequencies in Hz. JSON has no NaN or infinity, so no such value can be
//!   read.

use std::io::{Read, Write};

use serde::{Deserialize, Serialize};

use super::assemble::{assemble, Post};
use super::{Format, IoError, ReadReport};
use crate::model::{Dof, ModalData, ModalModel};

/// The `format` tag written and accepted.
pub const FORMAT_TAG: &str = "modalspace-modal-model";

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonModel {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    format: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    version: Option<u32>,
    node_ids: Vec<u64>,
    #[serde(default)]
    coords: Option<Vec<[f64; 3]>>,
    freqs_hz: Vec<f64>,
    damping: Vec<f64>,
    dofs: Vec<String>,
    #[serde(default)]
    mode_numbers: Option<Vec<u32>>,
    shapes: Vec<Vec<Vec<f64>>>,
}

fn aerr(array: &str, expected: impl Into<String>, found: impl Into<String>) -> IoError {
    IoError::Array {
        array: array.to_string(),
        expected: expected.into(),
        found: found.into(),
    }
}

/// Reads a JSON model (see the [module docs](self)).
pub fn read_json<R: Read>(reader: R) -> Result<(ModalModel, ReadReport), IoError> {
    let j: JsonModel = serde_json::from_reader(reader).map_err(|e| IoError::Parse {
        line: e.line(),
        expected: "a modalspace JSON model (see modal_core::io::json)".to_string(),
        found: format!("{e}"),
    })?;
    if let Some(f) = &j.format {
        if f != FORMAT_TAG {
            return Err(aerr("format", format!("{FORMAT_TAG:?}"), format!("{f:?}")));
        }
    }
    if let Some(v) = j.version {
        if v != 1 {
            return Err(aerr("version", "1", v.to_string()));
        }
    }
    let dofs = j
        .dofs
        .iter()
        .map(|s| {
            s.parse::<Dof>()
                .map_err(|_| aerr("dofs", "labels x y z rx ry rz", s.as_str()))
        })
        .collect::<Result<Vec<Dof>, _>>()?;
    let (n, d, m) = (j.node_ids.len(), dofs.len(), j.freqs_hz.len());
    if j.shapes.len() != n {
        return Err(aerr(
            "shapes",
            format!("{n} rows (one per node)"),
            j.shapes.len().to_string(),
        ));
    }
    let mut shapes = Vec::with_capacity(n * d * m);
    for (i, node) in j.shapes.iter().enumerate() {
        if node.len() != d {
            return Err(aerr(
                "shapes",
                format!("{d} DOF rows at node index {i}"),
                node.len().to_string(),
            ));
        }
        for (k, row) in node.iter().enumerate() {
            if row.len() != m {
                return Err(aerr(
                    "shapes",
                    format!("{m} values (one per mode) at node index {i}, DOF {}", dofs[k]),
                    row.len().to_string(),
                ));
            }
            shapes.extend_from_slice(row);
        }
    }
    let mut report = ReadReport::new(Format::Json);
    if j.coords.is_none() {
        report.notes.push("no coords: model without coordinates".to_string());
    }
    if j.mode_numbers.is_none() {
        report
            .notes
            .push("no mode_numbers: modes numbered 1, 2, ...".to_string());
    }
    let data = ModalData {
        frequencies_hz: j.freqs_hz,
        damping: j.damping,
        node_ids: j.node_ids,
        dofs,
        shapes,
        coordinates: j.coords,
        mode_numbers: j.mode_numbers,
    };
    assemble(data, Post::default(), report)
}

/// Writes the model as JSON (see the [module docs](self)).
pub fn write_json<W: Write>(model: &ModalModel, writer: W) -> Result<(), IoError> {
    let (d, m) = (model.dofs().len(), model.n_modes());
    let j = JsonModel {
        format: Some(FORMAT_TAG.to_string()),
        version: Some(1),
        node_ids: model.node_ids().to_vec(),
        coords: model.coordinates().map(<[_]>::to_vec),
        freqs_hz: model.frequencies_hz(),
        damping: model.damping().to_vec(),
        dofs: model.dofs().iter().map(|d| d.as_str().to_string()).collect(),
        mode_numbers: Some(model.mode_numbers().to_vec()),
        shapes: model
            .shapes()
            .chunks(d * m)
            .map(|node| node.chunks(m).map(<[f64]>::to_vec).collect())
            .collect(),
    };
    serde_json::to_writer(writer, &j).map_err(|e| IoError::Io(e.into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documented_example_reads_and_round_trips() {
        let text = r#"{
          "format": "modalspace-modal-model", "version": 1,
          "node_ids": [1, 2],
          "coords": [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
          "freqs_hz": [10.0, 25.0],
          "damping": [0.01, 0.02],
          "dofs": ["x", "y", "z"],
          "mode_numbers": [1, 2],
          "shapes": [[[0.1, 0.2], [0.0, 0.0], [0.3, -0.1]],
                     [[0.2, 0.1], [0.0, 0.0], [0.5, 0.4]]]
        }"#;
        let (m, r) = read_json(text.as_bytes()).unwrap();
        assert!(r.notes.is_empty());
        assert_eq!(m.mode_shape(2, Dof::Z).unwrap(), &[0.5, 0.4]);
        let mut buf = Vec::new();
        write_json(&m, &mut buf).unwrap();
        let (b, _) = read_json(&buf[..]).unwrap();
        assert_eq!(b.shapes(), m.shapes());
        assert_eq!(b.frequencies_hz(), m.frequencies_hz());
        assert_eq!(b.coordinates(), m.coordinates());
        let bad = text.replace("[0.5, 0.4]", "[0.5]");
        assert!(matches!(read_json(bad.as_bytes()), Err(IoError::Array { .. })));
        let bad = text.replace("\"version\": 1,", "\"version\": 1, \"mode_number\": 3,");
        assert!(matches!(read_json(bad.as_bytes()), Err(IoError::Parse { line: 2, .. })));
    }
}
