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

pub use super::fe_error::FeReadError;
use super::fe_error::{cols, note_rigid_body_modes, parse_real, shorten, Lines};
pub use super::{Format, MassNormalisation, ReadReport};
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
    while let Some(line) = lines.next_line()? {
        let ln = lines.line;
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
        let vals: Option<Vec<f64>> = toks[1..].iter().map(|s| parse_real(s)).collect();
        let syntax = |what: &str| FeReadError::Syntax {
            line: ln,
            expected: what.to_string(),
            found: shorten(&line),
        };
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
            lines: lines.line,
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
    let syntax = |what: String| FeReadError::Syntax {
        line: ln,
        expected: what,
        found: shorten(line),
    };
    let id = cols(line, 3, id_end)
        .trim()
        .parse::<u64>()
        .map_err(|_| syntax(format!("a node id in columns 4-{id_end}")))?;
    let mut v = Vec::with_capacity(n);
    for k in 0..n {
        let field = cols(line, start + 12 * k, start + 12 * (k + 1));
        let x = parse_real(field).ok_or_else(|| {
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

#[derive(PartialEq)]
enum FrdState {
    Top,
    Nodes,
    SkipBlock,
    Disp,
}

fn read<R: BufRead>(frd: R, dat: Option<Vec<DatMode>>) -> Result<(ModalModel, ReadReport), FeReadError> {
    let mut lines = Lines::new(frd);
    let mut report = ReadReport::new(Format::CalculixFrd);
    let mut coords: HashMap<u64, [f64; 3]> = HashMap::new();
    let mut node_order: Vec<u64> = Vec::new();
    let mut long = true;
    let mut state = FrdState::Top;
    // Parameters of the coming result block.
    let mut p_mode: Option<u32> = None;
    let mut p_gm: Option<f64> = None;
    // The current 100C header: (line, frequency, step number, is modal).
    let mut header: Option<(usize, f64, u32, bool)> = None;
    let mut blocks: Vec<Block> = Vec::new();
    let mut seen_in_block: HashSet<u64> = HashSet::new();
    let mut skipped_other = 0usize;
    let mut saw_first = false;

    while let Some(line) = lines.next_line()? {
        let ln = lines.line;
        if line.trim().is_empty() {
            continue;
        }
        if !saw_first {
            saw_first = true;
            if !looks_like_frd(line.as_bytes()) {
                return Err(FeReadError::Syntax {
                    line: ln,
                    expected: "the frd model header `    1C`".into(),
                    found: shorten(&line),
                });
            }
        }
        let key = cols(&line, 0, 6);
        if line.starts_with(" -3") {
            if state == FrdState::Disp {
                let b = blocks.last().expect("a DISP block is open");
                if b.values.is_empty() {
                    return Err(FeReadError::Invalid {
                        line: ln,
                        message: format!("DISP block of mode {} has no nodes", b.mode),
                    });
                }
            }
            state = FrdState::Top;
            continue;
        }
        match state {
            FrdState::Nodes => {
                if line.starts_with(" -1") {
                    let (id, v) = data_record(&line, long, 3, ln)?;
                    if coords.insert(id, [v[0], v[1], v[2]]).is_some() {
                        return Err(FeReadError::Invalid {
                            line: ln,
                            message: format!("node {id} defined twice in the node block"),
                        });
                    }
                    node_order.push(id);
                    continue;
                }
                return Err(FeReadError::Syntax {
                    line: ln,
                    expected: "a ` -1` node record or ` -3`".into(),
                    found: shorten(&line),
                });
            }
            FrdState::SkipBlock => continue,
            FrdState::Disp => {
                if line.starts_with(" -5") {
                    continue;
                }
                if line.starts_with(" -1") {
                    let (id, v) = data_record(&line, long, 3, ln)?;
                    let b = blocks.last_mut().expect("a DISP block is open");
                    if !seen_in_block.insert(id) {
                        return Err(FeReadError::Invalid {
                            line: ln,
                            message: format!("node {id} appears twice in the DISP block of mode {}", b.mode),
                        });
                    }
                    if !coords.is_empty() && !coords.contains_key(&id) {
                        return Err(FeReadError::Invalid {
                            line: ln,
                            message: format!("node {id} of mode {} is not in the node block", b.mode),
                        });
                    }
                    b.values.push((id, [v[0], v[1], v[2]]));
                    continue;
                }
                return Err(FeReadError::Syntax {
                    line: ln,
                    expected: "a ` -1` DISP record (node, D1, D2, D3) or ` -3`".into(),
                    found: shorten(&line),
                });
            }
            FrdState::Top => {}
        }
        if key == "    2C" || key == "    3C" {
            let fmt = line.split_whitespace().last().and_then(|s| s.parse::<u32>().ok());
            match fmt {
                Some(0) => long = false,
                Some(1) => long = true,
                Some(2) => {
                    return Err(FeReadError::Syntax {
                        line: ln,
                        expected: "an ASCII frd (format 0 or 1)".into(),
                        found: "binary format 2".into(),
                    })
                }
                _ => {}
            }
            if key == "    2C" {
                if !coords.is_empty() {
                    return Err(FeReadError::Invalid {
                        line: ln,
                        message: "a second node block".into(),
                    });
                }
                state = FrdState::Nodes;
            } else {
                state = FrdState::SkipBlock;
            }
        } else if key == "    1P" {
            let name = cols(&line, 6, 14).trim();
            let val = cols(&line, 14, line.len()).trim();
            match name {
                "MODE" => p_mode = val.split_whitespace().next().and_then(|s| s.parse().ok()),
                "GM" => p_gm = val.split_whitespace().next().and_then(parse_real),
                "STEP" => {
                    p_mode = None;
                    p_gm = None;
                }
                _ => {}
            }
        } else if key == "  100C" {
            let value = parse_real(cols(&line, 12, 24));
            let numstp = cols(&line, 58, 63).trim().parse::<u32>().ok();
            let analysis = cols(&line, 63, 73).trim().to_ascii_uppercase();
            let (Some(value), Some(numstp)) = (value, numstp) else {
                return Err(FeReadError::Syntax {
                    line: ln,
                    expected: "a `  100C` header: value in columns 13-24, step number in 59-63".into(),
                    found: shorten(&line),
                });
            };
            if analysis.starts_with("BUCK") {
                return Err(FeReadError::NotNormalModes {
                    line: ln,
                    reason: "a buckling result block (its value is a load factor)".into(),
                });
            }
            let fmt = cols(&line, 73, 75).trim().parse::<u32>().ok();
            if fmt == Some(0) {
                long = false;
            } else if fmt == Some(1) {
                long = true;
            }
            header = Some((ln, value, numstp, analysis.starts_with("MODAL")));
        } else if line.starts_with(" -4") {
            let name = cols(&line, 5, 13).trim().to_string();
            let Some((hl, value, numstp, modal)) = header.take() else {
                return Err(FeReadError::Syntax {
                    line: ln,
                    expected: "a `  100C` result header before the ` -4` block".into(),
                    found: shorten(&line),
                });
            };
            if !modal || name != "DISP" {
                if !modal && name == "DISP" {
                    skipped_other += 1;
                }
                state = FrdState::SkipBlock;
                continue;
            }
            let mode = p_mode.unwrap_or(numstp);
            if let Some(b) = blocks.iter().find(|b| b.mode == mode) {
                return Err(FeReadError::Invalid {
                    line: hl,
                    message: format!("mode {mode} has a second DISP block (first at line {})", b.line),
                });
            }
            if !value.is_finite() {
                return Err(FeReadError::Invalid {
                    line: hl,
                    message: format!("mode {mode}: non-finite frequency"),
                });
            }
            blocks.push(Block {
                line: hl,
                mode,
                frequency_hz: value,
                gen_mass: p_gm,
                values: Vec::new(),
            });
            seen_in_block.clear();
            state = FrdState::Disp;
        } else if line.trim() == "9999" {
            break;
        }
    }
    let n_lines = lines.line;
    match state {
        FrdState::Top => {}
        FrdState::Nodes => {
            return Err(FeReadError::Truncated {
                line: n_lines,
                expected: "the end (` -3`) of the node block".into(),
            })
        }
        FrdState::Disp | FrdState::SkipBlock => {
            return Err(FeReadError::Truncated {
                line: n_lines,
                expected: "the end (` -3`) of a result block".into(),
            })
        }
    }
    if blocks.is_empty() {
        return Err(FeReadError::NoModes {
            lines: n_lines,
            expected: format!(
                "DISP blocks of a *FREQUENCY step (`  100C` with analysis MODAL){}",
                if skipped_other > 0 {
                    format!("; {skipped_other} DISP blocks of other analyses were skipped")
                } else {
                    String::new()
                }
            ),
        });
    }
    if skipped_other > 0 {
        report
            .notes
            .push(format!("{skipped_other} DISP blocks of non-modal analyses skipped"));
    }
    // Modes in ascending number; consecutive numbers expected.
    blocks.sort_by_key(|b| b.mode);
    for w in blocks.windows(2) {
        if w[1].mode != w[0].mode + 1 {
            return Err(FeReadError::Invalid {
                line: w[1].line,
                message: format!(
                    "mode {} follows mode {}: mode {} is missing",
                    w[1].mode,
                    w[0].mode,
                    w[0].mode + 1
                ),
            });
        }
    }
    // Same node set in every mode.
    let first = &blocks[0];
    let ids: Vec<u64> = first.values.iter().map(|v| v.0).collect();
    let id_set: HashSet<u64> = ids.iter().copied().collect();
    for b in &blocks[1..] {
        if b.values.len() != ids.len() {
            return Err(FeReadError::Invalid {
                line: b.line,
                message: format!(
                    "mode {} has {} nodes, expected {} as mode {}",
                    b.mode,
                    b.values.len(),
                    ids.len(),
                    first.mode
                ),
            });
        }
        if let Some(v) = b.values.iter().find(|v| !id_set.contains(&v.0)) {
            return Err(FeReadError::Invalid {
                line: b.line,
                message: format!("node {} of mode {} is not in mode {}", v.0, b.mode, first.mode),
            });
        }
    }
    let modes: Vec<u32> = blocks.iter().map(|b| b.mode).collect();
    let mut freqs = Vec::with_capacity(blocks.len());
    let fmax = blocks.iter().map(|b| b.frequency_hz).fold(0.0f64, f64::max);
    for b in &blocks {
        if b.frequency_hz < 0.0 {
            if -b.frequency_hz <= 1e-6 * fmax.max(1.0) {
                report.notes.push(format!(
                    "mode {}: frequency {:e} Hz (slightly negative) clamped to 0",
                    b.mode, b.frequency_hz
                ));
                freqs.push(0.0);
                continue;
            }
            return Err(FeReadError::Invalid {
                line: b.line,
                message: format!("mode {}: negative frequency {} Hz", b.mode, b.frequency_hz),
            });
        }
        freqs.push(b.frequency_hz);
    }
    note_rigid_body_modes(&mut report, &modes, &freqs);

    // Normalisation from 1PGM.
    let gm: Option<Vec<f64>> = blocks.iter().map(|b| b.gen_mass).collect();
    let mut scale = vec![1.0; blocks.len()];
    match &gm {
        Some(gm) => {
            for (b, g) in blocks.iter().zip(gm) {
                if !(g.is_finite() && *g > 0.0) {
                    return Err(FeReadError::Invalid {
                        line: b.line,
                        message: format!("mode {}: generalised mass {g} is not positive", b.mode),
                    });
                }
            }
            if gm.iter().all(|g| (g - 1.0).abs() <= GM_TOL) {
                report.mass_normalisation = MassNormalisation::Stated;
            } else {
                scale = gm.iter().map(|g| 1.0 / g.sqrt()).collect();
                report
                    .notes
                    .push("generalised masses are not 1: shapes rescaled by 1/sqrt(generalised mass)".into());
                report.mass_normalisation = MassNormalisation::Rescaled {
                    modal_masses: gm.clone(),
                };
            }
        }
        None => {
            report.mass_normalisation = MassNormalisation::Unknown;
        }
    }

    // Cross-check against the .dat.
    if let Some(dat) = &dat {
        if dat.len() != blocks.len() {
            return Err(FeReadError::Invalid {
                line: dat.last().map(|d| d.line).unwrap_or(0),
                message: format!("the .dat lists {} modes, the frd has {}", dat.len(), blocks.len()),
            });
        }
        let mut checked = 0usize;
        for (j, (b, f)) in blocks.iter().zip(&freqs).enumerate() {
            let d = dat
                .iter()
                .find(|d| d.mode == b.mode)
                .ok_or_else(|| FeReadError::Invalid {
                    line: b.line,
                    message: format!("mode {} of the frd is not in the .dat", b.mode),
                })?;
            if (d.frequency_hz.max(0.0) - f).abs() > DAT_TOL * f.max(1.0) {
                return Err(FeReadError::Invalid {
                    line: d.line,
                    message: format!(
                        "mode {}: the .dat gives {} Hz, the frd {} Hz (expected the same run)",
                        b.mode, d.frequency_hz, f
                    ),
                });
            }
            if let (Some(p), Some(e)) = (d.participation, d.effective_mass) {
                let k = (0..3).max_by(|&i, &j| p[i].abs().total_cmp(&p[j].abs())).unwrap_or(0);
                if e[k] > 0.0 {
                    // Gamma = phi^T M r / m_r, M_eff = (phi^T M r)^2 / m_r,
                    // so Gamma^2 / M_eff = 1 / m_r.
                    let ratio = p[k] * p[k] / e[k];
                    let want = 1.0 / scale[j].powi(2);
                    let m_r = 1.0 / ratio;
                    if (m_r - want).abs() > 1e-3 * want {
                        return Err(FeReadError::Invalid {
                            line: d.line,
                            message: format!(
                                "mode {}: participation^2 / effective mass gives generalised mass {m_r:.6}, \
                                 expected {want:.6} from the frd",
                                b.mode
                            ),
                        });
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
            if gm.is_none() {
                report.mass_normalisation = MassNormalisation::Stated;
            }
        } else {
            report.notes.push(format!(
                ".dat frequencies agree; normalisation checked for {checked} of {} modes (no participation factors for the rest)",
                blocks.len()
            ));
        }
    }

    if report.mass_normalisation == MassNormalisation::Unknown {
        report.notes.push(
            "mass normalisation unknown: no generalised mass (1PGM) in the frd and no .dat check; CalculiX \
             mass-normalises *FREQUENCY eigenvectors, so the shapes are used as written"
                .into(),
        );
    }
    report.notes.push("damping not in the file: set to 0".into());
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
                shapes[(i * 3 + k) * n_modes + j] = v[k] * scale[j];
            }
        }
    }
    let coordinates = if coords.is_empty() {
        report.notes.push("no node block: coordinates unknown".into());
        None
    } else {
        Some(ids.iter().map(|id| coords[id]).collect())
    };
    let model = ModalModel::new(ModalData {
        frequencies_hz: freqs,
        damping: vec![0.0],
        node_ids: ids,
        dofs: vec![Dof::X, Dof::Y, Dof::Z],
        shapes,
        coordinates,
        mode_numbers: Some(modes),
    })?;
    Ok((model, report))
}
