//! Closed-loop simulation throughput: the thesis chirp (2-100 Hz over 100 s
//! at 10 kHz, 1e6 steps) on the 6-mode beam with a 1-mode controller and
//! observer, every sensor sample kept.

use criterion::{criterion_group, criterion_main, Criterion};
use modal_benches::thesis_loop::{thesis_chirp, thesis_loop};
use modal_core::design::place::PlaceOptions;
use modal_core::design::{DiscreteDesign, DiscreteObserverGain};
use modal_core::runtime::ModalController;
use modal_core::sim::{
    simulate, simulate_outputs, simulate_outputs_into, Channels, Control, Integrator, Method, Sample, Scenario,
    SimOptions, Sink,
};

/// Keeps the sensor signal only (what an FRF needs).
struct SensorSink(Vec<f64>);

impl Sink for SensorSink {
    fn record(&mut self, s: &Sample<'_>) {
        self.0.push(s.y[0]);
    }
}

const N: usize = 1_000_000;
const DT: f64 = 1e-4;

fn sim(c: &mut Criterion) {
    let (plant, k, l) = thesis_loop();
    let chirp = [thesis_chirp()];
    let scenario = Scenario {
        disturbances: &chirp,
        ..Default::default()
    };
    let mut g = c.benchmark_group("thesis chirp, 1e6 steps");
    g.sample_size(10);
    g.bench_function("continuous observer, RK4", |b| {
        let opts = SimOptions::new(DT, N, Integrator::RungeKutta(Method::Rk4));
        b.iter(|| {
            let mut sink = SensorSink(Vec::with_capacity(N));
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
            sink.0
        })
    });
    g.bench_function("continuous observer, exact eigenbasis (closure per sample)", |b| {
        let opts = SimOptions::new(DT, N, Integrator::Exact);
        b.iter(|| {
            let mut y = Vec::with_capacity(N);
            simulate_outputs(
                &plant,
                &scenario,
                &opts,
                Control::Observer {
                    modes: &[1],
                    k: &k,
                    l: &l,
                },
                &mut |_, v| y.push(v[0]),
            )
            .unwrap();
            y
        })
    });
    g.bench_function("continuous observer, exact eigenbasis (into a buffer)", |b| {
        let opts = SimOptions::new(DT, N, Integrator::Exact);
        b.iter(|| {
            let mut y = vec![0.0; N];
            simulate_outputs_into(
                &plant,
                &scenario,
                &opts,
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
            y
        })
    });
    let (obs_plant, _) = plant.split(&[1]).unwrap();
    let design = DiscreteDesign::new(
        &obs_plant,
        &k,
        DiscreteObserverGain::PoleFactor(2.0),
        DT,
        &PlaceOptions::default(),
    )
    .unwrap();
    g.bench_function("discrete runtime controller at 10 kHz, exact plant", |b| {
        let opts = SimOptions::new(DT, N, Integrator::Exact);
        b.iter(|| {
            let mut ctrl: ModalController<f64, 2, 1, 1> = design.to_runtime().unwrap();
            let mut sink = SensorSink(Vec::with_capacity(N));
            simulate(
                &plant,
                &[],
                &scenario,
                &opts,
                Control::Discrete {
                    controller: &mut ctrl,
                    substeps: 1,
                },
                &mut sink,
            )
            .unwrap();
            sink.0
        })
    });
    g.finish();
}

criterion_group!(benches, sim);
criterion_main!(benches);
