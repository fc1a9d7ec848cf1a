//! UFF reading throughput and peak memory at scale.
//!
//! Generates (once, in the system temp dir) a dataset-55 UFF file of
//! 100,000 nodes x 6 DOF x 50 modes (about 450 MB) with `write_uff`, then
//! measures `read_uff_file` on it (the path `read_model` takes: the file
//! length sizes the shape array). Before the timed runs it reads the file once
//! more with the peak resident set size reset (`/proc/self/clear_refs`) and
//! prints peak memory over the shape matrix (8 bytes x nodes x 6 x 50); the
//! allocator-independent figure (counted heap bytes) is the `io_uff_memory`
//! test of modal-core.
//!
//! `MODALSPACE_BENCH_NODES` overrides the node count. Run with
//! `cargo bench -p modal-benches --bench io -- --quick` (or without `--quick`).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use modal_core::io::uff::{read_uff_file, write_uff};
use modal_core::model::{Dof, ModalData, ModalModel};

const DOFS: usize = 6;
const MODES: usize = 50;

fn nodes() -> usize {
    std::env::var("MODALSPACE_BENCH_NODES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000)
}

fn model(n: usize) -> ModalModel {
    let mut rng = modal_benches::rng::XorShift64(0x2545_f491_4f6c_dd1d);
    let shapes = (0..n * DOFS * MODES).map(|_| rng.symmetric()).collect();
    ModalModel::new(ModalData {
        frequencies_hz: (1..=MODES).map(|j| 3.7 * j as f64 * j as f64).collect(),
        damping: vec![0.01],
        node_ids: (1..=n as u64).collect(),
        dofs: Dof::ALL.to_vec(),
        shapes,
        coordinates: None,
        mode_numbers: None,
    })
    .expect("synthetic model")
}

fn file(n: usize) -> PathBuf {
    let path = std::env::temp_dir().join(format!("modalspace-bench-uff55-{n}x{DOFS}x{MODES}.uff"));
    if !path.exists() {
        let t = Instant::now();
        let m = model(n);
        let tmp = path.with_extension("part");
        let mut w = BufWriter::with_capacity(1 << 20, File::create(&tmp).expect("create bench file"));
        write_uff(&m, &mut w).expect("write bench file");
        w.flush().expect("flush");
        drop(w);
        std::fs::rename(&tmp, &path).expect("rename");
        eprintln!("generated {} in {:.1} s", path.display(), t.elapsed().as_secs_f64());
    }
    path
}

/// (VmRSS, VmHWM) in bytes.
fn rss() -> Option<(u64, u64)> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let get = |k: &str| {
        s.lines()
            .find(|l| l.starts_with(k))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|v| v.parse::<u64>().ok())
            .map(|kb| kb * 1024)
    };
    Some((get("VmRSS:")?, get("VmHWM:")?))
}

fn read(path: &PathBuf) -> ModalModel {
    read_uff_file(path).expect("read").0
}

fn bench(c: &mut Criterion) {
    let n = nodes();
    let path = file(n);
    let bytes = std::fs::metadata(&path).expect("stat").len();
    let shape_bytes = (n * DOFS * MODES * 8) as u64;

    // One untimed read for peak memory.
    let reset = std::fs::write("/proc/self/clear_refs", "5").is_ok();
    let before = rss();
    let t = Instant::now();
    let m = read(&path);
    let secs = t.elapsed().as_secs_f64();
    let after = rss();
    assert_eq!(m.shapes().len() as u64 * 8, shape_bytes);
    drop(m);
    eprintln!(
        "file {:.1} MB, shape matrix {:.1} MB; single read {:.2} s = {:.0} MB/s",
        bytes as f64 / 1e6,
        shape_bytes as f64 / 1e6,
        secs,
        bytes as f64 / 1e6 / secs
    );
    if let (true, Some((rss0, _)), Some((_, hwm))) = (reset, before, after) {
        eprintln!(
            "peak RSS during the read {:.1} MB above the {:.1} MB before it: {:.3} x the shape matrix",
            (hwm - rss0) as f64 / 1e6,
            rss0 as f64 / 1e6,
            (hwm - rss0) as f64 / shape_bytes as f64
        );
    } else {
        eprintln!("peak memory not measured (/proc/self/clear_refs unavailable)");
    }

    let mut g = c.benchmark_group("uff55_read");
    g.throughput(Throughput::Bytes(bytes));
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(20));
    g.bench_function(format!("{n}_nodes_{DOFS}_dof_{MODES}_modes"), |b| {
        b.iter(|| read(&path))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
