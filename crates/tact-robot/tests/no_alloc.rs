//! After set-up, kinematics, Jacobians, RNEA, CRBA and the closest point make no heap allocation.

use nalgebra::{DMatrix, Point3, Vector3};
use tact_robot::{RobotData, collision, crba, jacobian, kinematics, rnea, wam};

#[global_allocator]
static GLOBAL: tact_alloc_count::CountingAllocator = tact_alloc_count::CountingAllocator;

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
    let before = tact_alloc_count::allocations();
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
    let made = tact_alloc_count::allocations() - before;
    assert!(checksum.is_finite());
    assert_eq!(made, 0, "{made} allocations in 100 cycles");
    // The counter does see allocations.
    let before = tact_alloc_count::allocations();
    let v: Vec<u8> = std::hint::black_box(Vec::with_capacity(64));
    assert!(tact_alloc_count::allocations() > before && v.capacity() >= 64);
}
