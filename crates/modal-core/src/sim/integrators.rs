//! Fixed-step explicit Runge-Kutta methods: the Simulink fixed-step solvers
//! ode1-ode8 as Butcher tableaux, run by one generic stepper with an
//! explicit workspace (no allocation per step).

use super::SimError;
use crate::error::name_enum;
use faer::c64;

/// A Butcher tableau of an explicit Runge-Kutta method with `s` stages.
#[derive(Debug)]
pub struct Tableau {
    /// Short name (Simulink's).
    pub name: &'static str,
    /// Order of accuracy p (global error O(dt^p)).
    pub order: u32,
    /// Stage nodes c_i (fractions of the step), length s.
    pub c: &'static [f64],
    /// Strictly lower-triangular coefficients: row i holds a_i0 .. a_i(i-1).
    pub a: &'static [&'static [f64]],
    /// Weights b_i of the solution, length s.
    pub b: &'static [f64],
}

impl Tableau {
    /// Number of stages s (derivative evaluations per step).
    pub fn stages(&self) -> usize {
        self.b.len()
    }
}

/// The fixed-step explicit solvers of Simulink.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// ode1: forward Euler, order 1.
    Euler,
    /// ode2: Heun (explicit trapezoid), order 2.
    Heun,
    /// ode3: Bogacki-Shampine, order 3 (the third-order solution of the
    /// 3(2) pair; its fourth, error-estimate stage is not needed).
    BogackiShampine,
    /// ode4: the classic fourth-order Runge-Kutta.
    Rk4,
    /// ode5: Dormand-Prince, order 5 (the fifth-order solution of the 5(4)
    /// pair; its seventh stage has weight 0 and is skipped).
    DormandPrince5,
    /// ode8: Prince-Dormand RK8(7)13M (1981), order 8, 13 stages.
    DormandPrince8,
}

impl Method {
    /// Every method, lowest order first.
    pub const ALL: [Method; 6] = [
        Method::Euler,
        Method::Heun,
        Method::BogackiShampine,
        Method::Rk4,
        Method::DormandPrince5,
        Method::DormandPrince8,
    ];

    /// The method's Butcher tableau.
    pub fn tableau(self) -> &'static Tableau {
        match self {
            Method::Euler => &EULER,
            Method::Heun => &HEUN,
            Method::BogackiShampine => &BS3,
            Method::Rk4 => &RK4,
            Method::DormandPrince5 => &DP5,
            Method::DormandPrince8 => &DP8,
        }
    }

    /// Order of accuracy p.
    pub fn order(self) -> u32 {
        self.tableau().order
    }

    /// The stability function R(z): one step of y' = lambda y from y = 1
    /// with z = lambda dt (the step multiplies y by R(z); exact is e^z).
    pub fn amplification(self, z: c64) -> c64 {
        let tab = self.tableau();
        let mut k = [c64::new(0.0, 0.0); MAX_STAGES];
        for i in 0..tab.stages() {
            let mut stage = c64::new(1.0, 0.0);
            for (j, &aij) in tab.a[i].iter().enumerate() {
                stage += k[j] * aij;
            }
            k[i] = z * stage;
        }
        let mut y = c64::new(1.0, 0.0);
        for (i, &bi) in tab.b.iter().enumerate() {
            y += k[i] * bi;
        }
        y
    }

    /// Refuses a step `dt_s` (s) at which the method amplifies a decaying
    /// pole (|R(pole dt_s)| > 1 for Re pole < 0, 1/s): the numerical
    /// solution would grow, then overflow, where the true one decays. The
    /// error names the pole with the smallest stable step, that step and
    /// `alternative` (a solver that has no such limit).
    /// Poles with Re >= 0 (an unstable or undamped loop) grow anyway.
    pub fn check_step(self, dt_s: f64, poles: &[c64], alternative: &str) -> Result<(), SimError> {
        self.check_step_on(dt_s, poles, alternative, |p| p.re < 0.0)
    }

    /// [`Self::check_step`] on the poles `bounded` selects (those whose true
    /// response does not grow): the hardware-in-the-loop plant also refuses
    /// a step at which RK4 amplifies an undamped mode (`p.re <= 0`).
    pub(crate) fn check_step_on(
        self,
        dt_s: f64,
        poles: &[c64],
        alternative: &str,
        bounded: impl Fn(c64) -> bool,
    ) -> Result<(), SimError> {
        let grows = |p: c64, dt: f64| self.amplification(p * dt).norm() > 1.0 + 1e-12;
        // |R| <= 1 near dt = 0 for a decaying pole: bisect for the edge.
        let edge = |p: c64| {
            let (mut lo, mut hi) = (0.0, dt_s);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if grows(p, mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            lo
        };
        let offending = poles.iter().copied().filter(|&p| bounded(p) && grows(p, dt_s));
        // The pole with the smallest edge decides the limit.
        let Some((pole, max_dt_s)) = offending.map(|p| (p, edge(p))).min_by(|a, b| a.1.total_cmp(&b.1)) else {
            return Ok(());
        };
        Err(SimError::StepTooLarge(Box::new(super::StepLimit {
            solver: self.to_string(),
            dt_s,
            pole_re: pole.re,
            pole_im: pole.im.abs(),
            amplification: self.amplification(pole * dt_s).norm(),
            max_dt_s,
            alternative: alternative.into(),
        })))
    }
}

/// The most stages of any tableau (ode8: 13).
const MAX_STAGES: usize = 13;

// The Simulink names ("ode1" .. "ode5", "ode8"), and the aliases "euler",
// "heun", "bs3", "rk4", "dp5", "dp8".
name_enum!(Method, "method", {
    Euler => "ode1" | "euler",
    Heun => "ode2" | "heun",
    BogackiShampine => "ode3" | "bs3" | "bogacki-shampine",
    Rk4 => "ode4" | "rk4",
    DormandPrince5 => "ode5" | "dp5" | "dormand-prince",
    DormandPrince8 => "ode8" | "dp8",
});

static EULER: Tableau = Tableau {
    name: "ode1",
    order: 1,
    c: &[0.0],
    a: &[&[]],
    b: &[1.0],
};

static HEUN: Tableau = Tableau {
    name: "ode2",
    order: 2,
    c: &[0.0, 1.0],
    a: &[&[], &[1.0]],
    b: &[0.5, 0.5],
};

static BS3: Tableau = Tableau {
    name: "ode3",
    order: 3,
    c: &[0.0, 0.5, 0.75],
    a: &[&[], &[0.5], &[0.0, 0.75]],
    b: &[2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0],
};

static RK4: Tableau = Tableau {
    name: "ode4",
    order: 4,
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
    b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
};

static DP5: Tableau = Tableau {
    name: "ode5",
    order: 5,
    c: &[0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0],
    a: &[
        &[],
        &[1.0 / 5.0],
        &[3.0 / 40.0, 9.0 / 40.0],
        &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
        &[19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0],
        &[
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
        ],
    ],
    b: &[
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
};

/// Prince & Dormand (1981), "High order embedded Runge-Kutta formulae",
/// RK8(7)13M: the eighth-order solution (Simulink's ode8).
static DP8: Tableau = Tableau {
    name: "ode8",
    order: 8,
    c: &[
        0.0,
        1.0 / 18.0,
        1.0 / 12.0,
        1.0 / 8.0,
        5.0 / 16.0,
        3.0 / 8.0,
        59.0 / 400.0,
        93.0 / 200.0,
        5490023248.0 / 9719169821.0,
        13.0 / 20.0,
        1201146811.0 / 1299019798.0,
        1.0,
        1.0,
    ],
    a: &[
        &[],
        &[1.0 / 18.0],
        &[1.0 / 48.0, 1.0 / 16.0],
        &[1.0 / 32.0, 0.0, 3.0 / 32.0],
        &[5.0 / 16.0, 0.0, -75.0 / 64.0, 75.0 / 64.0],
        &[3.0 / 80.0, 0.0, 0.0, 3.0 / 16.0, 3.0 / 20.0],
        &[
            29443841.0 / 614563906.0,
            0.0,
            0.0,
            77736538.0 / 692538347.0,
            -28693883.0 / 1125000000.0,
            23124283.0 / 1800000000.0,
        ],
        &[
            16016141.0 / 946692911.0,
            0.0,
            0.0,
            61564180.0 / 158732637.0,
            22789713.0 / 633445777.0,
            545815736.0 / 2771057229.0,
            -180193667.0 / 1043307555.0,
        ],
        &[
            39632708.0 / 573591083.0,
            0.0,
            0.0,
            -433636366.0 / 683701615.0,
            -421739975.0 / 2616292301.0,
            100302831.0 / 723423059.0,
            790204164.0 / 839813087.0,
            800635310.0 / 3783071287.0,
        ],
        &[
            246121993.0 / 1340847787.0,
            0.0,
            0.0,
            -37695042795.0 / 15268766246.0,
            -309121744.0 / 1061227803.0,
            -12992083.0 / 490766935.0,
            6005943493.0 / 2108947869.0,
            393006217.0 / 1396673457.0,
            123872331.0 / 1001029789.0,
        ],
        &[
            -1028468189.0 / 846180014.0,
            0.0,
            0.0,
            8478235783.0 / 508512852.0,
            1311729495.0 / 1432422823.0,
            -10304129995.0 / 1701304382.0,
            -48777925059.0 / 3047939560.0,
            15336726248.0 / 1032824649.0,
            -45442868181.0 / 3398467696.0,
            3065993473.0 / 597172653.0,
        ],
        &[
            185892177.0 / 718116043.0,
            0.0,
            0.0,
            -3185094517.0 / 667107341.0,
            -477755414.0 / 1098053517.0,
            -703635378.0 / 230739211.0,
            5731566787.0 / 1027545527.0,
            5232866602.0 / 850066563.0,
            -4093664535.0 / 808688257.0,
            3962137247.0 / 1805957418.0,
            65686358.0 / 487910083.0,
        ],
        &[
            403863854.0 / 491063109.0,
            0.0,
            0.0,
            -5068492393.0 / 434740067.0,
            -411421997.0 / 543043805.0,
            652783627.0 / 914296604.0,
            11173962825.0 / 925320556.0,
            -13158990841.0 / 6184727034.0,
            3936647629.0 / 1978049680.0,
            -160528059.0 / 685178525.0,
            248638103.0 / 1413531060.0,
            0.0,
        ],
    ],
    b: &[
        14005451.0 / 335480064.0,
        0.0,
        0.0,
        0.0,
        0.0,
        -59238493.0 / 1068277825.0,
        181606767.0 / 758867731.0,
        561292985.0 / 797845732.0,
        -1041891430.0 / 1371343529.0,
        760417239.0 / 1151165299.0,
        118820643.0 / 751138087.0,
        -528747749.0 / 2220607170.0,
        1.0 / 4.0,
    ],
};

/// A system of first-order ODEs x' = f(t, x).
pub trait OdeSystem {
    /// Writes f(t, x) into `dxdt` (same length as `x`).
    fn derivative(&mut self, t: f64, x: &[f64], dxdt: &mut [f64]);
}

/// The fixed-step stepper: one tableau and its workspace (s + 1 vectors of
/// the state's length), allocated once.
#[derive(Clone, Debug)]
pub struct RungeKutta {
    tableau: &'static Tableau,
    n: usize,
    /// s stage derivatives, stage-major.
    k: Vec<f64>,
    /// The stage state.
    stage: Vec<f64>,
}

impl RungeKutta {
    /// A stepper for `method` on states of length `n`.
    pub fn new(method: Method, n: usize) -> Self {
        let tableau = method.tableau();
        Self {
            tableau,
            n,
            k: vec![0.0; tableau.stages() * n],
            stage: vec![0.0; n],
        }
    }

    /// The tableau in use.
    pub fn tableau(&self) -> &'static Tableau {
        self.tableau
    }

    /// Advances `x` (length n) from t to t + dt. Zero tableau entries are
    /// skipped; sums run in stage order, so a step is reproducible to the bit.
    pub fn step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, dt: f64, x: &mut [f64]) {
        let n = self.n;
        assert_eq!(x.len(), n, "state length");
        let tab = self.tableau;
        for i in 0..tab.stages() {
            self.stage.copy_from_slice(x);
            for (j, &aij) in tab.a[i].iter().enumerate() {
                if aij != 0.0 {
                    let h = dt * aij;
                    let kj = &self.k[j * n..(j + 1) * n];
                    for (s, &d) in self.stage.iter_mut().zip(kj) {
                        *s += h * d;
                    }
                }
            }
            let (_, rest) = self.k.split_at_mut(i * n);
            sys.derivative(t + tab.c[i] * dt, &self.stage, &mut rest[..n]);
        }
        for (i, &bi) in tab.b.iter().enumerate() {
            if bi != 0.0 {
                let h = dt * bi;
                let ki = &self.k[i * n..(i + 1) * n];
                for (s, &d) in x.iter_mut().zip(ki) {
                    *s += h * d;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Order conditions up to order 3 and the row-sum condition, which
    /// catch a mistyped coefficient.
    #[test]
    fn tableaux_are_consistent() {
        for m in Method::ALL {
            let t = m.tableau();
            assert_eq!(t.a.len(), t.stages());
            assert_eq!(t.c.len(), t.stages());
            assert!((t.b.iter().sum::<f64>() - 1.0).abs() < 1e-14, "{}", t.name);
            for (i, row) in t.a.iter().enumerate() {
                assert_eq!(row.len(), i);
                assert!((row.iter().sum::<f64>() - t.c[i]).abs() < 1e-13, "{} row {i}", t.name);
            }
            if t.order >= 2 {
                let bc: f64 = t.b.iter().zip(t.c).map(|(b, c)| b * c).sum();
                assert!((bc - 0.5).abs() < 1e-14, "{}", t.name);
            }
            if t.order >= 3 {
                let bc2: f64 = t.b.iter().zip(t.c).map(|(b, c)| b * c * c).sum();
                assert!((bc2 - 1.0 / 3.0).abs() < 1e-14, "{}", t.name);
            }
        }
    }
}
