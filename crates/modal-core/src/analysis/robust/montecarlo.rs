//! Monte-Carlo over sampled structures and the worst case over the
//! uncertainty box.
//!
//! Sample `i` of seed `s` is the structure [`sample_seed`]`(s, i)` draws:
//! each sample is computed alone from its own seed, so the result does not
//! depend on the number of threads or on how the index range is split
//! (over threads here, over processes by a caller: the chunks of
//! [`RobustProblem::samples`] concatenate to the same bits).

use super::loops::PlantParameters;
use super::roots::{supports, track, NominalRoots, RootWork};
use super::uncertainty::{sample_seed, Perturbation};
use super::{RobustError, RobustProblem};
use crate::error::ArgumentError;
use crate::linalg::eig::eigenvalues;
use faer::Mat;

/// One sampled structure and its loop.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Index in the run.
    pub index: u64,
    /// Its seed ([`sample_seed`]): [`RobustProblem::sample_perturbation`]
    /// rebuilds it.
    pub seed: u64,
    /// Largest real part of the delay-free closed loop (1/s).
    pub max_real_part: f64,
    /// The sampled actuator delay (s).
    pub delay_s: f64,
    /// Stable: delay-free stable and the delay below the delay margin; with
    /// a sampled loop, its spectral radius (with the delay) below 1.
    pub stable: bool,
    /// Spectral radius of the sampled loop with the sample's delay (NaN
    /// without a sampled loop).
    pub spectral_radius: f64,
    /// Reduction at each controlled resonance (dB; NaN when unstable or not
    /// computed), in the order of [`RobustProblem::controlled`].
    pub reductions_db: Vec<f64>,
}

/// 5th, 50th and 95th percentiles (linear interpolation, as numpy's default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Percentiles {
    /// 5 %.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95 %.
    pub p95: f64,
}

impl Percentiles {
    /// Of the finite values of `v` (NaN each when there is none).
    pub fn of(v: &[f64]) -> Self {
        let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        s.sort_by(f64::total_cmp);
        Self {
            p5: quantile(&s, 0.05),
            p50: quantile(&s, 0.5),
            p95: quantile(&s, 0.95),
        }
    }
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let pos = q * (n - 1) as f64;
            let k = pos.floor() as usize;
            let f = pos - k as f64;
            if k + 1 < n {
                sorted[k] + f * (sorted[k + 1] - sorted[k])
            } else {
                sorted[n - 1]
            }
        }
    }
}

/// The summary of a Monte-Carlo run.
#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarlo {
    /// The run's seed.
    pub seed: u64,
    /// Number of samples.
    pub n_samples: usize,
    /// Number of unstable samples.
    pub n_unstable: usize,
    /// n_unstable / n_samples.
    pub probability_unstable: f64,
    /// 95 % Wilson score interval of the probability.
    pub confidence_95: (f64, f64),
    /// Percentiles of the largest real part (1/s).
    pub max_real_part: Percentiles,
    /// Percentiles of each controlled mode's reduction over the stable
    /// samples (dB): (mode number, percentiles).
    pub reductions_db: Vec<(u32, Percentiles)>,
    /// The sample with the largest real part.
    pub worst: Option<Sample>,
}

/// The result of the worst-case search.
#[derive(Clone, Debug, PartialEq)]
pub struct WorstCase {
    /// The errors found (delay: the bound).
    pub perturbation: Perturbation,
    /// Largest real part of the delay-free loop there (1/s).
    pub max_real_part: f64,
    /// Delay margin there (s), when the delay-free loop is stable.
    pub delay_margin_s: Option<f64>,
    /// Stable at that point with the largest delay of the box (with a
    /// sampled loop: its spectral radius there below 1; the search itself
    /// maximises the analog loop's largest real part).
    pub stable: bool,
    /// Spectral radius of the sampled loop there with the largest delay
    /// (NaN without a sampled loop).
    pub spectral_radius: f64,
    /// Closed-loop evaluations used.
    pub evaluations: usize,
}

/// Workspace of one thread.
struct Work {
    perturbation: Perturbation,
    plant: PlantParameters,
    a: Mat<f64>,
    roots: RootWork,
}

impl RobustProblem {
    fn work(&self) -> Work {
        Work {
            perturbation: self.nominal_perturbation(),
            plant: self.nominal.clone(),
            a: Mat::zeros(0, 0),
            roots: RootWork::default(),
        }
    }

    /// Largest real part of the closed loop on the structure of `w.plant`:
    /// the certified fast path of `roots`, else the dense eigenvalues.
    fn alpha(&self, w: &mut Work) -> f64 {
        self.tracked(w).unwrap_or_else(|| self.alpha_dense(w))
    }

    /// The largest real part on `w.plant` by the certified fast path (its
    /// roots then in `w.roots`), or `None`.
    fn tracked(&self, w: &mut Work) -> Option<f64> {
        let fb = self.controller.feedback(&self.positions)?;
        if !supports(self.nominal.na, self.nominal.ns) {
            return None;
        }
        let trace = self.controller.closed_trace(&w.plant, &self.positions);
        track(&w.plant, &fb, &self.roots, trace, &mut w.roots)
    }

    /// A workspace holding the structure of the sample of seed `seed`.
    fn work_for(&self, seed: u64) -> Work {
        let mut w = self.work();
        self.uncertainty.sample_into(seed, &mut w.perturbation);
        self.nominal.perturb_into(&w.perturbation, &mut w.plant);
        w
    }

    /// Largest real part on the structure `p`, tracked from the roots in
    /// `start` (a nearby structure's: continuation), which become `p`'s;
    /// the dense eigenvalues when tracking does not certify.
    pub(crate) fn alpha_from(
        &self,
        p: &PlantParameters,
        start: &mut NominalRoots,
        w: &mut RootWork,
    ) -> Result<f64, RobustError> {
        if let Some(fb) = self.controller.feedback(&self.positions) {
            if supports(self.nominal.na, self.nominal.ns) {
                let trace = self.controller.closed_trace(p, &self.positions);
                if let Some(a) = track(p, &fb, start, trace, w) {
                    *start = NominalRoots::new(&w.roots(), p);
                    return Ok(a);
                }
            }
        }
        let eig = self.eigenvalues(p)?;
        *start = NominalRoots::new(&eig, p);
        Ok(eig.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max))
    }

    /// The nominal roots (start of every continuation).
    pub(crate) fn nominal_roots(&self) -> NominalRoots {
        self.roots.clone()
    }

    /// Every closed-loop eigenvalue of the sample of seed `seed` (1/s), by
    /// the same path the samples take (so its largest real part is the
    /// sample's, bit for bit).
    pub fn sample_eigenvalues(&self, seed: u64) -> Result<Vec<faer::c64>, RobustError> {
        let mut w = self.work_for(seed);
        match self.tracked(&mut w) {
            Some(_) => Ok(w.roots.roots()),
            None => self.eigenvalues(&w.plant),
        }
    }

    /// Whether the sample of seed `seed` is served by the structured root
    /// tracker (certified; module `roots`) rather than the dense
    /// eigenvalue solver: a diagnostic of the fast path.
    pub fn sample_is_tracked(&self, seed: u64) -> bool {
        let mut w = self.work_for(seed);
        self.tracked(&mut w).is_some()
    }

    /// Largest real part from the dense eigenvalues of the assembled loop.
    fn alpha_dense(&self, w: &mut Work) -> f64 {
        self.controller.closed_matrix(&w.plant, &self.positions, &mut w.a);
        match eigenvalues(w.a.as_ref()) {
            Some(e) => e.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max),
            None => f64::NAN,
        }
    }

    /// The sample of seed `seed` (index `index` in its run).
    pub fn sample(&self, index: u64, seed: u64) -> Sample {
        let mut w = self.work();
        self.sample_with(index, seed, &mut w)
    }

    fn sample_with(&self, index: u64, seed: u64, w: &mut Work) -> Sample {
        self.uncertainty.sample_into(seed, &mut w.perturbation);
        self.nominal.perturb_into(&w.perturbation, &mut w.plant);
        let alpha = self.alpha(w);
        let tau = w.perturbation.delay_s;
        let mut stable = alpha < 0.0;
        let mut spectral_radius = f64::NAN;
        if let Some(s) = &self.sampled {
            spectral_radius = s.spectral_radius(&w.plant, tau).unwrap_or(f64::NAN);
            stable = spectral_radius < 1.0;
        } else if stable && tau > 0.0 {
            stable = match self.delay_margin(&w.plant) {
                Ok(Some((dm, _))) => tau < dm,
                Ok(None) => true,
                Err(_) => false,
            };
        }
        let reductions_db = if stable && alpha < 0.0 && self.options.reductions {
            self.reductions(&w.plant, tau)
        } else {
            vec![f64::NAN; self.controlled.len()]
        };
        Sample {
            index,
            seed,
            max_real_part: alpha,
            delay_s: tau,
            stable,
            spectral_radius,
            reductions_db,
        }
    }

    /// Samples `start .. start + count` of the run with seed `seed`, on the
    /// configured number of threads.
    pub fn samples(&self, seed: u64, start: u64, count: usize) -> Vec<Sample> {
        let threads = match self.options.threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            t => t,
        }
        .clamp(1, count.max(1));
        let chunk = count.div_ceil(threads);
        let mut out: Vec<Option<Sample>> = vec![None; count];
        let cancel = crate::cancel::current();
        std::thread::scope(|scope| {
            for (t, slot) in out.chunks_mut(chunk.max(1)).enumerate() {
                scope.spawn(move || {
                    let mut w = self.work();
                    for (k, s) in slot.iter_mut().enumerate() {
                        if crate::cancel::with_current(cancel, crate::cancel::cancelled) {
                            break;
                        }
                        let index = start + (t * chunk + k) as u64;
                        *s = Some(self.sample_with(index, sample_seed(seed, index), &mut w));
                    }
                });
            }
        });
        out.into_iter().flatten().collect()
    }

    /// `n` samples of seed `seed` and their summary.
    pub fn monte_carlo(&self, n: usize, seed: u64) -> Result<(MonteCarlo, Vec<Sample>), RobustError> {
        if n == 0 {
            return Err(ArgumentError::out_of_range("n_samples", n, ">= 1").into());
        }
        let s = self.samples(seed, 0, n);
        Ok((self.summarize(seed, &s), s))
    }

    /// The summary of the samples `s` of a run with seed `seed`.
    pub fn summarize(&self, seed: u64, s: &[Sample]) -> MonteCarlo {
        let n = s.len();
        let n_unstable = s.iter().filter(|x| !x.stable).count();
        let p = if n > 0 { n_unstable as f64 / n as f64 } else { f64::NAN };
        let alphas: Vec<f64> = s.iter().map(|x| x.max_real_part).collect();
        let reductions_db = self
            .controlled
            .iter()
            .enumerate()
            .map(|(k, &m)| {
                let v: Vec<f64> = s.iter().filter(|x| x.stable).map(|x| x.reductions_db[k]).collect();
                (m, Percentiles::of(&v))
            })
            .collect();
        let worst = s
            .iter()
            .max_by(|a, b| {
                // Unstable by delay counts as worse than any stable sample.
                let key = |x: &Sample| (!x.stable, x.max_real_part);
                let (ka, kb) = (key(a), key(b));
                ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
            })
            .cloned();
        MonteCarlo {
            seed,
            n_samples: n,
            n_unstable,
            probability_unstable: p,
            confidence_95: wilson(n_unstable, n, 1.959963984540054),
            max_real_part: Percentiles::of(&alphas),
            reductions_db,
            worst,
        }
    }

    /// |H| (dB) from the configured disturbance to the configured sensor
    /// of the structure `p` at `freqs_hz` (Hz): open loop, or closed with
    /// the actuator delay `delay_s` (s).
    pub fn response_db(&self, p: &PlantParameters, delay_s: f64, freqs_hz: &[f64], closed: bool) -> Vec<f64> {
        let (i, j) = (self.options.sensor, self.options.disturbance);
        freqs_hz
            .iter()
            .map(|&f| {
                let w = 2.0 * core::f64::consts::PI * f;
                let h = if !closed {
                    p.open_entry(i, j, w)
                } else {
                    self.controller
                        .closed_entry(p, &self.positions, w, delay_s, i, j)
                        .unwrap_or_else(|| self.controller.response(p, &self.positions, w, delay_s).closed_yw()[(i, j)])
                };
                20.0 * h.norm().log10()
            })
            .collect()
    }

    /// Reduction (dB) at each controlled resonance of the structure `p`
    /// with delay `delay_s` (s): the open-loop peak of |H| from the
    /// configured disturbance to the configured sensor in a band around
    /// the mode's frequency, minus the closed-loop peak in the same band.
    pub fn reductions(&self, p: &PlantParameters, delay_s: f64) -> Vec<f64> {
        let (i, j) = (self.options.sensor, self.options.disturbance);
        let mut sorted: Vec<f64> = p.omega.clone();
        sorted.sort_by(f64::total_cmp);
        self.controlled
            .iter()
            .map(|mode| {
                let r = p.mode_numbers.iter().position(|x| x == mode).unwrap_or(0);
                let w0 = p.omega[r];
                let (mut lo, mut hi) = (w0 * (1.0 - self.options.peak_band), w0 * (1.0 + self.options.peak_band));
                for &o in &sorted {
                    if o < w0 {
                        lo = lo.max((o * w0).sqrt());
                    } else if o > w0 {
                        hi = hi.min((o * w0).sqrt());
                    }
                }
                let open = |w: f64| p.open_entry(i, j, w).norm();
                let closed = |w: f64| {
                    match self.controller.closed_entry(p, &self.positions, w, delay_s, i, j) {
                        Some(h) => h,
                        None => self.controller.response(p, &self.positions, w, delay_s).closed_yw()[(i, j)],
                    }
                    .norm()
                };
                let o = band_peak(&open, lo, hi);
                let c = band_peak(&closed, lo, hi);
                20.0 * (o / c).log10()
            })
            .collect()
    }

    /// Pattern search over the uncertainty box (every error within its
    /// bound; the delay at its bound) for the largest closed-loop real
    /// part, from `start`. Deterministic: coordinates in [`Perturbation`]
    /// order, steps halved from half the bound to 1e-3 of it.
    pub fn worst_case(&self, start: &Perturbation) -> WorstCase {
        let mut w = self.work();
        let bounds = start.bounds(&self.uncertainty);
        let mut x = start.to_vec();
        for (v, b) in x.iter_mut().zip(&bounds) {
            *v = v.clamp(-b, *b);
        }
        let mut evals = 0usize;
        let eval = |x: &[f64], w: &mut Work| {
            w.perturbation.set_from(x);
            self.nominal.perturb_into(&w.perturbation, &mut w.plant);
            self.alpha(w)
        };
        let mut best = eval(&x, &mut w);
        evals += 1;
        let active: Vec<usize> = (0..x.len()).filter(|&k| bounds[k] > 0.0).collect();
        let mut step = 0.5;
        let budget = self.options.worst_case_evaluations.max(1);
        'outer: while step >= 1e-3 {
            let mut improved = false;
            for &k in &active {
                for dir in [1.0, -1.0] {
                    if evals >= budget {
                        break 'outer;
                    }
                    let old = x[k];
                    let trial = (old + dir * step * bounds[k]).clamp(-bounds[k], bounds[k]);
                    if trial == old {
                        continue;
                    }
                    x[k] = trial;
                    let a = eval(&x, &mut w);
                    evals += 1;
                    if a > best {
                        best = a;
                        improved = true;
                        break;
                    }
                    x[k] = old;
                }
            }
            if !improved {
                step *= 0.5;
            }
        }
        let mut perturbation = start.clone();
        perturbation.set_from(&x);
        perturbation.delay_s = self.uncertainty.delay_s.bound;
        let plant = self.perturbed(&perturbation);
        let delay_margin_s = if best < 0.0 {
            self.delay_margin(&plant).ok().flatten().map(|(t, _)| t)
        } else {
            None
        };
        let mut stable = best < 0.0 && delay_margin_s.is_none_or(|dm| perturbation.delay_s < dm);
        let mut spectral_radius = f64::NAN;
        if let Some(s) = &self.sampled {
            spectral_radius = s.spectral_radius(&plant, perturbation.delay_s).unwrap_or(f64::NAN);
            stable = spectral_radius < 1.0;
        }
        WorstCase {
            perturbation,
            max_real_part: best,
            delay_margin_s,
            stable,
            spectral_radius,
            evaluations: evals,
        }
    }
}

/// Maximum of `f` on [lo, hi] (rad/s): 41 points, then a golden-section
/// refinement between the neighbours of the largest.
fn band_peak(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    const N: usize = 41;
    let w: Vec<f64> = (0..N).map(|k| lo + (hi - lo) * k as f64 / (N - 1) as f64).collect();
    let v: Vec<f64> = w.iter().map(|&x| f(x)).collect();
    let k = (0..N).max_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap_or(0);
    let (a, b) = (w[k.saturating_sub(1)], w[(k + 1).min(N - 1)]);
    // 40 steps shrink the bracket to 4e-9 of itself, ahead of the 1e-13 stop.
    super::margins::golden_max(f, a, b, w[k], v[k], 40).1
}

/// Wilson score interval of k successes in n trials at z standard errors.
pub(crate) fn wilson(k: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}
