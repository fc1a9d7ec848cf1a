//! Universal File Format (UFF / UNV, ASCII) reader and writer for normal
//! modes.
//!
//! # What is read
//! A UFF file is a sequence of datasets, each between two lines of `    -1`
//! (columns 1-6, nothing else on the line). The reader uses:
//!
//! - **15** (nodes, single precision) and **2411** (nodes, double precision):
//!   node label, definition coordinate system, displacement coordinate
//!   system, x y z in the definition system.
//! - **2420** (coordinate systems): label, type (0 Cartesian, 1 cylindrical,
//!   2 spherical) and a 4 x 3 matrix. Records 5-7 are the rows of the rotation
//!   R that takes local components to global ones, record 8 the origin o:
//!   `x_global = R x_local + o` (checked on the NX fixture: it makes mode 1 a
//!   planar bending mode and the element lengths equal the local spacing).
//! - **164** (units): the length and force factors (file unit = SI x factor);
//!   coordinates are converted to metres, and mass-normalised shapes to
//!   1/sqrt(kg) (translations x sqrt(Mf), rotations x Lf sqrt(Mf), with the
//!   mass factor Mf = force factor / length factor). Without 164, SI is assumed.
//! - **55** (data at nodes) with analysis type 2 (normal mode): record 7
//!   gives load case and mode number, record 8 frequency (Hz), modal mass,
//!   viscous and hysteretic damping ratio; records 9/10 node number and its
//!   3 (data characteristic 2: x y z) or 6 (characteristic 3: x y z rx ry rz)
//!   values, real (data type 2) or complex (5: real and imaginary parts
//!   interleaved; the real parts are kept).
//! - **2414** (analysis data) at nodes (location 1), analysis type 2, result
//!   type 8 (displacement): record 10 field 6 is the mode number, record 12
//!   fields 2, 4, 5, 6 frequency (Hz), modal mass, viscous and hysteretic
//!   damping ratio; data types 2/4 (real) and 5/6 (complex).
//!
//! Every other dataset (151, 164's temperature, 2400, 2412 elements, ...) and
//! every 55/2414 of another analysis or result type is skipped, with a note.
//!
//! # Policies
//! - The nodes and their order are those of the first mode; every later mode
//!   must give the same nodes (in any order). The specification lets writers
//!   leave out all-zero nodes, but that cannot be told apart from a truncated
//!   file, so a missing node is an error.
//! - Modal mass m_r other than 1 (and not 0): shapes are divided by
//!   sqrt(m_r) ([`MassNormalisation::Rescaled`](super::MassNormalisation::Rescaled));
//!   0 means "not stated" ([`MassNormalisation::Unknown`](super::MassNormalisation::Unknown)).
//! - Damping: the viscous ratio of the record; else half the hysteretic
//!   ratio (the equivalent viscous ratio at resonance); else 0. Each is noted.
//! - Mode numbers are kept; if any is 0 (not stated) all modes are numbered
//!   1, 2, ... in file order, with a note. A repeated mode number is an error.
//! - Local systems: values at nodes whose displacement system is a Cartesian
//!   2420 system are rotated to global ([`CoordinateSystems::TransformedToGlobal`]);
//!   values in a system the file does not define, or a non-Cartesian one, are
//!   kept local and listed ([`CoordinateSystems::Local`]).
//!
//! # Scale
//! The reader is streaming (one line in memory) and writes every value
//! straight into the final (node, DOF, mode) array, so the shapes are held
//! once. That array needs the number of modes, which UFF states nowhere; it
//! is estimated after the first mode from the bytes left to read
//! ([`read_uff_with_len`], which [`read_uff_file`] and
//! [`read_model`](super::read_model) call with the file length): modes
//! written alike take alike many bytes, so the estimate is exact for the
//! usual file of mode datasets only. Modes are staged mode-major in groups
//! of up to capacity / 8 (at most 8) and written into the array a group at a
//! time, so each of its cache lines is loaded once per group rather than
//! once per mode. The peak is the shape matrix, the stage (1/8) and the node
//! tables: 1.22 x for 6 DOF, 50 modes (`io_uff_memory` test).
//! If more modes come than estimated (or no length is given, [`read_uff`])
//! the array grows to 1.5 x its mode capacity, or to a new estimate, and
//! unused capacity is given back at the end; each growth or trim is one
//! reallocation.
//!
//! # Writing
//! [`write_uff`] writes one 2411 (if the model has coordinates) and one 55
//! per mode: modal mass 1, the mode's viscous damping ratio, 3 values per node
//! if the model carries translations only, else 6 (DOFs the model lacks are
//! written as 0). Values are written `E13.5` (six significant digits), as the
//! specification's format; coordinates `E25.16`.

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufRead, BufWriter, Write};
use std::path::Path;

use super::assemble::{assemble, mass_scale, rotate, MassScale, Post, Rescale, Rotation, Units};
use super::error::perr;
use super::lines::{is_blank, is_delimiter, Lines};
use super::numfmt::{fmt_e, parse_ints, parse_reals, trim};
use super::{show, CoordinateSystems, Format, IoError, ReadReport};
use crate::model::{Dof, ModalData, ModalModel};

/// A node of dataset 15 or 2411.
#[derive(Clone, Copy)]
struct NodeGeom {
    def_cs: i64,
    disp_cs: i64,
    xyz: [f64; 3],
}

/// A coordinate system of dataset 2420.
#[derive(Clone, Copy)]
struct CoordSys {
    kind: i64,
    rot: [[f64; 3]; 3],
    origin: [f64; 3],
}

/// The header of one mode (dataset 55 or 2414).
struct ModeHead {
    number: i64,
    freq_hz: f64,
    eigenvalue: f64,
    modal_mass: f64,
    viscous: f64,
    hysteretic: f64,
    line: usize,
}

/// Everything gathered while reading.
#[derive(Default)]
struct State {
    geom: HashMap<u64, NodeGeom>,
    systems: HashMap<i64, CoordSys>,
    /// Dataset 164: (description, length factor, force factor).
    units: Option<(String, f64, f64)>,
    /// Values per node of the modes (3 or 6) and where that was set.
    ndv: usize,
    ndv_line: usize,
    node_ids: Vec<u64>,
    node_index: HashMap<u64, usize>,
    modes: Vec<ModeHead>,
    /// Length of the input in bytes, if known (for the mode estimate).
    len_hint: Option<u64>,
    /// Byte offset of the dataset being read, and of the first mode's.
    dataset_byte: u64,
    first_mode_byte: u64,
    /// Mode values in the final layout: row `node * ndv + k`, mode j at
    /// `row * cap + j`; `cap` modes per row.
    shapes: Vec<f64>,
    cap: usize,
    /// Modes `staged_from..` not yet in `shapes`, mode-major (row r of the
    /// g-th at `g * rows + r`), up to `group` of them: written into `shapes`
    /// together, so each cache line of it is loaded once per group, not once
    /// per mode.
    stage: Vec<f64>,
    group: usize,
    staged_from: usize,
    /// `stamp[i] == mode + 1` once node i was seen in that mode.
    stamp: Vec<u32>,
    skipped: Vec<(String, usize)>,
    max_imag: f64,
    ints: Vec<i64>,
    reals: Vec<f64>,
}

impl State {
    /// Modes expected in all, with `done` modes read at byte `now` of the
    /// input: `done` plus the bytes left over the bytes per mode so far.
    /// `None` without a length hint.
    fn estimate_modes(&self, done: usize, now: u64) -> Option<usize> {
        let per_mode = (now - self.first_mode_byte) / done as u64;
        let left = self.len_hint?.saturating_sub(now) / per_mode.max(1);
        Some(done.saturating_add(usize::try_from(left).unwrap_or(usize::MAX)))
    }

    /// Sets the mode capacity of the shape array to `new_cap` (more than the
    /// modes read): one exact reallocation, then the rows move to their new
    /// places. Falls back to 1.5 x the capacity if `new_cap` (an estimate
    /// from a wrong length) cannot be allocated.
    fn grow(&mut self, new_cap: usize) {
        let (rows, cap) = (self.node_ids.len() * self.ndv, self.cap);
        let least = cap + cap.div_ceil(2);
        let len = match rows.checked_mul(new_cap) {
            Some(len) if self.shapes.try_reserve_exact(len - self.shapes.len()).is_ok() => len,
            _ if new_cap > least => return self.grow(least),
            _ => {
                let len = rows * new_cap;
                self.shapes.reserve_exact(len - self.shapes.len());
                len
            }
        };
        self.shapes.resize(len, 0.0);
        // Last row first: each moves up, past rows still to move.
        for r in (1..rows).rev() {
            self.shapes.copy_within(r * cap..r * cap + cap, r * new_cap);
        }
        self.cap = new_cap;
    }

    /// Moves the staged modes `staged_from..upto` into the shape array.
    fn flush(&mut self, upto: usize) {
        let (rows, cap, j0) = (self.node_ids.len() * self.ndv, self.cap, self.staged_from);
        let cnt = upto - j0;
        for (r, dst) in self.shapes.chunks_exact_mut(cap).enumerate() {
            for (g, d) in dst[j0..upto].iter_mut().enumerate().take(cnt) {
                *d = self.stage[g * rows + r];
            }
        }
        self.staged_from = upto;
    }

    /// Puts the values of node `i` in mode `j` (not the first) in the stage,
    /// or straight into the shape array.
    #[inline]
    fn put(&mut self, i: usize, j: usize, vals: &[f64]) {
        let ndv = self.ndv;
        if self.group > 1 {
            let at = (j - self.staged_from) * self.node_ids.len() * ndv + i * ndv;
            self.stage[at..at + ndv].copy_from_slice(vals);
        } else {
            let cap = self.cap;
            for (k, &v) in vals.iter().enumerate() {
                self.shapes[(i * ndv + k) * cap + j] = v;
            }
        }
    }

    /// Gives the shape array exactly `m` modes per row.
    fn trim(&mut self, m: usize) {
        let (rows, cap) = (self.node_ids.len() * self.ndv, self.cap);
        if cap == m {
            return;
        }
        for r in 1..rows {
            self.shapes.copy_within(r * cap..r * cap + m, r * m);
        }
        self.shapes.truncate(rows * m);
        self.shapes.shrink_to_fit();
        self.cap = m;
    }

    fn skip_note(&mut self, what: String) {
        if let Some(e) = self.skipped.iter_mut().find(|(w, _)| *w == what) {
            e.1 += 1;
        } else {
            self.skipped.push((what, 1));
        }
    }
}

/// Reads the normal modes of a UFF file (see the [module docs](self)).
///
/// # Examples
///
/// A UFF built in memory (datasets 2411 + 55 by [`write_uff`]) and read
/// back; the file states unit modal masses and keeps six significant digits
/// (`E13.5`) of each shape value:
///
/// ```
/// use modal_core::io::{read_uff, write_uff};
/// use modal_core::io::{Format, MassNormalisation};
/// use modal_core::model::Dof;
/// use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
///
/// let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default())?;
/// let mut file = Vec::new();
/// write_uff(&beam, &mut file)?;
/// let (back, report) = read_uff(file.as_slice())?;
/// assert_eq!(report.format, Format::Uff);
/// assert_eq!(report.mass_normalisation, MassNormalisation::Stated);
/// assert_eq!(back.n_modes(), 6);
/// let (a, b) = (beam.mode_shape(10, Dof::Y)?, back.mode_shape(10, Dof::Y)?);
/// assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 5e-6 * x.abs()));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn read_uff<R: BufRead>(reader: R) -> Result<(ModalModel, ReadReport), IoError> {
    read(reader, None)
}

/// [`read_uff`] of an input of `len_bytes` bytes: the length gives the
/// estimate of the number of modes that keeps the peak memory at the shape
/// matrix (see [Scale](self#scale)). A wrong length costs memory or time,
/// never correctness.
pub fn read_uff_with_len<R: BufRead>(reader: R, len_bytes: u64) -> Result<(ModalModel, ReadReport), IoError> {
    read(reader, Some(len_bytes))
}

fn read<R: BufRead>(reader: R, len_hint: Option<u64>) -> Result<(ModalModel, ReadReport), IoError> {
    let mut lines = Lines::new(reader);
    let mut st = State {
        len_hint,
        ..State::default()
    };
    loop {
        st.dataset_byte = lines.bytes_read();
        let start = lines.line_no() + 1;
        let Some(line) = lines.next_line()? else {
            break;
        };
        if is_blank(line) {
            continue;
        }
        if !is_delimiter(line) {
            return Err(perr(start, "'    -1' starting a dataset", show(line)));
        }
        let head_no = start + 1;
        let Some(head) = lines.next_line()? else {
            return Err(perr(head_no, "a dataset number after '    -1'", "end of file"));
        };
        let head_t = trim(head);
        let number_txt: &[u8] = head_t.split(|b| b.is_ascii_whitespace()).next().unwrap_or(b"");
        if number_txt.last().is_some_and(|b| b.eq_ignore_ascii_case(&b'b')) {
            return Err(IoError::Unsupported {
                format: Format::Uff,
                reason: format!(
                    "line {}: binary dataset {} (only ASCII UFF is read)",
                    head_no,
                    String::from_utf8_lossy(number_txt)
                ),
            });
        }
        let Some(number) = std::str::from_utf8(number_txt).ok().and_then(|s| s.parse::<u32>().ok()) else {
            return Err(perr(head_no, "a dataset number (I6)", show(head)));
        };
        match number {
            15 => read_15(&mut lines, &mut st)?,
            2411 => read_2411(&mut lines, &mut st)?,
            2420 => read_2420(&mut lines, &mut st)?,
            164 => read_164(&mut lines, &mut st)?,
            55 => read_55(&mut lines, &mut st, start)?,
            2414 => read_2414(&mut lines, &mut st, start)?,
            n => {
                skip_dataset(&mut lines, n, start)?;
                st.skip_note(format!("dataset {n}"));
            }
        }
    }
    finish(st, lines.line_no())
}

/// Reads a UFF file by path.
pub fn read_uff_file(path: impl AsRef<Path>) -> Result<(ModalModel, ReadReport), IoError> {
    let file = File::open(path)?;
    let len = file.metadata()?.len();
    read_uff_with_len(std::io::BufReader::with_capacity(1 << 16, file), len)
}

/// The next line inside dataset `n` (begun at line `start`); end of file
/// or the closing delimiter are errors, as the record `what` is required.
fn record<'a, R: BufRead>(lines: &'a mut Lines<R>, n: u32, start: usize, what: &str) -> Result<&'a [u8], IoError> {
    let no = lines.line_no() + 1;
    match lines.next_line()? {
        None => Err(perr(
            no,
            format!("{what} of dataset {n} (begun at line {start})"),
            "end of file",
        )),
        Some(l) if is_delimiter(l) => Err(perr(
            no,
            format!("{what} of dataset {n} (begun at line {start})"),
            "'    -1' (end of dataset)",
        )),
        Some(l) => Ok(l),
    }
}

fn skip_dataset<R: BufRead>(lines: &mut Lines<R>, n: u32, start: usize) -> Result<(), IoError> {
    loop {
        let no = lines.line_no() + 1;
        match lines.next_line()? {
            None => {
                return Err(perr(
                    no,
                    format!("'    -1' closing dataset {n} (begun at line {start})"),
                    "end of file",
                ))
            }
            Some(l) if is_delimiter(l) => return Ok(()),
            Some(_) => {}
        }
    }
}

/// Integer fields of a record, at least `min` of them.
fn ints_of<R: BufRead>(
    lines: &mut Lines<R>,
    st: &mut State,
    n: u32,
    start: usize,
    what: &str,
    min: usize,
) -> Result<(), IoError> {
    let no = lines.line_no() + 1;
    let l = record(lines, n, start, what)?;
    if let Err(bad) = parse_ints(l, 10, &mut st.ints) {
        return Err(perr(no, format!("{what}: integers (I10)"), show(bad)));
    }
    if st.ints.len() < min {
        return Err(perr(
            no,
            format!("{what}: {min} integers"),
            format!("{} in {}", st.ints.len(), show(l)),
        ));
    }
    Ok(())
}

/// `count` real fields, over as many lines as they take.
fn reals_of<R: BufRead>(
    lines: &mut Lines<R>,
    st: &mut State,
    n: u32,
    start: usize,
    what: &str,
    width: usize,
    count: usize,
) -> Result<(), IoError> {
    st.reals.clear();
    while st.reals.len() < count {
        let no = lines.line_no() + 1;
        let l = record(lines, n, start, what)?;
        if let Err(bad) = parse_reals(l, width, &mut st.reals) {
            return Err(perr(no, format!("{what}: real numbers"), show(bad)));
        }
        if st.reals.len() > count {
            return Err(perr(
                no,
                format!("{what}: {count} real numbers"),
                format!("{} ({})", st.reals.len(), show(l)),
            ));
        }
        if let Some(v) = st.reals.iter().find(|v| !v.is_finite()) {
            return Err(perr(no, format!("{what}: finite numbers"), v.to_string()));
        }
    }
    Ok(())
}

fn node_label(v: i64, line: usize, l: &[u8]) -> Result<u64, IoError> {
    if v <= 0 {
        return Err(perr(line, "a positive node label", show(l)));
    }
    Ok(v as u64)
}

fn add_node(st: &mut State, label: u64, g: NodeGeom, line: usize) -> Result<(), IoError> {
    if let Some(v) = g.xyz.iter().find(|v| !v.is_finite()) {
        return Err(perr(line, format!("finite coordinates of node {label}"), v.to_string()));
    }
    if st.geom.insert(label, g).is_some() {
        return Err(perr(
            line,
            format!("a node label not given before (node {label} is a duplicate)"),
            label.to_string(),
        ));
    }
    Ok(())
}

/// Dataset 15: `label def_cs disp_cs color x y z` on one line (4I10, 3E13.5).
fn read_15<R: BufRead>(lines: &mut Lines<R>, st: &mut State) -> Result<(), IoError> {
    loop {
        let no = lines.line_no() + 1;
        let Some(l) = lines.next_line()? else {
            return Err(perr(no, "'    -1' closing dataset 15", "end of file"));
        };
        if is_delimiter(l) {
            return Ok(());
        }
        let toks: Vec<&[u8]> = super::numfmt::tokens(l).collect();
        let bad = || perr(no, "a node record: label, 3 integers, x y z (4I10, 3E13.5)", show(l));
        let (ints, reals) = if toks.len() == 7 {
            (toks[..4].to_vec(), toks[4..].to_vec())
        } else if l.len() >= 40 + 3 * 13 {
            (
                (0..4).map(|i| trim(&l[i * 10..i * 10 + 10])).collect(),
                (0..3).map(|i| trim(&l[40 + i * 13..53 + i * 13])).collect(),
            )
        } else {
            return Err(bad());
        };
        let i: Vec<i64> = ints
            .iter()
            .map(|t| super::numfmt::parse_i64(t))
            .collect::<Option<_>>()
            .ok_or_else(bad)?;
        let r: Vec<f64> = reals
            .iter()
            .map(|t| super::numfmt::parse_f64(t))
            .collect::<Option<_>>()
            .ok_or_else(bad)?;
        let label = node_label(i[0], no, l)?;
        add_node(
            st,
            label,
            NodeGeom {
                def_cs: i[1],
                disp_cs: i[2],
                xyz: [r[0], r[1], r[2]],
            },
            no,
        )?;
    }
}

/// Dataset 2411: record 1 `label def_cs disp_cs color` (4I10), record 2
/// `x y z` (3D25.16).
fn read_2411<R: BufRead>(lines: &mut Lines<R>, st: &mut State) -> Result<(), IoError> {
    loop {
        let no = lines.line_no() + 1;
        let Some(l) = lines.next_line()? else {
            return Err(perr(no, "'    -1' closing dataset 2411", "end of file"));
        };
        if is_delimiter(l) {
            return Ok(());
        }
        if let Err(bad) = parse_ints(l, 10, &mut st.ints) {
            return Err(perr(
                no,
                "a node record: label, def. system, disp. system, colour (4I10)",
                show(bad),
            ));
        }
        if st.ints.len() != 4 {
            return Err(perr(
                no,
                "a node record: label, def. system, disp. system, colour (4I10)",
                show(l),
            ));
        }
        let (label, def_cs, disp_cs) = (node_label(st.ints[0], no, l)?, st.ints[1], st.ints[2]);
        reals_of(lines, st, 2411, no, &format!("coordinates of node {label}"), 25, 3)?;
        let xyz = [st.reals[0], st.reals[1], st.reals[2]];
        add_node(st, label, NodeGeom { def_cs, disp_cs, xyz }, no)?;
    }
}

/// Dataset 2420: part UID, part name, then per system: label/type/colour,
/// name, 4 rows of 3 reals.
fn read_2420<R: BufRead>(lines: &mut Lines<R>, st: &mut State) -> Result<(), IoError> {
    let start = lines.line_no() - 1;
    record(lines, 2420, start, "record 1 (part UID)")?;
    record(lines, 2420, start, "record 2 (part name)")?;
    loop {
        let no = lines.line_no() + 1;
        let Some(l) = lines.next_line()? else {
            return Err(perr(no, "'    -1' closing dataset 2420", "end of file"));
        };
        if is_delimiter(l) {
            return Ok(());
        }
        if parse_ints(l, 10, &mut st.ints).is_err() || st.ints.len() < 2 {
            return Err(perr(no, "record 3: system label, type, colour (3I10)", show(l)));
        }
        let (label, kind) = (st.ints[0], st.ints[1]);
        let found = show(l);
        record(lines, 2420, start, "record 4 (system name)")?;
        let mut m = [[0.0; 3]; 4];
        for (r, row) in m.iter_mut().enumerate() {
            reals_of(
                lines,
                st,
                2420,
                start,
                &format!("row {} of the matrix of system {label}", r + 1),
                25,
                3,
            )?;
            row.copy_from_slice(&st.reals[..3]);
        }
        if st
            .systems
            .insert(
                label,
                CoordSys {
                    kind,
                    rot: [m[0], m[1], m[2]],
                    origin: m[3],
                },
            )
            .is_some()
        {
            return Err(perr(
                no,
                format!("a new coordinate system label (system {label} is a duplicate)"),
                found,
            ));
        }
    }
}

/// Dataset 164: units code/description, then length, force, temperature
/// factors, then temperature offset.
fn read_164<R: BufRead>(lines: &mut Lines<R>, st: &mut State) -> Result<(), IoError> {
    let start = lines.line_no() - 1;
    let l = record(lines, 164, start, "record 1 (units code and description)")?;
    let desc = String::from_utf8_lossy(l.get(10..30).unwrap_or(b"")).trim().to_string();
    let no = lines.line_no() + 1;
    reals_of(
        lines,
        st,
        164,
        start,
        "record 2 (length, force, temperature factors)",
        25,
        3,
    )?;
    let (lf, ff) = (st.reals[0], st.reals[1]);
    if lf <= 0.0 || ff <= 0.0 {
        return Err(perr(no, "positive length and force factors", format!("{lf}, {ff}")));
    }
    st.units = Some((desc, lf, ff));
    skip_dataset(lines, 164, start)
}

/// Sets (first mode) or checks the number of values per node.
fn check_ndv(st: &mut State, ndv: usize, line: usize, n: u32) -> Result<(), IoError> {
    if st.ndv == 0 {
        st.ndv = ndv;
        st.ndv_line = line;
    } else if st.ndv != ndv {
        return Err(perr(
            line,
            format!("{} values per node, as the first mode (line {})", st.ndv, st.ndv_line),
            format!("{ndv} (dataset {n})"),
        ));
    }
    Ok(())
}

fn ndv_of(characteristic: i64) -> Option<usize> {
    match characteristic {
        2 => Some(3),
        3 => Some(6),
        _ => None,
    }
}

/// Dataset 55 (data at nodes).
fn read_55<R: BufRead>(lines: &mut Lines<R>, st: &mut State, start: usize) -> Result<(), IoError> {
    for k in 1..=5 {
        record(lines, 55, start, &format!("record {k} (ID line {k})"))?;
    }
    ints_of(
        lines,
        st,
        55,
        start,
        "record 6 (model type, analysis type, data characteristic, data type, data type, values per node)",
        6,
    )?;
    let rec6 = lines.line_no();
    let (analysis, characteristic, data_type, ndv_rec) = (st.ints[1], st.ints[2], st.ints[4], st.ints[5]);
    if analysis != 2 {
        st.skip_note(format!("dataset 55 of analysis type {analysis} (not normal modes)"));
        return skip_dataset(lines, 55, start);
    }
    let Some(ndv) = ndv_of(characteristic) else {
        st.skip_note(format!(
            "dataset 55 with data characteristic {characteristic} (not a 3- or 6-DOF vector)"
        ));
        return skip_dataset(lines, 55, start);
    };
    if ndv_rec != ndv as i64 {
        return Err(perr(
            rec6,
            format!("{ndv} values per node (data characteristic {characteristic})"),
            ndv_rec.to_string(),
        ));
    }
    let complex = match data_type {
        2 => false,
        5 => true,
        t => return Err(perr(rec6, "data type 2 (real) or 5 (complex)", t.to_string())),
    };
    check_ndv(st, ndv, rec6, 55)?;
    ints_of(
        lines,
        st,
        55,
        start,
        "record 7 (NINT, NRVAL, load case, mode number)",
        2,
    )?;
    let rec7 = lines.line_no();
    let (nint, nrval) = (st.ints[0], st.ints[1]);
    if !(1..=10).contains(&nint) || !(1..=12).contains(&nrval) || st.ints.len() < 2 + nint as usize {
        return Err(perr(
            rec7,
            "record 7: 1 <= NINT <= 10, 1 <= NRVAL <= 12, then NINT integers",
            format!("{:?}", st.ints),
        ));
    }
    let number = if nint >= 2 { st.ints[3] } else { 0 };
    reals_of(
        lines,
        st,
        55,
        start,
        "record 8 (frequency, modal mass, viscous and hysteretic damping)",
        13,
        nrval as usize,
    )?;
    let r = |i: usize| st.reals.get(i).copied().unwrap_or(0.0);
    let head = ModeHead {
        number,
        freq_hz: r(0),
        eigenvalue: 0.0,
        modal_mass: r(1),
        viscous: r(2),
        hysteretic: r(3),
        line: start,
    };
    read_values(lines, st, head, 55, start, complex)
}

/// Dataset 2414 (analysis data).
fn read_2414<R: BufRead>(lines: &mut Lines<R>, st: &mut State, start: usize) -> Result<(), IoError> {
    record(lines, 2414, start, "record 1 (analysis dataset label)")?;
    record(lines, 2414, start, "record 2 (analysis dataset name)")?;
    ints_of(lines, st, 2414, start, "record 3 (dataset location)", 1)?;
    let location = st.ints[0];
    for k in 4..=8 {
        record(lines, 2414, start, &format!("record {k} (ID line {})", k - 3))?;
    }
    ints_of(
        lines,
        st,
        2414,
        start,
        "record 9 (model type, analysis type, data characteristic, result type, data type, values)",
        6,
    )?;
    let rec9 = lines.line_no();
    let (analysis, characteristic, result, data_type, nvaldc) =
        (st.ints[1], st.ints[2], st.ints[3], st.ints[4], st.ints[5]);
    if location != 1 {
        st.skip_note(format!("dataset 2414 at location {location} (not data at nodes)"));
        return skip_dataset(lines, 2414, start);
    }
    if analysis != 2 {
        st.skip_note(format!("dataset 2414 of analysis type {analysis} (not normal modes)"));
        return skip_dataset(lines, 2414, start);
    }
    if result != 8 {
        st.skip_note(format!("dataset 2414 of result type {result} (not displacement)"));
        return skip_dataset(lines, 2414, start);
    }
    let Some(ndv) = ndv_of(characteristic) else {
        st.skip_note(format!(
            "dataset 2414 with data characteristic {characteristic} (not a 3- or 6-DOF vector)"
        ));
        return skip_dataset(lines, 2414, start);
    };
    if nvaldc != ndv as i64 {
        return Err(perr(
            rec9,
            format!("{ndv} values per node (data characteristic {characteristic})"),
            nvaldc.to_string(),
        ));
    }
    let complex = match data_type {
        2 | 4 => false,
        5 | 6 => true,
        t => return Err(perr(rec9, "data type 2 or 4 (real) or 5 or 6 (complex)", t.to_string())),
    };
    check_ndv(st, ndv, rec9, 2414)?;
    ints_of(lines, st, 2414, start, "record 10 (integer analysis data 1-8)", 6)?;
    let number = st.ints[5];
    ints_of(lines, st, 2414, start, "record 11 (integer analysis data 9-10)", 0)?;
    reals_of(lines, st, 2414, start, "record 12 (real analysis data 1-6)", 13, 6)?;
    let r = st.reals.clone();
    reals_of(lines, st, 2414, start, "record 13 (real analysis data 7-12)", 13, 6)?;
    let head = ModeHead {
        number,
        freq_hz: r[1],
        eigenvalue: r[2],
        modal_mass: r[3],
        viscous: r[4],
        hysteretic: r[5],
        line: start,
    };
    read_values(lines, st, head, 2414, start, complex)
}

/// Records "node number" / "values" up to the closing delimiter, for one mode.
fn read_values<R: BufRead>(
    lines: &mut Lines<R>,
    st: &mut State,
    head: ModeHead,
    n: u32,
    start: usize,
    complex: bool,
) -> Result<(), IoError> {
    let j = st.modes.len();
    let first = j == 0;
    if first {
        st.first_mode_byte = st.dataset_byte;
    } else if j == st.cap {
        // More modes than estimated: estimate again, or grow by half.
        let new_cap = match st.estimate_modes(j, lines.bytes_read()) {
            Some(e) => e.max(j + 1),
            None => j + j.div_ceil(2),
        };
        st.grow(new_cap);
    }
    let stamp = j as u32 + 1;
    let mut pos = 0usize;
    let mut seen = 0usize;
    loop {
        let no = lines.line_no() + 1;
        let Some(l) = lines.next_line()? else {
            return Err(perr(
                no,
                format!("a node number or '    -1' closing dataset {n} (begun at line {start})"),
                "end of file",
            ));
        };
        if is_delimiter(l) {
            break;
        }
        let node = match super::numfmt::parse_i64(trim(l)) {
            Some(v) if v > 0 => v as u64,
            _ => {
                return Err(perr(
                    no,
                    format!("a node number (I10) in dataset {n} (begun at line {start})"),
                    show(l),
                ))
            }
        };
        let vals = node_values(lines, st, node, complex)?;
        let repeated = || {
            perr(
                no,
                format!("each node once per mode (node {node} is repeated in dataset {n} begun at line {start})"),
                node.to_string(),
            )
        };
        if first {
            if st.node_index.insert(node, st.node_ids.len()).is_some() {
                return Err(repeated());
            }
            st.node_ids.push(node);
            st.stamp.push(stamp);
            st.shapes.extend_from_slice(&vals[..st.ndv]);
            continue;
        }
        let i = if st.node_ids.get(pos) == Some(&node) {
            pos
        } else {
            match st.node_index.get(&node) {
                Some(&i) => i,
                None => {
                    return Err(perr(
                        no,
                        format!("a node of the first mode (dataset at line {})", st.modes[0].line),
                        format!("node {node}, not in the first mode"),
                    ))
                }
            }
        };
        if st.stamp[i] == stamp {
            return Err(repeated());
        }
        st.stamp[i] = stamp;
        seen += 1;
        pos = i + 1;
        st.put(i, j, &vals[..st.ndv]);
    }
    close_mode(lines, st, head, n, start, seen)
}

/// The values of `node` in one mode, over one or more lines (6 per line in
/// the standard); of complex values the real parts (the largest imaginary
/// part is kept in `st`).
fn node_values<R: BufRead>(
    lines: &mut Lines<R>,
    st: &mut State,
    node: u64,
    complex: bool,
) -> Result<[f64; 12], IoError> {
    let ndv = st.ndv;
    let per_node = if complex { 2 * ndv } else { ndv };
    st.reals.clear();
    while st.reals.len() < per_node {
        let vno = lines.line_no() + 1;
        let l = match lines.next_line()? {
            Some(l) if !is_delimiter(l) => l,
            other => {
                let found = if other.is_some() {
                    "'    -1' (end of dataset)".to_string()
                } else {
                    "end of file".to_string()
                };
                return Err(perr(
                    vno,
                    format!("{per_node} values for node {node} (have {})", st.reals.len()),
                    found,
                ));
            }
        };
        if let Err(bad) = parse_reals(l, 13, &mut st.reals) {
            return Err(perr(vno, format!("{per_node} real values for node {node}"), show(bad)));
        }
        if st.reals.len() > per_node {
            return Err(perr(
                vno,
                format!("{per_node} values for node {node}"),
                format!("{} values ({})", st.reals.len(), show(l)),
            ));
        }
        if let Some(v) = st.reals.iter().find(|v| !v.is_finite()) {
            return Err(perr(vno, format!("finite values for node {node}"), v.to_string()));
        }
    }
    let mut vals = [0.0f64; 12];
    if complex {
        for (v, pair) in vals[..ndv].iter_mut().zip(st.reals.chunks_exact(2)) {
            *v = pair[0];
            st.max_imag = st.max_imag.max(pair[1].abs());
        }
    } else {
        vals[..ndv].copy_from_slice(&st.reals[..ndv]);
    }
    Ok(vals)
}

/// Ends mode `st.modes.len()` at its closing delimiter: after the first
/// mode, sizes the shape array from the estimate; after a later one, checks
/// that it gave every node (`seen` of them).
fn close_mode<R: BufRead>(
    lines: &Lines<R>,
    st: &mut State,
    head: ModeHead,
    n: u32,
    start: usize,
    seen: usize,
) -> Result<(), IoError> {
    let j = st.modes.len();
    let end = lines.line_no();
    if j == 0 {
        if st.node_ids.is_empty() {
            return Err(perr(
                end,
                format!("node data in dataset {n} (begun at line {start})"),
                "an empty dataset",
            ));
        }
        // One mode per row so far; the rest go into the estimated capacity.
        st.shapes.shrink_to_fit();
        st.cap = 1;
        if let Some(cap) = st.estimate_modes(1, lines.bytes_read()).filter(|&c| c > 1) {
            st.grow(cap);
            // Stage up to cap / 8 modes (1/8 of the matrix, and 8 modes,
            // one cache line per row, at most).
            st.group = (st.cap / 8).clamp(1, 8);
            if st.group > 1 {
                st.stage = vec![0.0; st.group * st.shapes.len() / st.cap];
            }
        }
        st.staged_from = 1;
    } else if seen != st.node_ids.len() {
        let stamp = j as u32 + 1;
        let missing = st.stamp.iter().position(|&s| s != stamp).map_or(0, |i| st.node_ids[i]);
        return Err(perr(
            end,
            format!(
                "data for every node of the first mode ({} nodes), e.g. node {missing}",
                st.node_ids.len()
            ),
            format!("{seen} nodes in dataset {n} (begun at line {start})"),
        ));
    }
    st.modes.push(head);
    if st.group > 1 && j + 1 - st.staged_from == st.group {
        st.flush(j + 1);
    }
    Ok(())
}

/// Mode numbers, frequencies, damping, normalisation, units and coordinate
/// systems; then the (node, DOF, mode) array.
fn finish(mut st: State, last_line: usize) -> Result<(ModalModel, ReadReport), IoError> {
    let mut report = ReadReport::new(Format::Uff);
    if st.modes.is_empty() {
        return Err(no_modes(&st, last_line));
    }
    let m = st.modes.len();
    let notes = &mut report.notes;
    for (w, c) in &st.skipped {
        notes.push(format!("skipped {c} x {w}"));
    }
    let numbers = mode_numbers(&st.modes, notes)?;
    let freqs = frequencies(&st.modes, &numbers, notes)?;
    let damping = damping(&st.modes, &numbers, notes)?;
    let mass = normalisation(&st.modes, &numbers, notes)?;
    report.mass_normalisation = mass.normalisation.clone();
    let units = units(&st.units, &mut report.notes);
    let geometry = geometry(&st, &mut report.notes);
    report.coordinate_systems = geometry.systems;
    if st.max_imag > 0.0 {
        report.notes.push(format!(
            "complex data: imaginary parts up to {:e} dropped (real parts kept)",
            st.max_imag
        ));
    }

    // Shapes: drop the spare mode capacity; assembly scales and rotates in place.
    drop(std::mem::take(&mut st.geom));
    drop(std::mem::take(&mut st.node_index));
    if st.group > 1 {
        st.flush(m);
        st.stage = Vec::new();
    }
    st.trim(m);
    let data = ModalData {
        frequencies_hz: freqs,
        damping,
        node_ids: st.node_ids,
        dofs: Dof::ALL[..st.ndv].to_vec(),
        shapes: st.shapes,
        coordinates: geometry.coordinates,
        mode_numbers: Some(numbers),
    };
    let post = Post {
        rotations: geometry.rotations,
        units: Some(units),
        ..Post::scaled(mass)
    };
    assemble(data, post, report)
}

/// The error of a file without normal modes: what it held instead.
fn no_modes(st: &State, last_line: usize) -> IoError {
    let found = if st.skipped.is_empty() {
        "none".to_string()
    } else {
        st.skipped
            .iter()
            .map(|(w, c)| format!("{c} x {w}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    perr(
        last_line,
        "at least one normal-mode dataset (55 or 2414, analysis type 2, displacement at nodes)",
        found,
    )
}

/// The file's mode numbers, all different; 1, 2, ... if any is 0.
fn mode_numbers(modes: &[ModeHead], notes: &mut Vec<String>) -> Result<Vec<u32>, IoError> {
    let mut numbers: Vec<u32> = Vec::with_capacity(modes.len());
    if modes.iter().any(|h| h.number <= 0) {
        notes.push("mode numbers not stated (0) in the file: modes numbered 1, 2, ... in file order".to_string());
        numbers.extend(1..=modes.len() as u32);
        return Ok(numbers);
    }
    for h in modes {
        let n = u32::try_from(h.number).map_err(|_| perr(h.line, "a mode number below 2^32", h.number.to_string()))?;
        if numbers.contains(&n) {
            return Err(perr(
                h.line,
                format!("a new mode number (mode {n} was given before)"),
                n.to_string(),
            ));
        }
        numbers.push(n);
    }
    Ok(numbers)
}

/// Frequencies (Hz): from the eigenvalue where the frequency is 0, slightly
/// negative ones clamped to 0.
fn frequencies(modes: &[ModeHead], numbers: &[u32], notes: &mut Vec<String>) -> Result<Vec<f64>, IoError> {
    let mut freqs = Vec::with_capacity(modes.len());
    for (h, &n) in modes.iter().zip(numbers) {
        let mut f = h.freq_hz;
        if f == 0.0 && h.eigenvalue > 0.0 {
            f = h.eigenvalue.sqrt() / (2.0 * core::f64::consts::PI);
            notes.push(format!(
                "mode {n}: frequency 0 but eigenvalue {}: f = sqrt(eigenvalue)/(2 pi) = {f} Hz used",
                h.eigenvalue
            ));
        }
        if f < 0.0 {
            if f > -crate::model::RIGID_BODY_HZ {
                notes.push(format!("mode {n}: frequency {f} Hz clamped to 0 (rigid-body mode)"));
                f = 0.0;
            } else {
                return Err(perr(
                    h.line,
                    format!("a non-negative frequency for mode {n}"),
                    f.to_string(),
                ));
            }
        }
        freqs.push(f);
    }
    Ok(freqs)
}

/// Damping ratios: viscous, else half the hysteretic, else 0.
fn damping(modes: &[ModeHead], numbers: &[u32], notes: &mut Vec<String>) -> Result<Vec<f64>, IoError> {
    let mut damping = Vec::with_capacity(modes.len());
    let (mut from_hyst, mut none) = (Vec::new(), Vec::new());
    for (h, &n) in modes.iter().zip(numbers) {
        let z = if h.viscous != 0.0 {
            h.viscous
        } else if h.hysteretic != 0.0 {
            from_hyst.push(n);
            h.hysteretic / 2.0
        } else {
            none.push(n);
            0.0
        };
        if !(0.0..1.0).contains(&z) {
            return Err(perr(
                h.line,
                format!("a damping ratio in [0, 1) for mode {n}"),
                z.to_string(),
            ));
        }
        damping.push(z);
    }
    if !from_hyst.is_empty() {
        notes.push(format!(
            "modes {}: no viscous damping ratio; half the hysteretic ratio used",
            list(&from_hyst)
        ));
    }
    if !none.is_empty() {
        notes.push(format!(
            "modes {}: no damping in the file; damping ratio 0 used",
            list(&none)
        ));
    }
    Ok(damping)
}

/// Mass normalisation: each mode divided by sqrt(modal mass) unless it is 1;
/// a modal mass of 0 means not stated.
fn normalisation(modes: &[ModeHead], numbers: &[u32], notes: &mut Vec<String>) -> Result<MassScale, IoError> {
    let mut masses = Vec::with_capacity(modes.len());
    for (h, &n) in modes.iter().zip(numbers) {
        let mm = h.modal_mass;
        if mm < 0.0 {
            return Err(perr(
                h.line,
                format!("a positive modal mass for mode {n}"),
                mm.to_string(),
            ));
        }
        masses.push((mm != 0.0).then_some(mm));
    }
    let mass = mass_scale(&masses, Rescale::EachBeyond(1e-6));
    let listed = |idx: &[usize]| list(&idx.iter().map(|&j| numbers[j]).collect::<Vec<_>>());
    if !mass.rescaled.is_empty() {
        notes.push(format!(
            "modes {}: modal mass other than 1; shapes divided by sqrt(modal mass)",
            listed(&mass.rescaled)
        ));
    }
    if !mass.unknown.is_empty() {
        notes.push(format!(
            "modes {}: no modal mass in the file (0): mass normalisation unknown, shapes kept as written",
            listed(&mass.unknown)
        ));
    }
    Ok(mass)
}

/// Units from dataset 164 (file unit = SI x factor); SI without it.
fn units(units: &Option<(String, f64, f64)>, notes: &mut Vec<String>) -> Units {
    let Some((desc, lf, ff)) = units else {
        notes.push("no units dataset (164): SI units assumed".to_string());
        return Units::SI;
    };
    let mf = ff / lf;
    if *lf != 1.0 || mf != 1.0 {
        notes.push(format!(
            "units (dataset 164) {desc:?}: length factor {lf}, mass factor {mf}: coordinates divided by {lf}; mass-normalised translations multiplied by {}, rotations by {}",
            mf.sqrt(),
            lf * mf.sqrt()
        ));
    }
    Units { length: *lf, mass: mf }
}

/// The nodes' geometry as the model needs it.
struct Geometry {
    /// In the global system, file length unit; `None` unless every node has
    /// them.
    coordinates: Option<Vec<[f64; 3]>>,
    /// Per node, the rotation of its values to global.
    rotations: Vec<Option<Rotation>>,
    /// What the report says about systems.
    systems: CoordinateSystems,
}

/// Coordinates, value rotations and coordinate systems of the mode nodes.
fn geometry(st: &State, notes: &mut Vec<String>) -> Geometry {
    let n_nodes = st.node_ids.len();
    let mut transformed = Vec::new();
    let mut local = Vec::new();
    let mut disp_rot: Vec<Option<Rotation>> = vec![None; n_nodes];
    let mut coords = Vec::with_capacity(if st.geom.is_empty() { 0 } else { n_nodes });
    let mut no_geom = 0usize;
    let cartesian = |cs: i64| st.systems.get(&cs).filter(|s| s.kind == 0);
    for (i, id) in st.node_ids.iter().enumerate() {
        let Some(g) = st.geom.get(id) else {
            no_geom += 1;
            continue;
        };
        let mut is_local = false;
        let mut is_transformed = false;
        let mut xyz = g.xyz;
        if g.def_cs != 0 {
            match cartesian(g.def_cs) {
                Some(s) => {
                    xyz = add(rotate(&s.rot, &xyz), s.origin);
                    is_transformed = true;
                }
                None => is_local = true,
            }
        }
        if g.disp_cs != 0 {
            match cartesian(g.disp_cs) {
                Some(s) => {
                    disp_rot[i] = Some(s.rot);
                    is_transformed = true;
                }
                None => is_local = true,
            }
        }
        coords.push(xyz);
        if is_local {
            local.push(*id);
        } else if is_transformed {
            transformed.push(*id);
        }
    }
    let coordinates = if st.geom.is_empty() {
        notes.push("no node coordinates (no dataset 15 or 2411)".to_string());
        None
    } else if no_geom > 0 {
        notes.push(format!(
            "{no_geom} nodes with mode data have no coordinates: coordinates dropped"
        ));
        None
    } else {
        Some(coords)
    };
    let extra = st.geom.keys().filter(|id| !st.node_index.contains_key(id)).count();
    if extra > 0 {
        notes.push(format!(
            "{extra} nodes of the geometry carry no mode data and were left out"
        ));
    }
    if !transformed.is_empty() {
        notes.push(format!(
            "{} nodes in local Cartesian systems (2420): coordinates and shape values transformed to global",
            transformed.len()
        ));
    }
    let systems = if !local.is_empty() {
        notes.push(format!(
            "nodes {}: in a coordinate system the file does not define as Cartesian (2420): their values are LOCAL, not global",
            list(&local)
        ));
        CoordinateSystems::Local { nodes: local }
    } else if !transformed.is_empty() {
        CoordinateSystems::TransformedToGlobal { nodes: transformed }
    } else {
        CoordinateSystems::Global
    };
    Geometry {
        coordinates,
        rotations: disp_rot,
        systems,
    }
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn list<T: ToString>(v: &[T]) -> String {
    let s: Vec<String> = v.iter().take(20).map(|x| x.to_string()).collect();
    if v.len() > 20 {
        format!("{}, ... ({} in all)", s.join(", "), v.len())
    } else {
        s.join(", ")
    }
}

fn pad80(w: &mut impl Write, s: &str) -> std::io::Result<()> {
    writeln!(w, "{s:<80}")
}

/// Writes the model as UFF: one dataset 2411 (if the model has coordinates,
/// in metres, global system) and one dataset 55 per mode (see the
/// [module docs](self)).
pub fn write_uff<W: Write>(model: &ModalModel, mut w: W) -> Result<(), IoError> {
    let mut s = String::with_capacity(128);
    if let Some(coords) = model.coordinates() {
        writeln!(w, "    -1")?;
        pad80(&mut w, "  2411")?;
        for (id, xyz) in model.node_ids().iter().zip(coords) {
            writeln!(w, "{id:>10}{:>10}{:>10}{:>10}", 0, 0, 11)?;
            s.clear();
            for &v in xyz {
                fmt_e(&mut s, v, 25, 16, 'E');
            }
            writeln!(w, "{s}")?;
        }
        writeln!(w, "    -1")?;
    }
    let translations_only = model.dofs().iter().all(|d| !d.is_rotation());
    let (characteristic, ndv) = if translations_only { (2, 3) } else { (3, 6) };
    // Column k of the file (x y z rx ry rz) comes from the model's DOF index.
    let cols: Vec<Option<usize>> = Dof::ALL[..ndv]
        .iter()
        .map(|d| model.dofs().iter().position(|e| e == d))
        .collect();
    let m = model.n_modes();
    let nd = model.dofs().len();
    let shapes = model.shapes();
    let freqs = model.frequencies_hz();
    for (j, (&number, &f)) in model.mode_numbers().iter().zip(&freqs).enumerate() {
        writeln!(w, "    -1")?;
        pad80(&mut w, "    55")?;
        pad80(&mut w, "modalspace normal modes (mass-normalised, SI units)")?;
        pad80(&mut w, "NONE")?;
        pad80(&mut w, "NONE")?;
        pad80(&mut w, "NONE")?;
        pad80(&mut w, &format!("      MODE{number:>10}  FREQUENCY{f:>13.5E}"))?;
        writeln!(
            w,
            "{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}",
            1, 2, characteristic, 8, 2, ndv
        )?;
        writeln!(w, "{:>10}{:>10}{:>10}{:>10}", 2, 4, 1, number)?;
        s.clear();
        for v in [f, 1.0, model.damping()[j], 0.0] {
            fmt_e(&mut s, v, 13, 5, 'E');
        }
        writeln!(w, "{s}")?;
        for (i, id) in model.node_ids().iter().enumerate() {
            writeln!(w, "{id:>10}")?;
            s.clear();
            for c in &cols {
                let v = c.map_or(0.0, |k| shapes[(i * nd + k) * m + j]);
                fmt_e(&mut s, v, 13, 5, 'E');
            }
            writeln!(w, "{s}")?;
        }
        writeln!(w, "    -1")?;
    }
    Ok(())
}

/// Writes the model as UFF to a file (see [`write_uff`]).
pub fn write_uff_file(model: &ModalModel, path: impl AsRef<Path>) -> Result<(), IoError> {
    let mut w = BufWriter::new(File::create(path)?);
    write_uff(model, &mut w)?;
    w.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::MassNormalisation;

    fn model() -> ModalModel {
        ModalModel::new(ModalData {
            frequencies_hz: vec![1.5, 20.25],
            damping: vec![0.01, 0.02],
            node_ids: vec![5, 3],
            dofs: vec![Dof::X, Dof::Y, Dof::Z],
            shapes: (0..12).map(|v| v as f64 * 0.125 - 0.5).collect(),
            coordinates: Some(vec![[0.0, 1.0, 2.0], [3.5, -1.0, 0.25]]),
            mode_numbers: Some(vec![4, 7]),
        })
        .unwrap()
    }

    #[test]
    fn written_modes_read_back() {
        let mut buf = Vec::new();
        write_uff(&model(), &mut buf).unwrap();
        let (back, report) = read_uff(&buf[..]).unwrap();
        assert_eq!(report.mass_normalisation, MassNormalisation::Stated);
        assert_eq!(back.mode_numbers(), &[4, 7]);
        assert_eq!(back.node_ids(), &[5, 3]);
        assert_eq!(back.shapes(), model().shapes());
        assert_eq!(back.coordinates(), model().coordinates());
        assert_eq!(back.damping(), &[0.01, 0.02]);
        assert!((back.frequencies_hz()[1] - 20.25).abs() < 1e-12);
    }

    #[test]
    fn modal_mass_rescales_and_zero_is_unknown() {
        let text = "    -1\n    55\nNONE\nNONE\nNONE\nNONE\nNONE\n         1         2         2         8         2         3\n         2         4         1         1\n  1.00000e+01  4.00000e+00  0.00000e+00  0.00000e+00\n         1\n  2.0 4.0 6.0\n    -1\n";
        let (m, r) = read_uff(text.as_bytes()).unwrap();
        assert_eq!(m.shapes(), &[1.0, 2.0, 3.0]);
        assert_eq!(
            r.mass_normalisation,
            MassNormalisation::Rescaled {
                modal_masses: vec![4.0]
            }
        );
        let (m, r) = read_uff(text.replace("4.00000e+00", "0.00000e+00").as_bytes()).unwrap();
        assert_eq!(m.shapes(), &[2.0, 4.0, 6.0]);
        assert_eq!(r.mass_normalisation, MassNormalisation::Unknown);
        assert!(r.notes.iter().any(|n| n.contains("damping ratio 0")));
    }
}
