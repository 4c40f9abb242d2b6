//! A global allocator that forwards to the system allocator and counts, per thread, the
//! allocations and reallocations made, for the "allocates nothing after start-up" tests
//! (docs/architecture.md, "One trial loop"). Shared by the crates' allocation tests through
//! `#[path = …] mod counting_alloc;`; each test binary installs it with `#[global_allocator]`.
//!
//! The count is the calling thread's own: the test harness's main thread (which prints results
//! and watches for slow tests) and parallel tests allocate on their own threads, and a
//! process-wide count picked those up at random (a CI run once saw one such allocation).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The counting allocator.
pub struct Counting;

thread_local! {
    /// Allocations and reallocations made on this thread.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// Allocations and reallocations made so far on the calling thread.
pub fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

fn count() {
    // `try_with`: allocations during thread teardown, after the slot is gone, go uncounted.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

// SAFETY: forwards to the system allocator unchanged; only counts calls.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Panics unless an allocation made on this thread is counted: the allocation tests call it so
/// that they cannot pass with a counter that sees nothing.
pub fn check_counter_sees_allocations() {
    let before = allocations();
    let boxed = std::hint::black_box(Box::new(std::hint::black_box(7_u64)));
    drop(boxed);
    assert!(
        allocations() > before,
        "the counting allocator saw no allocation"
    );
}
