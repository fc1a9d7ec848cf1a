//! The output folder of `--out DIR`: summary.json, time series (CSV, NPZ),
//! FRFs (CSV) and plots. Everything is written to a temporary sibling
//! folder that is renamed to DIR at the end, so a failure never leaves a
//! half-written DIR.

use crate::case::{Built, Case};
use crate::error::CliError;
use crate::report::{FrfTable, Outcome, RunSeries};
use modal_core::io::npz::{f64_bytes, npy_bytes};
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

fn io_err(path: &Path, e: impl std::fmt::Display) -> CliError {
    CliError::Input(format!("{}: {e}", path.display()))
}

/// Removes the staging folder unless it was renamed into place.
struct Staging {
    path: PathBuf,
    done: bool,
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

/// Runs `fill` on a fresh temporary sibling of `dir` and renames it to
/// `dir` when it succeeds (replacing an earlier output folder, one holding
/// a summary.json, or an empty one). On failure nothing is left.
pub fn stage(dir: &Path, fill: impl FnOnce(&Path) -> Result<(), CliError>) -> Result<(), CliError> {
    let name = dir
        .file_name()
        .ok_or_else(|| CliError::Input(format!("--out {}: not a folder name", dir.display())))?;
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if dir.exists() {
        let ours = dir.join("summary.json").is_file()
            || std::fs::read_dir(dir).map(|mut d| d.next().is_none()).unwrap_or(false);
        if !ours {
            return Err(CliError::Input(format!(
                "--out {}: exists and is not a modalspace output folder (no summary.json); not replacing it",
                dir.display()
            )));
        }
    }
    let tmp = parent.join(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(|e| io_err(&tmp, e))?;
    let mut guard = Staging { path: tmp, done: false };
    fill(&guard.path)?;
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| io_err(dir, e))?;
    }
    std::fs::rename(&guard.path, dir).map_err(|e| io_err(dir, e))?;
    guard.done = true;
    Ok(())
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    std::fs::write(path, bytes).map_err(|e| io_err(path, e))
}

/// The summary as JSON text.
pub fn summary_json(outcome: &Outcome) -> Result<String, CliError> {
    serde_json::to_string_pretty(&outcome.summary).map_err(|e| CliError::Computation(e.to_string()))
}

/// Writes the whole output folder of a run.
pub fn write(dir: &Path, case: &Case, built: &Built, outcome: &Outcome) -> Result<(), CliError> {
    let opts = case.output();
    stage(dir, |tmp| {
        write_file(&tmp.join("summary.json"), summary_json(outcome)?.as_bytes())?;
        for s in &outcome.series {
            if opts.csv {
                write_file(
                    &tmp.join(format!("time_{}.csv", s.name)),
                    series_csv(s, built, opts.decimation).as_bytes(),
                )?;
            }
            if opts.npz {
                let path = tmp.join(format!("time_{}.npz", s.name));
                let bytes = series_npz(s, built, opts.decimation).map_err(|e| io_err(&path, e))?;
                write_file(&path, &bytes)?;
            }
        }
        if let Some(frf) = &outcome.frf {
            write_file(&tmp.join("frf.csv"), frf_csv(frf).as_bytes())?;
        }
        if opts.plots {
            crate::plots::write_all(tmp, built, outcome)?;
        }
        Ok(())
    })
}

fn width(rec: &[f64], n_samples: usize) -> usize {
    rec.len().checked_div(n_samples).unwrap_or(0)
}

/// Time series of one run as CSV: t_s, then per record each sensor and each
/// actuator force (N). Values with 17 significant digits.
pub fn series_csv(s: &RunSeries, built: &Built, decimation: usize) -> String {
    let plant = &built.plant;
    let mut out = String::from("t_s");
    for (label, _) in &s.records {
        for name in plant.sensor_names() {
            let _ = write!(out, ",{label}: {name}");
        }
        for name in plant.actuator_names() {
            let _ = write!(out, ",{label}: force {name} (N)");
        }
    }
    out.push('\n');
    let (ny, nu) = (plant.sensor_names().len(), plant.actuator_names().len());
    let n = s.records.first().map_or(0, |r| r.1.len());
    for k in (0..n).step_by(decimation) {
        let _ = write!(out, "{:e}", s.records[0].1.t[k]);
        for (_, rec) in &s.records {
            for j in 0..ny {
                let _ = write!(out, ",{:e}", rec.y.get(k * ny + j).copied().unwrap_or(f64::NAN));
            }
            let w = width(&rec.u, rec.len());
            for j in 0..nu {
                let v = if w == nu { rec.u[k * nu + j] } else { 0.0 };
                let _ = write!(out, ",{v:e}");
            }
        }
        out.push('\n');
    }
    out
}

/// FRF magnitudes as CSV: freq_hz, then per curve and sensor the dB value.
pub fn frf_csv(frf: &FrfTable) -> String {
    let mut out = String::from("freq_hz");
    for (label, _) in &frf.curves {
        for s in &frf.sensors {
            let _ = write!(out, ",{label}: {s} (dB re 1 unit/N)");
        }
    }
    out.push('\n');
    for (k, f) in frf.freqs_hz.iter().enumerate() {
        let _ = write!(out, "{f:e}");
        for (_, per_sensor) in &frf.curves {
            for v in per_sensor {
                let _ = write!(out, ",{:e}", v[k]);
            }
        }
        out.push('\n');
    }
    out
}

/// Strings as a fixed-width UTF-32 array ('<U n').
fn strings(v: &[String]) -> Vec<u8> {
    let w = v.iter().map(|s| s.chars().count()).max().unwrap_or(1).max(1);
    let mut data = Vec::new();
    for s in v {
        let mut n = 0;
        for c in s.chars() {
            data.extend_from_slice(&(c as u32).to_le_bytes());
            n += 1;
        }
        data.resize(data.len() + 4 * (w - n), 0);
    }
    npy_bytes(&format!("<U{w}"), &[v.len()], &data)
}

/// Time series of one run as NPZ: `t` (n,), `y` (n_records, n, n_sensors),
/// `u` (n_records, n, n_actuators) in N, `w` (n, n_disturbances) in N,
/// `labels` (n_records,), `sensors`, `actuators`.
pub fn series_npz(s: &RunSeries, built: &Built, decimation: usize) -> Result<Vec<u8>, String> {
    let plant = &built.plant;
    let (ny, nu, nw) = (
        plant.sensor_names().len(),
        plant.actuator_names().len(),
        plant.disturbance_names().len(),
    );
    let n = s.records.first().map_or(0, |r| r.1.len());
    let ks: Vec<usize> = (0..n).step_by(decimation).collect();
    let rec0 = &s.records[0].1;
    let mut y = Vec::new();
    let mut u = Vec::new();
    for (_, rec) in &s.records {
        let wu = width(&rec.u, rec.len());
        for &k in &ks {
            y.extend((0..ny).map(|j| rec.y[k * ny + j]));
            u.extend((0..nu).map(|j| if wu == nu { rec.u[k * nu + j] } else { 0.0 }));
        }
    }
    let nr = s.records.len();
    let labels: Vec<String> = s.records.iter().map(|r| r.0.clone()).collect();
    let arrays: Vec<(&str, Vec<u8>)> = vec![
        (
            "t",
            npy_bytes("<f8", &[ks.len()], &f64_bytes(ks.iter().map(|&k| rec0.t[k]))),
        ),
        ("y", npy_bytes("<f8", &[nr, ks.len(), ny], &f64_bytes(y))),
        ("u", npy_bytes("<f8", &[nr, ks.len(), nu], &f64_bytes(u))),
        (
            "w",
            npy_bytes(
                "<f8",
                &[ks.len(), nw],
                &f64_bytes(ks.iter().flat_map(|&k| (0..nw).map(move |j| rec0.w[k * nw + j]))),
            ),
        ),
        ("labels", strings(&labels)),
        ("sensors", strings(plant.sensor_names())),
        ("actuators", strings(plant.actuator_names())),
    ];
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, bytes) in arrays {
        zip.start_file(format!("{name}.npy"), opts).map_err(|e| e.to_string())?;
        zip.write_all(&bytes).map_err(|e| e.to_string())?;
    }
    Ok(zip.finish().map_err(|e| e.to_string())?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_fill_leaves_nothing() {
        let base = std::env::temp_dir().join(format!("modalspace-stage-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        std::fs::create_dir_all(&base).unwrap();
        let dir = base.join("out");
        let r = stage(&dir, |tmp| {
            std::fs::write(tmp.join("summary.json"), "{}").unwrap();
            Err(CliError::Computation("boom".into()))
        });
        assert!(r.is_err());
        assert!(!dir.exists());
        assert_eq!(
            std::fs::read_dir(&base).unwrap().count(),
            0,
            "staging folder left behind"
        );
        // A successful fill lands, and a second one replaces it.
        stage(&dir, |tmp| write_file(&tmp.join("summary.json"), b"1")).unwrap();
        stage(&dir, |tmp| write_file(&tmp.join("summary.json"), b"2")).unwrap();
        assert_eq!(std::fs::read(dir.join("summary.json")).unwrap(), b"2");
        assert_eq!(std::fs::read_dir(&base).unwrap().count(), 1);
        // A foreign folder is not replaced.
        let foreign = base.join("foreign");
        std::fs::create_dir_all(&foreign).unwrap();
        std::fs::write(foreign.join("thesis.tex"), "x").unwrap();
        assert!(stage(&foreign, |_| Ok(())).is_err());
        assert!(foreign.join("thesis.tex").exists());
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn npy_headers_are_aligned_and_parse() {
        let a = npy_bytes("<f8", &[2, 3], &f64_bytes([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
        let hlen = u16::from_le_bytes([a[8], a[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let header = std::str::from_utf8(&a[10..10 + hlen]).unwrap();
        assert!(header.contains("'shape': (2, 3)"));
        assert_eq!(a.len(), 10 + hlen + 48);
        let s = strings(&["ab".into(), "c".into()]);
        let hlen = u16::from_le_bytes([s[8], s[9]]) as usize;
        assert!(std::str::from_utf8(&s[10..10 + hlen]).unwrap().contains("<U2"));
        assert_eq!(&s[10 + hlen..10 + hlen + 4], &(b'a' as u32).to_le_bytes());
    }
}
