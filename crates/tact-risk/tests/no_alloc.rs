//! A counting global allocator shows that a whole per-cycle update allocates nothing, in every
//! tracking state (tracking, holding, stale, never seen, recovery) and for degenerate inputs.

use nalgebra::Vector3;
use tact_risk::{ClosestPoint, HeadPose, HeadSample, MonitorSettings, RiskMonitor, TrackingStatus};

#[global_allocator]
static GLOBAL: tact_alloc_count::CountingAllocator = tact_alloc_count::CountingAllocator;

#[test]
fn per_cycle_update_allocates_nothing() {
    let mut monitor = RiskMonitor::new(MonitorSettings::default()).unwrap();
    let robot = Vector3::new(0.6, 0.1, 1.0);
    let mut seen = [false; 4];

    let before = tact_alloc_count::allocations();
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
    let after = tact_alloc_count::allocations();

    assert!(sum.is_finite());
    assert_eq!(seen, [true; 4], "every tracking state was exercised");
    assert_eq!(after - before, 0, "allocations during 3000 cycles");

    // The counter does see allocations.
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(tact_alloc_count::allocations() > after);
    drop(v);
}
