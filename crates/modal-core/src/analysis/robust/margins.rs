//! Stability margins of a loop (module docs of [`super`]: which test to
//! trust). Conventions: positive feedback at the actuator inputs,
//! u = L(s) u_applied; python-control's and MATLAB's negative-feedback loop
//! transfer is -L, and the input sensitivity S = (I - L)^-1.

use super::loops::PlantParameters;
use super::roots::RootWork;
use super::{RobustError, RobustProblem};
use core::f64::consts::PI;
use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{c64, Mat};

/// The destabilising frequency scalings on either side of the nominal
/// model: the loop is stable for every scaling in (low, high) (within the
/// search range); `None` where no scaling in the range destabilises it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShiftMargin {
    /// Largest destabilising factor below 1 (omega -> low omega).
    pub low: Option<f64>,
    /// Smallest destabilising factor above 1.
    pub high: Option<f64>,
}

impl ShiftMargin {
    /// The smaller relative distance of the two boundaries from 1 (inf
    /// when neither exists).
    pub fn relative(&self) -> f64 {
        let lo = self.low.map_or(f64::INFINITY, |l| 1.0 - l);
        let hi = self.high.map_or(f64::INFINITY, |h| h - 1.0);
        lo.min(hi)
    }
}

/// Gain margins of one actuator loop (the others closed): the loop stays
/// stable for a gain factor in (low, high) on that actuator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GainMargin {
    /// Actuator index.
    pub actuator: usize,
    /// Largest destabilising factor below 1; `None` if even 0 (the actuator
    /// off) leaves the loop stable.
    pub low: Option<f64>,
    /// Frequency of the `low` crossing (Hz).
    pub low_hz: Option<f64>,
    /// Smallest destabilising factor above 1; `None` if none.
    pub high: Option<f64>,
    /// Frequency of the `high` crossing (Hz).
    pub high_hz: Option<f64>,
}

/// A balanced disk margin (skew 0, as MATLAB's `diskmargin`): the loop
/// stays stable for simultaneous gain and phase changes f in the disk
/// |(f - 1) / (f + 1)| < alpha / 2 of every channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiskMargin {
    /// alpha = 1 / max_w mu(S - I/2) (mu by D-scaling: exact for one or two
    /// channels, an upper bound for more, so alpha is then a lower bound).
    pub alpha: f64,
    /// Gain range (factor) that the disk guarantees: (2 - alpha) / (2 +
    /// alpha) .. (2 + alpha) / (2 - alpha) (inf for alpha >= 2).
    pub gain: (f64, f64),
    /// Phase change the disk guarantees (deg): 2 atan(alpha / 2).
    pub phase_deg: f64,
    /// Frequency of the worst case (Hz).
    pub frequency_hz: f64,
}

impl DiskMargin {
    fn from_peak(mu: f64, w: f64) -> Self {
        let alpha = if mu > 0.0 { 1.0 / mu } else { f64::INFINITY };
        let gain = if alpha >= 2.0 {
            (0.0, f64::INFINITY)
        } else {
            ((2.0 - alpha) / (2.0 + alpha), (2.0 + alpha) / (2.0 - alpha))
        };
        Self {
            alpha,
            gain,
            phase_deg: 2.0 * (alpha / 2.0).atan().to_degrees(),
            frequency_hz: w / (2.0 * PI),
        }
    }
}

/// Every margin of a loop on one structure.
#[derive(Clone, Debug, PartialEq)]
pub struct Margins {
    /// Largest real part of the closed-loop eigenvalues (1/s).
    pub max_real_part: f64,
    /// Whether the loop is stable (largest real part < 0); the other figures
    /// are `None` / empty when it is not.
    pub stable: bool,
    /// Uniform frequency scaling of every mode.
    pub frequency_shift: ShiftMargin,
    /// Scaling of one mode at a time: (mode number, margin).
    pub per_mode_shift: Vec<(u32, ShiftMargin)>,
    /// Smallest destabilising actuator delay (s); `None` if none.
    pub delay_s: Option<f64>,
    /// Frequency of the delay crossing (Hz).
    pub delay_frequency_hz: Option<f64>,
    /// Gain margins per actuator loop.
    pub gain: Vec<GainMargin>,
    /// Multiloop disk margin at the actuator inputs.
    pub disk: Option<DiskMargin>,
    /// Disk margin of each actuator loop with the others closed.
    pub disk_per_actuator: Vec<DiskMargin>,
    /// The sampled loop's verdict and delay margin, when the problem has
    /// one ([`RobustProblem::with_sampled`]).
    pub sampled: Option<SampledMargins>,
}

/// Stability and delay margin of the sampled loop (the runtime controller at
/// Ts on the exactly discretised structure, exact delay).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledMargins {
    /// Sample time Ts (s).
    pub sample_time_s: f64,
    /// Spectral radius of the undelayed sampled loop.
    pub spectral_radius: f64,
    /// Spectral radius < 1.
    pub stable: bool,
    /// Smallest destabilising actuator delay (s), searched up to
    /// 200 samples; `None` if none there.
    pub delay_s: Option<f64>,
    /// Uniform frequency-shift margin of the undelayed sampled loop (in the
    /// problem's `shift_range`).
    pub frequency_shift: ShiftMargin,
}

/// Samples of delay the sampled delay margin searches.
pub(crate) const SAMPLED_DELAY_SEARCH: f64 = 200.0;

/// Largest log(scale) step of the shift search and its smallest.
const SHIFT_STEP_MAX: f64 = 2e-3;
const SHIFT_STEP_MIN: f64 = 1e-6;

impl RobustProblem {
    /// Largest real part of the closed loop on the structure `p` (1/s).
    pub fn max_real_part(&self, p: &PlantParameters) -> Result<f64, RobustError> {
        Ok(self
            .eigenvalues(p)?
            .iter()
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max))
    }

    /// Every margin of the loop on the nominal structure.
    pub fn margins(&self) -> Result<Margins, RobustError> {
        let eig = self.eigenvalues(&self.nominal)?;
        let max_real_part = eig.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        let stable = max_real_part < 0.0;
        let mut out = Margins {
            max_real_part,
            stable,
            frequency_shift: ShiftMargin { low: None, high: None },
            per_mode_shift: Vec::new(),
            delay_s: None,
            delay_frequency_hz: None,
            gain: Vec::new(),
            disk: None,
            disk_per_actuator: Vec::new(),
            sampled: None,
        };
        if let Some(s) = &self.sampled {
            let rho = s.spectral_radius(&self.nominal, 0.0)?;
            out.sampled = Some(SampledMargins {
                sample_time_s: s.ts,
                spectral_radius: rho,
                stable: rho < 1.0,
                delay_s: if rho < 1.0 {
                    s.delay_margin(&self.nominal, SAMPLED_DELAY_SEARCH * s.ts)?
                } else {
                    None
                },
                frequency_shift: if rho < 1.0 {
                    s.shift_margin(&self.nominal, self.options.shift_range)?
                } else {
                    ShiftMargin { low: None, high: None }
                },
            });
        }
        if !stable {
            return Ok(out);
        }
        out.frequency_shift = self.shift_margin(None)?;
        for r in 0..self.nominal.n_modes() {
            out.per_mode_shift
                .push((self.nominal.mode_numbers[r], self.shift_margin(Some(r))?));
        }
        let grid = self.grid(&self.nominal, &eig);
        if let Some((tau, w)) = self.delay_margin_on(&self.nominal, &grid) {
            out.delay_s = Some(tau);
            out.delay_frequency_hz = Some(w / (2.0 * PI));
        }
        out.gain = (0..self.nominal.na).map(|j| self.gain_margin(j, &grid)).collect();
        let (disk, per) = self.disk_margins(&grid);
        out.disk = Some(disk);
        out.disk_per_actuator = per;
        Ok(out)
    }

    /// The frequency-shift margin: every mode scaled (`mode` None) or mode
    /// at state position `mode` alone.
    pub fn shift_margin(&self, mode: Option<usize>) -> Result<ShiftMargin, RobustError> {
        let mut work = self.nominal.clone();
        let mut start = self.nominal_roots();
        let mut roots = RootWork::default();
        let mut alpha = |scale: f64| -> Result<f64, RobustError> {
            for r in 0..self.nominal.n_modes() {
                let s = if mode.is_none_or(|q| q == r) { scale } else { 1.0 };
                work.omega[r] = self.nominal.omega[r] * s;
            }
            self.alpha_from(&work, &mut start, &mut roots)
        };
        let a0 = alpha(1.0)?;
        if a0 >= 0.0 {
            return Ok(ShiftMargin {
                low: Some(1.0),
                high: Some(1.0),
            });
        }
        let (lo, hi) = self.options.shift_range;
        let side =
            |end: f64, alpha: &mut dyn FnMut(f64) -> Result<f64, RobustError>| -> Result<Option<f64>, RobustError> {
                let dir = if end < 1.0 { -1.0 } else { 1.0 };
                let last = end.ln().abs();
                let (mut x0, mut a_prev) = (0.0f64, a0);
                let mut step = 1e-4f64;
                let mut slope: Option<f64> = None;
                loop {
                    if let Some(sl) = slope {
                        // Toward instability at rate sl: step to halve the distance.
                        step = if sl > 0.0 {
                            0.5 * a_prev.abs() / sl
                        } else {
                            SHIFT_STEP_MAX
                        };
                        step = step.clamp(SHIFT_STEP_MIN, SHIFT_STEP_MAX);
                    }
                    let x1 = (x0 + step).min(last);
                    let a1 = alpha((dir * x1).exp())?;
                    if a1 >= 0.0 {
                        // Bisect [x0 stable, x1 unstable].
                        let (mut s, mut u) = (x0, x1);
                        while u - s > 1e-13 {
                            let mid = 0.5 * (s + u);
                            if alpha((dir * mid).exp())? >= 0.0 {
                                u = mid;
                            } else {
                                s = mid;
                            }
                        }
                        return Ok(Some((dir * u).exp()));
                    }
                    if x1 >= last {
                        return Ok(None);
                    }
                    slope = Some((a1 - a_prev) / (x1 - x0));
                    x0 = x1;
                    a_prev = a1;
                }
            };
        let low = side(lo, &mut alpha)?;
        let high = side(hi, &mut alpha)?;
        Ok(ShiftMargin { low, high })
    }

    /// Largest closed-loop real part (1/s) with every natural frequency
    /// scaled by each of `scales`.
    pub fn shift_curve(&self, scales: &[f64]) -> Result<Vec<f64>, RobustError> {
        let mut work = self.nominal.clone();
        scales
            .iter()
            .map(|&s| {
                for (w, &w0) in work.omega.iter_mut().zip(&self.nominal.omega) {
                    *w = w0 * s;
                }
                self.max_real_part(&work)
            })
            .collect()
    }

    /// Frequencies (rad/s) that resolve every pole of the structure `p`, of
    /// the controller and of the closed loop `cl`.
    pub(crate) fn grid(&self, p: &PlantParameters, cl: &[c64]) -> Vec<f64> {
        let mut poles: Vec<c64> = p.poles();
        poles.extend_from_slice(self.controller.poles());
        poles.extend_from_slice(cl);
        let mags: Vec<f64> = poles
            .iter()
            .map(|z| z.norm())
            .filter(|&r| r > 0.0 && r.is_finite())
            .collect();
        let (lo, hi) = mags
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
        let (lo, hi) = if lo.is_finite() {
            (0.05 * lo, 20.0 * hi)
        } else {
            (1e-2, 1e4)
        };
        let decades = (hi / lo).log10();
        let n = (60.0 * decades).ceil() as usize + 1;
        let mut w: Vec<f64> = (0..n).map(|k| lo * (hi / lo).powf(k as f64 / (n - 1) as f64)).collect();
        const OFFSETS: [f64; 14] = [
            0.0, 0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0, 8.0, 13.0, 21.0, 34.0,
        ];
        for z in &poles {
            let c = z.im.abs();
            if c == 0.0 || !c.is_finite() {
                continue;
            }
            let h = z.re.abs().max(1e-6 * z.norm());
            for t in OFFSETS {
                for s in [-1.0, 1.0] {
                    let x = c + s * t * h;
                    if x > 0.0 {
                        w.push(x);
                    }
                }
            }
        }
        w.sort_by(f64::total_cmp);
        w.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
        w
    }

    fn loop_gain(&self, p: &PlantParameters, w: f64) -> Mat<c64> {
        self.controller.response(p, &self.positions, w, 0.0).loop_gain
    }

    /// Delay margin of the loop on `p`: the smallest actuator delay (s) that
    /// destabilises it, with its crossing frequency (rad/s).
    pub fn delay_margin(&self, p: &PlantParameters) -> Result<Option<(f64, f64)>, RobustError> {
        let eig = self.eigenvalues(p)?;
        if eig.iter().any(|z| z.re >= 0.0) {
            return Ok(Some((0.0, 0.0)));
        }
        let grid = self.grid(p, &eig);
        Ok(self.delay_margin_on(p, &grid))
    }

    fn delay_margin_on(&self, p: &PlantParameters, grid: &[f64]) -> Option<(f64, f64)> {
        let above = |w: f64| {
            small_eigenvalues(&self.loop_gain(p, w))
                .iter()
                .filter(|z| z.norm() > 1.0)
                .count()
        };
        let mut best: Option<(f64, f64)> = None;
        let mut prev = (grid[0], above(grid[0]));
        for &w in &grid[1..] {
            let cur = (w, above(w));
            if cur.1 != prev.1 {
                let (mut a, mut b) = (prev.0, cur.0);
                let ca = prev.1;
                while b - a > 1e-13 * b {
                    let mid = 0.5 * (a + b);
                    if above(mid) == ca {
                        a = mid;
                    } else {
                        b = mid;
                    }
                }
                let wc = 0.5 * (a + b);
                let lam = small_eigenvalues(&self.loop_gain(p, wc));
                if let Some(z) = lam
                    .iter()
                    .min_by(|x, y| (x.norm() - 1.0).abs().total_cmp(&(y.norm() - 1.0).abs()))
                {
                    // lambda = e^{j w tau}: tau = arg(lambda) / w, arg in [0, 2 pi).
                    let tau = z.arg().rem_euclid(2.0 * PI) / wc;
                    if best.is_none_or(|(t, _)| tau < t) {
                        best = Some((tau, wc));
                    }
                }
            }
            prev = cur;
        }
        best
    }

    /// Loop j with the others closed, positive feedback:
    /// L_j = e_j^T (I - L P)^-1 L e_j, P = I - e_j e_j^T.
    fn siso_loop(&self, j: usize, w: f64) -> c64 {
        siso(&self.loop_gain(&self.nominal, w), j)
    }

    fn gain_margin(&self, j: usize, grid: &[f64]) -> GainMargin {
        let mut out = GainMargin {
            actuator: j,
            low: None,
            low_hz: None,
            high: None,
            high_hz: None,
        };
        let mut consider = |g: f64, w: f64| {
            if !(g.is_finite() && g > 0.0) {
                return;
            }
            if g > 1.0 && out.high.is_none_or(|h| g < h) {
                out.high = Some(g);
                out.high_hz = Some(w / (2.0 * PI));
            } else if g < 1.0 && out.low.is_none_or(|l| g > l) {
                out.low = Some(g);
                out.low_hz = Some(w / (2.0 * PI));
            }
        };
        // w = 0: a real closed-loop pole through s = 0 at g = 1 / L_j(0).
        let l0 = self.siso_loop(j, 0.0);
        if l0.re > 0.0 {
            consider(1.0 / l0.re, 0.0);
        }
        let im = |w: f64| self.siso_loop(j, w).im;
        let mut prev = (grid[0], im(grid[0]));
        for &w in &grid[1..] {
            let cur = (w, im(w));
            if (prev.1 < 0.0) != (cur.1 < 0.0) {
                let (mut a, mut b) = (prev.0, cur.0);
                let sa = prev.1 < 0.0;
                while b - a > 1e-13 * b {
                    let mid = 0.5 * (a + b);
                    if (im(mid) < 0.0) == sa {
                        a = mid;
                    } else {
                        b = mid;
                    }
                }
                let wc = 0.5 * (a + b);
                let l = self.siso_loop(j, wc);
                if l.re > 0.0 {
                    consider(1.0 / l.re, wc);
                }
            }
            prev = cur;
        }
        out
    }

    fn disk_margins(&self, grid: &[f64]) -> (DiskMargin, Vec<DiskMargin>) {
        let na = self.nominal.na;
        let sens = |w: f64| sensitivity(&self.loop_gain(&self.nominal, w));
        let multi = |w: f64| mu_upper(&shifted(&sens(w)));
        let per = |j: usize, w: f64| {
            let l = self.siso_loop(j, w);
            ((c64::new(1.0, 0.0) - l).inv() - c64::new(0.5, 0.0)).norm()
        };
        let peak = |f: &dyn Fn(f64) -> f64| -> (f64, f64) {
            let vals: Vec<f64> = grid.iter().map(|&w| f(w)).collect();
            let k = (0..grid.len())
                .max_by(|&a, &b| vals[a].total_cmp(&vals[b]))
                .unwrap_or(0);
            let a = if k > 0 { grid[k - 1] } else { grid[0] };
            let b = if k + 1 < grid.len() { grid[k + 1] } else { grid[k] };
            let (w, v) = golden_max(f, a, b, grid[k], vals[k], 200);
            (v, w)
        };
        let (mu, w) = peak(&multi);
        let all = DiskMargin::from_peak(mu, w);
        if na == 1 {
            // One actuator: its loop is the multiloop one.
            return (all, vec![all]);
        }
        let per_act = (0..na)
            .map(|j| {
                let (v, w) = peak(&|w| per(j, w));
                DiskMargin::from_peak(v, w)
            })
            .collect();
        (all, per_act)
    }
}

/// Loop j of the positive-feedback loop matrix `l` with the others closed.
pub(crate) fn siso(l: &Mat<c64>, j: usize) -> c64 {
    let na = l.nrows();
    if na == 1 {
        return l[(0, 0)];
    }
    // (I - L P) x = L e_j; L_j = x_j.
    let mut m = Mat::<c64>::from_fn(na, na, |r, c| if c == j { c64::new(0.0, 0.0) } else { -l[(r, c)] });
    for i in 0..na {
        m[(i, i)] += c64::new(1.0, 0.0);
    }
    let rhs = Mat::<c64>::from_fn(na, 1, |r, _| l[(r, j)]);
    let x = m.partial_piv_lu().solve(&rhs);
    x[(j, 0)]
}

/// S = (I - L)^-1.
fn sensitivity(l: &Mat<c64>) -> Mat<c64> {
    let na = l.nrows();
    let mut m = Mat::<c64>::from_fn(na, na, |r, c| -l[(r, c)]);
    for i in 0..na {
        m[(i, i)] += c64::new(1.0, 0.0);
    }
    m.partial_piv_lu().inverse()
}

/// S - I/2.
fn shifted(s: &Mat<c64>) -> Mat<c64> {
    let mut m = s.clone();
    for i in 0..m.nrows() {
        m[(i, i)] -= c64::new(0.5, 0.0);
    }
    m
}

/// Largest singular value.
fn sigma_max(m: &Mat<c64>) -> f64 {
    if m.nrows() == 1 {
        return m[(0, 0)].norm();
    }
    m.singular_values()
        .map(|s| s.into_iter().fold(0.0, f64::max))
        .unwrap_or(f64::NAN)
}

/// Upper bound of mu for diagonal complex scalar uncertainty:
/// min over positive diagonal D of sigma_max(D M D^-1), minimised over
/// log d (convex; Sezginer and Overton 1990) by golden-section coordinate
/// descent, d_0 = 1.
pub(crate) fn mu_upper(m: &Mat<c64>) -> f64 {
    let n = m.nrows();
    if n == 1 {
        return m[(0, 0)].norm();
    }
    let mut logd = vec![0.0f64; n];
    let eval = |ld: &[f64]| {
        let s = Mat::<c64>::from_fn(n, n, |i, j| m[(i, j)] * (ld[i] - ld[j]).exp());
        sigma_max(&s)
    };
    let mut best = eval(&logd);
    for _sweep in 0..50 {
        let before = best;
        for i in 1..n {
            let f = |x: f64| {
                let mut ld = logd.clone();
                ld[i] = x;
                -eval(&ld)
            };
            let (x, v) = golden_max(&f, logd[i] - 30.0, logd[i] + 30.0, logd[i], -best, 200);
            if -v < best {
                logd[i] = x;
                best = -v;
            }
        }
        if before - best <= 1e-12 * before {
            break;
        }
    }
    best
}

/// Golden-section search for the maximum of `f` on [a, b] (with a known
/// value `fx` at `x` inside), at most `max_iter` steps, stopping when the
/// bracket is 1e-13 of its end points; returns (argmax, max), never below
/// (x, fx).
pub(super) fn golden_max(f: &dyn Fn(f64) -> f64, a: f64, b: f64, x: f64, fx: f64, max_iter: usize) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (a, b);
    let mut best = (x, fx);
    if b <= a {
        return best;
    }
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..max_iter {
        if (b - a) <= 1e-13 * (a.abs() + b.abs()).max(1e-300) {
            break;
        }
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    for (p, v) in [(c, fc), (d, fd)] {
        if v > best.1 {
            best = (p, v);
        }
    }
    best
}

/// Eigenvalues of a small complex matrix (closed form up to 2 x 2).
pub(crate) fn small_eigenvalues(m: &Mat<c64>) -> Vec<c64> {
    match m.nrows() {
        0 => vec![],
        1 => vec![m[(0, 0)]],
        2 => {
            let (a, b, c, d) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
            let half_tr = (a + d) * 0.5;
            let disc = ((a - d) * 0.5 * ((a - d) * 0.5) + b * c).sqrt();
            vec![half_tr + disc, half_tr - disc]
        }
        _ => m.eigenvalues().unwrap_or_default(),
    }
}
