//! The runtime controller never touches the heap: a counting global
//! allocator sees no allocation across many `step` calls, f32 and f64,
//! every form, faults included.

use modal_core::runtime::{
    ControllerStep, CurrentConfig, CurrentState, Float, Guard, ModalBlockConfig, ModalBlockState, ModalController,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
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
    let before = ALLOCS.load(Ordering::SeqCst);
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
    let after = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations during step");
    assert!(u64_.iter().chain(&ud).all(|v| v.is_finite()) && u32_.iter().all(|v| v.is_finite()));
    assert_eq!((sm64.counters.fault_samples, sc32.counters.fault_samples), (1000, 1000));
}
