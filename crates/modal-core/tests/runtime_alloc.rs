//! The runtime controller and the HIL plant step never touch the heap: a
//! counting global allocator sees no allocation across many `step` calls,
//! f32 and f64, every controller form, faults included.

use modal_core::runtime::{
    ControllerStep, CurrentConfig, CurrentState, Float, Guard, ModalBlockConfig, ModalBlockState, ModalController,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Allocations made by this thread: the test harness and the other
    /// tests allocate on their own threads meanwhile.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn allocs() -> usize {
    ALLOCS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|n| n.set(n.get() + 1));
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn controller<T: Float>() -> ModalController<T, 4, 2, 2> {
    let f = |v: f64| T::from_f64(v);
    ModalController::new(
        core::array::from_fn(|i| core::array::from_fn(|j| f(if i == j { 0.99 } else { 0.01 }))),
        core::array::from_fn(|i| core::array::from_fn(|j| f(1e-3 * (i + j) as f64))),
        core::array::from_fn(|i| core::array::from_fn(|j| f(0.1 / (1 + i + j) as f64))),
        core::array::from_fn(|i| core::array::from_fn(|j| f(0.5 * (i == j) as u8 as f64))),
        [[f(0.0); 2]; 2],
        core::array::from_fn(|i| core::array::from_fn(|j| f(0.2 * (1 + i + j) as f64))),
    )
    .with_limits([f(-1.0); 2], [f(1.0); 2])
}

fn modal<T: Float>() -> ModalBlockConfig<T, 2, 2, 2> {
    let f = |v: f64| T::from_f64(v);
    ModalBlockConfig::new(
        [[f(0.99), f(0.01), f(-0.01), f(0.99)]; 2],
        [[[f(1e-3); 2]; 2]; 2],
        [[[f(0.05); 2]; 2]; 2],
        [[[f(0.5); 2]; 2]; 2],
        [[f(0.0); 2]; 2],
        [[[f(0.2); 2]; 2]; 2],
    )
    .with_guard(Guard::new().with_limits([f(-1.0); 2], [f(1.0); 2]))
}

fn current<T: Float>() -> CurrentConfig<T, 4, 2, 2> {
    let f = |v: f64| T::from_f64(v);
    let m = |r: usize, c: usize| f(0.01 * (r + c) as f64);
    CurrentConfig::new(
        core::array::from_fn(|i| core::array::from_fn(|j| f(if i == j { 0.99 } else { 0.01 }))),
        [[f(1e-3); 2]; 4],
        [[f(0.05); 2]; 4],
        [[f(0.5); 4]; 2],
        [[f(0.0); 2]; 2],
        [[f(0.2); 4]; 2],
        core::array::from_fn(|i| core::array::from_fn(|j| m(i, j))),
        core::array::from_fn(|i| core::array::from_fn(|j| m(i, j))),
    )
    .with_guard(Guard::new().with_limits([f(-1.0); 2], [f(1.0); 2]))
}

#[test]
fn step_does_not_allocate() {
    let (m64, m32, cur64, cur32) = (modal::<f64>(), modal::<f32>(), current::<f64>(), current::<f32>());
    let (mut sm64, mut sm32) = (ModalBlockState::new(), ModalBlockState::new());
    let (mut sc64, mut sc32) = (CurrentState::new(), CurrentState::new());
    let mut c64 = controller::<f64>();
    let mut c32 = controller::<f32>();
    let dynamic: &mut dyn ControllerStep<f64> = &mut controller::<f64>();
    let (mut u64_, mut u32_, mut ud) = ([0.0f64; 2], [0.0f32; 2], [0.0f64; 2]);
    let before = allocs();
    for k in 0..10_000 {
        let y = (k as f64 * 1e-3).sin();
        c64.step(&[y, -y], &mut u64_);
        c32.step(&[y as f32, -y as f32], &mut u32_);
        dynamic.step(&[y, -y], &mut ud);
        c64.step_arrays(&[y, 0.5 * y], &mut u64_);
        // Every tenth sample a NaN: the fault path.
        let y2 = if k % 10 == 0 { f64::NAN } else { -y };
        m64.step(&mut sm64, &[y, y2], &mut u64_);
        m32.step(&mut sm32, &[y as f32, y2 as f32], &mut u32_);
        cur64.output(&mut sc64, &[y, y2], &mut u64_);
        cur64.update(&mut sc64);
        cur32.step(&mut sc32, &[y as f32, y2 as f32], &mut u32_);
    }
    c64.reset();
    let after = allocs();
    assert_eq!(after - before, 0, "allocations during step");
    assert!(u64_.iter().chain(&ud).all(|v| v.is_finite()) && u32_.iter().all(|v| v.is_finite()));
    assert_eq!((sm64.counters.fault_samples, sc32.counters.fault_samples), (1000, 1000));
}

#[test]
fn hil_plant_step_does_not_allocate() {
    use core::num::NonZeroU32;
    use modal_core::model::Dof;
    use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
    use modal_core::sim::{hil_plant, HilMethod};
    use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

    let beam = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    let spec = PlantSpec {
        modes: None,
        actuators: &[LoadPattern::point("a", 11, Dof::Y)],
        disturbances: &[LoadPattern::point("w", 6, Dof::Y)],
        sensors: &[
            Sensor::point("d", 10, Dof::Y, Quantity::Displacement),
            Sensor::point("a", 4, Dof::Y, Quantity::Acceleration),
        ],
    };
    let plant = ModalPlant::new(&beam, &spec).unwrap();
    let rk4 = HilMethod::Rk4 {
        substeps: NonZeroU32::new(2).unwrap(),
    };
    let mut zoh64 = hil_plant::<f64, 6, 2, 2>(&plant, 1e-4, HilMethod::Zoh).unwrap();
    let mut rk64 = hil_plant::<f64, 6, 2, 2>(&plant, 1e-4, rk4).unwrap();
    let mut zoh32 = hil_plant::<f32, 6, 2, 2>(&plant, 1e-4, HilMethod::Zoh).unwrap();
    let (mut y64, mut y32) = ([0.0f64; 2], [0.0f32; 2]);
    let before = allocs();
    for k in 0..10_000 {
        let u = (k as f64 * 1e-3).sin();
        zoh64.step(&[u, -u], &mut y64);
        rk64.step(&[u, 0.5 * u], &mut y64);
        zoh32.step(&[u as f32, 0.0], &mut y32);
        zoh64.output(&[u, u], &mut y64);
    }
    zoh64.reset();
    let after = allocs();
    assert_eq!(after - before, 0, "allocations during the plant step");
    // The counter sees this thread's allocations.
    let probe = std::hint::black_box(Box::new(0u8));
    assert_eq!(allocs(), after + 1, "{probe}");
    assert!(y64.iter().all(|v| v.is_finite()) && y32.iter().all(|v| v.is_finite()) && y32[0] != 0.0);
}
