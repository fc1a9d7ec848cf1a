//! CalculiX modal results: the `.frd` result file and the `.dat` eigenvalue
//! table.
//!
//! # frd
//! [`read_frd`] reads the node block (`    2C`, coordinates), and every
//! result block of a *FREQUENCY step: the `  100C` header (its value is the
//! frequency in Hz, cycles/time), the `    1PMODE` / `    1PGM` parameter
//! records (mode number, generalised mass) and the `DISP` block with
//! D1 D2 D3 per node. Records are fixed-column (I5 or I10 node ids, E12.5
//! values), so negative values that run together
//! (`-1.23456E-01-2.34567E+00`) are read correctly. Blocks of other
//! quantities (STRESS, ...) and of other analyses (static, dynamic) are
//! skipped; a buckling block is an error. Binary frd files are rejected.
//!
//! # Normalisation
//! CalculiX mass-normalises the eigenvectors of *FREQUENCY. If the frd
//! states a generalised mass (`1PGM`) of 1 for every mode, the report says
//! [`MassNormalisation::Stated`]; other values are rescaled by 1/sqrt(m_r). With
//! the `.dat` ([`read_frd_with_dat`]) the normalisation is checked: for a
//! mass-normalised mode, participation factor^2 = effective modal mass for
//! every direction; a mismatch (or a frequency that differs from the frd)
//! is an error.
//!
//! Units: the deck's own (SI if the deck is in SI: m, kg, s; then shapes
//! are in 1/sqrt(kg)). DOFs: x y z (solid elements carry translations only).

use super::assemble::{
    assemble, check_gen_mass, mass_scale, note_rigid_body_modes, MassScale, Post, Rescale, NO_DAMPING,
};
use super::error::{invalid, syntax};
use super::lines::{cols, Lines};
use super::numfmt::parse_fortran;
pub use super::{FeReadError, Format, MassNormalisation, ReadReport};
use crate::model::{Dof, ModalData, ModalModel};
use std::collections::{HashMap, HashSet};
use std::io::BufRead;

/// Generalised masses within this relative distance of 1 count as 1.
const GM_TOL: f64 = 1e-4;
/// Relative tolerance of the .dat cross-checks (7 printed digits).
const DAT_TOL: f64 = 1e-4;

/// True if `head` (the first bytes of a file) looks like a CalculiX / CGX
/// `.frd` file: it starts with the `    1C` model header record.
pub fn looks_like_frd(head: &[u8]) -> bool {
    let s = String::from_utf8_lossy(head);
    let mut lines = s.lines().filter(|l| !l.trim().is_empty());
    match lines.next() {
        Some(first) => {
            let t = first.trim_start();
            t.starts_with("1C") && first.len() - t.len() == 4
        }
        None => false,
    }
}

/// One row of the `.dat` eigenvalue output.
#[derive(Clone, Debug, PartialEq)]
pub struct DatMode {
    /// Mode number.
    pub mode: u32,
    /// Eigenvalue omega^2 ((rad/time)^2).
    pub eigenvalue: f64,
    /// Frequency (cycles/time, Hz in SI decks).
    pub frequency_hz: f64,
    /// Participation factors X, Y, Z, RX, RY, RZ, if printed.
    pub participation: Option<[f64; 6]>,
    /// Effective modal masses X, Y, Z, RX, RY, RZ, if printed.
    pub effective_mass: Option<[f64; 6]>,
    /// Line of the eigenvalue row in the `.dat`.
    pub line: usize,
}

#[derive(Clone, Copy, PartialEq)]
enum DatSection {
    None,
    Eigen,
    Participation,
    Effective,
}

/// Reads the `E I G E N V A L U E   O U T P U T` table of a CalculiX `.dat`,
/// with the participation factors and effective modal masses when printed.
/// Only the first *FREQUENCY step is read.
pub fn read_dat_modes<R: BufRead>(dat: R) -> Result<Vec<DatMode>, FeReadError> {
    let mut lines = Lines::new(dat);
    let mut modes: Vec<DatMode> = Vec::new();
    let mut section = DatSection::None;
    let mut tables = 0usize;
    loop {
        let ln = lines.line_no() + 1;
        let Some(line) = lines.next_text()? else { break };
        let t = line.trim();
        if t.starts_with("E I G E N V A L U E   O U T P U T") {
            tables += 1;
            section = if tables == 1 {
                DatSection::Eigen
            } else {
                DatSection::None
            };
            continue;
        }
        if tables > 1 {
            break;
        }
        if t.starts_with("P A R T I C I P A T I O N   F A C T O R S") {
            section = DatSection::Participation;
            continue;
        }
        if t.starts_with("E F F E C T I V E   M O D A L   M A S S") {
            section = DatSection::Effective;
            continue;
        }
        if section == DatSection::None || t.is_empty() {
            continue;
        }
        let toks: Vec<&str> = t.split_whitespace().collect();
        let Some(mode) = toks.first().and_then(|s| s.parse::<u32>().ok()) else {
            // Column headers and the TOTAL row stay in the section; any other
            // text starts another section.
            if !["MODE", "REAL", "(RAD", "TOTAL"].iter().any(|h| t.starts_with(h)) {
                section = DatSection::None;
            }
            continue;
        };
        let vals: Option<Vec<f64>> = toks[1..].iter().map(|s| parse_fortran(s)).collect();
        let syntax = |what: &str| syntax(ln, what, &line);
        let vals = vals.ok_or_else(|| syntax("a mode number followed by reals"))?;
        if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
            return Err(FeReadError::Invalid {
                line: ln,
                message: format!("mode {mode}: non-finite value {v} in the .dat"),
            });
        }
        match section {
            DatSection::Eigen => {
                if vals.len() != 4 {
                    return Err(syntax("mode, eigenvalue, rad/time, cycles/time, imaginary part"));
                }
                if modes.iter().any(|m| m.mode == mode) {
                    return Err(FeReadError::Invalid {
                        line: ln,
                        message: format!("mode {mode} twice in the eigenvalue output"),
                    });
                }
                modes.push(DatMode {
                    mode,
                    eigenvalue: vals[0],
                    frequency_hz: vals[2],
                    participation: None,
                    effective_mass: None,
                    line: ln,
                });
            }
            DatSection::Participation | DatSection::Effective => {
                if vals.len() != 6 {
                    return Err(syntax("mode and six components X Y Z RX RY RZ"));
                }
                let m = modes
                    .iter_mut()
                    .find(|m| m.mode == mode)
                    .ok_or_else(|| FeReadError::Invalid {
                        line: ln,
                        message: format!("mode {mode} is not in the eigenvalue output above"),
                    })?;
                let mut a = [0.0; 6];
                a.copy_from_slice(&vals);
                if section == DatSection::Participation {
                    m.participation = Some(a);
                } else {
                    m.effective_mass = Some(a);
                }
            }
            DatSection::None => {}
        }
    }
    if modes.is_empty() {
        return Err(FeReadError::NoModes {
            lines: lines.line_no(),
            expected: "an `E I G E N V A L U E   O U T P U T` table".into(),
        });
    }
    Ok(modes)
}

/// A result block being read.
struct Block {
    line: usize,
    mode: u32,
    frequency_hz: f64,
    gen_mass: Option<f64>,
    values: Vec<(u64, [f64; 3])>,
}

/// Node id and the values of a ` -1` record in short (I5) or long (I10) form.
fn data_record(line: &str, long: bool, n: usize, ln: usize) -> Result<(u64, Vec<f64>), FeReadError> {
    let (id_end, start) = if long { (13, 13) } else { (8, 8) };
    let syntax = |what: String| syntax(ln, what, line);
    let id = cols(line, 3, id_end)
        .trim()
        .parse::<u64>()
        .map_err(|_| syntax(format!("a node id in columns 4-{id_end}")))?;
    let mut v = Vec::with_capacity(n);
    for k in 0..n {
        let field = cols(line, start + 12 * k, start + 12 * (k + 1));
        let x = parse_fortran(field).ok_or_else(|| {
            syntax(format!(
                "{n} values in 12-column fields from column {} (value {} of node {id})",
                start + 1,
                k + 1
            ))
        })?;
        if !x.is_finite() {
            return Err(FeReadError::Invalid {
                line: ln,
                message: format!("node {id}: non-finite value {x}"),
            });
        }
        v.push(x);
    }
    Ok((id, v))
}

/// Reads the modes of a CalculiX `.frd` (see the [module docs](self)).
///
/// The model has DOFs x y z, frequencies in Hz, zero damping, the mode
/// numbers of the file and the node coordinates of the node block.
pub fn read_frd<R: BufRead>(frd: R) -> Result<(ModalModel, ReadReport), FeReadError> {
    read(frd, None)
}

/// Reads the modes of a CalculiX `.frd` and cross-checks them against the
/// `.dat` of the same run: same modes and frequencies, and mass
/// normalisation from participation factors and effective modal masses.
pub fn read_frd_with_dat<R: BufRead, S: BufRead>(frd: R, dat: S) -> Result<(ModalModel, ReadReport), FeReadError> {
    let dat = read_dat_modes(dat)?;
    read(frd, Some(dat))
}

#[derive(Clone, Copy, PartialEq)]
enum FrdState {
    Top,
    Nodes,
    SkipBlock,
    Disp,
}

/// What the scan of an frd gathered, and where it is.
struct Frd {
    coords: HashMap<u64, [f64; 3]>,
    blocks: Vec<Block>,
    /// DISP blocks of non-modal analyses.
    skipped_other: usize,
    /// Records with long (I10) node ids.
    long: bool,
    state: FrdState,
    // Parameters of the coming result block.
    p_mode: Option<u32>,
    p_gm: Option<f64>,
    /// The current 100C header: (line, frequency, step number, is modal).
    header: Option<(usize, f64, u32, bool)>,
    seen_in_block: HashSet<u64>,
}

fn read<R: BufRead>(frd: R, dat: Option<Vec<DatMode>>) -> Result<(ModalModel, ReadReport), FeReadError> {
    let mut report = ReadReport::new(Format::CalculixFrd);
    let (mut frd, n_lines) = scan_frd(frd)?;
    if frd.blocks.is_empty() {
        return Err(FeReadError::NoModes {
            lines: n_lines,
            expected: format!(
                "DISP blocks of a *FREQUENCY step (`  100C` with analysis MODAL){}",
                if frd.skipped_other > 0 {
                    format!("; {} DISP blocks of other analyses were skipped", frd.skipped_other)
                } else {
                    String::new()
                }
            ),
        });
    }
    if frd.skipped_other > 0 {
        report.notes.push(format!(
            "{} DISP blocks of non-modal analyses skipped",
            frd.skipped_other
        ));
    }
    let blocks = &mut frd.blocks;
    let ids = check_blocks(blocks)?;
    let modes: Vec<u32> = blocks.iter().map(|b| b.mode).collect();
    let freqs = frequencies(blocks, &mut report)?;
    note_rigid_body_modes(&mut report, &modes, &freqs);
    let mut mass = normalisation(blocks, &mut report)?;
    if let Some(dat) = &dat {
        cross_check(dat, blocks, &freqs, &mut mass, &mut report)?;
    }
    report.mass_normalisation = mass.normalisation.clone();
    if report.mass_normalisation == MassNormalisation::Unknown {
        report.notes.push(
            "mass normalisation unknown: no generalised mass (1PGM) in the frd and no .dat check; CalculiX \
             mass-normalises *FREQUENCY eigenvectors, so the shapes are used as written"
                .into(),
        );
    }
    report.notes.push(NO_DAMPING.into());
    report
        .notes
        .push("units are the deck's own (SI decks: m, 1/sqrt(kg)); frequencies in Hz".into());

    // Shapes (n_nodes, 3, n_modes), nodes in the order of the first block.
    let n_modes = blocks.len();
    let mut shapes = vec![0.0; ids.len() * 3 * n_modes];
    let index: HashMap<u64, usize> = ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    for (j, b) in blocks.iter().enumerate() {
        for (id, v) in &b.values {
            let i = index[id];
            for k in 0..3 {
                shapes[(i * 3 + k) * n_modes + j] = v[k];
            }
        }
    }
    let coordinates = if frd.coords.is_empty() {
        report.notes.push("no node block: coordinates unknown".into());
        None
    } else {
        Some(ids.iter().map(|id| frd.coords[id]).collect())
    };
    let data = ModalData {
        frequencies_hz: freqs,
        damping: vec![0.0],
        node_ids: ids,
        dofs: vec![Dof::X, Dof::Y, Dof::Z],
        shapes,
        coordinates,
        mode_numbers: Some(modes),
    };
    assemble(data, Post::scaled(mass), report)
}

/// Reads the records of an frd up to its end (`9999` or end of file), and
/// the number of lines read.
fn scan_frd<R: BufRead>(frd: R) -> Result<(Frd, usize), FeReadError> {
    let mut lines = Lines::new(frd);
    let mut f = Frd {
        coords: HashMap::new(),
        blocks: Vec::new(),
        skipped_other: 0,
        long: true,
        state: FrdState::Top,
        p_mode: None,
        p_gm: None,
        header: None,
        seen_in_block: HashSet::new(),
    };
    let mut saw_first = false;
    loop {
        let ln = lines.line_no() + 1;
        let Some(line) = lines.next_text()? else { break };
        if line.trim().is_empty() {
            continue;
        }
        if !saw_first {
            saw_first = true;
            if !looks_like_frd(line.as_bytes()) {
                return Err(syntax(ln, "the frd model header `    1C`", &line));
            }
        }
        if line.starts_with(" -3") {
            if f.state == FrdState::Disp {
                let b = f.blocks.last().expect("a DISP block is open");
                if b.values.is_empty() {
                    return Err(invalid(ln, format!("DISP block of mode {} has no nodes", b.mode)));
                }
            }
            f.state = FrdState::Top;
            continue;
        }
        match f.state {
            FrdState::Nodes => f.node_record(&line, ln)?,
            FrdState::SkipBlock => {}
            FrdState::Disp => f.disp_record(&line, ln)?,
            FrdState::Top => {
                if !f.top_record(&line, ln)? {
                    break;
                }
            }
        }
    }
    let n_lines = lines.line_no();
    match f.state {
        FrdState::Top => Ok((f, n_lines)),
        FrdState::Nodes => Err(FeReadError::Truncated {
            line: n_lines,
            expected: "the end (` -3`) of the node block".into(),
        }),
        FrdState::Disp | FrdState::SkipBlock => Err(FeReadError::Truncated {
            line: n_lines,
            expected: "the end (` -3`) of a result block".into(),
        }),
    }
}

impl Frd {
    /// A record of the node block.
    fn node_record(&mut self, line: &str, ln: usize) -> Result<(), FeReadError> {
        if !line.starts_with(" -1") {
            return Err(syntax(ln, "a ` -1` node record or ` -3`", line));
        }
        let (id, v) = data_record(line, self.long, 3, ln)?;
        if self.coords.insert(id, [v[0], v[1], v[2]]).is_some() {
            return Err(invalid(ln, format!("node {id} defined twice in the node block")));
        }
        Ok(())
    }

    /// A record of a DISP block of a mode.
    fn disp_record(&mut self, line: &str, ln: usize) -> Result<(), FeReadError> {
        if line.starts_with(" -5") {
            return Ok(());
        }
        if !line.starts_with(" -1") {
            return Err(syntax(ln, "a ` -1` DISP record (node, D1, D2, D3) or ` -3`", line));
        }
        let (id, v) = data_record(line, self.long, 3, ln)?;
        let b = self.blocks.last_mut().expect("a DISP block is open");
        if !self.seen_in_block.insert(id) {
            return Err(invalid(
                ln,
                format!("node {id} appears twice in the DISP block of mode {}", b.mode),
            ));
        }
        if !self.coords.is_empty() && !self.coords.contains_key(&id) {
            return Err(invalid(
                ln,
                format!("node {id} of mode {} is not in the node block", b.mode),
            ));
        }
        b.values.push((id, [v[0], v[1], v[2]]));
        Ok(())
    }

    /// A record outside any block; `false` at the end record `9999`.
    fn top_record(&mut self, line: &str, ln: usize) -> Result<bool, FeReadError> {
        let key = cols(line, 0, 6);
        if key == "    2C" || key == "    3C" {
            match line.split_whitespace().last().and_then(|s| s.parse::<u32>().ok()) {
                Some(0) => self.long = false,
                Some(1) => self.long = true,
                Some(2) => return Err(syntax(ln, "an ASCII frd (format 0 or 1)", "binary format 2")),
                _ => {}
            }
            if key == "    3C" {
                self.state = FrdState::SkipBlock;
            } else if !self.coords.is_empty() {
                return Err(invalid(ln, "a second node block"));
            } else {
                self.state = FrdState::Nodes;
            }
        } else if key == "    1P" {
            let val = cols(line, 14, line.len()).trim();
            match cols(line, 6, 14).trim() {
                "MODE" => self.p_mode = val.split_whitespace().next().and_then(|s| s.parse().ok()),
                "GM" => self.p_gm = val.split_whitespace().next().and_then(parse_fortran),
                "STEP" => {
                    self.p_mode = None;
                    self.p_gm = None;
                }
                _ => {}
            }
        } else if key == "  100C" {
            self.result_header(line, ln)?;
        } else if line.starts_with(" -4") {
            self.block_start(line, ln)?;
        } else if line.trim() == "9999" {
            return Ok(false);
        }
        Ok(true)
    }

    /// A `  100C` result header.
    fn result_header(&mut self, line: &str, ln: usize) -> Result<(), FeReadError> {
        let value = parse_fortran(cols(line, 12, 24));
        let numstp = cols(line, 58, 63).trim().parse::<u32>().ok();
        let analysis = cols(line, 63, 73).trim().to_ascii_uppercase();
        let (Some(value), Some(numstp)) = (value, numstp) else {
            return Err(syntax(
                ln,
                "a `  100C` header: value in columns 13-24, step number in 59-63",
                line,
            ));
        };
        if analysis.starts_with("BUCK") {
            return Err(FeReadError::NotNormalModes {
                line: ln,
                reason: "a buckling result block (its value is a load factor)".into(),
            });
        }
        match cols(line, 73, 75).trim().parse::<u32>().ok() {
            Some(0) => self.long = false,
            Some(1) => self.long = true,
            _ => {}
        }
        self.header = Some((ln, value, numstp, analysis.starts_with("MODAL")));
        Ok(())
    }

    /// The ` -4` record opening a result block: a DISP block of a modal
    /// step is read, any other skipped.
    fn block_start(&mut self, line: &str, ln: usize) -> Result<(), FeReadError> {
        let name = cols(line, 5, 13).trim();
        let Some((hl, value, numstp, modal)) = self.header.take() else {
            return Err(syntax(ln, "a `  100C` result header before the ` -4` block", line));
        };
        if !modal || name != "DISP" {
            if !modal && name == "DISP" {
                self.skipped_other += 1;
            }
            self.state = FrdState::SkipBlock;
            return Ok(());
        }
        let mode = self.p_mode.unwrap_or(numstp);
        if let Some(b) = self.blocks.iter().find(|b| b.mode == mode) {
            return Err(invalid(
                hl,
                format!("mode {mode} has a second DISP block (first at line {})", b.line),
            ));
        }
        if !value.is_finite() {
            return Err(invalid(hl, format!("mode {mode}: non-finite frequency")));
        }
        self.blocks.push(Block {
            line: hl,
            mode,
            frequency_hz: value,
            gen_mass: self.p_gm,
            values: Vec::new(),
        });
        self.seen_in_block.clear();
        self.state = FrdState::Disp;
        Ok(())
    }
}

/// Sorts the blocks by mode (consecutive numbers expected) and checks that
/// every mode gives the nodes of the first; those nodes, in its order.
fn check_blocks(blocks: &mut [Block]) -> Result<Vec<u64>, FeReadError> {
    blocks.sort_by_key(|b| b.mode);
    for w in blocks.windows(2) {
        if w[1].mode != w[0].mode + 1 {
            return Err(invalid(
                w[1].line,
                format!(
                    "mode {} follows mode {}: mode {} is missing",
                    w[1].mode,
                    w[0].mode,
                    w[0].mode + 1
                ),
            ));
        }
    }
    let first = &blocks[0];
    let ids: Vec<u64> = first.values.iter().map(|v| v.0).collect();
    let id_set: HashSet<u64> = ids.iter().copied().collect();
    for b in &blocks[1..] {
        if b.values.len() != ids.len() {
            return Err(invalid(
                b.line,
                format!(
                    "mode {} has {} nodes, expected {} as mode {}",
                    b.mode,
                    b.values.len(),
                    ids.len(),
                    first.mode
                ),
            ));
        }
        if let Some(v) = b.values.iter().find(|v| !id_set.contains(&v.0)) {
            return Err(invalid(
                b.line,
                format!("node {} of mode {} is not in mode {}", v.0, b.mode, first.mode),
            ));
        }
    }
    Ok(ids)
}

/// The frequencies of the blocks, slightly negative ones clamped to 0.
fn frequencies(blocks: &[Block], report: &mut ReadReport) -> Result<Vec<f64>, FeReadError> {
    let mut freqs = Vec::with_capacity(blocks.len());
    let fmax = blocks.iter().map(|b| b.frequency_hz).fold(0.0f64, f64::max);
    for b in blocks {
        if b.frequency_hz < 0.0 {
            if -b.frequency_hz <= 1e-6 * fmax.max(1.0) {
                report.notes.push(format!(
                    "mode {}: frequency {:e} Hz (slightly negative) clamped to 0",
                    b.mode, b.frequency_hz
                ));
                freqs.push(0.0);
                continue;
            }
            return Err(invalid(
                b.line,
                format!("mode {}: negative frequency {} Hz", b.mode, b.frequency_hz),
            ));
        }
        freqs.push(b.frequency_hz);
    }
    Ok(freqs)
}

/// Normalisation from 1PGM: stated for every mode, or unknown.
fn normalisation(blocks: &[Block], report: &mut ReadReport) -> Result<MassScale, FeReadError> {
    let gm: Option<Vec<f64>> = blocks.iter().map(|b| b.gen_mass).collect();
    let masses: Vec<Option<f64>> = match &gm {
        Some(gm) => {
            for (b, g) in blocks.iter().zip(gm) {
                check_gen_mass(b.mode, *g, b.line)?;
            }
            gm.iter().copied().map(Some).collect()
        }
        None => vec![None; blocks.len()],
    };
    let mass = mass_scale(&masses, Rescale::AllUnlessWithin(GM_TOL));
    if !mass.rescaled.is_empty() {
        report
            .notes
            .push("generalised masses are not 1: shapes rescaled by 1/sqrt(generalised mass)".into());
    }
    Ok(mass)
}

/// Cross-checks the modes against the `.dat`: the same modes and
/// frequencies, and participation^2 / effective mass = 1 / m_r; a full check
/// makes an unknown normalisation stated.
fn cross_check(
    dat: &[DatMode],
    blocks: &[Block],
    freqs: &[f64],
    mass: &mut MassScale,
    report: &mut ReadReport,
) -> Result<(), FeReadError> {
    if dat.len() != blocks.len() {
        return Err(invalid(
            dat.last().map(|d| d.line).unwrap_or(0),
            format!("the .dat lists {} modes, the frd has {}", dat.len(), blocks.len()),
        ));
    }
    let mut checked = 0usize;
    for (j, (b, f)) in blocks.iter().zip(freqs).enumerate() {
        let d = dat
            .iter()
            .find(|d| d.mode == b.mode)
            .ok_or_else(|| invalid(b.line, format!("mode {} of the frd is not in the .dat", b.mode)))?;
        if (d.frequency_hz.max(0.0) - f).abs() > DAT_TOL * f.max(1.0) {
            return Err(invalid(
                d.line,
                format!(
                    "mode {}: the .dat gives {} Hz, the frd {} Hz (expected the same run)",
                    b.mode, d.frequency_hz, f
                ),
            ));
        }
        if let (Some(p), Some(e)) = (d.participation, d.effective_mass) {
            let k = (0..3).max_by(|&i, &j| p[i].abs().total_cmp(&p[j].abs())).unwrap_or(0);
            if e[k] > 0.0 {
                // Gamma = phi^T M r / m_r, M_eff = (phi^T M r)^2 / m_r,
                // so Gamma^2 / M_eff = 1 / m_r.
                let ratio = p[k] * p[k] / e[k];
                let want = 1.0 / mass.scale[j].powi(2);
                let m_r = 1.0 / ratio;
                if (m_r - want).abs() > 1e-3 * want {
                    return Err(invalid(
                        d.line,
                        format!(
                            "mode {}: participation^2 / effective mass gives generalised mass {m_r:.6}, \
                             expected {want:.6} from the frd",
                            b.mode
                        ),
                    ));
                }
                checked += 1;
            }
        }
    }
    if checked == blocks.len() {
        report.notes.push(format!(
            "mass normalisation checked against the .dat: participation^2 / effective modal mass = 1 / m_r \
             for all {checked} modes"
        ));
        if mass.unknown.len() == blocks.len() {
            mass.normalisation = MassNormalisation::Stated;
        }
    } else {
        report.notes.push(format!(
            ".dat frequencies agree; normalisation checked for {checked} of {} modes (no participation factors for the rest)",
            blocks.len()
        ));
    }
    Ok(())
}
