//! Force-limited design on the thesis 5.2.2.1 beam (actuator node 11,
//! disturbance node 6, displacement sensor node 10, 6 modes, mode 1
//! controlled): the bisection's design peaks within the limit and the next
//! more aggressive design of the bracket exceeds it.

mod common;

use modal_core::design::force_limit::{DesignFamily, ForceLimitError, ForceLimitProblem, ForceLimitSettings};
use modal_core::design::imsc::Allocation;
use modal_core::error::ArgumentError;
use modal_core::plant::ModalPlant;
use modal_core::sim::{ChirpKind, Integrator, Method, Signal, SimOptions};

fn plant() -> ModalPlant {
    common::thesis_plant().1
}

#[test]
fn bisection_brackets_the_force_limit() {
    let plant = plant();
    let sim = SimOptions::new(2e-4, 2500, Integrator::RungeKutta(Method::Rk4));
    let step = [Signal::Step {
        amplitude: 1.0,
        t0: 0.0,
    }];
    let chirp = [Signal::Chirp {
        amplitude: 1.0,
        f0_hz: 5.0,
        f1_hz: 60.0,
        t1: 0.5,
        kind: ChirpKind::Linear,
        t0: 0.0,
    }];
    let settings = ForceLimitSettings::default();
    let families = [
        DesignFamily::ImscOptimal {
            r_min: 1e-8,
            r_max: 1e2,
            allocation: Allocation::RequireExact,
        },
        DesignFamily::Lqr {
            r_min: 1e-8,
            r_max: 1e2,
        },
        DesignFamily::ImscDamping {
            zeta_min: 0.02,
            zeta_max: 0.99,
            allocation: Allocation::RequireExact,
        },
    ];
    for family in families {
        for (name, dist) in [("step", &step[..]), ("chirp", &chirp[..])] {
            // Damping-only gains (g = 0) need less force than the optimal ones.
            let limit = match (family, name) {
                (DesignFamily::ImscDamping { .. }, "step") => 0.05,
                (DesignFamily::ImscDamping { .. }, _) => 0.15,
                _ => 0.6,
            };
            let prob = ForceLimitProblem {
                plant: &plant,
                modes: &[1],
                limit_n: limit,
                disturbances: dist,
                sim: &sim,
                family,
            };
            let sol = prob.solve(&settings).unwrap();
            let (bad, bad_peak) = sol.exceeding.expect("the limit is active in this range");
            assert!(sol.peak_force_n <= limit, "{family:?} {name}: {}", sol.peak_force_n);
            assert!(bad_peak > limit);
            let gap = match family {
                DesignFamily::ImscDamping { .. } => bad - sol.parameter,
                _ => sol.parameter / bad - 1.0,
            };
            assert!(gap > 0.0 && gap <= settings.tolerance, "{family:?} {name}: gap {gap}");
            // Independent re-simulation of both ends.
            assert_eq!(prob.peak_force(sol.parameter).unwrap(), sol.peak_force_n);
            assert!(prob.peak_force(bad).unwrap() > limit);
            // The limit binds: within 2 % of it.
            assert!(
                sol.peak_force_n > 0.98 * limit,
                "{family:?} {name}: {}",
                sol.peak_force_n
            );
            assert!(sol.max_real_part < 0.0);
            eprintln!(
                "{family:?} {name}: parameter {:.6e}, peak {:.4} N (limit {limit} N), next {:.6e} peaks {:.4} N, \
                 peak y {:.3e} m, {} simulations",
                sol.parameter, sol.peak_force_n, bad, bad_peak, sol.peak_output, sol.simulations
            );
        }
    }
}

#[test]
fn force_limit_errors() {
    let plant = plant();
    let sim = SimOptions::new(2e-4, 500, Integrator::RungeKutta(Method::Rk4));
    let step = [Signal::Step {
        amplitude: 1.0,
        t0: 0.0,
    }];
    let mut prob = ForceLimitProblem {
        plant: &plant,
        modes: &[1],
        limit_n: 1e-6,
        disturbances: &step,
        sim: &sim,
        family: DesignFamily::Lqr {
            r_min: 1e-6,
            r_max: 1.0,
        },
    };
    assert!(matches!(
        prob.solve(&ForceLimitSettings::default()),
        Err(ForceLimitError::Infeasible { .. })
    ));
    prob.limit_n = -1.0;
    assert!(matches!(
        prob.solve(&ForceLimitSettings::default()),
        Err(ForceLimitError::Argument(ArgumentError::OutOfRange { arg, .. })) if arg == "limit_n"
    ));
    prob.limit_n = 1.0;
    prob.family = DesignFamily::Lqr { r_min: 1.0, r_max: 0.5 };
    assert!(matches!(
        prob.solve(&ForceLimitSettings::default()),
        Err(ForceLimitError::Argument(ArgumentError::OutOfRange { arg, .. })) if arg == "r_max"
    ));
}
