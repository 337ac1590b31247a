//! The per-cycle evaluation API allocates nothing: counted with a global allocator, on the test's own thread.

use tact_skill::{Blend, LearnParams, PhaseClock, Task, learn};

#[global_allocator]
static GLOBAL: tact_alloc_count::CountingAllocator = tact_alloc_count::CountingAllocator;

#[test]
fn the_control_loop_api_does_not_allocate() {
    let demos = tact_skill::synthetic::generate(Task::Ironing, 7, 1).unwrap();
    let m = learn(&demos, &LearnParams::with_states(8)).unwrap();
    let mut clock = PhaseClock::new(m.alpha(), 0.001).unwrap();
    let (mut x, mut v) = ([0.5, -0.06, 0.25], [0.0; 3]);
    let (mut a, mut k, mut s, mut mu) = ([0.0; 3], [0.0; 9], [0.0; 9], [0.0; 3]);
    let mut h = [0.0; 8];
    let mut sum = 0.0;
    let before = tact_alloc_count::allocations();
    for step in 0..5000 {
        let t = clock.time();
        m.desired_acceleration(t, &x, &v, &mut a).unwrap();
        m.desired_acceleration_with(Blend::Mixed, t, &x, &v, &mut a)
            .unwrap();
        m.weights_into(t, &mut h).unwrap();
        m.stiffness_at(t, &mut k).unwrap();
        m.covariance_at(t, &mut s).unwrap();
        m.attractor_at(t, &mut mu).unwrap();
        let q = m.orientation_at(t).unwrap();
        sum += q[1] + k[8] + s[0] + h[0] + mu[0];
        for d in 0..3 {
            v[d] += a[d] * 0.001;
            x[d] += v[d] * 0.001;
        }
        clock.advance_at(if step % 2 == 0 {
            m.alpha()
        } else {
            0.5 * m.alpha()
        });
    }
    let after = tact_alloc_count::allocations();
    assert_eq!(after - before, 0, "allocations in the control loop");
    // the counter does see an allocation on this thread
    let boxed = std::hint::black_box(Box::new(sum));
    assert!(tact_alloc_count::allocations() > after && boxed.is_finite());
    assert!(sum.is_finite());
}
