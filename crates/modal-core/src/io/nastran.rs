//! Nastran real normal modes (SOL 103): the printed output `.f06` and the
//! punch file `.pch`.
//!
//! # f06
//! [`read_f06`] reads the `R E A L   E I G E N V A L U E S` table (mode
//! number, eigenvalue omega^2 in (rad/s)^2, frequency in Hz from the `CYCLES`
//! column, generalised mass) and the `R E A L   E I G E N V E C T O R   N O . n`
//! tables (T1 T2 T3 R1 R2 R3 of every grid point), also where a table runs
//! over a page break and repeats its title. Only rows after the title *and*
//! the `POINT ID.` column header are read, so SPC-force and kinetic-energy
//! tables with the same column header are never taken for vectors.
//!
//! From the sorted bulk-data echo, if present, it takes GRID cards (CP,
//! coordinates, CD) and CORD2R cards, to give node coordinates in the basic
//! system and to rotate vectors printed in a local output system (CD != 0)
//! to the basic system. A grid whose CD cannot be resolved (CORD2C/S, CORD1x,
//! a missing card) is left out of the model and listed in the report.
//!
//! Normalisation: generalised mass 1 for every mode is [`MassNormalisation::Stated`];
//! otherwise each shape is divided by sqrt(generalised mass)
//! ([`MassNormalisation::Rescaled`]); without an eigenvalue table it is
//! [`MassNormalisation::Unknown`], with the reason in the notes.
//!
//! Subcases: the first real-eigenvalue table and the vectors after it are
//! read; further tables (other subcases) are noted in the report.
//! Buckling runs (SOL 105 / `ANALYSIS = BUCK` / `STATSUB` in the echo) are
//! rejected with [`FeReadError::NotNormalModes`]: their eigenvalues are load
//! factors, not omega^2.
//!
//! # pch
//! [`read_pch`] reads SORT1 `$EIGENVECTOR` / `$REAL OUTPUT` blocks: a
//! `$EIGENVALUE = x  MODE = n` header, then per grid an 80-column record
//! `id (cols 1-10), type (cols 11-18), T1 T2 T3 (3 x 18 columns)` and a
//! `-CONT-` record with R1 R2 R3, the sequence number in columns 73-80. Other
//! blocks (element forces, stresses, displacements) are skipped. Punch files
//! state neither generalised mass nor coordinates nor CD.
//!
//! Units: Nastran files carry none; frequencies are in Hz, coordinates and
//! shapes are in the model's own units (SI if the model was built in SI).

use super::fe_error::{cols, note_rigid_body_modes, parse_real, shorten, split_reals, Lines};
pub use super::fe_error::{CdHandling, FeReadError, LocalCdGrid};
pub use super::{Format, MassNormalisation, ReadReport};
use crate::model::{Dof, ModalData, ModalModel};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::io::BufRead;

const TWO_PI: f64 = 2.0 * core::f64::consts::PI;
/// Generalised masses within this relative distance of 1 count as 1.
const GM_TOL: f64 = 1e-4;
/// Negative eigenvalues down to this fraction of the largest are clamped to 0.
const NEG_EIG_TOL: f64 = 1e-4;

/// True if `head` (the first few kB of a file) looks like a Nastran `.f06`.
pub fn looks_like_f06(head: &[u8]) -> bool {
    let s = String::from_utf8_lossy(head);
    if s.starts_with('$') {
        return false; // punch records start with `$` headers
    }
    let lower = s.to_ascii_lowercase();
    [
        "r e a l   e i g e n",
        "s o r t e d   b u l k   d a t a",
        "c a s e    c o n t r o l",
        "n a s t r a n",
        "e x e c u t i v e   c o n t r o l",
        "nastran",
    ]
    .iter()
    .any(|k| lower.contains(k))
}

/// True if `head` looks like a Nastran punch file: 80-column records whose
/// `$` header lines name a Nastran output block.
pub fn looks_like_pch(head: &[u8]) -> bool {
    let s = String::from_utf8_lossy(head);
    s.lines().take(20).any(|l| {
        l.starts_with("$TITLE   =")
            || l.starts_with("$EIGENVECTOR")
            || l.starts_with("$DISPLACEMENTS")
            || l.starts_with("$ELEMENT FORCES")
            || l.starts_with("$SUBCASE ID =")
    })
}

/// A CORD2R card: origin A, a point B on the z axis, a point C in the xz plane,
/// all in system `rid`.
#[derive(Clone, Copy)]
struct Cord2r {
    rid: u32,
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
}

/// A resolved rectangular system: origin and unit axes (columns) in basic.
#[derive(Clone, Copy)]
struct Frame {
    origin: [f64; 3],
    axes: [[f64; 3]; 3],
}

impl Frame {
    const BASIC: Frame = Frame {
        origin: [0.0; 3],
        axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };
    fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let mut out = [0.0; 3];
        for (k, axis) in self.axes.iter().enumerate() {
            for i in 0..3 {
                out[i] += axis[i] * v[k];
            }
        }
        out
    }
    fn point(&self, p: [f64; 3]) -> [f64; 3] {
        let r = self.rotate(p);
        [r[0] + self.origin[0], r[1] + self.origin[1], r[2] + self.origin[2]]
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(a, a).sqrt();
    (n > 0.0 && n.is_finite()).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

/// Coordinate systems from the bulk echo, resolved on demand.
#[derive(Default)]
struct Systems {
    cord2r: HashMap<u32, Cord2r>,
    /// Ids of systems of other kinds (CORD2C, CORD1R, ...), not resolved.
    other: HashMap<u32, String>,
}

impl Systems {
    fn frame(&self, id: u32) -> Result<Frame, String> {
        self.frame_depth(id, 0)
    }
    fn frame_depth(&self, id: u32, depth: usize) -> Result<Frame, String> {
        if id == 0 {
            return Ok(Frame::BASIC);
        }
        if depth > 32 {
            return Err(format!("coordinate system {id}: reference chain too long or circular"));
        }
        let Some(c) = self.cord2r.get(&id) else {
            return Err(match self.other.get(&id) {
                Some(kind) => format!("coordinate system {id} is a {kind}, which this reader does not resolve"),
                None => format!("coordinate system {id} is not defined in the bulk-data echo"),
            });
        };
        let r = self.frame_depth(c.rid, depth + 1)?;
        let (a, b, cc) = (r.point(c.a), r.point(c.b), r.point(c.c));
        let bad = || format!("CORD2R {id}: points A, B, C do not define a system");
        let z = unit(sub(b, a)).ok_or_else(bad)?;
        let ac = sub(cc, a);
        let xv = sub(ac, [z[0] * dot(ac, z), z[1] * dot(ac, z), z[2] * dot(ac, z)]);
        let x = unit(xv).ok_or_else(bad)?;
        let y = cross(z, x);
        Ok(Frame {
            origin: a,
            axes: [x, y, z],
        })
    }
}

/// A GRID card.
struct GridCard {
    cp: u32,
    xyz: [f64; 3],
    cd: u32,
}

/// One bulk-data card: its name and fields 2..n (continuations appended).
struct Card {
    line: usize,
    name: String,
    fields: Vec<String>,
}

/// Splits one fixed-format card image into its name and fields.
fn card_fields(image: &str) -> (String, Vec<String>) {
    if image.contains(',') {
        let mut it = image.split(',').map(|f| f.trim().to_string());
        let name = it.next().unwrap_or_default();
        return (name, it.collect());
    }
    let name = cols(image, 0, 8).trim().to_string();
    let width = if name.ends_with('*') { 16 } else { 8 };
    let n = if width == 16 { 4 } else { 8 };
    let fields = (0..n)
        .map(|i| cols(image, 8 + i * width, 8 + (i + 1) * width).trim().to_string())
        .collect();
    (name, fields)
}

/// If `line` is a bulk-data echo line (`   12-        GRID    ...`), the card
/// image after the count.
fn echo_card(line: &str) -> Option<&str> {
    let t = line.trim_start();
    let digits = t.bytes().take_while(u8::is_ascii_digit).count();
    if digits == 0 || t.as_bytes().get(digits) != Some(&b'-') {
        return None;
    }
    let rest = &t[digits + 1..];
    if rest.len() < 9 || !rest.as_bytes()[..8].iter().all(|&c| c == b' ') {
        return None;
    }
    Some(&rest[8..])
}

/// Bulk data the f06 reader uses.
#[derive(Default)]
struct Bulk {
    grids: HashMap<u64, GridCard>,
    systems: Systems,
    /// `PARAM OUGCORD GLOBAL/BASIC`: output already in basic.
    ougcord_global: bool,
    seen_echo: bool,
}

impl Bulk {
    fn add(&mut self, card: Card) -> Result<(), FeReadError> {
        self.seen_echo = true;
        let name = card.name.trim_end_matches('*').to_ascii_uppercase();
        let f = |i: usize| card.fields.get(i).map(String::as_str).unwrap_or("");
        let int = |i: usize| -> Result<u32, FeReadError> {
            let s = f(i);
            if s.is_empty() {
                return Ok(0);
            }
            s.parse().map_err(|_| FeReadError::Syntax {
                line: card.line,
                expected: format!("an integer in field {} of {}", i + 2, card.name),
                found: s.to_string(),
            })
        };
        let real = |i: usize| -> Result<f64, FeReadError> {
            let s = f(i);
            if s.is_empty() {
                return Ok(0.0);
            }
            match parse_real(s) {
                Some(v) if v.is_finite() => Ok(v),
                _ => Err(FeReadError::Syntax {
                    line: card.line,
                    expected: format!("a finite real in field {} of {}", i + 2, card.name),
                    found: s.to_string(),
                }),
            }
        };
        match name.as_str() {
            "GRID" => {
                let id = int(0)?;
                let g = GridCard {
                    cp: int(1)?,
                    xyz: [real(2)?, real(3)?, real(4)?],
                    cd: int(5)?,
                };
                self.grids.insert(u64::from(id), g);
            }
            "CORD2R" => {
                let id = int(0)?;
                let c = Cord2r {
                    rid: int(1)?,
                    a: [real(2)?, real(3)?, real(4)?],
                    b: [real(5)?, real(6)?, real(7)?],
                    c: [real(8)?, real(9)?, real(10)?],
                };
                self.systems.cord2r.insert(id, c);
            }
            "CORD2C" | "CORD2S" | "CORD1R" | "CORD1C" | "CORD1S" | "CORD3G" => {
                if let Ok(id) = f(0).parse::<u32>() {
                    self.systems.other.insert(id, name.clone());
                }
                if name.starts_with("CORD1") {
                    if let Ok(id) = f(4).parse::<u32>() {
                        self.systems.other.insert(id, name.clone());
                    }
                }
            }
            "PARAM" => {
                let v = f(1).to_ascii_uppercase();
                if f(0).eq_ignore_ascii_case("OUGCORD") && (v == "GLOBAL" || v == "BASIC") {
                    self.ougcord_global = true;
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// One row of the real-eigenvalue table.
struct EigRow {
    line: usize,
    eigenvalue: f64,
    cycles: f64,
    gen_mass: f64,
}

/// One eigenvector as read: grid id -> (6 components, line).
struct Vector {
    line: usize,
    eigenvalue: Option<f64>,
    cycles: Option<f64>,
    grids: Vec<(u64, [f64; 6], usize)>,
}

enum State {
    Other,
    EigTable { rows_started: bool, skip: bool },
    Vector { mode: u32, header_seen: bool },
}

fn is_eig_row(line: &str) -> Option<(u32, [f64; 5])> {
    let t: Vec<&str> = line.split_whitespace().collect();
    if t.len() != 7 {
        return None;
    }
    let mode: u32 = t[0].parse().ok()?;
    t[1].parse::<u32>().ok()?;
    let mut v = [0.0; 5];
    for (k, s) in t[2..].iter().enumerate() {
        v[k] = parse_real(s)?;
    }
    Some((mode, v))
}

fn buckling_card(line: &str) -> Option<&'static str> {
    let t = line.trim_start();
    let t = t.trim_start_matches(|c: char| c.is_ascii_digit()).trim_start();
    if t.starts_with('$') {
        return None;
    }
    let squeezed: String = t
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect::<String>()
        .to_ascii_uppercase();
    if squeezed.starts_with("SOL105") || squeezed.starts_with("SOLSEBUCKL") {
        Some("the executive control is SOL 105 (buckling)")
    } else if squeezed.starts_with("ANALYSIS=BUCK") {
        Some("the case control has ANALYSIS = BUCK")
    } else if squeezed.starts_with("STATSUB") {
        Some("the case control has STATSUB (a buckling subcase)")
    } else {
        None
    }
}

fn value_after(line: &str, key: &str) -> Option<f64> {
    let p = line.find(key)? + key.len();
    parse_real(line[p..].split_whitespace().next()?)
}

/// Reads real normal modes from a Nastran `.f06` (see the [module docs](self)).
///
/// The model has DOFs x y z rx ry rz (T1..R3), frequencies in Hz from the
/// `CYCLES` column, zero damping, the file's mode numbers, and coordinates
/// when the file echoes GRID cards for every grid.
pub fn read_f06<R: BufRead>(reader: R) -> Result<(ModalModel, ReadReport), FeReadError> {
    let mut lines = Lines::new(reader);
    let mut report = ReadReport::new(Format::NastranF06);
    let mut bulk = Bulk::default();
    let mut pending: Option<Card> = None;
    let mut eig: BTreeMap<u32, EigRow> = BTreeMap::new();
    let mut eig_tables = 0usize;
    let mut extra_tables = 0usize;
    let mut vectors: BTreeMap<u32, Vector> = BTreeMap::new();
    let mut state = State::Other;
    let mut last_eigenvalue: Option<f64> = None;
    let mut subcase: Option<String> = None;
    let mut first_subcase: Option<String> = None;
    let mut scalar_points = HashSet::new();
    let mut buckling: Option<(usize, &'static str)> = None;
    let mut last_title_mode: Option<u32> = None;

    while let Some(line) = lines.next_line()? {
        let ln = lines.line;
        // Bulk echo cards (with continuations).
        if let Some(image) = echo_card(&line) {
            let (name, fields) = card_fields(image);
            let is_cont = name.is_empty() || name.starts_with('+') || name.starts_with('*');
            match (&mut pending, is_cont) {
                (Some(card), true) => card.fields.extend(fields),
                (_, true) => {}
                (p, false) => {
                    if let Some(done) = p.take() {
                        bulk.add(done)?;
                    }
                    *p = Some(Card { line: ln, name, fields });
                }
            }
            continue;
        } else if let Some(done) = pending.take() {
            bulk.add(done)?;
        }
        if buckling.is_none() {
            if let Some(why) = buckling_card(&line) {
                buckling = Some((ln, why));
            }
        }
        let trimmed = line.trim();
        if let Some(rest) = trimmed.strip_prefix("SUBCASE ").or_else(|| {
            trimmed
                .rfind("SUBCASE ")
                .filter(|&p| p > 40 && !trimmed.contains('='))
                .map(|p| &trimmed[p + 8..])
        }) {
            if rest.trim().parse::<u64>().is_ok() {
                subcase = Some(rest.trim().to_string());
            }
        }
        if line.contains("R E A L   E I G E N V A L U E S") {
            if let Some((l, why)) = buckling {
                return Err(FeReadError::NotNormalModes {
                    line: l,
                    reason: why.to_string(),
                });
            }
            let continuation = matches!(state, State::EigTable { .. }) || (eig_tables > 0 && vectors.is_empty());
            if !continuation {
                if eig_tables == 0 {
                    first_subcase = subcase.clone();
                } else {
                    extra_tables += 1;
                }
                eig_tables += 1;
            }
            state = State::EigTable {
                rows_started: false,
                skip: extra_tables > 0,
            };
            continue;
        }
        if line.contains("R E A L   E I G E N V E C T O R   N O .") {
            let mode: u32 = line
                .split_whitespace()
                .last()
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| FeReadError::Syntax {
                    line: ln,
                    expected: "a mode number after `R E A L   E I G E N V E C T O R   N O .`".into(),
                    found: shorten(&line),
                })?;
            if extra_tables > 0 {
                state = State::Other;
                continue;
            }
            let cycles = value_after(&line, "CYCLES =");
            match vectors.entry(mode) {
                // The same title again: a page break inside the table, unless
                // another vector came in between.
                std::collections::btree_map::Entry::Occupied(_) => {
                    if last_title_mode != Some(mode) {
                        return Err(FeReadError::Invalid {
                            line: ln,
                            message: format!("eigenvector {mode} printed twice"),
                        });
                    }
                }
                std::collections::btree_map::Entry::Vacant(e) => {
                    e.insert(Vector {
                        line: ln,
                        eigenvalue: last_eigenvalue,
                        cycles,
                        grids: Vec::new(),
                    });
                }
            }
            last_title_mode = Some(mode);
            state = State::Vector {
                mode,
                header_seen: false,
            };
            continue;
        }
        if trimmed.starts_with("EIGENVALUE =") {
            last_eigenvalue = value_after(trimmed, "EIGENVALUE =");
        }
        match &mut state {
            State::Other => {}
            State::EigTable { rows_started, skip } => {
                if let Some((mode, v)) = is_eig_row(&line) {
                    *rows_started = true;
                    if *skip {
                        continue;
                    }
                    if v.iter().any(|x| !x.is_finite()) {
                        return Err(FeReadError::Invalid {
                            line: ln,
                            message: format!("mode {mode}: non-finite value in the eigenvalue table"),
                        });
                    }
                    if eig.contains_key(&mode) {
                        return Err(FeReadError::Invalid {
                            line: ln,
                            message: format!("mode {mode} appears twice in the eigenvalue table"),
                        });
                    }
                    eig.insert(
                        mode,
                        EigRow {
                            line: ln,
                            eigenvalue: v[0],
                            cycles: v[2],
                            gen_mass: v[3],
                        },
                    );
                } else if *rows_started && !trimmed.is_empty() {
                    state = State::Other;
                }
            }
            State::Vector { mode, header_seen } => {
                if trimmed.starts_with("POINT ID.") {
                    *header_seen = true;
                    continue;
                }
                if trimmed.is_empty() || trimmed.starts_with("EIGENVALUE =") {
                    continue;
                }
                // Rows start with a blank (Fortran carriage control); a line
                // starting with `1` or `0` is a page header or a new section.
                let toks: Vec<&str> = trimmed.split_whitespace().collect();
                let id = toks.first().and_then(|s| s.parse::<u64>().ok());
                let kind = toks.get(1).copied().filter(|k| matches!(*k, "G" | "S" | "E" | "H"));
                let (Some(id), Some(kind), true, true) = (id, kind, *header_seen, line.starts_with(' ')) else {
                    state = State::Other;
                    continue;
                };
                let rest = trimmed.split_once(kind).map(|(_, r)| r).unwrap_or("");
                let values = split_reals(rest).ok_or_else(|| FeReadError::Syntax {
                    line: ln,
                    expected: "six reals T1 T2 T3 R1 R2 R3 after the point id and type".into(),
                    found: shorten(&line),
                })?;
                match kind {
                    "G" => {
                        if values.len() != 6 {
                            return Err(FeReadError::Syntax {
                                line: ln,
                                expected: format!("6 components (T1..R3) for grid {id}, found {}", values.len()),
                                found: shorten(&line),
                            });
                        }
                        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                            return Err(FeReadError::Invalid {
                                line: ln,
                                message: format!("grid {id}, mode {mode}: non-finite component {v}"),
                            });
                        }
                        let vec = vectors.get_mut(mode).expect("vector inserted at its title");
                        if vec.grids.iter().any(|g| g.0 == id) {
                            return Err(FeReadError::Invalid {
                                line: ln,
                                message: format!("grid {id} appears twice in eigenvector {mode}"),
                            });
                        }
                        let mut a = [0.0; 6];
                        a.copy_from_slice(&values);
                        vec.grids.push((id, a, ln));
                    }
                    // S, E, H: scalar / extra points (one value).
                    _ => {
                        scalar_points.insert(id);
                    }
                }
            }
        }
    }
    if let Some(done) = pending.take() {
        bulk.add(done)?;
    }
    let n_lines = lines.line;
    if let Some((l, why)) = buckling {
        return Err(FeReadError::NotNormalModes {
            line: l,
            reason: why.to_string(),
        });
    }
    if vectors.is_empty() {
        return Err(FeReadError::NoModes {
            lines: n_lines,
            expected: "`R E A L   E I G E N V E C T O R   N O . n` tables".into(),
        });
    }
    if extra_tables > 0 {
        report.notes.push(format!(
            "{} real-eigenvalue tables (subcases) in the file: read the first{}, skipped {extra_tables}",
            extra_tables + 1,
            first_subcase
                .as_deref()
                .map(|s| format!(" (SUBCASE {s})"))
                .unwrap_or_default()
        ));
    }
    if !scalar_points.is_empty() {
        report.notes.push(format!(
            "{} scalar/extra points not included (one value each; the model holds grids with 6 DOF)",
            scalar_points.len()
        ));
    }

    // Modes: the eigenvalue table, when there is one, is the reference.
    let modes: Vec<u32> = if eig.is_empty() {
        vectors.keys().copied().collect()
    } else {
        for (m, v) in &vectors {
            if !eig.contains_key(m) {
                return Err(FeReadError::Invalid {
                    line: v.line,
                    message: format!("eigenvector {m} has no row in the real-eigenvalue table"),
                });
            }
        }
        for (m, row) in &eig {
            if !vectors.contains_key(m) {
                let last = vectors.keys().next_back().copied().unwrap_or(0);
                return if *m > last {
                    Err(FeReadError::Truncated {
                        line: n_lines,
                        expected: format!("the eigenvector of mode {m} (listed at line {})", row.line),
                    })
                } else {
                    Err(FeReadError::Invalid {
                        line: row.line,
                        message: format!("mode {m} is in the eigenvalue table but its eigenvector is missing"),
                    })
                };
            }
        }
        eig.keys().copied().collect()
    };

    // Grid set: that of the first vector; every vector must match it.
    let first = &vectors[&modes[0]];
    if first.grids.is_empty() {
        return Err(FeReadError::Invalid {
            line: first.line,
            message: format!("eigenvector {} has no grid rows", modes[0]),
        });
    }
    let grid_ids: Vec<u64> = first.grids.iter().map(|g| g.0).collect();
    for m in &modes[1..] {
        let v = &vectors[m];
        if v.grids.len() != grid_ids.len() {
            let end = v.grids.last().map(|g| g.2).unwrap_or(v.line);
            let is_last = Some(m) == modes.last();
            return Err(if is_last && v.grids.len() < grid_ids.len() && end + 1 >= n_lines {
                FeReadError::Truncated {
                    line: n_lines,
                    expected: format!(
                        "{} grid rows in eigenvector {m} (as in eigenvector {}), found {}",
                        grid_ids.len(),
                        modes[0],
                        v.grids.len()
                    ),
                }
            } else {
                FeReadError::Invalid {
                    line: v.line,
                    message: format!(
                        "eigenvector {m} has {} grids, expected {} as in eigenvector {}",
                        v.grids.len(),
                        grid_ids.len(),
                        modes[0]
                    ),
                }
            });
        }
        for (k, g) in v.grids.iter().enumerate() {
            if g.0 != grid_ids[k] && !grid_ids.contains(&g.0) {
                return Err(FeReadError::Invalid {
                    line: g.2,
                    message: format!("grid {} of eigenvector {m} is not in eigenvector {}", g.0, modes[0]),
                });
            }
        }
    }

    // Frequencies and eigenvalue clamping.
    let max_eig = modes
        .iter()
        .map(|m| {
            eig.get(m)
                .map(|r| r.eigenvalue)
                .or(vectors[m].eigenvalue)
                .unwrap_or(0.0)
        })
        .fold(0.0f64, f64::max);
    let mut freqs = Vec::with_capacity(modes.len());
    for m in &modes {
        let (lam, cycles, line) = match eig.get(m) {
            Some(r) => (r.eigenvalue, Some(r.cycles), r.line),
            None => {
                let v = &vectors[m];
                let lam = v.eigenvalue.ok_or_else(|| FeReadError::Syntax {
                    line: v.line,
                    expected: format!("an `EIGENVALUE =` line before eigenvector {m}"),
                    found: String::new(),
                })?;
                (lam, v.cycles, v.line)
            }
        };
        if !lam.is_finite() {
            return Err(FeReadError::Invalid {
                line,
                message: format!("mode {m}: non-finite eigenvalue"),
            });
        }
        let f = if lam < 0.0 {
            if -lam <= NEG_EIG_TOL * max_eig.max(1.0) {
                report
                    .notes
                    .push(format!("mode {m}: eigenvalue {lam:e} (slightly negative) clamped to 0"));
                0.0
            } else {
                return Err(FeReadError::Invalid {
                    line,
                    message: format!("mode {m}: eigenvalue {lam:e} is negative beyond round-off"),
                });
            }
        } else {
            match cycles {
                Some(c) if c.is_finite() && c >= 0.0 => c,
                _ => lam.sqrt() / TWO_PI,
            }
        };
        freqs.push(f);
    }
    note_rigid_body_modes(&mut report, &modes, &freqs);

    // Normalisation.
    let scale: Vec<f64> = if eig.is_empty() {
        report.mass_normalisation = MassNormalisation::Unknown;
        report
            .notes
            .push("mass normalisation unknown: no REAL EIGENVALUES table, so no generalised mass".into());
        vec![1.0; modes.len()]
    } else {
        let gm: Vec<f64> = modes.iter().map(|m| eig[m].gen_mass).collect();
        for (m, g) in modes.iter().zip(&gm) {
            if !(g.is_finite() && *g > 0.0) {
                return Err(FeReadError::Invalid {
                    line: eig[m].line,
                    message: format!("mode {m}: generalised mass {g} is not positive"),
                });
            }
        }
        if gm.iter().all(|g| (g - 1.0).abs() <= GM_TOL) {
            report.mass_normalisation = MassNormalisation::Stated;
            vec![1.0; modes.len()]
        } else {
            report.notes.push(
                "generalised masses are not 1: shapes rescaled by 1/sqrt(generalised mass) to mass-normalise them"
                    .into(),
            );
            let s = gm.iter().map(|g| 1.0 / g.sqrt()).collect();
            report.mass_normalisation = MassNormalisation::Rescaled { modal_masses: gm };
            s
        }
    };

    // Coordinate systems.
    let mut keep = Vec::with_capacity(grid_ids.len());
    let mut frames: Vec<Option<Frame>> = Vec::with_capacity(grid_ids.len());
    let mut coords: Option<Vec<[f64; 3]>> = Some(Vec::with_capacity(grid_ids.len()));
    let mut coord_problem: Option<String> = None;
    if !bulk.seen_echo || bulk.grids.is_empty() {
        report.notes.push(
            "no GRID cards in the file (no bulk-data echo): coordinates and output coordinate systems (CD) \
             unknown; components taken as printed"
                .into(),
        );
    } else if bulk.ougcord_global {
        report
            .notes
            .push("PARAM OUGCORD GLOBAL/BASIC: components are printed in the basic system".into());
    }
    for &id in &grid_ids {
        let card = bulk.grids.get(&id);
        let mut frame = None;
        let mut excluded = false;
        if let Some(g) = card {
            if g.cd != 0 && !bulk.ougcord_global {
                match bulk.systems.frame(g.cd) {
                    Ok(f) => {
                        frame = Some(f);
                        report.push_local_cd_grid(LocalCdGrid {
                            grid: id,
                            cd: g.cd,
                            handling: CdHandling::RotatedToBasic,
                        });
                    }
                    Err(reason) => {
                        excluded = true;
                        report.push_local_cd_grid(LocalCdGrid {
                            grid: id,
                            cd: g.cd,
                            handling: CdHandling::Excluded { reason },
                        });
                    }
                }
            }
        }
        if excluded {
            continue;
        }
        keep.push(id);
        frames.push(frame);
        if let Some(c) = coords.as_mut() {
            match card.map(|g| bulk.systems.frame(g.cp).map(|f| f.point(g.xyz))) {
                Some(Ok(p)) => c.push(p),
                Some(Err(e)) => {
                    coord_problem.get_or_insert(format!("grid {id}: {e}"));
                    coords = None;
                }
                None => {
                    if bulk.seen_echo && !bulk.grids.is_empty() {
                        coord_problem.get_or_insert(format!("grid {id} has no GRID card in the echo"));
                    }
                    coords = None;
                }
            }
        }
    }
    if let Some(p) = coord_problem {
        report.notes.push(format!("coordinates not given: {p}"));
    }
    if keep.is_empty() {
        return Err(FeReadError::Invalid {
            line: first.line,
            message: "every grid has an unresolved output coordinate system".into(),
        });
    }
    report.notes.push("damping not in the file: set to 0".into());
    report
        .notes
        .push("units are the model's own (Nastran files state none); frequencies in Hz".into());

    // Shapes (n_nodes, 6, n_modes).
    let n_modes = modes.len();
    let mut shapes = vec![0.0; keep.len() * 6 * n_modes];
    for (j, m) in modes.iter().enumerate() {
        let lookup: HashMap<u64, &[f64; 6]> = vectors[m].grids.iter().map(|g| (g.0, &g.1)).collect();
        for (i, (id, frame)) in keep.iter().zip(&frames).enumerate() {
            let v = lookup[id];
            let (t, r) = match frame {
                Some(f) => (f.rotate([v[0], v[1], v[2]]), f.rotate([v[3], v[4], v[5]])),
                None => ([v[0], v[1], v[2]], [v[3], v[4], v[5]]),
            };
            for k in 0..3 {
                shapes[(i * 6 + k) * n_modes + j] = t[k] * scale[j];
                shapes[(i * 6 + 3 + k) * n_modes + j] = r[k] * scale[j];
            }
        }
    }
    let model = ModalModel::new(ModalData {
        frequencies_hz: freqs,
        damping: vec![0.0],
        node_ids: keep,
        dofs: Dof::ALL.to_vec(),
        shapes,
        coordinates: coords,
        mode_numbers: Some(modes),
    })?;
    Ok((model, report))
}

/// Reads real eigenvectors from a Nastran punch file (SORT1, see the
/// [module docs](self)).
///
/// Frequencies come from the `$EIGENVALUE` header (omega^2, (rad/s)^2):
/// f = sqrt(lambda) / (2 pi) Hz. The normalisation is
/// [`MassNormalisation::Unknown`]: a punch file does not state the generalised
/// mass. Only the first subcase with eigenvectors is read.
pub fn read_pch<R: BufRead>(reader: R) -> Result<(ModalModel, ReadReport), FeReadError> {
    let mut lines = Lines::new(reader);
    let mut report = ReadReport::new(Format::NastranPunch);
    // Block state from the `$` headers.
    let mut block = String::new();
    let mut real = true;
    let mut subcase: Option<u64> = None;
    let mut first_subcase: Option<u64> = None;
    let mut other_subcases: Vec<u64> = Vec::new();
    let mut complex_blocks = 0usize;
    let mut current: Option<u32> = None;
    let mut vectors: BTreeMap<u32, Vector> = BTreeMap::new();
    let mut order: Vec<u32> = Vec::new();
    let mut pending: Option<(u64, [f64; 3], usize)> = None;
    let mut scalar_points = HashSet::new();

    while let Some(raw) = lines.next_line()? {
        let ln = lines.line;
        let line = cols(&raw, 0, 72);
        if line.trim().is_empty() {
            continue;
        }
        if let Some(head) = line.strip_prefix('$') {
            if let Some((id, _, l)) = pending.take() {
                return Err(FeReadError::Syntax {
                    line: ln,
                    expected: format!("the -CONT- record of grid {id} (line {l})"),
                    found: shorten(line),
                });
            }
            let h = head.trim();
            if let Some(rest) = h.strip_prefix("EIGENVALUE =") {
                current = None;
                if block != "EIGENVECTOR" {
                    continue;
                }
                if !real {
                    continue;
                }
                if first_subcase.is_some() && subcase != first_subcase {
                    continue;
                }
                first_subcase = subcase;
                let lam = rest.split_whitespace().next().and_then(parse_real);
                let mode = rest
                    .split_once("MODE =")
                    .and_then(|(_, m)| m.split_whitespace().next())
                    .and_then(|m| m.parse::<u32>().ok());
                let (Some(lam), Some(mode)) = (lam, mode) else {
                    return Err(FeReadError::Syntax {
                        line: ln,
                        expected: "`$EIGENVALUE = <real>  MODE = <integer>`".into(),
                        found: shorten(line),
                    });
                };
                if vectors.contains_key(&mode) {
                    return Err(FeReadError::Invalid {
                        line: ln,
                        message: format!("eigenvector {mode} appears twice in subcase {}", subcase.unwrap_or(0)),
                    });
                }
                vectors.insert(
                    mode,
                    Vector {
                        line: ln,
                        eigenvalue: Some(lam),
                        cycles: None,
                        grids: Vec::new(),
                    },
                );
                order.push(mode);
                current = Some(mode);
            } else if let Some(rest) = h.strip_prefix("SUBCASE ID =") {
                let id = rest.trim().parse::<u64>().map_err(|_| FeReadError::Syntax {
                    line: ln,
                    expected: "`$SUBCASE ID = <integer>`".into(),
                    found: shorten(line),
                })?;
                subcase = Some(id);
                if block == "EIGENVECTOR" && first_subcase.is_some_and(|f| f != id) && !other_subcases.contains(&id) {
                    other_subcases.push(id);
                }
            } else if h.starts_with("REAL OUTPUT") {
                real = true;
            } else if h.starts_with("REAL-IMAGINARY OUTPUT") || h.starts_with("MAGNITUDE-PHASE OUTPUT") {
                real = false;
                if block == "EIGENVECTOR" {
                    complex_blocks += 1;
                }
            } else if h.starts_with("TITLE") || h.starts_with("SUBTITLE") || h.starts_with("LABEL") {
                current = None;
            } else if !h.contains('=') {
                // A block name: EIGENVECTOR, ELEMENT FORCES, DISPLACEMENTS, ...
                block = h.to_string();
                current = None;
                real = true;
            }
            continue;
        }
        let Some(mode) = current else {
            continue;
        };
        if let Some(rest) = line.strip_prefix("-CONT-") {
            let Some((id, t, l)) = pending.take() else {
                return Err(FeReadError::Syntax {
                    line: ln,
                    expected: "a grid record (id, G, T1 T2 T3) before -CONT-".into(),
                    found: shorten(line),
                });
            };
            let r = fixed3(rest, 12, ln, line)?;
            let vec = vectors.get_mut(&mode).expect("current vector exists");
            if vec.grids.iter().any(|g| g.0 == id) {
                return Err(FeReadError::Invalid {
                    line: l,
                    message: format!("grid {id} appears twice in eigenvector {mode}"),
                });
            }
            vec.grids.push((id, [t[0], t[1], t[2], r[0], r[1], r[2]], l));
            continue;
        }
        if let Some((id, _, l)) = pending.take() {
            return Err(FeReadError::Syntax {
                line: ln,
                expected: format!("the -CONT- record of grid {id} (line {l})"),
                found: shorten(line),
            });
        }
        let id = cols(line, 0, 10)
            .trim()
            .parse::<u64>()
            .map_err(|_| FeReadError::Syntax {
                line: ln,
                expected: "a point id in columns 1-10".into(),
                found: shorten(line),
            })?;
        match cols(line, 10, 18).trim() {
            "G" => pending = Some((id, fixed3(cols(line, 18, 72), 0, ln, line)?, ln)),
            "S" | "E" | "H" => {
                scalar_points.insert(id);
            }
            other => {
                return Err(FeReadError::Syntax {
                    line: ln,
                    expected: "point type G, S, E or H in columns 11-18".into(),
                    found: other.to_string(),
                })
            }
        }
    }
    let n_lines = lines.line;
    if let Some((id, _, _)) = pending {
        return Err(FeReadError::Truncated {
            line: n_lines,
            expected: format!("the -CONT- record (R1 R2 R3) of grid {id}"),
        });
    }
    if vectors.is_empty() {
        let why = if complex_blocks > 0 {
            format!("real $EIGENVECTOR blocks (found {complex_blocks} complex ones)")
        } else {
            "$EIGENVECTOR blocks with $REAL OUTPUT".into()
        };
        return Err(FeReadError::NoModes {
            lines: n_lines,
            expected: why,
        });
    }
    if !other_subcases.is_empty() {
        report.notes.push(format!(
            "eigenvectors of subcase {} read; subcases {other_subcases:?} skipped",
            first_subcase.unwrap_or(0)
        ));
    }
    if complex_blocks > 0 {
        report
            .notes
            .push(format!("{complex_blocks} complex eigenvector blocks skipped"));
    }
    if !scalar_points.is_empty() {
        report
            .notes
            .push(format!("{} scalar/extra points not included", scalar_points.len()));
    }
    let modes: Vec<u32> = order;
    let first = &vectors[&modes[0]];
    if first.grids.is_empty() {
        return Err(FeReadError::Invalid {
            line: first.line,
            message: format!("eigenvector {} has no grid records", modes[0]),
        });
    }
    let grid_ids: Vec<u64> = first.grids.iter().map(|g| g.0).collect();
    for (k, m) in modes.iter().enumerate().skip(1) {
        let v = &vectors[m];
        if v.grids.len() != grid_ids.len() {
            return Err(if k + 1 == modes.len() && v.grids.len() < grid_ids.len() {
                FeReadError::Truncated {
                    line: n_lines,
                    expected: format!(
                        "{} grids in eigenvector {m} (as in eigenvector {}), found {}",
                        grid_ids.len(),
                        modes[0],
                        v.grids.len()
                    ),
                }
            } else {
                FeReadError::Invalid {
                    line: v.line,
                    message: format!(
                        "eigenvector {m} has {} grids, expected {} as in eigenvector {}",
                        v.grids.len(),
                        grid_ids.len(),
                        modes[0]
                    ),
                }
            });
        }
        if let Some(g) = v.grids.iter().find(|g| !grid_ids.contains(&g.0)) {
            return Err(FeReadError::Invalid {
                line: g.2,
                message: format!("grid {} of eigenvector {m} is not in eigenvector {}", g.0, modes[0]),
            });
        }
    }
    let max_eig = modes
        .iter()
        .filter_map(|m| vectors[m].eigenvalue)
        .fold(0.0f64, f64::max);
    let mut freqs = Vec::with_capacity(modes.len());
    for m in &modes {
        let v = &vectors[m];
        let lam = v.eigenvalue.unwrap_or(0.0);
        if !lam.is_finite() {
            return Err(FeReadError::Invalid {
                line: v.line,
                message: format!("mode {m}: non-finite eigenvalue"),
            });
        }
        if lam < 0.0 {
            if -lam <= NEG_EIG_TOL * max_eig.max(1.0) {
                report
                    .notes
                    .push(format!("mode {m}: eigenvalue {lam:e} (slightly negative) clamped to 0"));
                freqs.push(0.0);
            } else {
                return Err(FeReadError::Invalid {
                    line: v.line,
                    message: format!("mode {m}: eigenvalue {lam:e} is negative beyond round-off"),
                });
            }
        } else {
            freqs.push(lam.sqrt() / TWO_PI);
        }
    }
    note_rigid_body_modes(&mut report, &modes, &freqs);
    report.mass_normalisation = MassNormalisation::Unknown;
    report.notes.push(
        "mass normalisation unknown: a punch file does not state the generalised mass; shapes used as punched".into(),
    );
    report.notes.push(
        "punch files carry no coordinates and no output coordinate systems (CD): components taken as punched".into(),
    );
    report.notes.push("damping not in the file: set to 0".into());
    let n_modes = modes.len();
    let mut shapes = vec![0.0; grid_ids.len() * 6 * n_modes];
    for (j, m) in modes.iter().enumerate() {
        let lookup: HashMap<u64, &[f64; 6]> = vectors[m].grids.iter().map(|g| (g.0, &g.1)).collect();
        for (i, id) in grid_ids.iter().enumerate() {
            for (k, v) in lookup[id].iter().enumerate() {
                shapes[(i * 6 + k) * n_modes + j] = *v;
            }
        }
    }
    let model = ModalModel::new(ModalData {
        frequencies_hz: freqs,
        damping: vec![0.0],
        node_ids: grid_ids,
        dofs: Dof::ALL.to_vec(),
        shapes,
        coordinates: None,
        mode_numbers: Some(modes),
    })?;
    Ok((model, report))
}

/// Three reals in 18-column fields starting at `offset` of `s` (the punch
/// record layout), with a whitespace fallback; all must be finite.
fn fixed3(s: &str, offset: usize, line: usize, whole: &str) -> Result<[f64; 3], FeReadError> {
    let s = cols(s, offset.min(s.len()), s.len());
    let fixed: Option<Vec<f64>> = (0..3).map(|k| parse_real(cols(s, k * 18, (k + 1) * 18))).collect();
    let vals = match fixed {
        Some(v) => v,
        None => split_reals(s)
            .filter(|v| v.len() == 3)
            .ok_or_else(|| FeReadError::Syntax {
                line,
                expected: "three reals in 18-column fields (columns 19-72)".into(),
                found: shorten(whole),
            })?,
    };
    if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
        return Err(FeReadError::Invalid {
            line,
            message: format!("non-finite component {v}"),
        });
    }
    Ok([vals[0], vals[1], vals[2]])
}
