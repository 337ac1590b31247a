//! A whole mode (a) control step allocates nothing, nor does an [`Observed`] wrapper around it.
use tact_control::{Controller, CycleInput, CycleObserver, Observed, Superposition};
use tact_testkit::alloc::{self, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn a_control_step_does_not_allocate() {
    let mut controller = tact_testkit::wam_superposition(tact_testkit::wam_params());
    let q = [0.1, 0.6, -0.2, 1.7, 0.1, 0.3, 0.2];
    let qd = [0.1, -0.1, 0.2, 0.1, -0.2, 0.3, 0.1];
    let mut tau = [0.0; 7];
    let before = alloc::allocations();
    let mut checksum = 0.0;
    for k in 0..3000 {
        let time = k as f64 * 1e-3;
        // 30 Hz motion capture with a dropout in the middle, and one NaN input.
        let head = (k % 33 == 0 && !(1000..1500).contains(&k))
            .then(|| tact_testkit::head_at(time, [0.5, 0.3 + 1e-4 * k as f64, 0.9], 3.0));
        let qd_k = if k == 2000 { [f64::NAN; 7] } else { qd };
        let input = CycleInput {
            time,
            q: &q,
            qd: &qd_k,
            head,
        };
        controller.step(&input, &mut tau);
        checksum += tau[1];
    }
    let made = alloc::allocations() - before;
    assert!(checksum.is_finite());
    assert_eq!(made, 0, "{made} allocations in 3000 control steps");

    /// Sums the first joint's torque.
    struct Sum(f64);
    impl CycleObserver<Superposition> for Sum {
        fn after(&mut self, _c: &Superposition, _input: &CycleInput<'_>, torques: &[f64]) {
            self.0 += torques[0];
        }
    }
    let mut observed = Observed::new(controller, Sum(0.0));
    let before = alloc::allocations();
    for k in 3000..3300 {
        let input = CycleInput {
            time: k as f64 * 1e-3,
            q: &q,
            qd: &qd,
            head: None,
        };
        observed.step(&input, &mut tau);
    }
    let made = alloc::allocations() - before;
    assert!(observed.observer().0.is_finite());
    assert_eq!(made, 0, "{made} allocations in 300 observed control steps");
    let before = alloc::allocations();
    let v: Vec<u8> = std::hint::black_box(Vec::with_capacity(8));
    assert!(
        alloc::allocations() > before && v.capacity() >= 8,
        "the counter sees allocations"
    );
}
