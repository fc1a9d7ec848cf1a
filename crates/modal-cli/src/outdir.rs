//! The output folder of `--out DIR`: summary.json, time series (CSV, NPZ),
//! FRFs (CSV) and plots. Everything is written to a hidden staging sibling
//! folder (`.DIR.tmp-PID`) that is renamed to DIR at the end, so a failure
//! never leaves a half-written DIR. The folder's [`MANIFEST`] lists every
//! file this program wrote: an existing DIR is replaced only when it is
//! empty or every file in it is in its manifest. A DIR that is a symbolic
//! link stays one: the folder it points to is replaced.
//!
//! An interrupt (SIGINT, SIGTERM) removes the staging folder being written
//! ([`remove_staging`], called by the binary's handler); staging folders
//! left by processes that died otherwise (SIGKILL, power loss) are removed
//! by the next run writing beside them (their PID is in their name).

use crate::case::{Built, Case};
use crate::error::CliError;
use crate::report::{FrfTable, Outcome, RunSeries};
use modal_core::io::npz::{f64_bytes, npy_bytes};
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// The manifest of an output folder: the name of every file this program
/// wrote there, one a line.
pub const MANIFEST: &str = ".modalspace-manifest";

/// The staging folder being written, for [`remove_staging`].
static STAGING: Mutex<Option<PathBuf>> = Mutex::new(None);

fn staging() -> MutexGuard<'static, Option<PathBuf>> {
    STAGING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes the staging folder being written, if any, and keeps the lock
/// so that no rename into place follows: for the interrupt handler, which
/// then ends the process.
pub fn remove_staging() -> MutexGuard<'static, Option<PathBuf>> {
    let guard = staging();
    if let Some(p) = guard.as_ref() {
        // A file being created while the folder is removed fails the first
        // pass; the next one finds it.
        for _ in 0..5 {
            if std::fs::remove_dir_all(p).is_ok() || !p.exists() {
                break;
            }
        }
    }
    guard
}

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
        let mut registered = staging();
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.path);
        }
        *registered = None;
    }
}

/// The PID in a staging folder's name `.NAME.tmp-PID`.
fn staging_pid(name: &str) -> Option<u32> {
    let (head, pid) = name.rsplit_once(".tmp-")?;
    if !head.starts_with('.') || pid.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

/// Whether process `pid` runs (unknown is "yes": nothing is removed).
fn alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else {
            return true;
        };
        // SAFETY: kill with signal 0 only checks that the process exists.
        let r = unsafe { libc::kill(pid, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// Removes the staging folders in `parent` whose process is dead.
fn remove_stale_staging(parent: &Path) {
    let Ok(entries) = std::fs::read_dir(parent) else { return };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(staging_pid) else {
            continue;
        };
        if pid != std::process::id() && e.file_type().is_ok_and(|t| t.is_dir()) && !alive(pid) {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// Refuses an existing `dir` unless it is empty or every file in it is in
/// its manifest.
fn check_replaceable(dir: &Path) -> Result<(), CliError> {
    let refuse = |why: String| {
        CliError::Input(format!(
            "--out {}: {why}; not replacing it (choose another folder, or move those files away)",
            dir.display()
        ))
    };
    let meta = std::fs::metadata(dir).map_err(|e| io_err(dir, e))?;
    if !meta.is_dir() {
        return Err(refuse("exists and is not a folder".into()));
    }
    let mut names = Vec::new();
    for e in std::fs::read_dir(dir).map_err(|e| io_err(dir, e))? {
        let e = e.map_err(|e| io_err(dir, e))?;
        names.push(e.file_name().to_string_lossy().into_owned());
    }
    if names.is_empty() {
        return Ok(());
    }
    let manifest = std::fs::read_to_string(dir.join(MANIFEST)).map_err(|_| {
        refuse(format!(
            "holds files and no {MANIFEST} (the list of files modalspace wrote), e.g. {:?}",
            names.iter().min().expect("not empty")
        ))
    })?;
    let ours: std::collections::HashSet<&str> = manifest.lines().collect();
    names.sort();
    match names
        .iter()
        .find(|n| n.as_str() != MANIFEST && !ours.contains(n.as_str()))
    {
        Some(foreign) => Err(refuse(format!(
            "holds {foreign:?}, a file modalspace did not write (not in its {MANIFEST})"
        ))),
        None => Ok(()),
    }
}

/// Runs `fill` on a fresh staging sibling of `dir`, writes its manifest
/// and renames it to `dir` when it succeeds (replacing an empty folder or
/// an earlier output folder, see [`check_replaceable`]). On failure nothing
/// is left.
pub fn stage(dir: &Path, fill: impl FnOnce(&Path) -> Result<(), CliError>) -> Result<(), CliError> {
    // A link to an earlier output folder stays a link: its target is replaced.
    let dir = match std::fs::symlink_metadata(dir) {
        Ok(m) if m.file_type().is_symlink() => std::fs::canonicalize(dir).map_err(|e| io_err(dir, e))?,
        _ => dir.to_path_buf(),
    };
    let name = dir
        .file_name()
        .ok_or_else(|| CliError::Input(format!("--out {}: not a folder name", dir.display())))?;
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    remove_stale_staging(&parent);
    if dir.exists() {
        check_replaceable(&dir)?;
    }
    let tmp = parent.join(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let mut guard = {
        let mut registered = staging();
        std::fs::create_dir_all(&tmp).map_err(|e| io_err(&tmp, e))?;
        *registered = Some(tmp.clone());
        Staging { path: tmp, done: false }
    };
    fill(&guard.path)?;
    let mut written = Vec::new();
    for e in std::fs::read_dir(&guard.path).map_err(|e| io_err(&guard.path, e))? {
        written.push(
            e.map_err(|e| io_err(&guard.path, e))?
                .file_name()
                .to_string_lossy()
                .into_owned(),
        );
    }
    written.sort();
    let list: String = written.iter().map(|n| format!("{n}\n")).collect();
    write_file(&guard.path.join(MANIFEST), list.as_bytes())?;
    // Under the lock: an interrupt either removes the staging folder before
    // this or finds it renamed.
    let registered = staging();
    if dir.exists() {
        std::fs::remove_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
    }
    std::fs::rename(&guard.path, &dir).map_err(|e| io_err(&dir, e))?;
    guard.done = true;
    drop(registered);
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
