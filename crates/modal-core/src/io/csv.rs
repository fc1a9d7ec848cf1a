//! CSV tables for small hand-made models.
//!
//! ```text
//! # comment lines start with '#'; blank lines are ignored
//! node,dof,mode_1,mode_2
//! freq_hz,,10.0,25.0
//! damping,,0.01,0.02
//! 1,x,0.1,0.2
//! 1,z,0.3,-0.1
//! 2,x,0.2,0.1
//! 2,z,0.5,0.4
//! ```
//!
//! - Header: `node,dof`, then one column per mode named `mode_<number>`
//!   (the mode number, kept).
//! - A `freq_hz` row (Hz, required) and a `damping` row (damping ratios;
//!   optional, 0 with a note when absent), the `dof` field empty; both before
//!   the shape rows.
//! - One row per (node, DOF): node id, DOF label (`x y z rx ry rz`, or the
//!   FE names `t1 .. r3`), then the mass-normalised value of each mode
//!   (1/sqrt(kg)). Every node must carry the same DOFs; node and DOF order
//!   are those of first appearance.
//! - No coordinates. Fields are split at commas (no quoting); spaces around
//!   fields are ignored.
//! - A comment `# rows = N` (written by [`write_csv`]) states the number of
//!   shape rows: a file with fewer (cut short) is read with the shortfall in
//!   [`ReadReport::incomplete`], one with more is an error. A last line
//!   without its line end is noted there too.

use std::io::{BufRead, Write};

use super::assemble::{assemble, Post};
use super::error::perr;
use super::lines::Lines;
use super::numfmt::parse_f64;
use super::{show, Format, IoError, ReadReport};
use crate::model::{Dof, ModalData, ModalModel};

fn values(fields: &[&str], m: usize, line: usize, what: &str) -> Result<Vec<f64>, IoError> {
    if fields.len() != 2 + m {
        return Err(perr(
            line,
            format!("{} fields (node, dof and {m} modes) in {what}", 2 + m),
            format!("{} fields", fields.len()),
        ));
    }
    fields[2..]
        .iter()
        .map(|f| match parse_f64(f.as_bytes()) {
            Some(v) if v.is_finite() => Ok(v),
            _ => Err(perr(line, format!("a finite number in {what}"), show(f.as_bytes()))),
        })
        .collect()
}

/// N of a `# rows = N` comment (the text after `#`).
fn rows_comment(comment: &str) -> Option<usize> {
    let rest = comment.trim().strip_prefix("rows")?.trim_start().strip_prefix('=')?;
    rest.trim().parse().ok()
}

/// Whether a table line is the `freq_hz` or `damping` row (not a shape row).
fn fields_start_with_key(t: &str) -> bool {
    let first = t.split(',').next().unwrap_or("").trim().to_ascii_lowercase();
    first == "freq_hz" || first == "damping"
}

/// Reads a CSV table (see the [module docs](self)).
pub fn read_csv<R: BufRead>(reader: R) -> Result<(ModalModel, ReadReport), IoError> {
    let mut lines = Lines::new(reader);
    let mut numbers: Option<Vec<u32>> = None;
    let (mut freqs, mut damping): (Option<Vec<f64>>, Option<Vec<f64>>) = (None, None);
    let mut node_ids: Vec<u64> = Vec::new();
    let mut node_line: Vec<usize> = Vec::new();
    let mut node_index = std::collections::HashMap::new();
    let mut dofs: Vec<Dof> = Vec::new();
    // Per node, per DOF slot: the values.
    let mut rows: Vec<Vec<Option<Vec<f64>>>> = Vec::new();
    // The `# rows = N` comment (N, its line), and the shape rows read.
    let mut declared: Option<(usize, usize)> = None;
    let mut shape_rows = 0usize;
    loop {
        let no = lines.line_no() + 1;
        let Some(raw) = lines.next_line()? else { break };
        let text = std::str::from_utf8(raw).map_err(|_| perr(no, "UTF-8 text", show(raw)))?;
        let t = text.trim();
        if t.is_empty() {
            continue;
        }
        if let Some(comment) = t.strip_prefix('#') {
            if let Some(n) = rows_comment(comment) {
                declared = Some((n, no));
            }
            continue;
        }
        shape_rows += usize::from(numbers.is_some() && !fields_start_with_key(t));
        let fields: Vec<&str> = t.split(',').map(str::trim).collect();
        let Some(nums) = &numbers else {
            if fields.len() < 3 || !fields[0].eq_ignore_ascii_case("node") || !fields[1].eq_ignore_ascii_case("dof") {
                return Err(perr(no, "the header node,dof,mode_1,...", show(raw)));
            }
            let mut v = Vec::new();
            for f in &fields[2..] {
                match f.strip_prefix("mode_").and_then(|n| n.parse::<u32>().ok()) {
                    Some(n) => v.push(n),
                    None => return Err(perr(no, "mode columns named mode_<number>", show(f.as_bytes()))),
                }
            }
            numbers = Some(v);
            continue;
        };
        let m = nums.len();
        let key = fields[0].to_ascii_lowercase();
        if key == "freq_hz" || key == "damping" {
            if !node_ids.is_empty() {
                return Err(perr(no, format!("the {key} row before the shape rows"), show(raw)));
            }
            let v = values(&fields, m, no, &format!("the {key} row"))?;
            let slot = if key == "freq_hz" { &mut freqs } else { &mut damping };
            if slot.replace(v).is_some() {
                return Err(perr(no, format!("one {key} row"), "a second one"));
            }
            continue;
        }
        if freqs.is_none() {
            return Err(perr(no, "a freq_hz row before the shape rows", show(raw)));
        }
        let node: u64 = fields[0].parse().map_err(|_| {
            perr(
                no,
                "a node id (integer >= 0), freq_hz or damping",
                show(fields[0].as_bytes()),
            )
        })?;
        let label = fields.get(1).copied().unwrap_or("");
        let dof: Dof = label
            .parse()
            .map_err(|_| perr(no, "a DOF label x y z rx ry rz", label))?;
        let v = values(&fields, m, no, &format!("the row of node {node}, DOF {dof}"))?;
        let i = *node_index.entry(node).or_insert_with(|| {
            node_ids.push(node);
            node_line.push(no);
            rows.push(Vec::new());
            node_ids.len() - 1
        });
        let k = match dofs.iter().position(|&d| d == dof) {
            Some(k) => k,
            None if i == 0 => {
                dofs.push(dof);
                dofs.len() - 1
            }
            None => {
                return Err(perr(
                    no,
                    format!(
                        "a DOF of the first node ({}): every node carries the same DOFs",
                        dofs.iter().map(|d| d.as_str()).collect::<Vec<_>>().join(" ")
                    ),
                    dof.to_string(),
                ));
            }
        };
        let r = &mut rows[i];
        if r.len() <= k {
            r.resize(k + 1, None);
        }
        if r[k].replace(v).is_some() {
            return Err(perr(
                no,
                format!("one row per node and DOF (node {node}, DOF {dof} is a duplicate)"),
                show(raw),
            ));
        }
    }
    let end = lines.line_no();
    let Some(nums) = numbers else {
        return Err(perr(end, "the header node,dof,mode_1,...", "end of file"));
    };
    let Some(freqs) = freqs else {
        return Err(perr(end, "a freq_hz row", "end of file"));
    };
    if node_ids.is_empty() {
        return Err(perr(end, "shape rows node,dof,values...", "end of file"));
    }
    let mut report = ReadReport::new(Format::Csv);
    report.notes.push("CSV carries no coordinates".to_string());
    if let Some((n, at)) = declared {
        if shape_rows > n {
            return Err(super::error::invalid(
                at,
                format!("`# rows = {n}`, but the file holds {shape_rows} shape rows"),
            ));
        }
        if shape_rows < n {
            report.incomplete.push(format!(
                "line {at} states {n} shape rows, the file ends at line {end} after {shape_rows} ({} nodes read)",
                node_ids.len()
            ));
        }
    }
    if lines.unterminated() {
        report.incomplete.push(format!(
            "line {end}, the last, has no line end: the file may be cut short"
        ));
    }
    let damping = damping.unwrap_or_else(|| {
        report.notes.push("no damping row: damping ratio 0 used".to_string());
        vec![0.0]
    });
    let (d, m) = (dofs.len(), nums.len());
    let mut shapes = Vec::with_capacity(node_ids.len() * d * m);
    for (i, r) in rows.iter().enumerate() {
        for (k, dof) in dofs.iter().enumerate() {
            match r.get(k).and_then(Option::as_ref) {
                Some(v) => shapes.extend_from_slice(v),
                None => {
                    let have = r.iter().filter(|x| x.is_some()).count();
                    return Err(perr(
                        node_line[i],
                        format!(
                            "{d} DOF rows for node {} (as the first node), incl. {}",
                            node_ids[i], dof
                        ),
                        format!("{have}"),
                    ));
                }
            }
        }
    }
    let data = ModalData {
        frequencies_hz: freqs,
        damping,
        node_ids,
        dofs,
        shapes,
        coordinates: None,
        mode_numbers: Some(nums),
    };
    assemble(data, Post::default(), report)
}

/// Writes the model as a CSV table (see the [module docs](self));
/// coordinates are not written. Values use the shortest form that reads back
/// exactly (`{:e}`).
pub fn write_csv<W: Write>(model: &ModalModel, mut w: W) -> Result<(), IoError> {
    let m = model.n_modes();
    writeln!(w, "# rows = {}", model.n_nodes() * model.dofs().len())?;
    write!(w, "node,dof")?;
    for n in model.mode_numbers() {
        write!(w, ",mode_{n}")?;
    }
    write!(w, "\nfreq_hz,")?;
    for f in model.frequencies_hz() {
        write!(w, ",{f:e}")?;
    }
    write!(w, "\ndamping,")?;
    for z in model.damping() {
        write!(w, ",{z:e}")?;
    }
    writeln!(w)?;
    let rows = model.shapes().chunks(m);
    let keys = model
        .node_ids()
        .iter()
        .flat_map(|id| model.dofs().iter().map(move |d| (id, d)));
    for ((id, d), row) in keys.zip(rows) {
        write!(w, "{id},{d}")?;
        for v in row {
            write!(w, ",{v:e}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "# comment\nnode,dof,mode_1,mode_2\nfreq_hz,,10.0,25.0\ndamping,,0.01,0.02\n1,x,0.1,0.2\n1,z,0.3,-0.1\n2,x,0.2,0.1\n2,z,0.5,0.4\n";

    #[test]
    fn documented_example_reads_and_round_trips() {
        let (m, r) = read_csv(DOC.as_bytes()).unwrap();
        assert_eq!(m.dofs(), &[Dof::X, Dof::Z]);
        assert_eq!(m.mode_shape(2, Dof::Z).unwrap(), &[0.5, 0.4]);
        assert_eq!(r.notes, vec!["CSV carries no coordinates"]);
        let mut buf = Vec::new();
        write_csv(&m, &mut buf).unwrap();
        let (b, _) = read_csv(&buf[..]).unwrap();
        assert_eq!(b.shapes(), m.shapes());
        assert_eq!(b.frequencies_hz(), m.frequencies_hz());
    }

    #[test]
    fn bad_tables_name_the_line() {
        let err = |t: &str| match read_csv(t.as_bytes()) {
            Err(IoError::Parse { line, .. }) => line,
            other => panic!("{other:?}"),
        };
        assert_eq!(err(&DOC.replace("2,z,0.5,0.4", "2,z,0.5")), 8);
        assert_eq!(err(&DOC.replace("2,z,0.5,0.4", "2,x,0.5,0.4")), 8);
        assert_eq!(err(&DOC.replace("2,z,0.5,0.4", "2,y,0.5,0.4")), 8);
        assert_eq!(err(&DOC.replace("2,z,0.5,0.4\n", "")), 7);
        assert_eq!(err(&DOC.replace("0.3,-0.1", "0.3,nan")), 6);
        assert_eq!(err(&DOC.replace("mode_2", "two")), 2);
        assert_eq!(err(&DOC.replace("freq_hz,,10.0,25.0\n", "")), 4);
    }
}
