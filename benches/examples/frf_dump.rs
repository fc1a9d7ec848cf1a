//! Writes the thesis 5.2.2.1 closed loop (a, b_w, c_y, d_y) for
//! `benches/frf_peers.py`: the simply supported beam (6 modes, 1 % damping),
//! disturbance node 6, displacement sensor node 10, actuator node 11; IMSC
//! pole placement of mode 1 to damping 1/sqrt(2) with a Luenberger observer
//! on all 6 modes at 5x (24 states). Per matrix a line `name rows cols`
//! then its rows, full precision (`{:.17e}`).
//!
//! Usage: `cargo run --release -p modal-benches --example frf_dump -- [OUT]`
//! (default `target/tmp/frf_5221_closed_loop.txt`, the file
//! `benches/frf_peers.py` reads by default). Formerly the test
//! `dump_the_thesis_closed_loop_for_the_python_peers` in
//! crates/modal-core/tests/frf.rs, which wrote the same text.

use faer::Mat;
use modal_benches::thesis_loop::thesis_plant;
use modal_core::analysis::closed_loop::closed_loop;
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
use modal_core::design::observer::luenberger;
use modal_core::design::place::PlaceOptions;
use std::f64::consts::FRAC_1_SQRT_2;

fn main() {
    let out = std::path::PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "target/tmp/frf_5221_closed_loop.txt".into()),
    );
    let plant = thesis_plant();
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let design =
        ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(FRAC_1_SQRT_2)], Allocation::RequireExact).unwrap();
    let modes = [1, 2, 3, 4, 5, 6];
    let obs = luenberger(&plant, 5.0, &PlaceOptions::default()).unwrap();
    let mut k = Mat::zeros(1, 12);
    k[(0, 0)] = design.k[(0, 0)];
    k[(0, 6)] = design.k[(0, 1)];
    let cl = closed_loop(&plant, &modes, &k, Some(&obs.l)).unwrap();
    let mut text = String::new();
    for (name, m) in [("a", &cl.a), ("b_w", &cl.b_w), ("c_y", &cl.c_y), ("d_y", &cl.d_y)] {
        text += &format!("{name} {} {}\n", m.nrows(), m.ncols());
        for i in 0..m.nrows() {
            let row: Vec<String> = (0..m.ncols()).map(|j| format!("{:.17e}", m[(i, j)])).collect();
            text += &(row.join(" ") + "\n");
        }
    }
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).unwrap();
    }
    std::fs::write(&out, text).unwrap();
    eprintln!("wrote {}", out.display());
}
