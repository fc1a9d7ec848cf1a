//! The kernels on slices (run-time sizes): what every controller form of
//! this crate, the simulator (`modal_core::design::DynController`) and the
//! exported C run. Matrices are stored **by columns** (column j of an
//! (r, c) matrix at `[j * r .. (j + 1) * r]`), so that each product
//! vectorises across the rows it produces while every row keeps the
//! summation order of the [crate docs](crate#summation-order).

use super::fault::{check_sensors, FaultPolicy, GuardRef, Status};
use super::Float;

/// acc_i <- acc_i + sum_j cols(i, j) v_j, j = 0, 1, .. in order, one
/// rounding per product and per addition; `cols` holds `v.len()` columns
/// of `acc.len()` entries.
#[inline(always)]
pub fn add_columns<T: Float>(acc: &mut [T], cols: &[T], v: &[T]) {
    let n = acc.len();
    if n == 0 {
        return;
    }
    for (col, &vj) in cols.chunks_exact(n).zip(v) {
        for (a, &c) in acc.iter_mut().zip(col) {
            *a = *a + c * vj;
        }
    }
}

/// acc_i <- acc_i - sum_j cols(i, j) v_j, in the order of [`add_columns`].
#[inline(always)]
pub fn sub_columns<T: Float>(acc: &mut [T], cols: &[T], v: &[T]) {
    let n = acc.len();
    if n == 0 {
        return;
    }
    for (col, &vj) in cols.chunks_exact(n).zip(v) {
        for (a, &c) in acc.iter_mut().zip(col) {
            *a = *a - c * vj;
        }
    }
}

/// Clamps each u_i to [u_min_i, u_max_i] (first against u_max, then
/// against u_min); true if any was clamped.
#[inline(always)]
pub fn clamp<T: Float>(u: &mut [T], u_min: &[T], u_max: &[T]) -> bool {
    let mut saturated = false;
    for ((v, &lo), &hi) in u.iter_mut().zip(u_min).zip(u_max) {
        let mut a = *v;
        if a > hi {
            a = hi;
        }
        if a < lo {
            a = lo;
        }
        saturated |= a != *v;
        *v = a;
    }
    saturated
}

/// The state transition x_next = Ad x of an observer: dense or per mode.
pub trait Transition<T: Float> {
    /// x_next <- Ad x (summed from zero, in the transition's order).
    fn apply(&self, x: &[T], x_next: &mut [T]);
}

/// A dense Ad, by columns (n_x * n_x): x_next_i = 0 + sum_j Ad_ij x_j.
#[derive(Clone, Copy, Debug)]
pub struct DenseAd<'a, T>(pub &'a [T]);

impl<T: Float> Transition<T> for DenseAd<'_, T> {
    #[inline(always)]
    fn apply(&self, x: &[T], x_next: &mut [T]) {
        x_next.fill(T::ZERO);
        add_columns(x_next, self.0, x);
    }
}

/// A block-diagonal Ad in modal coordinates, state [eta (m); eta' (m)]:
/// the 2x2 block [[p11, p12], [p21, p22]] of mode r (the zero-order-hold
/// transition of the mode) stored as four rows of m entries,
/// `[p11 (m); p12 (m); p21 (m); p22 (m)]`, so that
/// eta_next_r = (0 + p11_r eta_r) + p12_r eta'_r and
/// eta'_next_r = (0 + p21_r eta_r) + p22_r eta'_r.
#[derive(Clone, Copy, Debug)]
pub struct ModalAd<'a, T>(pub &'a [T]);

impl<T: Float> Transition<T> for ModalAd<'_, T> {
    #[inline(always)]
    fn apply(&self, x: &[T], x_next: &mut [T]) {
        let m = x.len() / 2;
        let (p11, rest) = self.0.split_at(m);
        let (p12, rest) = rest.split_at(m);
        let (p21, p22) = rest.split_at(m);
        let (eta, deta) = x.split_at(m);
        let (n_eta, n_deta) = x_next.split_at_mut(m);
        for r in 0..m.min(p22.len()) {
            n_eta[r] = (T::ZERO + p11[r] * eta[r]) + p12[r] * deta[r];
            n_deta[r] = (T::ZERO + p21[r] * eta[r]) + p22[r] * deta[r];
        }
    }
}

/// The matrices of a predictor-form (or current-form) observer
/// controller as column slices: `ad` its [`Transition`], `bd` (n_x, n_u),
/// `ld` (n_x, n_y), `cd` (n_y, n_x), `dd` (n_y, n_u), `k` (n_u, n_x), and
/// its [`GuardRef`].
#[derive(Clone, Copy, Debug)]
pub struct ObserverRef<'a, T, A> {
    /// Ad.
    pub ad: A,
    /// Bd by columns.
    pub bd: &'a [T],
    /// Ld by columns.
    pub ld: &'a [T],
    /// Cd by columns.
    pub cd: &'a [T],
    /// Dd by columns.
    pub dd: &'a [T],
    /// K by columns.
    pub k: &'a [T],
    /// Limits, sensor ranges, policy.
    pub guard: GuardRef<'a, T>,
}

/// The force of a sample: u = clamp(0 - sum_j K_.j x_j) normally; on a
/// fault the policy's force. Returns whether a force was clamped.
#[inline(always)]
fn force<T: Float, A>(m: &ObserverRef<'_, T, A>, fault: bool, x: &[T], u_last: &[T], u: &mut [T]) -> bool {
    match (fault, m.guard.policy) {
        (true, FaultPolicy::HoldForce) => {
            u.copy_from_slice(u_last);
            false
        }
        (true, FaultPolicy::ZeroForce) => {
            u.fill(T::ZERO);
            false
        }
        _ => {
            u.fill(T::ZERO);
            sub_columns(u, m.k, x);
            clamp(u, m.guard.u_min, m.guard.u_max)
        }
    }
}

/// The observer update with the force `u` that was written:
/// e = (y - sum_j Cd_.j x_j) - sum_j Dd_.j u_j (zero on a fault), then
/// x <- ((Ad x) + sum_j Bd_.j u_j) + sum_j Ld_.j e_j. `innov` (n_y) and
/// `x_next` (n_x) are scratch.
#[inline(always)]
pub fn observe<T: Float, A: Transition<T>>(
    m: &ObserverRef<'_, T, A>,
    fault: bool,
    x: &mut [T],
    y: &[T],
    u: &[T],
    innov: &mut [T],
    x_next: &mut [T],
) {
    if fault {
        innov.fill(T::ZERO);
    } else {
        innov.copy_from_slice(y);
        sub_columns(innov, m.cd, x);
        sub_columns(innov, m.dd, u);
    }
    m.ad.apply(x, x_next);
    add_columns(x_next, m.bd, u);
    add_columns(x_next, m.ld, innov);
    x.copy_from_slice(x_next);
}

/// The mutable part of a controller as slices: the estimate `x` (n_x),
/// the last written force `u_last` (n_u), scratch `innov` (n_y) and
/// `x_next` (n_x), and the event counters.
#[derive(Debug)]
pub struct StateMut<'a, T> {
    /// Estimate (the prediction x_bar the next sample starts from).
    pub x: &'a mut [T],
    /// The force written last.
    pub u_last: &'a mut [T],
    /// Scratch, n_y.
    pub innov: &'a mut [T],
    /// Scratch, n_x.
    pub x_next: &'a mut [T],
    /// Event counters.
    pub counters: &'a mut super::Counters,
}

/// One sample of the predictor-form controller: checks `y`, writes `u`
/// ([`force`](self) of the estimate, or the policy's on a fault), updates
/// the estimate with [`observe`], counts the events.
#[inline(always)]
pub fn predictor_step<T: Float, A: Transition<T>>(
    m: &ObserverRef<'_, T, A>,
    s: StateMut<'_, T>,
    y: &[T],
    u: &mut [T],
) -> Status {
    let fault = check_sensors(y, m.guard.y_min, m.guard.y_max);
    let saturated = force(m, fault.is_some(), s.x, s.u_last, u);
    observe(m, fault.is_some(), s.x, y, u, s.innov, s.x_next);
    s.u_last.copy_from_slice(u);
    let status = Status { fault, saturated };
    s.counters.record(status);
    status
}

/// The extra matrices of the current-estimator form, by columns: `g`
/// (n_u, n_y) and `h` (n_u, n_x), with u = clamp(v - G y) and v = -H x_bar
/// precomputed by [`current_update`].
#[derive(Clone, Copy, Debug)]
pub struct CurrentRef<'a, T, A> {
    /// The observer (its `ld` is Ad M, M the current-estimator gain).
    pub observer: ObserverRef<'a, T, A>,
    /// G = (I - K M Dd)^-1 K M by columns.
    pub g: &'a [T],
    /// H = (I - K M Dd)^-1 K (I - M Cd) by columns.
    pub h: &'a [T],
}

/// The state of the current form as slices: the estimate x_bar (n_x), the
/// last written force (n_u), `v` (n_u, the precomputed part of the force),
/// `y` (n_y, the measurements of the sample), whether they had a fault,
/// and the counters. No scratch: the latency path needs none.
#[derive(Debug)]
pub struct CurrentMut<'a, T> {
    /// The prediction x_bar.
    pub x: &'a mut [T],
    /// The force written last.
    pub u_last: &'a mut [T],
    /// v = 0 - sum_j H_.j x_bar_j.
    pub v: &'a mut [T],
    /// The sample's measurements.
    pub y: &'a mut [T],
    /// The sample's measurements were refused.
    pub fault: &'a mut bool,
    /// Event counters.
    pub counters: &'a mut super::Counters,
}

/// The latency path of the current form: checks `y`, then
/// u = clamp(v - sum_j G_.j y_j) (or, on a fault, the policy's force, with
/// [`FaultPolicy::Predict`] the control law on x_bar). Call
/// [`current_update`] after the force is written.
#[inline(always)]
pub fn current_output<T: Float, A>(m: &CurrentRef<'_, T, A>, s: CurrentMut<'_, T>, y: &[T], u: &mut [T]) -> Status {
    let fault = check_sensors(y, m.observer.guard.y_min, m.observer.guard.y_max);
    let saturated = if fault.is_none() {
        u.copy_from_slice(s.v);
        sub_columns(u, m.g, y);
        s.y.copy_from_slice(y);
        clamp(u, m.observer.guard.u_min, m.observer.guard.u_max)
    } else {
        force(&m.observer, true, s.x, s.u_last, u)
    };
    s.u_last.copy_from_slice(u);
    *s.fault = fault.is_some();
    let status = Status { fault, saturated };
    s.counters.record(status);
    status
}

/// The rest of a current-form sample, off the latency path: the observer
/// update with the force written ([`observe`], Ld = Ad M), then
/// v <- 0 - sum_j H_.j x_bar_j for the next `output`. `innov` (n_y) and
/// `x_next` (n_x) are scratch.
#[inline(always)]
pub fn current_update<T: Float, A: Transition<T>>(
    m: &CurrentRef<'_, T, A>,
    s: CurrentMut<'_, T>,
    innov: &mut [T],
    x_next: &mut [T],
) {
    observe(&m.observer, *s.fault, s.x, s.y, s.u_last, innov, x_next);
    precompute(m.h, s.x, s.v);
}

/// v <- 0 - sum_j H_.j x_j: the part of the current-form force known
/// before the measurements (after an update, a reset or a new estimate).
#[inline(always)]
pub fn precompute<T: Float>(h: &[T], x: &[T], v: &mut [T]) {
    v.fill(T::ZERO);
    sub_columns(v, h, x);
}
