//! A counting global allocator: install it with
//! `#[global_allocator] static A: solver_bench::alloc::Counting = solver_bench::alloc::Counting;`
//! and read [`count`] around the code of interest (single-threaded measurements).
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

static ALLOCS: AtomicU64 = AtomicU64::new(0);
static BYTES: AtomicU64 = AtomicU64::new(0);

/// Counts every allocation (`alloc`, `alloc_zeroed`, and `realloc`, which may move the block)
/// and forwards to the system allocator.
pub struct Counting;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(layout.size() as u64, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(layout.size() as u64, Ordering::Relaxed);
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(new_size as u64, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Allocations so far (0 forever when [`Counting`] is not the global allocator).
#[inline]
pub fn count() -> u64 {
    ALLOCS.load(Ordering::Relaxed)
}

/// Bytes requested so far.
#[inline]
pub fn bytes() -> u64 {
    BYTES.load(Ordering::Relaxed)
}

/// Whether [`Counting`] is installed (an allocation moves the counter).
pub fn installed() -> bool {
    let before = count();
    let b = std::hint::black_box(Box::new([0u8; 16]));
    drop(b);
    count() > before
}
