//! The hot dynamics functions never touch the heap once the workspace exists
//! (a counting global allocator; this test binary holds only this test).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use armhil::dynamics::{self, euler_lagrange, Workspace};
use armhil::rng::Rng;

struct CountingAllocator;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn hot_dynamics_functions_do_not_allocate() {
    let model = common::irb120();
    let mut ws = Workspace::new(&model);
    let mut rng = Rng::new(9);
    let states: Vec<_> = (0..20)
        .map(|_| {
            (
                common::random_vector::<6>(&mut rng, 3.0),
                common::random_vector::<6>(&mut rng, 3.0),
                common::random_vector::<6>(&mut rng, 10.0),
            )
        })
        .collect();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut sink = 0.0;
    for (q, qd, x) in &states {
        dynamics::forward_kinematics(&model, &mut ws, q);
        sink += dynamics::flange_pose(&model, &ws)[(0, 3)];
        sink += dynamics::flange_jacobian(&model, &mut ws, q)[(0, 0)];
        sink += dynamics::rnea(&model, &mut ws, q, qd, x)[0];
        sink += dynamics::nonlinear_effects(&model, &mut ws, q, qd)[0];
        sink += dynamics::crba(&model, &mut ws, q)[(0, 0)];
        sink += dynamics::gravity(&model, &mut ws, q)[1];
        sink += dynamics::coriolis_matrix(&model, &mut ws, q, qd)[(0, 1)];
        sink += dynamics::aba(&model, &mut ws, q, qd, x)[2];
        sink += dynamics::kinetic_energy(&model, &mut ws, q, qd);
        sink += dynamics::potential_energy(&model, &mut ws, q);
        sink += euler_lagrange::mass_matrix(&model, &mut ws, q)[(0, 0)];
        sink += euler_lagrange::coriolis_matrix(&model, &mut ws, q, qd)[(0, 0)];
        sink += euler_lagrange::forward_dynamics(&model, &mut ws, q, qd, x).unwrap()[0];
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "hot path allocated {} times",
        after - before
    );
}
