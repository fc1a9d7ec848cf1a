//! Peak heap memory of the UFF reader over the shape matrix, counted by a
//! global allocator (so independent of how the system allocator lays out or
//! returns memory).
//!
//! The counter is conservative about `realloc`: it counts the old and the new
//! block as both live at that moment (what a moving reallocation costs),
//! whether or not the system allocator grows the block in place.
//!
//! Files: dataset-55 UFF written by `write_uff`, N nodes x 6 DOF x 50 modes,
//! in the system temp dir (generated once). The default test uses 10,000
//! nodes (45 MB file); `cargo test --release -p modal-core --test
//! io_uff_memory -- --ignored` runs the 100,000 nodes (450 MB).

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::sync::Mutex;

use modal_core::io::read_model;
use modal_core::io::uff::{read_uff, write_uff};
use modal_core::model::{Dof, ModalData, ModalModel};

mod common;
use common::rng::XorShift64;

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn raise_peak(v: usize) {
    PEAK.fetch_max(v, Relaxed);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            raise_peak(LIVE.fetch_add(layout.size(), Relaxed) + layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            raise_peak(LIVE.fetch_add(layout.size(), Relaxed) + layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // Old and new block both live, as in a moving reallocation.
        raise_peak(LIVE.load(Relaxed) + new_size);
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            LIVE.fetch_add(new_size, Relaxed);
            LIVE.fetch_sub(layout.size(), Relaxed);
        }
        p
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// One measurement at a time: the counter is global.
static SERIAL: Mutex<()> = Mutex::new(());

const DOFS: usize = 6;
const MODES: usize = 50;

fn file(n: usize) -> PathBuf {
    let path = std::env::temp_dir().join(format!("modalspace-test-uff55-{n}x{DOFS}x{MODES}.uff"));
    if path.exists() {
        return path;
    }
    let mut rng = XorShift64(0x2545_f491_4f6c_dd1d);
    let shapes = (0..n * DOFS * MODES).map(|_| rng.symmetric()).collect();
    let model = ModalModel::new(ModalData {
        frequencies_hz: (1..=MODES).map(|j| 3.7 * (j * j) as f64).collect(),
        damping: vec![0.01],
        node_ids: (1..=n as u64).collect(),
        dofs: Dof::ALL.to_vec(),
        shapes,
        coordinates: Some((0..n).map(|i| [i as f64 * 1e-3, 0.5, -0.25]).collect()),
        mode_numbers: None,
    })
    .unwrap();
    let tmp = path.with_extension(format!("part{}", std::process::id()));
    let mut w = BufWriter::with_capacity(1 << 20, std::fs::File::create(&tmp).unwrap());
    write_uff(&model, &mut w).unwrap();
    w.flush().unwrap();
    drop(w);
    std::fs::rename(&tmp, &path).unwrap();
    path
}

/// The model `f` returns, and its peak heap bytes above those live before
/// it, over the shape matrix bytes.
fn peak_ratio(n: usize, f: impl FnOnce() -> ModalModel) -> (ModalModel, f64) {
    let before = LIVE.load(Relaxed);
    PEAK.store(before, Relaxed);
    let m = f();
    let peak = PEAK.load(Relaxed) - before;
    let shape_bytes = n * DOFS * MODES * 8;
    assert_eq!(m.shapes().len() * 8, shape_bytes);
    assert_eq!((m.n_nodes(), m.n_modes()), (n, MODES));
    (m, peak as f64 / shape_bytes as f64)
}

fn measure(n: usize) -> (f64, f64) {
    let _guard = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let path = file(n);
    // From a file: the length sizes the shape array.
    let (a, hinted) = peak_ratio(n, || read_model(&path).unwrap().0);
    // From bytes without a length: the shape array grows by half.
    let bytes = std::fs::read(&path).unwrap();
    let (b, plain) = peak_ratio(n, || read_uff(&bytes[..]).unwrap().0);
    // Both ways give the same model; the file was written from values in
    // [-1, 1), the frequencies 3.7 j^2 Hz.
    assert!(a.shapes() == b.shapes() && a.frequencies_hz() == b.frequencies_hz());
    assert!(a.shapes().iter().all(|v| v.abs() <= 1.0) && a.shapes().iter().any(|v| v.abs() > 0.99));
    assert!((a.frequencies_hz()[MODES - 1] - 3.7 * (MODES * MODES) as f64).abs() < 1e-9 * 1e4);
    eprintln!("{n} nodes x {DOFS} x {MODES}: peak / shape matrix = {hinted:.4} (file), {plain:.4} (no length)");
    (hinted, plain)
}

#[test]
fn peak_memory_is_within_1_5_shape_matrices() {
    let (hinted, plain) = measure(10_000);
    assert!(hinted <= 1.5, "{hinted}");
    // Without a length: growth by half up to 62 modes, then the trim to 50,
    // counted with old and new block live: (62 + 50) / 50 = 2.24 plus the
    // node tables.
    assert!(plain <= 2.4, "{plain}");
}

#[test]
#[ignore = "450 MB file; run with --release -- --ignored"]
fn peak_memory_at_100k_nodes() {
    let (hinted, _) = measure(100_000);
    assert!(hinted <= 1.5, "{hinted}");
}
