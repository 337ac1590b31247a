//! Rigid-body algorithms of tact-robot beside MuJoCo's on the same WAM model and state.
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{DMatrix, Point3, Vector3};
use std::hint::black_box;
use tact::robot::{RobotData, collision, crba, factor, jacobian, kinematics, rnea, wam};
use tact::sim::mujoco_rs::mujoco_c;

const Q: [f64; 7] = [0.3, 0.8, -0.5, 1.57, 0.4, -0.7, 0.2];
const QD: [f64; 7] = [0.2, -0.3, 0.5, 0.4, -1.0, 1.2, 0.8];
const QDD: [f64; 7] = [1.0, -0.5, 0.3, 0.8, -2.0, 1.5, 0.5];

fn robot(c: &mut Criterion) {
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    let tool = model.link_index(wam::TOOL_LINK).unwrap();
    let mut jac = DMatrix::zeros(6, 7);
    let head = Point3::new(0.6, 0.3, 0.9);
    let mut g = c.benchmark_group("wam");
    g.bench_function("tact rnea (with kinematics)", |b| {
        b.iter(|| {
            rnea::rnea(
                &model,
                &mut data,
                black_box(&Q),
                black_box(&QD),
                black_box(&QDD),
            )[0]
        })
    });
    // Positions precomputed, as for mj_rne below: the first call runs the position stage, the loop reuses it.
    rnea::rnea(&model, &mut data, &Q, &QD, &QDD);
    g.bench_function("tact rnea (positions precomputed)", |b| {
        b.iter(|| {
            rnea::rnea_at_current_kinematics(&model, &mut data, black_box(&QD), black_box(&QDD))[0]
        })
    });
    g.bench_function("tact kinematics", |b| {
        b.iter(|| {
            kinematics::forward_kinematics(&model, &mut data, black_box(&Q));
            data.link_in_world(tool).translation.vector.x
        })
    });
    g.bench_function("tact rnea with two external wrenches", |b| {
        b.iter(|| {
            kinematics::forward_kinematics(&model, &mut data, black_box(&Q));
            data.clear_external_wrenches();
            data.add_force_at_point(
                &model,
                tool,
                &Vector3::new(1.0, 2.0, 3.0),
                &Point3::new(0.5, 0.0, 0.8),
            );
            data.add_force_at_point(
                &model,
                4,
                &Vector3::new(-3.0, 0.0, 1.0),
                &Point3::new(0.2, 0.1, 0.9),
            );
            rnea::rnea(
                &model,
                &mut data,
                black_box(&Q),
                black_box(&QD),
                black_box(&QDD),
            )[0]
        })
    });
    g.bench_function("tact crba", |b| {
        b.iter(|| crba::mass_matrix(&model, &mut data, black_box(&Q))[(0, 0)])
    });
    g.bench_function("tact crba + factor", |b| {
        b.iter(|| {
            crba::mass_matrix(&model, &mut data, black_box(&Q));
            factor::factor_mass_matrix(&model, &mut data)
        })
    });
    // Positions precomputed, as for mj_crb below (the first call runs the position stage).
    kinematics::forward_kinematics(&model, &mut data, &Q);
    crba::mass_matrix_at_current_kinematics(&model, &mut data);
    g.bench_function("tact crba (positions precomputed)", |b| {
        b.iter(|| crba::mass_matrix_at_current_kinematics(&model, &mut data)[(0, 0)])
    });
    g.bench_function("tact crba + factor (positions precomputed)", |b| {
        b.iter(|| {
            crba::mass_matrix_at_current_kinematics(&model, &mut data);
            factor::factor_mass_matrix(&model, &mut data)
        })
    });
    g.bench_function("tact factor", |b| {
        b.iter(|| factor::factor_mass_matrix(&model, &mut data))
    });
    // The dynamics of one mode (b) cycle after its kinematics: mode (a)'s torque (q̈ = 0, wrenches),
    // h and M with its factor, through the shared kinematics and through the old entry points.
    let zeros = [0.0; 7];
    g.bench_function("tact cycle dynamics, shared kinematics", |b| {
        b.iter(|| {
            kinematics::forward_velocities(&model, &mut data, black_box(&Q), black_box(&QD));
            let t = rnea::rnea_with_kinematics(&model, &mut data, &zeros)[0];
            let h = rnea::bias_forces_with_kinematics(&model, &mut data)[0];
            crba::mass_matrix_at_current_kinematics(&model, &mut data);
            factor::factor_mass_matrix(&model, &mut data);
            t + h
        })
    });
    g.bench_function("tact cycle dynamics, separate passes", |b| {
        b.iter(|| {
            kinematics::forward_velocities(&model, &mut data, black_box(&Q), black_box(&QD));
            let t = rnea::rnea_at_current_kinematics(&model, &mut data, &QD, &zeros)[0];
            let h = rnea::bias_forces_at_current_kinematics(&model, &mut data, &QD)[0];
            crba::mass_matrix_at_current_kinematics(&model, &mut data);
            factor::factor_mass_matrix(&model, &mut data);
            t + h
        })
    });
    g.bench_function("tact kinematics + tool jacobian", |b| {
        b.iter(|| {
            kinematics::forward_kinematics(&model, &mut data, black_box(&Q));
            jacobian::jacobian_at_point(&model, &data, tool, &Point3::origin(), &mut jac);
            jac[(0, 0)]
        })
    });
    g.bench_function("tact closest point (10 shapes, kinematics included)", |b| {
        b.iter(|| {
            kinematics::forward_kinematics(&model, &mut data, black_box(&Q));
            collision::closest_point(&model, &mut data, black_box(&head), 0.02)
                .unwrap()
                .distance
        })
    });

    let mj = tact::sim::load_wam().unwrap();
    let mut md = mj.make_data();
    md.qpos_mut().copy_from_slice(&Q);
    md.qvel_mut().copy_from_slice(&QD);
    md.forward();
    md.qacc_mut().copy_from_slice(&QDD);
    let mut out = [0.0; 7];
    g.bench_function("mujoco mj_rne (positions precomputed)", |b| {
        b.iter(|| unsafe {
            mujoco_c::mj_rne(mj.ffi(), md.ffi_mut(), 1, out.as_mut_ptr());
            black_box(out[0])
        })
    });
    g.bench_function("mujoco mj_kinematics + mj_comPos + mj_rne", |b| {
        b.iter(|| unsafe {
            mujoco_c::mj_kinematics(mj.ffi(), md.ffi_mut());
            mujoco_c::mj_comPos(mj.ffi(), md.ffi_mut());
            mujoco_c::mj_rne(mj.ffi(), md.ffi_mut(), 1, out.as_mut_ptr());
            black_box(out[0])
        })
    });
    g.bench_function("mujoco mj_crb (positions precomputed)", |b| {
        b.iter(|| unsafe {
            mujoco_c::mj_crb(mj.ffi(), md.ffi_mut());
            black_box(md.ffi().M.read())
        })
    });
    g.bench_function("mujoco mj_crb + mj_factorM (positions precomputed)", |b| {
        b.iter(|| unsafe {
            mujoco_c::mj_crb(mj.ffi(), md.ffi_mut());
            mujoco_c::mj_factorM(mj.ffi(), md.ffi_mut());
            black_box(md.ffi().qLD.read())
        })
    });
    g.bench_function("mujoco mj_factorM", |b| {
        b.iter(|| unsafe {
            mujoco_c::mj_factorM(mj.ffi(), md.ffi_mut());
            black_box(md.ffi().qLD.read())
        })
    });
    g.bench_function(
        "mujoco mj_kinematics + mj_comPos + mj_crb + mj_factorM",
        |b| {
            b.iter(|| unsafe {
                mujoco_c::mj_kinematics(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_comPos(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_crb(mj.ffi(), md.ffi_mut());
                mujoco_c::mj_factorM(mj.ffi(), md.ffi_mut());
                black_box(md.ffi().qLD.read())
            })
        },
    );
    g.finish();
}

criterion_group!(benches, robot);
criterion_main!(benches);
