//! A counting global allocator shows that a whole per-cycle update allocates nothing, in every
//! tracking state (tracking, holding, stale, never seen, recovery) and for degenerate inputs.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::Vector3;
use tact_risk::{ClosestPoint, HeadPose, HeadSample, MonitorSettings, RiskMonitor, TrackingStatus};

struct Counting;

thread_local! {
    /// Allocations made by this thread (per thread, so that the test harness's other threads do not
    /// count).
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn per_cycle_update_allocates_nothing() {
    let mut monitor = RiskMonitor::new(MonitorSettings::default()).unwrap();
    let robot = Vector3::new(0.6, 0.1, 1.0);
    let mut seen = [false; 4];

    let before = allocations();
    let mut sum = 0.0;
    for k in 0..3000u32 {
        let now = f64::from(k) * 1e-3;
        // 30 Hz samples, a 0.3 s dropout from 1.0 s to 1.3 s, a NaN sample and a head inside the
        // geometry now and then.
        let sample = (k >= 200 && k % 33 == 0 && !(1000..1300).contains(&k)).then(|| {
            let x = if k % 99 == 0 {
                f64::NAN
            } else {
                0.3 * (now).sin()
            };
            HeadSample::new(
                now,
                HeadPose::looking_along(Vector3::new(x, 0.0, 1.0), &Vector3::new(-1.0, 0.2, 0.0)),
            )
        });
        let out = monitor.update_with(now, sample, |x_u| {
            let x_o = if k % 250 == 0 { *x_u } else { robot };
            ClosestPoint::new(x_o, Vector3::z())
        });
        sum += out.risk.force.x + out.phase_time;
        seen[match out.head.status {
            TrackingStatus::NeverSeen => 0,
            TrackingStatus::Tracking => 1,
            TrackingStatus::Holding => 2,
            TrackingStatus::Stale => 3,
        }] = true;
    }
    let after = allocations();

    assert!(sum.is_finite());
    assert_eq!(seen, [true; 4], "every tracking state was exercised");
    assert_eq!(after - before, 0, "allocations during 3000 cycles");

    // The counter does see allocations.
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > after);
    drop(v);
}
