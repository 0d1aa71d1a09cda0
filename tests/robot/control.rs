//! The control law's solves (`robot::control::joint_acceleration`) allocate nothing: they run
//! for every arm at every step of a run (counted by a per-thread allocator shim, as in
//! tests/distributor/distributor_reuse.rs).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use coload::robot::control::joint_acceleration;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to `System`; the counter is a const-initialised
// thread-local `Cell` (no allocation, no reentrancy).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

#[test]
fn joint_acceleration_allocates_nothing() {
    let jac = |r: usize, c: usize| if r == c { 2.0 } else { 0.1 * (r as f64 - c as f64) };
    let (rhs, qd) = ([0.5; 6], [0.2; 7]);
    let mut out = [0.0; 7];
    let before = ALLOCATIONS.with(Cell::get);
    for (m, n) in [(6, 6), (6, 7), (3, 3), (3, 5)] {
        joint_acceleration(jac, m, n, &rhs[..m], &qd[..n], 4.0, &mut out[..n]).unwrap();
    }
    let after = ALLOCATIONS.with(Cell::get);
    assert_eq!(after - before, 0, "allocations in joint_acceleration");
    assert!(out.iter().all(|x| x.is_finite() && *x != 0.0), "{out:?}");
}
