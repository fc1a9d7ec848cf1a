//! Reading and writing modal data files.
//!
//! | format | module | read | write | detected by |
//! |---|---|---|---|---|
//! | Universal File Format (UFF/UNV, ASCII): datasets 15, 2411, 2420, 164, 55, 2414 | [`uff`] | yes | 2411 + 55 | first non-blank line is `    -1` |
//! | NPZ, the project's own format (zip of `.npy` arrays) | [`npz`] | yes | yes | zip magic `PK\x03\x04` |
//! | JSON, the same fields as NPZ | [`json`] | yes | yes | first non-blank byte `{` |
//! | CSV tables for small hand-made models | [`csv`] | yes | yes | first non-comment line starts with `node,` |
//! | Nastran f06 / punch | [`nastran`] | yes | no | content markers (page headers, `$TITLE`, `$EIGENVECTOR`) |
//! | CalculiX frd (+ dat) | [`calculix`] | yes | no | `    1C` / `    2C` block markers |
//!
//! Every reader returns the [`ModalModel`] with a [`ReadReport`]: how the
//! shapes were mass-normalised (stated by the file, rescaled by the reader, or
//! unknown), whether values were in local coordinate systems, and free-text
//! notes on every assumption the reader made. Every reader is streaming
//! (`BufRead`, line by line) where the format allows and never panics: bad
//! input gives an [`IoError`] naming the line and what was expected.

pub mod calculix;
pub mod csv;
pub mod json;
pub mod nastran;
pub mod npz;
pub mod uff;

mod assemble;
mod error;
mod lines;
mod numfmt;

pub use calculix::{read_dat_modes, read_frd, read_frd_with_dat, DatMode};
pub use csv::{read_csv, write_csv};
pub(crate) use error::show;
pub use error::{FeReadError, IoError};
pub use json::{read_json, write_json};
pub use nastran::{read_f06, read_pch};
pub use npz::{read_npz, write_npz};
pub use uff::{read_uff, read_uff_file, write_uff, write_uff_file};

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::Path;

use crate::model::ModalModel;

/// A modal-data file format, as told by [`detect_format`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// Universal File Format (ASCII), see [`uff`].
    Uff,
    /// The project's NPZ format, see [`npz`].
    Npz,
    /// The project's JSON format, see [`json`].
    Json,
    /// The project's CSV table, see [`csv`].
    Csv,
    /// Nastran printed output (`.f06`).
    NastranF06,
    /// Nastran punch output (`.pch`).
    NastranPunch,
    /// CalculiX result file (`.frd`, ASCII).
    CalculixFrd,
    /// None of the above.
    Unknown,
}

/// How the shapes of a model read from a file came to be mass-normalised
/// (Phi^T M Phi = I).
#[derive(Clone, Debug, PartialEq)]
pub enum MassNormalisation {
    /// The file states that its shapes are mass-normalised: a modal mass of 1
    /// for every mode (UFF), or the format is mass-normalised by definition
    /// (NPZ, JSON, CSV).
    Stated,
    /// The file gives a modal mass other than 1 for some modes; the reader
    /// divided those shapes by sqrt(modal mass). One modal mass per mode, in
    /// model order, in the file's mass unit (1.0 for modes left as they were).
    Rescaled {
        /// Modal mass of each mode as the file gave it.
        modal_masses: Vec<f64>,
    },
    /// At least one mode carries no usable modal mass (absent or 0): its
    /// scale is whatever the writer chose (often "largest component = 1").
    /// The notes say which modes, and which (if any) were rescaled.
    Unknown,
}

/// In which coordinate systems the values of a model read from a file were
/// given.
#[derive(Clone, Debug, PartialEq)]
pub enum CoordinateSystems {
    /// Every coordinate and shape value was given in the global system.
    Global,
    /// Some nodes had a local (Cartesian) definition or displacement system;
    /// the reader transformed their coordinates and shape values to global.
    TransformedToGlobal {
        /// Nodes whose values were transformed.
        nodes: Vec<u64>,
    },
    /// Some nodes' values are in local systems the reader could not resolve
    /// (system not defined in the file, or not Cartesian): those values are
    /// kept as the file gave them, in the local system, and listed here.
    Local {
        /// Nodes whose coordinates or shape values are in a local system.
        nodes: Vec<u64>,
    },
}

/// What a reader did with a grid whose vector components are given in a
/// local output coordinate system (Nastran GRID field CD != 0).
#[derive(Clone, Debug, PartialEq)]
pub enum CdHandling {
    /// The system is defined in the file (CORD2R chain): T1..T3 and R1..R3
    /// were rotated to the basic system.
    RotatedToBasic,
    /// The system cannot be resolved from the file: the grid was left out
    /// of the model so that local and global components never mix.
    Excluded {
        /// Why the system could not be resolved.
        reason: String,
    },
}

/// One grid with a local output coordinate system.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalCdGrid {
    /// Grid id.
    pub grid: u64,
    /// Output coordinate system id (CD).
    pub cd: u32,
    /// What the reader did about it.
    pub handling: CdHandling,
}

/// What a reader did to produce the model, returned beside it by every
/// reader (UFF, NPZ, JSON, CSV, Nastran, CalculiX).
#[derive(Clone, Debug, PartialEq)]
pub struct ReadReport {
    /// The format that was read.
    pub format: Format,
    /// Mass normalisation of the shapes.
    pub mass_normalisation: MassNormalisation,
    /// Coordinate systems of coordinates and shape values.
    pub coordinate_systems: CoordinateSystems,
    /// Nastran grids whose components the file gives in a local output
    /// system (GRID field CD != 0), and what the reader did with each (the
    /// rotated ones are also in [`CoordinateSystems::TransformedToGlobal`];
    /// the excluded ones are not in the model). Empty for other formats.
    pub local_cd_grids: Vec<LocalCdGrid>,
    /// Every assumption, default and conversion, in plain words (also the
    /// reason when the mass normalisation is unknown, and the rigid-body
    /// modes, which [`ModalModel::rigid_body_modes`] lists).
    pub notes: Vec<String>,
    /// What the reader found missing: fewer records than the file's own
    /// structure implies (an eigenvector block that ends before its first
    /// record, fewer CSV rows than its `# rows = N` line states, a last line
    /// without its line end), each with its line. The model holds what was
    /// there; a truncated file shows here. [`ReadReport::strict`] turns
    /// these into an error.
    pub incomplete: Vec<String>,
}

impl ReadReport {
    /// A report with no notes: stated normalisation, global values.
    pub fn new(format: Format) -> Self {
        Self {
            format,
            mass_normalisation: MassNormalisation::Stated,
            coordinate_systems: CoordinateSystems::Global,
            local_cd_grids: Vec::new(),
            notes: Vec::new(),
            incomplete: Vec::new(),
        }
    }

    /// The report, or [`IoError::Incomplete`] when the reader found the
    /// file incomplete (see [`ReadReport::incomplete`]): strict reading.
    pub fn strict(self) -> Result<Self, IoError> {
        if self.incomplete.is_empty() {
            Ok(self)
        } else {
            Err(IoError::Incomplete {
                what: self.incomplete.join("; "),
            })
        }
    }

    /// Records a Nastran grid with a local output system: a rotated grid is
    /// added to [`CoordinateSystems::TransformedToGlobal`], an excluded one
    /// gets a note.
    pub(crate) fn push_local_cd_grid(&mut self, g: LocalCdGrid) {
        match &g.handling {
            CdHandling::RotatedToBasic => match &mut self.coordinate_systems {
                CoordinateSystems::TransformedToGlobal { nodes } | CoordinateSystems::Local { nodes } => {
                    nodes.push(g.grid)
                }
                cs @ CoordinateSystems::Global => *cs = CoordinateSystems::TransformedToGlobal { nodes: vec![g.grid] },
            },
            CdHandling::Excluded { reason } => self.notes.push(format!(
                "grid {} (output system {}) left out of the model: {reason}",
                g.grid, g.cd
            )),
        }
        self.local_cd_grids.push(g);
    }
}

/// Tells the format of a file from its first bytes (8 KiB are plenty).
///
/// Content decides, not the file name: zip magic means NPZ; a first non-blank
/// line of `    -1` means UFF; `{` means JSON; a first line `node,...` (after
/// `#` comments) means CSV; Nastran and CalculiX are recognised by their
/// banners, section titles and record keys.
pub fn detect_format(head: &[u8]) -> Format {
    if head.starts_with(b"PK\x03\x04") || head.starts_with(b"PK\x05\x06") {
        return Format::Npz;
    }
    let text = String::from_utf8_lossy(head);
    let mut first = None;
    for line in text.lines() {
        if line.trim().is_empty() {
            continue;
        }
        first = Some(line);
        break;
    }
    let Some(first) = first else {
        return Format::Unknown;
    };
    let t = first.trim();
    if lines::is_delimiter(first.as_bytes()) || t == "-1" {
        return Format::Uff;
    }
    if t.starts_with('{') {
        return Format::Json;
    }
    // CalculiX frd: records are keyed in columns 1-6, "    1C" first.
    if first.starts_with("    1C") || first.starts_with("    1U") {
        return Format::CalculixFrd;
    }
    // Nastran punch: `$TITLE   =`, `$EIGENVECTOR`, ... records.
    if t.starts_with("$TITLE")
        || t.starts_with("$LABEL")
        || t.starts_with("$SUBTITLE")
        || t.starts_with("$EIGENVECTOR")
        || t.starts_with("$REAL OUTPUT")
    {
        return Format::NastranPunch;
    }
    for line in text.lines().filter(|l| !l.trim_start().starts_with('#')) {
        if line.trim().is_empty() {
            continue;
        }
        if line.trim_start().to_ascii_lowercase().starts_with("node,") {
            return Format::Csv;
        }
        break;
    }
    const F06_MARKERS: [&str; 8] = [
        "N A S T R A N",
        "NASTRAN",
        "C A S E    C O N T R O L",
        "E I G E N V",
        "E I G E N V A L U E S",
        "ID MSC",
        "SOL 10",
        "SIMCENTER",
    ];
    let upper = text.to_ascii_uppercase();
    if F06_MARKERS.iter().any(|m| upper.contains(m)) {
        return Format::NastranF06;
    }
    Format::Unknown
}

/// Reads a modal model from a file of any supported format, detected from
/// its content (see [`detect_format`]).
///
/// The errors name the line (or NPZ array) but not the file: the caller,
/// who knows how the user named it, prefixes the path.
///
/// # Examples
///
/// Writes the thesis beam as NPZ ([`write_model`] picks the format from the
/// extension), reads it back and compares:
///
/// ```
/// use modal_core::io::{read_model, write_model, Format};
/// use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
///
/// let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
/// let path = std::env::temp_dir().join(format!("modal-core-doc-{}.npz", std::process::id()));
/// write_model(&beam, &path)?;
/// let (back, report) = read_model(&path)?;
/// std::fs::remove_file(&path)?;
/// assert_eq!(report.format, Format::Npz);
/// assert_eq!(back.node_ids(), beam.node_ids());
/// assert_eq!(back.frequencies_hz(), beam.frequencies_hz());
/// assert_eq!(back.shapes(), beam.shapes());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn read_model(path: impl AsRef<Path>) -> Result<(ModalModel, ReadReport), IoError> {
    let mut file = File::open(path.as_ref())?;
    let mut head = Vec::with_capacity(8192);
    (&mut file).take(8192).read_to_end(&mut head)?;
    file.seek(SeekFrom::Start(0))?;
    let format = detect_format(&head);
    match format {
        Format::Uff => {
            let len = file.metadata()?.len();
            uff::read_uff_with_len(BufReader::with_capacity(1 << 16, file), len)
        }
        Format::Npz => npz::read_npz(BufReader::new(file)),
        Format::Json => json::read_json(BufReader::new(file)),
        Format::Csv => csv::read_csv(BufReader::new(file)),
        Format::NastranF06 => nastran::read_f06(BufReader::new(file)),
        Format::NastranPunch => nastran::read_pch(BufReader::new(file)),
        Format::CalculixFrd => {
            // A `.dat` beside the `.frd` carries the eigenvalue table and
            // the generalised masses.
            let dat = path.as_ref().with_extension("dat");
            let frd = BufReader::new(file);
            match File::open(&dat) {
                Ok(d) => calculix::read_frd_with_dat(frd, BufReader::new(d)),
                Err(_) => calculix::read_frd(frd),
            }
        }
        Format::Unknown => Err(IoError::Unsupported {
            format,
            reason: format!(
                "not UFF, NPZ, JSON, CSV, Nastran or CalculiX (first bytes {})",
                show(&head[..head.len().min(40)])
            ),
        }),
    }
}

/// Writes a model to a file whose format is chosen by the extension:
/// `.uff`/`.unv` (UFF 2411 + 55), `.npz`, `.json`, `.csv`.
pub fn write_model(model: &ModalModel, path: impl AsRef<Path>) -> Result<(), IoError> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let format = match ext.as_str() {
        "uff" | "unv" => Format::Uff,
        "npz" => Format::Npz,
        "json" => Format::Json,
        "csv" => Format::Csv,
        _ => {
            return Err(IoError::Unsupported {
                format: Format::Unknown,
                reason: format!("{}: write needs a .uff, .unv, .npz, .json or .csv name", path.display()),
            })
        }
    };
    let file = File::create(path)?;
    match format {
        Format::Npz => npz::write_npz(model, file),
        _ => {
            let mut w = BufWriter::new(file);
            match format {
                Format::Uff => uff::write_uff(model, &mut w)?,
                Format::Json => json::write_json(model, &mut w)?,
                _ => csv::write_csv(model, &mut w)?,
            }
            w.flush()?;
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_are_told_from_content() {
        assert_eq!(detect_format(b"    -1\n    55\n"), Format::Uff);
        assert_eq!(detect_format(b"\n    -1   \n  2411\n"), Format::Uff);
        assert_eq!(detect_format(b"PK\x03\x04rest"), Format::Npz);
        assert_eq!(detect_format(b"  {\"node_ids\": []}"), Format::Json);
        assert_eq!(detect_format(b"# comment\nnode,dof,mode_1\n"), Format::Csv);
        assert_eq!(detect_format(b"    1C\n    1UUSER\n"), Format::CalculixFrd);
        assert_eq!(detect_format(b"$TITLE   = X\n$EIGENVECTOR\n"), Format::NastranPunch);
        assert_eq!(detect_format(b"1\n   N A S T R A N  EXECUTIVE\n"), Format::NastranF06);
        assert_eq!(detect_format(b"hello"), Format::Unknown);
        assert_eq!(detect_format(b""), Format::Unknown);
        assert_eq!(detect_format(&[0xff, 0xfe, 0x00]), Format::Unknown);
    }
}
