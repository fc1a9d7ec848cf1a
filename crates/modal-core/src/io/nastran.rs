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

use super::assemble::{
    assemble, check_gen_mass, mass_scale, note_rigid_body_modes, rotate, MassScale, Post, Rescale, Rotation, NO_DAMPING,
};
use super::error::{invalid, perr, syntax};
use super::lines::{cols, Lines};
use super::numfmt::{parse_fortran, split_reals};
pub use super::{CdHandling, FeReadError, Format, LocalCdGrid, MassNormalisation, ReadReport};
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

/// A resolved rectangular system: origin in basic, and the rotation from
/// its components to basic ones (its unit axes are the columns).
#[derive(Clone, Copy)]
struct Frame {
    origin: [f64; 3],
    rot: Rotation,
}

impl Frame {
    const BASIC: Frame = Frame {
        origin: [0.0; 3],
        rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };
    /// The system with unit axes `x`, `y`, `z` (in basic) at `origin`.
    fn new(origin: [f64; 3], [x, y, z]: [[f64; 3]; 3]) -> Frame {
        Frame {
            origin,
            rot: [0, 1, 2].map(|i| [x[i], y[i], z[i]]),
        }
    }
    fn point(&self, p: [f64; 3]) -> [f64; 3] {
        let r = rotate(&self.rot, &p);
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
        Ok(Frame::new(a, [x, y, z]))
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
            s.parse().map_err(|_| {
                let expected = format!("an integer in field {} of {}", i + 2, card.name);
                perr(card.line, expected, format!("{s:?}"))
            })
        };
        let real = |i: usize| -> Result<f64, FeReadError> {
            let s = f(i);
            if s.is_empty() {
                return Ok(0.0);
            }
            match parse_fortran(s) {
                Some(v) if v.is_finite() => Ok(v),
                _ => {
                    let expected = format!("a finite real in field {} of {}", i + 2, card.name);
                    Err(perr(card.line, expected, format!("{s:?}")))
                }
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

#[derive(Clone, Copy, Default)]
enum State {
    #[default]
    Other,
    EigTable {
        rows_started: bool,
        skip: bool,
    },
    Vector {
        mode: u32,
        header_seen: bool,
    },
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
        v[k] = parse_fortran(s)?;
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
    parse_fortran(line[p..].split_whitespace().next()?)
}

/// Reads real normal modes from a Nastran `.f06` (see the [module docs](self)).
///
/// The model has DOFs x y z rx ry rz (T1..R3), frequencies in Hz from the
/// `CYCLES` column, zero damping, the file's mode numbers, and coordinates
/// when the file echoes GRID cards for every grid.
pub fn read_f06<R: BufRead>(reader: R) -> Result<(ModalModel, ReadReport), FeReadError> {
    let mut report = ReadReport::new(Format::NastranF06);
    let (f, n_lines) = scan_f06(reader)?;
    f.note_skipped(&mut report);
    let modes = f.modes(n_lines)?;
    let vectors = &f.vectors;
    let grid_ids = common_grids(&modes, vectors, n_lines, F06_WORDS, |v| {
        v.grids.last().map(|g| g.2).unwrap_or(v.line) + 1 >= n_lines
    })?;
    let freqs = f.frequencies(&modes, &mut report)?;
    note_rigid_body_modes(&mut report, &modes, &freqs);
    let mass = f.normalisation(&modes, &mut report)?;
    report.mass_normalisation = mass.normalisation.clone();
    let grids = f.bulk.resolve(&grid_ids, &mut report);
    if grids.keep.is_empty() {
        return Err(invalid(
            vectors[&modes[0]].line,
            "every grid has an unresolved output coordinate system",
        ));
    }
    report.notes.push(NO_DAMPING.into());
    report
        .notes
        .push("units are the model's own (Nastran files state none); frequencies in Hz".into());
    let data = ModalData {
        frequencies_hz: freqs,
        damping: vec![0.0],
        shapes: raw_shapes(&modes, vectors, &grids.keep),
        node_ids: grids.keep,
        dofs: Dof::ALL.to_vec(),
        coordinates: grids.coordinates,
        mode_numbers: Some(modes),
    };
    let post = Post {
        rotations: grids.rotations,
        ..Post::scaled(mass)
    };
    assemble(data, post, report)
}

/// What the scan of an f06 gathered, and where it is.
#[derive(Default)]
struct F06 {
    bulk: Bulk,
    /// The echo card being read (continuations follow).
    pending: Option<Card>,
    eig: BTreeMap<u32, EigRow>,
    eig_tables: usize,
    extra_tables: usize,
    vectors: BTreeMap<u32, Vector>,
    state: State,
    last_eigenvalue: Option<f64>,
    subcase: Option<String>,
    first_subcase: Option<String>,
    scalar_points: HashSet<u64>,
    buckling: Option<(usize, &'static str)>,
    last_title_mode: Option<u32>,
}

const EIG_TITLE: &str = "R E A L   E I G E N V A L U E S";
const VECTOR_TITLE: &str = "R E A L   E I G E N V E C T O R   N O .";

/// Reads an f06 to its end: the scan and the number of lines.
fn scan_f06<R: BufRead>(reader: R) -> Result<(F06, usize), FeReadError> {
    let mut lines = Lines::new(reader);
    let mut f = F06::default();
    loop {
        let ln = lines.line_no() + 1;
        let Some(line) = lines.next_text()? else { break };
        f.line(&line, ln)?;
    }
    if let Some(done) = f.pending.take() {
        f.bulk.add(done)?;
    }
    let n_lines = lines.line_no();
    if let Some((l, why)) = f.buckling {
        return Err(FeReadError::NotNormalModes {
            line: l,
            reason: why.to_string(),
        });
    }
    if f.vectors.is_empty() {
        return Err(FeReadError::NoModes {
            lines: n_lines,
            expected: format!("`{VECTOR_TITLE} n` tables"),
        });
    }
    Ok((f, n_lines))
}

impl F06 {
    /// One line of the f06.
    fn line(&mut self, line: &str, ln: usize) -> Result<(), FeReadError> {
        if self.echo(line, ln)? {
            return Ok(());
        }
        if self.buckling.is_none() {
            self.buckling = buckling_card(line).map(|why| (ln, why));
        }
        let trimmed = line.trim();
        if let Some(rest) = trimmed.strip_prefix("SUBCASE ").or_else(|| {
            trimmed
                .rfind("SUBCASE ")
                .filter(|&p| p > 40 && !trimmed.contains('='))
                .map(|p| &trimmed[p + 8..])
        }) {
            if rest.trim().parse::<u64>().is_ok() {
                self.subcase = Some(rest.trim().to_string());
            }
        }
        if line.contains(EIG_TITLE) {
            return self.eig_title();
        }
        if line.contains(VECTOR_TITLE) {
            return self.vector_title(line, ln);
        }
        if trimmed.starts_with("EIGENVALUE =") {
            self.last_eigenvalue = value_after(trimmed, "EIGENVALUE =");
        }
        match self.state {
            State::Other => Ok(()),
            State::EigTable { rows_started, skip } => {
                if !self.eig_row(line, ln, skip)? && rows_started && !trimmed.is_empty() {
                    self.state = State::Other;
                }
                Ok(())
            }
            State::Vector { mode, header_seen } => self.vector_row(line, trimmed, ln, mode, header_seen),
        }
    }

    /// A bulk-data echo line (a card or its continuation): `true` if it was one.
    fn echo(&mut self, line: &str, ln: usize) -> Result<bool, FeReadError> {
        let Some(image) = echo_card(line) else {
            if let Some(done) = self.pending.take() {
                self.bulk.add(done)?;
            }
            return Ok(false);
        };
        let (name, fields) = card_fields(image);
        let is_cont = name.is_empty() || name.starts_with('+') || name.starts_with('*');
        match (&mut self.pending, is_cont) {
            (Some(card), true) => card.fields.extend(fields),
            (_, true) => {}
            (p, false) => {
                if let Some(done) = p.take() {
                    self.bulk.add(done)?;
                }
                self.pending = Some(Card { line: ln, name, fields });
            }
        }
        Ok(true)
    }

    /// The title of a real-eigenvalue table (or its repetition after a page
    /// break).
    fn eig_title(&mut self) -> Result<(), FeReadError> {
        if let Some((l, why)) = self.buckling {
            return Err(FeReadError::NotNormalModes {
                line: l,
                reason: why.to_string(),
            });
        }
        let continuation =
            matches!(self.state, State::EigTable { .. }) || (self.eig_tables > 0 && self.vectors.is_empty());
        if !continuation {
            if self.eig_tables == 0 {
                self.first_subcase = self.subcase.clone();
            } else {
                self.extra_tables += 1;
            }
            self.eig_tables += 1;
        }
        self.state = State::EigTable {
            rows_started: false,
            skip: self.extra_tables > 0,
        };
        Ok(())
    }

    /// The title of an eigenvector table (or its repetition after a page
    /// break).
    fn vector_title(&mut self, line: &str, ln: usize) -> Result<(), FeReadError> {
        let mode: u32 = line
            .split_whitespace()
            .last()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| syntax(ln, format!("a mode number after `{VECTOR_TITLE}`"), line))?;
        if self.extra_tables > 0 {
            self.state = State::Other;
            return Ok(());
        }
        let cycles = value_after(line, "CYCLES =");
        match self.vectors.entry(mode) {
            // The same title again: a page break inside the table, unless
            // another vector came in between.
            std::collections::btree_map::Entry::Occupied(_) => {
                if self.last_title_mode != Some(mode) {
                    return Err(invalid(ln, format!("eigenvector {mode} printed twice")));
                }
            }
            std::collections::btree_map::Entry::Vacant(e) => {
                e.insert(Vector {
                    line: ln,
                    eigenvalue: self.last_eigenvalue,
                    cycles,
                    grids: Vec::new(),
                });
            }
        }
        self.last_title_mode = Some(mode);
        self.state = State::Vector {
            mode,
            header_seen: false,
        };
        Ok(())
    }

    /// A line inside a real-eigenvalue table: `true` if it is a row, which
    /// is kept (unless the table is skipped) and marks the rows as started.
    fn eig_row(&mut self, line: &str, ln: usize, skip: bool) -> Result<bool, FeReadError> {
        let Some((mode, v)) = is_eig_row(line) else {
            return Ok(false);
        };
        self.state = State::EigTable {
            rows_started: true,
            skip,
        };
        if skip {
            return Ok(true);
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(invalid(
                ln,
                format!("mode {mode}: non-finite value in the eigenvalue table"),
            ));
        }
        if self.eig.contains_key(&mode) {
            return Err(invalid(
                ln,
                format!("mode {mode} appears twice in the eigenvalue table"),
            ));
        }
        let row = EigRow {
            line: ln,
            eigenvalue: v[0],
            cycles: v[2],
            gen_mass: v[3],
        };
        self.eig.insert(mode, row);
        Ok(true)
    }

    /// A line inside eigenvector table `mode`: after the column header, a
    /// grid row (T1..R3) or a scalar point; anything else ends the table.
    fn vector_row(
        &mut self,
        line: &str,
        trimmed: &str,
        ln: usize,
        mode: u32,
        header_seen: bool,
    ) -> Result<(), FeReadError> {
        if trimmed.starts_with("POINT ID.") {
            self.state = State::Vector {
                mode,
                header_seen: true,
            };
            return Ok(());
        }
        if trimmed.is_empty() || trimmed.starts_with("EIGENVALUE =") {
            return Ok(());
        }
        // Rows start with a blank (Fortran carriage control); a line
        // starting with `1` or `0` is a page header or a new section.
        let toks: Vec<&str> = trimmed.split_whitespace().collect();
        let id = toks.first().and_then(|s| s.parse::<u64>().ok());
        let kind = toks.get(1).copied().filter(|k| matches!(*k, "G" | "S" | "E" | "H"));
        let (Some(id), Some(kind), true, true) = (id, kind, header_seen, line.starts_with(' ')) else {
            self.state = State::Other;
            return Ok(());
        };
        let rest = trimmed.split_once(kind).map(|(_, r)| r).unwrap_or("");
        let values = split_reals(rest)
            .ok_or_else(|| syntax(ln, "six reals T1 T2 T3 R1 R2 R3 after the point id and type", line))?;
        if kind != "G" {
            // S, E, H: scalar / extra points (one value).
            self.scalar_points.insert(id);
            return Ok(());
        }
        if values.len() != 6 {
            return Err(syntax(
                ln,
                format!("6 components (T1..R3) for grid {id}, found {}", values.len()),
                line,
            ));
        }
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(invalid(ln, format!("grid {id}, mode {mode}: non-finite component {v}")));
        }
        let vec = self.vectors.get_mut(&mode).expect("vector inserted at its title");
        if vec.grids.iter().any(|g| g.0 == id) {
            return Err(invalid(ln, format!("grid {id} appears twice in eigenvector {mode}")));
        }
        let mut a = [0.0; 6];
        a.copy_from_slice(&values);
        vec.grids.push((id, a, ln));
        Ok(())
    }

    /// Notes on what the model leaves out: other subcases, scalar points.
    fn note_skipped(&self, report: &mut ReadReport) {
        if self.extra_tables > 0 {
            report.notes.push(format!(
                "{} real-eigenvalue tables (subcases) in the file: read the first{}, skipped {}",
                self.extra_tables + 1,
                self.first_subcase
                    .as_deref()
                    .map(|s| format!(" (SUBCASE {s})"))
                    .unwrap_or_default(),
                self.extra_tables
            ));
        }
        if !self.scalar_points.is_empty() {
            report.notes.push(format!(
                "{} scalar/extra points not included (one value each; the model holds grids with 6 DOF)",
                self.scalar_points.len()
            ));
        }
    }

    /// The modes: those of the eigenvalue table, when there is one (every
    /// vector must have a row and every row a vector), else the vectors'.
    fn modes(&self, n_lines: usize) -> Result<Vec<u32>, FeReadError> {
        let (eig, vectors) = (&self.eig, &self.vectors);
        if eig.is_empty() {
            return Ok(vectors.keys().copied().collect());
        }
        if let Some((m, v)) = vectors.iter().find(|(m, _)| !eig.contains_key(m)) {
            return Err(invalid(
                v.line,
                format!("eigenvector {m} has no row in the real-eigenvalue table"),
            ));
        }
        if let Some((m, row)) = eig.iter().find(|(m, _)| !vectors.contains_key(m)) {
            let last = vectors.keys().next_back().copied().unwrap_or(0);
            return Err(if *m > last {
                FeReadError::Truncated {
                    line: n_lines,
                    expected: format!("the eigenvector of mode {m} (listed at line {})", row.line),
                }
            } else {
                invalid(
                    row.line,
                    format!("mode {m} is in the eigenvalue table but its eigenvector is missing"),
                )
            });
        }
        Ok(eig.keys().copied().collect())
    }

    /// Frequencies: the table's CYCLES, else from the eigenvalue.
    fn frequencies(&self, modes: &[u32], report: &mut ReadReport) -> Result<Vec<f64>, FeReadError> {
        let (eig, vectors) = (&self.eig, &self.vectors);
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
        for m in modes {
            let (lam, cycles, line) = match eig.get(m) {
                Some(r) => (r.eigenvalue, Some(r.cycles), r.line),
                None => {
                    let v = &vectors[m];
                    let lam = v
                        .eigenvalue
                        .ok_or_else(|| syntax(v.line, format!("an `EIGENVALUE =` line before eigenvector {m}"), ""))?;
                    (lam, v.cycles, v.line)
                }
            };
            freqs.push(frequency(*m, lam, cycles, max_eig, line, report)?);
        }
        Ok(freqs)
    }

    /// Mass normalisation from the generalised masses of the eigenvalue
    /// table; unknown without one.
    fn normalisation(&self, modes: &[u32], report: &mut ReadReport) -> Result<MassScale, FeReadError> {
        if self.eig.is_empty() {
            report
                .notes
                .push("mass normalisation unknown: no REAL EIGENVALUES table, so no generalised mass".into());
            return Ok(mass_scale(&vec![None; modes.len()], Rescale::AllUnlessWithin(GM_TOL)));
        }
        let mut masses = Vec::with_capacity(modes.len());
        for m in modes {
            let row = &self.eig[m];
            check_gen_mass(*m, row.gen_mass, row.line)?;
            masses.push(Some(row.gen_mass));
        }
        let mass = mass_scale(&masses, Rescale::AllUnlessWithin(GM_TOL));
        if !mass.rescaled.is_empty() {
            report.notes.push(
                "generalised masses are not 1: shapes rescaled by 1/sqrt(generalised mass) to mass-normalise them"
                    .into(),
            );
        }
        Ok(mass)
    }
}

/// The grids of the model, with the rotation of each to basic and the
/// coordinates (basic system) if known for all.
struct Grids {
    keep: Vec<u64>,
    rotations: Vec<Option<Rotation>>,
    coordinates: Option<Vec<[f64; 3]>>,
}

impl Bulk {
    /// Resolves the output (CD) and location (CP) systems of `grid_ids`: a
    /// grid whose CD cannot be resolved is left out (and reported).
    fn resolve(&self, grid_ids: &[u64], report: &mut ReadReport) -> Grids {
        let mut g = Grids {
            keep: Vec::with_capacity(grid_ids.len()),
            rotations: Vec::with_capacity(grid_ids.len()),
            coordinates: Some(Vec::with_capacity(grid_ids.len())),
        };
        let echo = self.seen_echo && !self.grids.is_empty();
        let mut coord_problem: Option<String> = None;
        if !echo {
            report.notes.push(
                "no GRID cards in the file (no bulk-data echo): coordinates and output coordinate systems (CD) \
                 unknown; components taken as printed"
                    .into(),
            );
        } else if self.ougcord_global {
            report
                .notes
                .push("PARAM OUGCORD GLOBAL/BASIC: components are printed in the basic system".into());
        }
        for &id in grid_ids {
            let card = self.grids.get(&id);
            let mut rotation = None;
            if let Some(c) = card.filter(|c| c.cd != 0 && !self.ougcord_global) {
                let handling = match self.systems.frame(c.cd) {
                    Ok(f) => {
                        rotation = Some(f.rot);
                        CdHandling::RotatedToBasic
                    }
                    Err(reason) => CdHandling::Excluded { reason },
                };
                let excluded = matches!(handling, CdHandling::Excluded { .. });
                report.push_local_cd_grid(LocalCdGrid {
                    grid: id,
                    cd: c.cd,
                    handling,
                });
                if excluded {
                    continue;
                }
            }
            g.keep.push(id);
            g.rotations.push(rotation);
            let Some(coords) = g.coordinates.as_mut() else {
                continue;
            };
            match card.map(|c| self.systems.frame(c.cp).map(|f| f.point(c.xyz))) {
                Some(Ok(p)) => coords.push(p),
                Some(Err(e)) => {
                    coord_problem.get_or_insert(format!("grid {id}: {e}"));
                    g.coordinates = None;
                }
                None => {
                    if echo {
                        coord_problem.get_or_insert(format!("grid {id} has no GRID card in the echo"));
                    }
                    g.coordinates = None;
                }
            }
        }
        if let Some(p) = coord_problem {
            report.notes.push(format!("coordinates not given: {p}"));
        }
        g
    }
}

/// How [`common_grids`] names grid records: (none in a vector, counted).
type GridWords = (&'static str, &'static str);
const F06_WORDS: GridWords = ("grid rows", "grid rows");
const PCH_WORDS: GridWords = ("grid records", "grids");

/// The grid set of the first mode's vector, which every other vector must
/// give too. A last vector short of grids whose end `ends_file` is reported
/// as truncated.
fn common_grids(
    modes: &[u32],
    vectors: &BTreeMap<u32, Vector>,
    n_lines: usize,
    words: GridWords,
    ends_file: impl Fn(&Vector) -> bool,
) -> Result<Vec<u64>, FeReadError> {
    let first = &vectors[&modes[0]];
    if first.grids.is_empty() {
        return Err(invalid(
            first.line,
            format!("eigenvector {} has no {}", modes[0], words.0),
        ));
    }
    let grid_ids: Vec<u64> = first.grids.iter().map(|g| g.0).collect();
    for m in &modes[1..] {
        let v = &vectors[m];
        if v.grids.len() != grid_ids.len() {
            let is_last = Some(m) == modes.last();
            return Err(if is_last && v.grids.len() < grid_ids.len() && ends_file(v) {
                FeReadError::Truncated {
                    line: n_lines,
                    expected: format!(
                        "{} {} in eigenvector {m} (as in eigenvector {}), found {}",
                        grid_ids.len(),
                        words.1,
                        modes[0],
                        v.grids.len()
                    ),
                }
            } else {
                invalid(
                    v.line,
                    format!(
                        "eigenvector {m} has {} grids, expected {} as in eigenvector {}",
                        v.grids.len(),
                        grid_ids.len(),
                        modes[0]
                    ),
                )
            });
        }
        for (k, g) in v.grids.iter().enumerate() {
            if g.0 != grid_ids[k] && !grid_ids.contains(&g.0) {
                return Err(invalid(
                    g.2,
                    format!("grid {} of eigenvector {m} is not in eigenvector {}", g.0, modes[0]),
                ));
            }
        }
    }
    Ok(grid_ids)
}

/// The frequency (Hz) of mode `m` from its eigenvalue `lam` (omega^2), or
/// the printed `cycles`; an eigenvalue negative by round-off (relative to
/// `max_eig`) is clamped to 0 with a note.
fn frequency(
    m: u32,
    lam: f64,
    cycles: Option<f64>,
    max_eig: f64,
    line: usize,
    report: &mut ReadReport,
) -> Result<f64, FeReadError> {
    if !lam.is_finite() {
        return Err(invalid(line, format!("mode {m}: non-finite eigenvalue")));
    }
    if lam >= 0.0 {
        return Ok(match cycles {
            Some(c) if c.is_finite() && c >= 0.0 => c,
            _ => lam.sqrt() / TWO_PI,
        });
    }
    if -lam <= NEG_EIG_TOL * max_eig.max(1.0) {
        report
            .notes
            .push(format!("mode {m}: eigenvalue {lam:e} (slightly negative) clamped to 0"));
        Ok(0.0)
    } else {
        Err(invalid(
            line,
            format!("mode {m}: eigenvalue {lam:e} is negative beyond round-off"),
        ))
    }
}

/// The (grid, T1..R3, mode) array of `grids` as printed.
fn raw_shapes(modes: &[u32], vectors: &BTreeMap<u32, Vector>, grids: &[u64]) -> Vec<f64> {
    let n_modes = modes.len();
    let mut shapes = vec![0.0; grids.len() * 6 * n_modes];
    for (j, m) in modes.iter().enumerate() {
        let lookup: HashMap<u64, &[f64; 6]> = vectors[m].grids.iter().map(|g| (g.0, &g.1)).collect();
        for (i, id) in grids.iter().enumerate() {
            for (k, v) in lookup[id].iter().enumerate() {
                shapes[(i * 6 + k) * n_modes + j] = *v;
            }
        }
    }
    shapes
}

/// Reads real eigenvectors from a Nastran punch file (SORT1, see the
/// [module docs](self)).
///
/// Frequencies come from the `$EIGENVALUE` header (omega^2, (rad/s)^2):
/// f = sqrt(lambda) / (2 pi) Hz. The normalisation is
/// [`MassNormalisation::Unknown`]: a punch file does not state the generalised
/// mass. Only the first subcase with eigenvectors is read.
pub fn read_pch<R: BufRead>(reader: R) -> Result<(ModalModel, ReadReport), FeReadError> {
    let mut report = ReadReport::new(Format::NastranPunch);
    let (p, n_lines) = scan_pch(reader)?;
    p.note_skipped(&mut report);
    if let Some(at) = p.open_block {
        report.incomplete.push(format!(
            "the block headed at line {at} ends with the file (line {n_lines}) before its first record: output after mode {} is cut off",
            p.order.last().copied().unwrap_or(0)
        ));
    }
    if p.unterminated {
        report.incomplete.push(format!(
            "line {n_lines}, the last, has no line end: the file may be cut short"
        ));
    }
    let modes = &p.order;
    let grid_ids = common_grids(modes, &p.vectors, n_lines, PCH_WORDS, |_| true)?;
    let max_eig = modes
        .iter()
        .filter_map(|m| p.vectors[m].eigenvalue)
        .fold(0.0f64, f64::max);
    let mut freqs = Vec::with_capacity(modes.len());
    for m in modes {
        let v = &p.vectors[m];
        freqs.push(frequency(
            *m,
            v.eigenvalue.unwrap_or(0.0),
            None,
            max_eig,
            v.line,
            &mut report,
        )?);
    }
    note_rigid_body_modes(&mut report, modes, &freqs);
    report.mass_normalisation = MassNormalisation::Unknown;
    report.notes.push(
        "mass normalisation unknown: a punch file does not state the generalised mass; shapes used as punched".into(),
    );
    report.notes.push(
        "punch files carry no coordinates and no output coordinate systems (CD): components taken as punched".into(),
    );
    report.notes.push(NO_DAMPING.into());
    let data = ModalData {
        frequencies_hz: freqs,
        damping: vec![0.0],
        shapes: raw_shapes(modes, &p.vectors, &grid_ids),
        node_ids: grid_ids,
        dofs: Dof::ALL.to_vec(),
        coordinates: None,
        mode_numbers: Some(p.order),
    };
    assemble(data, Post::default(), report)
}

/// What the scan of a punch file gathered, and where it is.
struct Pch {
    /// Block state from the `$` headers.
    block: String,
    real: bool,
    subcase: Option<u64>,
    first_subcase: Option<u64>,
    other_subcases: Vec<u64>,
    complex_blocks: usize,
    /// The eigenvector being read.
    current: Option<u32>,
    vectors: BTreeMap<u32, Vector>,
    order: Vec<u32>,
    /// A grid record waiting for its -CONT- record: (id, T1..T3, line).
    pending: Option<(u64, [f64; 3], usize)>,
    scalar_points: HashSet<u64>,
    /// The first line of `$` header records not yet followed by a data
    /// record: at the end of the file, a block cut off after its header.
    open_block: Option<usize>,
    /// The last line has no line end.
    unterminated: bool,
}

/// Reads a punch file to its end: the scan and the number of lines.
fn scan_pch<R: BufRead>(reader: R) -> Result<(Pch, usize), FeReadError> {
    let mut lines = Lines::new(reader);
    let mut p = Pch {
        block: String::new(),
        real: true,
        subcase: None,
        first_subcase: None,
        other_subcases: Vec::new(),
        complex_blocks: 0,
        current: None,
        vectors: BTreeMap::new(),
        order: Vec::new(),
        pending: None,
        scalar_points: HashSet::new(),
        open_block: None,
        unterminated: false,
    };
    loop {
        let ln = lines.line_no() + 1;
        let Some(raw) = lines.next_text()? else { break };
        let line = cols(&raw, 0, 72);
        if line.trim().is_empty() {
            continue;
        }
        if let Some(head) = line.strip_prefix('$') {
            p.open_block.get_or_insert(ln);
            p.header(head.trim(), line, ln)?;
            continue;
        }
        p.open_block = None;
        if let Some(mode) = p.current {
            p.record(line, ln, mode)?;
        }
    }
    let n_lines = lines.line_no();
    p.unterminated = lines.unterminated();
    if let Some((id, _, _)) = p.pending {
        return Err(FeReadError::Truncated {
            line: n_lines,
            expected: format!("the -CONT- record (R1 R2 R3) of grid {id}"),
        });
    }
    if p.vectors.is_empty() {
        let why = if p.complex_blocks > 0 {
            format!("real $EIGENVECTOR blocks (found {} complex ones)", p.complex_blocks)
        } else {
            "$EIGENVECTOR blocks with $REAL OUTPUT".into()
        };
        return Err(FeReadError::NoModes {
            lines: n_lines,
            expected: why,
        });
    }
    Ok((p, n_lines))
}

impl Pch {
    /// The error of a grid record whose -CONT- record is missing at `ln`.
    fn check_no_pending(&mut self, line: &str, ln: usize) -> Result<(), FeReadError> {
        match self.pending.take() {
            Some((id, _, l)) => Err(syntax(ln, format!("the -CONT- record of grid {id} (line {l})"), line)),
            None => Ok(()),
        }
    }

    /// A `$` header record `h` (trimmed, without the `$`).
    fn header(&mut self, h: &str, line: &str, ln: usize) -> Result<(), FeReadError> {
        self.check_no_pending(line, ln)?;
        if let Some(rest) = h.strip_prefix("EIGENVALUE =") {
            self.current = None;
            if self.block != "EIGENVECTOR" || !self.real {
                return Ok(());
            }
            if self.first_subcase.is_some() && self.subcase != self.first_subcase {
                return Ok(());
            }
            self.first_subcase = self.subcase;
            return self.eigenvector_header(rest, line, ln);
        }
        if let Some(rest) = h.strip_prefix("SUBCASE ID =") {
            let id = rest
                .trim()
                .parse::<u64>()
                .map_err(|_| syntax(ln, "`$SUBCASE ID = <integer>`", line))?;
            self.subcase = Some(id);
            if self.block == "EIGENVECTOR"
                && self.first_subcase.is_some_and(|f| f != id)
                && !self.other_subcases.contains(&id)
            {
                self.other_subcases.push(id);
            }
        } else if h.starts_with("REAL OUTPUT") {
            self.real = true;
        } else if h.starts_with("REAL-IMAGINARY OUTPUT") || h.starts_with("MAGNITUDE-PHASE OUTPUT") {
            self.real = false;
            if self.block == "EIGENVECTOR" {
                self.complex_blocks += 1;
            }
        } else if h.starts_with("TITLE") || h.starts_with("SUBTITLE") || h.starts_with("LABEL") {
            self.current = None;
        } else if !h.contains('=') {
            // A block name: EIGENVECTOR, ELEMENT FORCES, DISPLACEMENTS, ...
            self.block = h.to_string();
            self.current = None;
            self.real = true;
        }
        Ok(())
    }

    /// `$EIGENVALUE = x  MODE = n` of a read block: a new eigenvector.
    fn eigenvector_header(&mut self, rest: &str, line: &str, ln: usize) -> Result<(), FeReadError> {
        let lam = rest.split_whitespace().next().and_then(parse_fortran);
        let mode = rest
            .split_once("MODE =")
            .and_then(|(_, m)| m.split_whitespace().next())
            .and_then(|m| m.parse::<u32>().ok());
        let (Some(lam), Some(mode)) = (lam, mode) else {
            return Err(syntax(ln, "`$EIGENVALUE = <real>  MODE = <integer>`", line));
        };
        if self.vectors.contains_key(&mode) {
            return Err(invalid(
                ln,
                format!(
                    "eigenvector {mode} appears twice in subcase {}",
                    self.subcase.unwrap_or(0)
                ),
            ));
        }
        let v = Vector {
            line: ln,
            eigenvalue: Some(lam),
            cycles: None,
            grids: Vec::new(),
        };
        self.vectors.insert(mode, v);
        self.order.push(mode);
        self.current = Some(mode);
        Ok(())
    }

    /// A data record of eigenvector `mode`: a grid record (id, type,
    /// T1 T2 T3) or its -CONT- record (R1 R2 R3).
    fn record(&mut self, line: &str, ln: usize, mode: u32) -> Result<(), FeReadError> {
        if let Some(rest) = line.strip_prefix("-CONT-") {
            let Some((id, t, l)) = self.pending.take() else {
                return Err(syntax(ln, "a grid record (id, G, T1 T2 T3) before -CONT-", line));
            };
            let r = fixed3(rest, 12, ln, line)?;
            let vec = self.vectors.get_mut(&mode).expect("current vector exists");
            if vec.grids.iter().any(|g| g.0 == id) {
                return Err(invalid(l, format!("grid {id} appears twice in eigenvector {mode}")));
            }
            vec.grids.push((id, [t[0], t[1], t[2], r[0], r[1], r[2]], l));
            return Ok(());
        }
        self.check_no_pending(line, ln)?;
        let id = cols(line, 0, 10)
            .trim()
            .parse::<u64>()
            .map_err(|_| syntax(ln, "a point id in columns 1-10", line))?;
        match cols(line, 10, 18).trim() {
            "G" => self.pending = Some((id, fixed3(cols(line, 18, 72), 0, ln, line)?, ln)),
            "S" | "E" | "H" => {
                self.scalar_points.insert(id);
            }
            other => return Err(syntax(ln, "point type G, S, E or H in columns 11-18", other)),
        }
        Ok(())
    }

    /// Notes on what the model leaves out: other subcases, complex blocks,
    /// scalar points.
    fn note_skipped(&self, report: &mut ReadReport) {
        if !self.other_subcases.is_empty() {
            report.notes.push(format!(
                "eigenvectors of subcase {} read; subcases {:?} skipped",
                self.first_subcase.unwrap_or(0),
                self.other_subcases
            ));
        }
        if self.complex_blocks > 0 {
            report
                .notes
                .push(format!("{} complex eigenvector blocks skipped", self.complex_blocks));
        }
        if !self.scalar_points.is_empty() {
            report
                .notes
                .push(format!("{} scalar/extra points not included", self.scalar_points.len()));
        }
    }
}

/// Three reals in 18-column fields starting at `offset` of `s` (the punch
/// record layout), with a whitespace fallback; all must be finite.
fn fixed3(s: &str, offset: usize, line: usize, whole: &str) -> Result<[f64; 3], FeReadError> {
    let s = cols(s, offset.min(s.len()), s.len());
    let fixed: Option<Vec<f64>> = (0..3).map(|k| parse_fortran(cols(s, k * 18, (k + 1) * 18))).collect();
    let vals = match fixed {
        Some(v) => v,
        None => split_reals(s)
            .filter(|v| v.len() == 3)
            .ok_or_else(|| syntax(line, "three reals in 18-column fields (columns 19-72)", whole))?,
    };
    if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
        return Err(invalid(line, format!("non-finite component {v}")));
    }
    Ok([vals[0], vals[1], vals[2]])
}
