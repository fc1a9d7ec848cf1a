//! `lsim`: the response of a dense state-space system to sampled inputs,
//! with `scipy.signal.lsim` semantics (u sampled at equally spaced t and
//! linearly interpolated between samples), by any fixed-step method or by
//! exact discretisation.

use super::discretize::{foh, zoh};
use super::integrators::{Method, OdeSystem, RungeKutta};
use super::SimError;
use crate::error::ArgumentError;
use faer::{Mat, MatRef};

/// How to integrate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LsimMethod {
    /// A fixed-step Runge-Kutta method; u linear between samples at the stage times.
    RungeKutta(Method),
    /// Exact for inputs held over each sample (zero-order hold).
    Zoh,
    /// Exact for inputs linear between samples (first-order hold).
    Foh,
}

impl core::str::FromStr for LsimMethod {
    type Err = ArgumentError;

    /// "zoh", "foh", or a [`Method`] name ("ode1" .. "ode8" and aliases).
    fn from_str(s: &str) -> Result<Self, ArgumentError> {
        match s.trim().to_ascii_lowercase().as_str() {
            "zoh" => Ok(LsimMethod::Zoh),
            "foh" => Ok(LsimMethod::Foh),
            _ => s.parse().map(LsimMethod::RungeKutta).map_err(|_| {
                let names: Vec<&str> = Method::NAMES.iter().copied().chain(["zoh", "foh"]).collect();
                ArgumentError::unknown_name("method", s, &names)
            }),
        }
    }
}

impl core::fmt::Display for LsimMethod {
    /// The canonical name: "ode4", "zoh", "foh".
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            LsimMethod::RungeKutta(m) => m.fmt(f),
            LsimMethod::Zoh => f.write_str("zoh"),
            LsimMethod::Foh => f.write_str("foh"),
        }
    }
}

struct Dense<'a> {
    a: MatRef<'a, f64>,
    b: MatRef<'a, f64>,
    u0: &'a [f64],
    u1: &'a [f64],
    t0: f64,
    dt: f64,
}

impl OdeSystem for Dense<'_> {
    fn derivative(&mut self, t: f64, x: &[f64], dxdt: &mut [f64]) {
        let s = (t - self.t0) / self.dt;
        for (i, d) in dxdt.iter_mut().enumerate() {
            let mut v = 0.0;
            for (j, xj) in x.iter().enumerate() {
                v += self.a[(i, j)] * xj;
            }
            for j in 0..self.b.ncols() {
                v += self.b[(i, j)] * (self.u0[j] + s * (self.u1[j] - self.u0[j]));
            }
            *d = v;
        }
    }
}

fn finite(m: MatRef<'_, f64>) -> bool {
    (0..m.ncols()).all(|j| (0..m.nrows()).all(|i| m[(i, j)].is_finite()))
}

/// A dense system x' = A x + B u, y = C x + D u: A (n, n), B (n, m),
/// C (p, n), D (p, m).
#[derive(Clone, Copy, Debug)]
pub struct Lti<'a> {
    /// State matrix.
    pub a: MatRef<'a, f64>,
    /// Input matrix.
    pub b: MatRef<'a, f64>,
    /// Output matrix.
    pub c: MatRef<'a, f64>,
    /// Feedthrough.
    pub d: MatRef<'a, f64>,
}

/// Response y (n_t, p) and state x (n_t, n) of `sys` to `u` (n_t, m)
/// sampled at the equally spaced times `t` (s), from `x0` (zero when `None`).
pub fn lsim(
    sys: Lti<'_>,
    u: MatRef<'_, f64>,
    t: &[f64],
    x0: Option<&[f64]>,
    method: LsimMethod,
) -> Result<(Mat<f64>, Mat<f64>), SimError> {
    let Lti { a, b, c, d } = sys;
    let (n, m, p, nt) = (a.nrows(), b.ncols(), c.nrows(), t.len());
    let shape = |arg: &'static str, expected: String, found: String| -> SimError {
        ArgumentError::Shape {
            arg: arg.into(),
            expected,
            found,
        }
        .into()
    };
    if a.ncols() != n {
        return Err(shape("A", "a square matrix".into(), format!("{}x{}", n, a.ncols())));
    }
    if b.nrows() != n {
        return Err(shape("B", format!("{n} rows"), b.nrows().to_string()));
    }
    if c.ncols() != n {
        return Err(shape("C", format!("{n} columns"), c.ncols().to_string()));
    }
    if d.nrows() != p || d.ncols() != m {
        return Err(shape("D", format!("{p}x{m}"), format!("{}x{}", d.nrows(), d.ncols())));
    }
    if u.nrows() != nt || u.ncols() != m {
        return Err(shape(
            "U",
            format!("({nt}, {m})"),
            format!("({}, {})", u.nrows(), u.ncols()),
        ));
    }
    if nt < 2 {
        return Err(ArgumentError::length("T", 2, nt).into());
    }
    for (name, mat) in [("A", a), ("B", b), ("C", c), ("D", d), ("U", u)] {
        if !finite(mat) {
            return Err(ArgumentError::non_finite(name).into());
        }
    }
    let dt = (t[nt - 1] - t[0]) / (nt - 1) as f64;
    let uniform = dt > 0.0
        && t.windows(2)
            .all(|w| ((w[1] - w[0]) - dt).abs() <= 1e-9 * dt.abs().max(1.0));
    if !uniform || !t.iter().all(|v| v.is_finite()) {
        return Err(ArgumentError::out_of_range(
            "T",
            "unequal or non-finite times",
            "finite, increasing, equally spaced times",
        )
        .into());
    }
    let mut x = match x0 {
        Some(v) if v.len() != n => return Err(shape("X0", format!("{n} values"), v.len().to_string())),
        Some(v) if v.iter().any(|x| !x.is_finite()) => return Err(ArgumentError::non_finite("X0").into()),
        Some(v) => v.to_vec(),
        None => vec![0.0; n],
    };
    // The state and output records (the product C x makes a second of y).
    crate::memory::check(
        "T",
        nt as u128,
        "samples",
        8 * (n + 2 * p) as u128,
        "simulate fewer samples",
    )?;
    let mut xs = Mat::zeros(nt, n);
    let row = |k: usize, into: &mut [f64]| into.iter_mut().enumerate().for_each(|(j, v)| *v = u[(k, j)]);
    let (mut uk, mut uk1) = (vec![0.0; m], vec![0.0; m]);
    row(0, &mut uk);
    match method {
        LsimMethod::RungeKutta(meth) => {
            let poles = crate::linalg::eig::eigenvalues(a).ok_or_else(|| ArgumentError::non_finite("A"))?;
            meth.check_step(dt, &poles, "method \"foh\" or \"zoh\" (no step limit)")?;
            let mut rk = RungeKutta::new(meth, n);
            for k in 0..nt {
                for (i, v) in x.iter().enumerate() {
                    xs[(k, i)] = *v;
                }
                if k + 1 == nt || crate::cancel::requested(k + 1) {
                    break;
                }
                row(k + 1, &mut uk1);
                let mut sys = Dense {
                    a,
                    b,
                    u0: &uk,
                    u1: &uk1,
                    t0: t[k],
                    dt,
                };
                rk.step(&mut sys, t[k], dt, &mut x);
                std::mem::swap(&mut uk, &mut uk1);
            }
        }
        LsimMethod::Zoh | LsimMethod::Foh => {
            let (phi, g0, g1) = if method == LsimMethod::Zoh {
                let (ad, bd) = zoh(a, b, dt)?;
                (ad, bd, Mat::zeros(n, m))
            } else {
                let f = foh(a, b, dt)?;
                (f.phi, f.gamma_k, f.gamma_k1)
            };
            let mut next = vec![0.0; n];
            for k in 0..nt {
                for (i, v) in x.iter().enumerate() {
                    xs[(k, i)] = *v;
                }
                if k + 1 == nt || crate::cancel::requested(k + 1) {
                    break;
                }
                row(k + 1, &mut uk1);
                for (i, nx) in next.iter_mut().enumerate() {
                    let mut v = 0.0;
                    for (j, xj) in x.iter().enumerate() {
                        v += phi[(i, j)] * xj;
                    }
                    for j in 0..m {
                        v += g0[(i, j)] * uk[j] + g1[(i, j)] * uk1[j];
                    }
                    *nx = v;
                }
                std::mem::swap(&mut x, &mut next);
                std::mem::swap(&mut uk, &mut uk1);
            }
        }
    }
    let y = &xs * c.transpose() + u * d.transpose();
    if let Some((k, j)) = (0..nt).find_map(|k| (0..p).find(|&j| !y[(k, j)].is_finite()).map(|j| (k, j))) {
        return Err(SimError::Overflow {
            t_s: t[k],
            channel: format!("output {j}"),
            value: y[(k, j)].to_string(),
        });
    }
    Ok((y, xs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_lag_ramp_response() {
        // x' = -x + u, u = t: x(t) = t - 1 + e^-t; exact for FOH.
        let (a, b, c, d) = (
            faer::mat![[-1.0]],
            faer::mat![[1.0]],
            faer::mat![[1.0]],
            faer::mat![[0.0]],
        );
        let sys = Lti {
            a: a.as_ref(),
            b: b.as_ref(),
            c: c.as_ref(),
            d: d.as_ref(),
        };
        let t: Vec<f64> = (0..101).map(|k| k as f64 * 0.05).collect();
        let u = Mat::from_fn(t.len(), 1, |k, _| t[k]);
        let exact = |t: f64| t - 1.0 + (-t).exp();
        let (y, _) = lsim(sys, u.as_ref(), &t, None, LsimMethod::Foh).unwrap();
        for (k, &tk) in t.iter().enumerate() {
            assert!((y[(k, 0)] - exact(tk)).abs() < 1e-13, "t = {tk}");
        }
        let rk4: LsimMethod = "rk4".parse().unwrap();
        assert_eq!(rk4.to_string(), "ode4");
        assert_eq!("ZOH".parse::<LsimMethod>().unwrap(), LsimMethod::Zoh);
        let (y4, _) = lsim(sys, u.as_ref(), &t, None, rk4).unwrap();
        assert!((y4[(100, 0)] - exact(5.0)).abs() < 1e-7);
        let e = "ode6".parse::<LsimMethod>().unwrap_err();
        assert!(e.to_string().ends_with("\"ode8\", \"zoh\" or \"foh\""), "{e}");
        let bad = lsim(sys, u.as_ref(), &t[..50], None, LsimMethod::Zoh);
        assert!(matches!(&bad, Err(SimError::Argument(a)) if a.arg() == "U"), "{bad:?}");
    }
}
