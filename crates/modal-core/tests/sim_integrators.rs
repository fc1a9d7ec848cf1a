//! Orders of convergence and stability limits of the fixed-step solvers,
//! and the exact discretisation against them.

use modal_core::sim::{Method, OdeSystem, RungeKutta};

/// x'' + 2 zeta w x' + w^2 x = 0 as a first-order system.
struct Oscillator {
    w: f64,
    zeta: f64,
}

impl OdeSystem for Oscillator {
    fn derivative(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -self.w * self.w * x[0] - 2.0 * self.zeta * self.w * x[1];
    }
}

fn exact(w: f64, zeta: f64, t: f64) -> f64 {
    // x(0) = 1, x'(0) = 0.
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let s = zeta * w;
    (-s * t).exp() * ((wd * t).cos() + s / wd * (wd * t).sin())
}

fn error(method: Method, n: usize) -> f64 {
    let (w, zeta, t_end) = (2.0 * std::f64::consts::PI, 0.05, 1.0);
    let mut sys = Oscillator { w, zeta };
    let mut rk = RungeKutta::new(method, 2);
    let mut x = [1.0, 0.0];
    let dt = t_end / n as f64;
    let mut max = 0.0f64;
    for k in 0..n {
        rk.step(&mut sys, k as f64 * dt, dt, &mut x);
        max = max.max((x[0] - exact(w, zeta, (k + 1) as f64 * dt)).abs());
    }
    max
}

#[test]
fn every_method_converges_at_its_order() {
    for (method, n) in [
        (Method::Euler, 4000),
        (Method::Heun, 400),
        (Method::BogackiShampine, 200),
        (Method::Rk4, 100),
        (Method::DormandPrince5, 50),
        (Method::DormandPrince8, 16),
    ] {
        let (e1, e2) = (error(method, n), error(method, 2 * n));
        let observed = (e1 / e2).log2();
        let p = method.order() as f64;
        println!("{method:?}: errors {e1:.3e} {e2:.3e}, observed order {observed:.3}");
        assert!(
            (observed - p).abs() < 0.15 * p.max(2.0),
            "{method:?}: observed order {observed}, expected {p}"
        );
    }
}

/// Amplitude growth over `steps` steps of the undamped oscillator at w dt = `wdt`.
fn growth(method: Method, wdt: f64, steps: usize) -> f64 {
    let mut sys = Oscillator { w: wdt, zeta: 0.0 };
    let mut rk = RungeKutta::new(method, 2);
    let mut x = [1.0, 0.0];
    for k in 0..steps {
        rk.step(&mut sys, k as f64, 1.0, &mut x);
    }
    // Energy-like norm: x^2 + (x'/w)^2 is 1 for the exact solution.
    (x[0] * x[0] + (x[1] / wdt) * (x[1] / wdt)).sqrt()
}

#[test]
fn stability_limits_on_the_imaginary_axis() {
    // Euler is unstable for any step on an undamped oscillator.
    assert!(growth(Method::Euler, 0.01, 10_000) > 1.5);
    // RK4's stability interval on the imaginary axis ends at 2 sqrt(2) = 2.828.
    assert!(growth(Method::Rk4, 2.80, 2000) < 1.0);
    assert!(growth(Method::Rk4, 2.86, 2000) > 10.0);
    // Heun (ode2) grows slowly for any step on the axis; ode3 is stable to sqrt(3).
    assert!(growth(Method::Heun, 0.1, 100_000) > 1.01);
    assert!(growth(Method::BogackiShampine, 1.70, 2000) < 1.0);
    assert!(growth(Method::BogackiShampine, 1.76, 2000) > 2.0);
}
