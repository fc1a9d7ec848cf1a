//! Writes the thesis closed loop (plant + continuous mode-1 observer) and
//! its chirp responses for `benches/sim_peers.py`: the closed-loop
//! matrices, a reference (ode8 at dt / 2) and modal-core's own runs with
//! their wall times. Usage: `cargo run --release -p modal-benches --example sim_peers -- OUT_DIR`.

use modal_benches::thesis_loop::{thesis_chirp, thesis_loop};
use modal_core::analysis::closed_loop::closed_loop;
use modal_core::design::place::PlaceOptions;
use modal_core::design::{DiscreteDesign, DiscreteObserverGain};
use modal_core::runtime::ModalController;
use modal_core::sim::{
    simulate, simulate_outputs_into, Channels, Control, Integrator, Method, Sample, Scenario, SimOptions, Sink,
};
use std::io::Write;
use std::time::Instant;

struct SensorSink(Vec<f64>);

impl Sink for SensorSink {
    fn record(&mut self, s: &Sample<'_>) {
        self.0.push(s.y[0]);
    }
}

fn write_f64(path: &std::path::Path, v: &[f64]) {
    let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    std::fs::write(path, bytes).unwrap();
}

fn main() {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "target/sim_peers".into()));
    std::fs::create_dir_all(&out).unwrap();
    let (plant, k, l) = thesis_loop();
    let cl = closed_loop(&plant, &[1], &k, Some(&l)).unwrap();
    let mut f = std::fs::File::create(out.join("matrices.txt")).unwrap();
    for (name, m) in [("A", &cl.a), ("B", &cl.b_w), ("C", &cl.c_y), ("D", &cl.d_y)] {
        writeln!(f, "{name} {} {}", m.nrows(), m.ncols()).unwrap();
        for i in 0..m.nrows() {
            let row: Vec<String> = (0..m.ncols()).map(|j| format!("{:.17e}", m[(i, j)])).collect();
            writeln!(f, "{}", row.join(" ")).unwrap();
        }
    }
    let chirp = [thesis_chirp()];
    let scenario = Scenario {
        disturbances: &chirp,
        ..Default::default()
    };
    let n = 1_000_000;
    let dt = 1e-4;
    let run = |method: Method, dt: f64, n: usize, decimation: usize| {
        let mut opts = SimOptions::new(dt, n, Integrator::RungeKutta(method));
        opts.decimation = decimation;
        let mut sink = SensorSink(Vec::with_capacity(n / decimation));
        let t0 = Instant::now();
        simulate(
            &plant,
            &[],
            &scenario,
            &opts,
            Control::Observer {
                modes: &[1],
                k: &k,
                l: &l,
            },
            &mut sink,
        )
        .unwrap();
        (sink.0, t0.elapsed().as_secs_f64())
    };
    let (reference, _) = run(Method::DormandPrince8, dt / 2.0, 2 * n, 2);
    write_f64(&out.join("reference.bin"), &reference);
    for (name, method) in [("rk4", Method::Rk4), ("ode5", Method::DormandPrince5)] {
        let best = (0..3)
            .map(|_| run(method, dt, n, 1))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        write_f64(&out.join(format!("{name}.bin")), &best.0);
        println!("{name} {:.6}", best.1);
    }
    // The same continuous loop stepped exactly in its eigenbasis (outputs only).
    let best = (0..3)
        .map(|_| {
            let t0 = Instant::now();
            let mut y = vec![0.0; n];
            simulate_outputs_into(
                &plant,
                &scenario,
                &SimOptions::new(dt, n, Integrator::Exact),
                Control::Observer {
                    modes: &[1],
                    k: &k,
                    l: &l,
                },
                Channels::default(),
                &mut y,
                &mut [],
            )
            .unwrap();
            (y, t0.elapsed().as_secs_f64())
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    write_f64(&out.join("eigen.bin"), &best.0);
    println!("eigen {:.6}", best.1);
    // The rig's loop: runtime controller at 10 kHz (ZOH), exact plant.
    let (obs_plant, _) = plant.split(&[1]).unwrap();
    let design = DiscreteDesign::new(
        &obs_plant,
        &k,
        DiscreteObserverGain::PoleFactor(2.0),
        dt,
        &PlaceOptions::default(),
    )
    .unwrap();
    let best = (0..3)
        .map(|_| {
            let mut ctrl: ModalController<f64, 2, 1, 1> = design.to_runtime().unwrap();
            let mut sink = SensorSink(Vec::with_capacity(n));
            let t0 = Instant::now();
            simulate(
                &plant,
                &[],
                &scenario,
                &SimOptions::new(dt, n, Integrator::Exact),
                Control::Discrete {
                    controller: &mut ctrl,
                    substeps: 1,
                },
                &mut sink,
            )
            .unwrap();
            (sink.0, t0.elapsed().as_secs_f64())
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    write_f64(&out.join("discrete.bin"), &best.0);
    println!("discrete {:.6}", best.1);
}
