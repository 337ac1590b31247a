//! After set-up, kinematics, Jacobians, RNEA, CRBA and the closest point make no heap allocation.
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::{DMatrix, Point3, Vector3};
use tact_robot::{RobotData, collision, crba, jacobian, kinematics, rnea, wam};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn the_algorithms_do_not_allocate() {
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    let mut jac = DMatrix::zeros(6, model.dof_count());
    let tool = model.link_index(wam::TOOL_LINK).unwrap();
    let q = [0.2, 0.5, -0.3, 1.2, 0.1, -0.4, 0.3];
    let qd = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6, -0.7];
    let qdd = [1.0, -1.0, 0.5, 0.2, -0.3, 0.1, 0.0];
    let head = Point3::new(0.6, 0.2, 0.8);
    let before = allocations();
    let mut checksum = 0.0;
    for _ in 0..100 {
        kinematics::forward_velocities(&model, &mut data, &q, &qd);
        jacobian::jacobian_at_point(&model, &data, tool, &Point3::origin(), &mut jac);
        let (a, _) = jacobian::point_bias_acceleration(&data, tool, &Point3::origin());
        let c = collision::closest_point(&model, &mut data, &head, 0.02).unwrap();
        data.clear_external_wrenches();
        data.add_force_at_point(
            &model,
            c.link,
            &Vector3::new(1.0, 2.0, 3.0),
            &c.point_in_world,
        );
        checksum += rnea::rnea(&model, &mut data, &q, &qd, &qdd)[0];
        checksum += crba::mass_matrix(&model, &mut data, &q)[(0, 0)];
        checksum += rnea::bias_forces(&model, &mut data, &q, &qd)[1];
        checksum += rnea::gravity_torques(&model, &mut data, &q)[1] + a.x + c.distance;
    }
    let made = allocations() - before;
    assert!(checksum.is_finite());
    assert_eq!(made, 0, "{made} allocations in 100 cycles");
    // The counter does see allocations.
    let before = allocations();
    let v: Vec<u8> = std::hint::black_box(Vec::with_capacity(64));
    assert!(allocations() > before && v.capacity() >= 64);
}
