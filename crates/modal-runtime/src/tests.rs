//! Every kernel against a plain f64 reference written from the equations
//! (row by row, `Iterator::sum`), the fault policies, config sharing.

use super::*;

struct Rng(u64);
impl Rng {
    /// Uniform in [-1, 1).
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn mat<const R: usize, const C: usize>(&mut self, scale: f64) -> [[f64; C]; R] {
        core::array::from_fn(|_| core::array::from_fn(|_| scale * self.next()))
    }
}

/// A random observer controller with NM modes: block-diagonal Ad (a
/// rotation scaled by 0.9 per mode: stable), the rest dense.
struct Plant<const NM: usize, const NX: usize, const NY: usize, const NU: usize> {
    blocks: [[f64; 4]; NM],
    ad: [[f64; NX]; NX],
    bd: [[f64; NU]; NX],
    ld: [[f64; NY]; NX],
    cd: [[f64; NX]; NY],
    dd: [[f64; NU]; NY],
    k: [[f64; NX]; NU],
}

fn plant<const NM: usize, const NX: usize, const NY: usize, const NU: usize>(
    seed: u64,
    with_dd: bool,
) -> Plant<NM, NX, NY, NU> {
    assert_eq!(NX, 2 * NM);
    let mut r = Rng(seed);
    let blocks: [[f64; 4]; NM] = core::array::from_fn(|m| {
        let (s, c) = (0.3 * (m + 1) as f64 / NM as f64).sin_cos();
        [0.9 * c, 0.9 * s, -0.9 * s, 0.9 * c]
    });
    let mut ad = [[0.0; NX]; NX];
    for (m, b) in blocks.iter().enumerate() {
        ad[m][m] = b[0];
        ad[m][NM + m] = b[1];
        ad[NM + m][m] = b[2];
        ad[NM + m][NM + m] = b[3];
    }
    Plant {
        blocks,
        ad,
        bd: r.mat(0.1),
        ld: r.mat(0.01),
        cd: r.mat(1.0),
        dd: if with_dd { r.mat(0.1) } else { [[0.0; NU]; NY] },
        k: r.mat(0.2),
    }
}

fn cast<T: Float, const R: usize, const C: usize>(m: &[[f64; C]; R]) -> [[T; C]; R] {
    core::array::from_fn(|i| core::array::from_fn(|j| T::from_f64(m[i][j])))
}

fn halves_rows<T: Float, const NM: usize, const NX: usize, const C: usize>(m: &[[f64; C]; NX]) -> [[[T; C]; NM]; 2] {
    core::array::from_fn(|h| core::array::from_fn(|r| core::array::from_fn(|j| T::from_f64(m[h * NM + r][j]))))
}

fn halves_cols<T: Float, const NM: usize, const NX: usize, const R: usize>(m: &[[f64; NX]; R]) -> [[[T; NM]; 2]; R] {
    core::array::from_fn(|i| core::array::from_fn(|h| core::array::from_fn(|r| T::from_f64(m[i][h * NM + r]))))
}

fn mv<const R: usize, const C: usize>(m: &[[f64; C]; R], v: &[f64; C]) -> [f64; R] {
    core::array::from_fn(|i| m[i].iter().zip(v).map(|(a, b)| a * b).sum())
}

fn measurement<const NY: usize>(k: usize) -> [f64; NY] {
    core::array::from_fn(|i| (0.05 * k as f64 + i as f64).sin() * (1.0 + 0.1 * i as f64))
}

/// The predictor form from its three equations.
fn reference_predictor<const NM: usize, const NX: usize, const NY: usize, const NU: usize>(
    p: &Plant<NM, NX, NY, NU>,
    lim: f64,
    n: usize,
) -> Vec<[f64; NU]> {
    let mut x = [0.0; NX];
    (0..n)
        .map(|k| {
            let y = measurement::<NY>(k);
            let u = mv(&p.k, &x).map(|v| (-v).clamp(-lim, lim));
            let (cx, du) = (mv(&p.cd, &x), mv(&p.dd, &u));
            let e: [f64; NY] = core::array::from_fn(|i| y[i] - cx[i] - du[i]);
            let (ax, bu, le) = (mv(&p.ad, &x), mv(&p.bd, &u), mv(&p.ld, &e));
            x = core::array::from_fn(|i| ax[i] + bu[i] + le[i]);
            assert!(x.iter().all(|v| v.abs() < 100.0), "the test loop must be stable");
            u
        })
        .collect()
}

/// Largest |a - b| over the largest |b| of a run.
fn rel_error<const NU: usize>(got: &[[f64; NU]], want: &[[f64; NU]]) -> f64 {
    let scale = want.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = got
        .iter()
        .flatten()
        .zip(want.iter().flatten())
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    err / scale
}

fn run_dense<T: Float, const NM: usize, const NX: usize, const NY: usize, const NU: usize>(
    p: &Plant<NM, NX, NY, NU>,
    lim: f64,
    n: usize,
) -> Vec<[f64; NU]> {
    let cfg = DenseConfig::<T, NX, NY, NU>::try_new(
        cast(&p.ad),
        cast(&p.bd),
        cast(&p.ld),
        cast(&p.cd),
        cast(&p.dd),
        cast(&p.k),
    )
    .unwrap()
    .with_guard(Guard::new().with_limits([T::from_f64(-lim); NU], [T::from_f64(lim); NU]));
    let mut s = DenseState::new();
    (0..n)
        .map(|k| {
            let y = measurement::<NY>(k).map(T::from_f64);
            let mut u = [T::ZERO; NU];
            assert_eq!(cfg.step(&mut s, &y, &mut u).fault, None);
            u.map(T::to_f64)
        })
        .collect()
}

fn run_modal<T: Float, const NM: usize, const NX: usize, const NY: usize, const NU: usize>(
    p: &Plant<NM, NX, NY, NU>,
    lim: f64,
    n: usize,
) -> Vec<[f64; NU]> {
    let cfg = ModalBlockConfig::<T, NM, NY, NU>::try_new(
        cast(&p.blocks),
        halves_rows(&p.bd),
        halves_rows(&p.ld),
        halves_cols(&p.cd),
        cast(&p.dd),
        halves_cols(&p.k),
    )
    .unwrap()
    .with_guard(Guard::new().with_limits([T::from_f64(-lim); NU], [T::from_f64(lim); NU]));
    let mut s = ModalBlockState::new();
    (0..n)
        .map(|k| {
            let y = measurement::<NY>(k).map(T::from_f64);
            let mut u = [T::ZERO; NU];
            cfg.step(&mut s, &y, &mut u);
            u.map(T::to_f64)
        })
        .collect()
}

#[test]
fn dense_and_modal_kernels_match_the_f64_reference() {
    // (10 modes, 4, 4) with saturation in part of the run, and unlimited.
    let p = plant::<10, 20, 4, 4>(7, true);
    for lim in [0.05, f64::MAX] {
        let want = reference_predictor(&p, lim, 400);
        let dense = run_dense::<f64, 10, 20, 4, 4>(&p, lim, 400);
        let modal = run_modal::<f64, 10, 20, 4, 4>(&p, lim, 400);
        // Measured: 1.2e-15 of the peak force (dense and modal).
        assert!(rel_error(&dense, &want) < 1e-12, "{}", rel_error(&dense, &want));
        assert!(rel_error(&modal, &want) < 1e-12, "{}", rel_error(&modal, &want));
        // The structured Ad product only leaves out exact zeros.
        assert_eq!(dense, modal);
        // f32: measured 9.8e-7.
        let d32 = run_dense::<f32, 10, 20, 4, 4>(&p, lim, 400);
        let m32 = run_modal::<f32, 10, 20, 4, 4>(&p, lim, 400);
        assert!(rel_error(&d32, &want) < 1e-5, "{}", rel_error(&d32, &want));
        assert!(rel_error(&m32, &want) < 1e-5, "{}", rel_error(&m32, &want));
    }
    let p = plant::<1, 2, 1, 1>(3, false);
    let want = reference_predictor(&p, f64::MAX, 100);
    assert!(rel_error(&run_dense::<f64, 1, 2, 1, 1>(&p, f64::MAX, 100), &want) < 1e-12);
}

/// The current estimator from its equations: x_hat = x_bar + M (y - Cd
/// x_bar - Dd u), u = clamp(-K x_hat) (Dd = 0), x_bar <- Ad x_hat + Bd u.
fn reference_current<const NM: usize, const NX: usize, const NY: usize, const NU: usize>(
    p: &Plant<NM, NX, NY, NU>,
    m: &[[f64; NY]; NX],
    lim: f64,
    n: usize,
) -> Vec<[f64; NU]> {
    let mut x = [0.0; NX];
    (0..n)
        .map(|k| {
            let y = measurement::<NY>(k);
            let cx = mv(&p.cd, &x);
            let e: [f64; NY] = core::array::from_fn(|i| y[i] - cx[i]);
            let me = mv(m, &e);
            let xh: [f64; NX] = core::array::from_fn(|i| x[i] + me[i]);
            let u = mv(&p.k, &xh).map(|v| (-v).clamp(-lim, lim));
            let (ax, bu) = (mv(&p.ad, &xh), mv(&p.bd, &u));
            x = core::array::from_fn(|i| ax[i] + bu[i]);
            assert!(x.iter().all(|v| v.abs() < 100.0), "the test loop must be stable");
            u
        })
        .collect()
}

fn current_config<T: Float, const NM: usize, const NX: usize, const NY: usize, const NU: usize>(
    p: &Plant<NM, NX, NY, NU>,
    m: &[[f64; NY]; NX],
    lim: f64,
) -> CurrentConfig<T, NX, NY, NU> {
    // Dd = 0: G = K M, H = K (I - M Cd), Ld = Ad M.
    let g: [[f64; NY]; NU] =
        core::array::from_fn(|i| core::array::from_fn(|j| (0..NX).map(|l| p.k[i][l] * m[l][j]).sum()));
    let mc: [[f64; NX]; NX] = core::array::from_fn(|i| {
        core::array::from_fn(|j| (i == j) as u8 as f64 - (0..NY).map(|l| m[i][l] * p.cd[l][j]).sum::<f64>())
    });
    let h: [[f64; NX]; NU] =
        core::array::from_fn(|i| core::array::from_fn(|j| (0..NX).map(|l| p.k[i][l] * mc[l][j]).sum()));
    let ld: [[f64; NY]; NX] =
        core::array::from_fn(|i| core::array::from_fn(|j| (0..NX).map(|l| p.ad[i][l] * m[l][j]).sum()));
    CurrentConfig::try_new(
        cast(&p.ad),
        cast(&p.bd),
        cast(&ld),
        cast(&p.cd),
        cast(&p.dd),
        cast(&p.k),
        cast(&g),
        cast(&h),
    )
    .unwrap()
    .with_guard(Guard::new().with_limits([T::from_f64(-lim); NU], [T::from_f64(lim); NU]))
}

fn run_current<T: Float, const NX: usize, const NY: usize, const NU: usize>(
    cfg: &CurrentConfig<T, NX, NY, NU>,
    n: usize,
) -> Vec<[f64; NU]> {
    let mut s = CurrentState::new();
    (0..n)
        .map(|k| {
            let y = measurement::<NY>(k).map(T::from_f64);
            let mut u = [T::ZERO; NU];
            cfg.output(&mut s, &y, &mut u);
            cfg.update(&mut s);
            u.map(T::to_f64)
        })
        .collect()
}

#[test]
fn current_estimator_matches_the_f64_reference() {
    let p = plant::<10, 20, 4, 4>(11, false);
    let m = Rng(5).mat::<20, 4>(0.01);
    for lim in [0.05, f64::MAX] {
        let want = reference_current(&p, &m, lim, 400);
        let got = run_current(&current_config::<f64, 10, 20, 4, 4>(&p, &m, lim), 400);
        // Measured: 1.1e-15 of the peak force.
        assert!(rel_error(&got, &want) < 1e-12, "{}", rel_error(&got, &want));
        // f32: measured 6.0e-7.
        let got = run_current(&current_config::<f32, 10, 20, 4, 4>(&p, &m, lim), 400);
        assert!(rel_error(&got, &want) < 1e-5, "{}", rel_error(&got, &want));
    }
    // step = output + update; set_estimate keeps v consistent.
    let cfg = current_config::<f64, 10, 20, 4, 4>(&p, &m, f64::MAX);
    let (mut a, mut b) = (CurrentState::new(), CurrentState::new());
    let x0: [f64; 20] = core::array::from_fn(|i| 0.01 * i as f64);
    cfg.set_estimate(&mut a, x0);
    cfg.set_estimate(&mut b, x0);
    let (mut ua, mut ub) = ([0.0; 4], [0.0; 4]);
    let y = measurement::<4>(3);
    cfg.step(&mut a, &y, &mut ua);
    cfg.output(&mut b, &y, &mut ub);
    cfg.update(&mut b);
    assert_eq!((ua, a), (ub, b));
    let xh: [f64; 20] =
        core::array::from_fn(|i| x0[i] + mv(&m, &core::array::from_fn(|j| y[j] - mv(&p.cd, &x0)[j]))[i]);
    let want = mv(&p.k, &xh).map(|v| -v);
    assert!(
        ua.iter()
            .zip(&want)
            .all(|(a, b)| (a - b).abs() < 1e-12 * b.abs().max(1.0)),
        "{ua:?} {want:?}"
    );
}

#[test]
fn a_nan_measurement_never_enters_the_estimate_and_is_named() {
    let p = plant::<2, 4, 2, 2>(13, false);
    for policy in [FaultPolicy::HoldForce, FaultPolicy::ZeroForce, FaultPolicy::Predict] {
        let cfg = DenseConfig::<f64, 4, 2, 2>::new(p.ad, p.bd, p.ld, p.cd, p.dd, p.k)
            .with_guard(Guard::new().with_limits([-0.5; 2], [0.5; 2]).with_policy(policy));
        let mut s = DenseState::new();
        let mut u = [0.0; 2];
        for k in 0..50 {
            cfg.step(&mut s, &measurement(k), &mut u);
        }
        let (before, u_before) = (s, u);
        let status = cfg.step(&mut s, &[0.1, f64::NAN], &mut u);
        assert_eq!(
            status.fault,
            Some(SensorFault {
                sensor: 1,
                kind: FaultKind::NonFinite
            })
        );
        assert!(s.x.iter().all(|v| v.is_finite()));
        // The estimate is the model's prediction with the force written.
        let (ax, bu) = (mv(&p.ad, &before.x), mv(&p.bd, &u));
        assert!(s
            .x
            .iter()
            .zip(ax.iter().zip(&bu))
            .all(|(x, (a, b))| (x - (a + b)).abs() < 1e-15));
        let law = mv(&p.k, &before.x).map(|v| (-v).clamp(-0.5, 0.5));
        let want = match policy {
            FaultPolicy::HoldForce => u_before,
            FaultPolicy::ZeroForce => [0.0; 2],
            FaultPolicy::Predict => law,
        };
        assert!(
            u.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-15),
            "{policy:?}: {u:?} vs {want:?}"
        );
        assert_eq!(s.counters.fault_samples, 1);
        // The run goes on with good measurements.
        for k in 51..60 {
            assert_eq!(cfg.step(&mut s, &measurement(k), &mut u).fault, None);
        }
    }
}

#[test]
fn out_of_range_and_infinite_measurements_are_faults_in_every_form() {
    let p = plant::<2, 4, 2, 2>(17, false);
    let guard = Guard::new().with_sensor_range([-1.0, -2.0], [1.0, 2.0]);
    let dense = DenseConfig::<f64, 4, 2, 2>::new(p.ad, p.bd, p.ld, p.cd, p.dd, p.k).with_guard(guard);
    let modal = ModalBlockConfig::<f64, 2, 2, 2>::new(
        p.blocks,
        halves_rows(&p.bd),
        halves_rows(&p.ld),
        halves_cols(&p.cd),
        p.dd,
        halves_cols(&p.k),
    )
    .with_guard(guard);
    let m = Rng(2).mat::<4, 2>(0.1);
    let current = current_config::<f64, 2, 4, 2, 2>(&p, &m, f64::MAX).with_guard(guard);
    let cases = [
        ([0.5, 1.5], None),
        ([1.5, 0.0], Some((0, FaultKind::OutOfRange))),
        ([0.0, -2.5], Some((1, FaultKind::OutOfRange))),
        ([f64::INFINITY, 0.0], Some((0, FaultKind::NonFinite))),
        ([1.5, f64::NAN], Some((0, FaultKind::OutOfRange))),
    ];
    let (mut sd, mut sm, mut sc) = (DenseState::new(), ModalBlockState::new(), CurrentState::new());
    for (y, want) in cases {
        let want = want.map(|(sensor, kind)| SensorFault { sensor, kind });
        let mut u = [0.0; 2];
        assert_eq!(dense.step(&mut sd, &y, &mut u).fault, want, "{y:?}");
        assert_eq!(modal.step(&mut sm, &y, &mut u).fault, want, "{y:?}");
        assert_eq!(current.output(&mut sc, &y, &mut u).fault, want, "{y:?}");
        current.update(&mut sc);
        assert!(sd
            .x
            .iter()
            .chain(sm.x.as_flattened())
            .chain(sc.estimate())
            .all(|v| v.is_finite()));
    }
    assert_eq!(sd.counters.fault_samples, 4);
    assert_eq!(sc.counters.fault_samples, 4);
}

#[test]
fn saturated_samples_are_counted_and_reported() {
    let p = plant::<2, 4, 2, 2>(19, false);
    let cfg = DenseConfig::<f64, 4, 2, 2>::new(p.ad, p.bd, p.ld, p.cd, p.dd, p.k)
        .with_guard(Guard::new().with_limits([-0.01; 2], [0.01; 2]));
    let mut s = DenseState::new();
    let (mut reported, mut clamped) = (0, 0);
    for k in 0..200 {
        let free = mv(&p.k, &s.x).map(|v| -v);
        let mut u = [0.0; 2];
        reported += cfg.step(&mut s, &measurement(k), &mut u).saturated as u32;
        clamped += free.iter().any(|v| v.abs() > 0.01) as u32;
    }
    assert!(clamped > 10 && clamped < 200, "{clamped}");
    assert_eq!((reported, s.counters.saturated_samples), (clamped, clamped));
}

#[test]
fn one_configuration_drives_several_channels() {
    static CONFIG: DenseConfig<f64, 2, 1, 1> = DenseConfig::new(
        [[0.9, 0.1], [-0.1, 0.9]],
        [[0.0], [0.1]],
        [[0.2], [0.1]],
        [[1.0, 0.0]],
        [[0.0]],
        [[0.3, 0.4]],
    );
    let mut channels = [DenseState::new(); 3];
    let mut alone: Vec<ModalController<f64, 2, 1, 1>> = (0..3)
        .map(|_| {
            ModalController::new(
                [[0.9, 0.1], [-0.1, 0.9]],
                [[0.0], [0.1]],
                [[0.2], [0.1]],
                [[1.0, 0.0]],
                [[0.0]],
                [[0.3, 0.4]],
            )
        })
        .collect();
    for k in 0..100 {
        for (c, (s, a)) in channels.iter_mut().zip(alone.iter_mut()).enumerate() {
            let y = [(0.1 * (k + 7 * c) as f64).sin()];
            let (mut u1, mut u2) = ([0.0], [0.0]);
            CONFIG.step(s, &y, &mut u1);
            a.step(&y, &mut u2);
            assert_eq!(u1[0].to_bits(), u2[0].to_bits());
        }
    }
    assert!(channels[0].x != channels[1].x);
}

#[test]
fn constructors_refuse_non_finite_matrices() {
    let p = plant::<1, 2, 1, 1>(23, false);
    let mut bad = p.blocks;
    bad[0][2] = f64::NAN;
    let e = ModalBlockConfig::<f64, 1, 1, 1>::try_new(
        bad,
        halves_rows(&p.bd),
        halves_rows(&p.ld),
        halves_cols(&p.cd),
        p.dd,
        halves_cols(&p.k),
    )
    .unwrap_err();
    assert_eq!(e.matrix, "Ad");
    let e = CurrentConfig::<f64, 2, 1, 1>::try_new(p.ad, p.bd, p.ld, p.cd, p.dd, p.k, [[f64::INFINITY]], [[0.0; 2]])
        .unwrap_err();
    assert_eq!(e.matrix, "G");
    let e = DenseConfig::<f32, 2, 1, 1>::try_new(
        cast(&p.ad),
        cast(&p.bd),
        cast(&p.ld),
        cast(&p.cd),
        [[f32::NAN]],
        cast(&p.k),
    )
    .unwrap_err();
    assert_eq!(e.matrix, "Dd");
}

/// ns per call of `f`, best of 5 runs of `n` calls.
fn ns_per_call(n: u32, mut f: impl FnMut(u32)) -> f64 {
    (0..5)
        .map(|_| {
            let t = std::time::Instant::now();
            for k in 0..n {
                f(k);
            }
            t.elapsed().as_nanos() as f64 / n as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn latency<T: Float, const NM: usize, const NX: usize, const NY: usize, const NU: usize>(name: &str) {
    use std::hint::black_box;
    let p = plant::<NM, NX, NY, NU>(29, false);
    let lim = [T::from_f64(10.0); NU];
    let guard = Guard::new().with_limits(lim.map(|v| -v), lim);
    let dense = DenseConfig::<T, NX, NY, NU>::new(
        cast(&p.ad),
        cast(&p.bd),
        cast(&p.ld),
        cast(&p.cd),
        cast(&p.dd),
        cast(&p.k),
    )
    .with_guard(guard);
    let modal = ModalBlockConfig::<T, NM, NY, NU>::new(
        cast(&p.blocks),
        halves_rows(&p.bd),
        halves_rows(&p.ld),
        halves_cols(&p.cd),
        cast(&p.dd),
        halves_cols(&p.k),
    )
    .with_guard(guard);
    let m = Rng(5).mat::<NX, NY>(0.01);
    let current = current_config::<T, NM, NX, NY, NU>(&p, &m, 10.0);
    let y = |k: u32| -> [T; NY] {
        core::array::from_fn(|i| T::from_f64(1e-3 * ((k & 255) as f64 - 128.0) * (i + 1) as f64))
    };
    let mut u = [T::ZERO; NU];
    let n = 2_000_000 / NX as u32;
    let (mut sd, mut sm, mut sc) = (DenseState::new(), ModalBlockState::new(), CurrentState::new());
    let td = ns_per_call(n, |k| {
        black_box(&dense).step(&mut sd, black_box(&y(k)), &mut u);
        black_box(&u);
    });
    let tm = ns_per_call(n, |k| {
        black_box(&modal).step(&mut sm, black_box(&y(k)), &mut u);
        black_box(&u);
    });
    let to = ns_per_call(n, |k| {
        black_box(&current).output(&mut sc, black_box(&y(k)), &mut u);
        black_box(&u);
    });
    let ts = ns_per_call(n, |k| {
        black_box(&current).step(&mut sc, black_box(&y(k)), &mut u);
        black_box(&u);
    });
    println!(
        "{name}: dense step {td:.1} ns, modal step {tm:.1} ns, current output {to:.1} ns, current step {ts:.1} ns"
    );
}

/// A quick timing (run with `cargo test --release -p modal-runtime -- --ignored --nocapture`);
/// the criterion benches are in `benches/`.
#[test]
#[ignore]
fn step_latency() {
    latency::<f64, 10, 20, 4, 4>("f64 (10 modes, 4, 4)");
    latency::<f32, 10, 20, 4, 4>("f32 (10 modes, 4, 4)");
    latency::<f64, 50, 100, 10, 10>("f64 (50 modes, 10, 10)");
    latency::<f32, 50, 100, 10, 10>("f32 (50 modes, 10, 10)");
}
