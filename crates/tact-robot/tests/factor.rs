//! The LᵀDL factorisation of M against dense Cholesky solves and M⁻¹(M v) = v, on the WAM (a chain)
//! and on a branched tree with prismatic, fixed and massless links (the sparse path); and the CRBA of
//! the tree against M's columns from RNEA.
use nalgebra::{DMatrix, DVector};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use tact_robot::{ModelOptions, RobotData, RobotModel, crba, factor, rnea, urdf, wam};

/// Two branches from the base, a prismatic joint, a massive link on a fixed joint, a massless frame.
const TREE: &str = r#"<robot name="tree">
<link name="base"/>
<link name="a1"><inertial><origin xyz="0.1 0 0.2" rpy="0.3 0 0.2"/><mass value="3"/><inertia ixx="0.05" ixy="0.001" ixz="0" iyy="0.04" iyz="0.002" izz="0.03"/></inertial></link>
<link name="a2"><inertial><origin xyz="0 0.05 0.3"/><mass value="2"/><inertia ixx="0.02" ixy="0" ixz="0.001" iyy="0.03" iyz="0" izz="0.01"/></inertial></link>
<link name="a3"><inertial><origin xyz="0 0 0.05"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
<link name="a_tip"/>
<link name="b1"><inertial><mass value="4"/><inertia ixx="0.06" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.06"/></inertial></link>
<link name="b2"><inertial><origin xyz="0.2 0 -0.1"/><mass value="1.5"/><inertia ixx="0.01" ixy="0.002" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial></link>
<link name="b3"><inertial><origin xyz="0 0.1 0"/><mass value="0.8"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.002"/></inertial></link>
<joint name="ja1" type="revolute"><parent link="base"/><child link="a1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="3"/></joint>
<joint name="ja2" type="revolute"><parent link="a1"/><child link="a2"/><origin xyz="0 0 0.4" rpy="1.5707963267948966 0 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="100" velocity="3"/></joint>
<joint name="ja3" type="fixed"><parent link="a2"/><child link="a3"/><origin xyz="0 0 0.5" rpy="0 0.4 0"/></joint>
<joint name="ja_tip" type="fixed"><parent link="a3"/><child link="a_tip"/><origin xyz="0 0 0.1"/></joint>
<joint name="jb1" type="prismatic"><parent link="base"/><child link="b1"/><origin xyz="0.2 0.1 0" rpy="0 0 0.5"/><axis xyz="0.6 0 0.8"/><limit lower="-0.5" upper="0.5" effort="100" velocity="1"/></joint>
<joint name="jb2" type="revolute"><parent link="b1"/><child link="b2"/><origin xyz="0 0.3 0"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="100" velocity="3"/></joint>
<joint name="jb3" type="continuous"><parent link="b2"/><child link="b3"/><origin xyz="0.1 0 0.2" rpy="0.2 -0.3 0.1"/><axis xyz="0 0.6 -0.8"/></joint>
</robot>"#;

fn tree() -> RobotModel {
    let options = ModelOptions {
        armature: Some(vec![0.1, 0.05, 0.0, 0.02, 0.01]),
        ..ModelOptions::default()
    };
    urdf::from_str(TREE, &options).unwrap()
}

fn random_q(model: &RobotModel, rng: &mut StdRng) -> Vec<f64> {
    model
        .limits()
        .iter()
        .map(|l| {
            let (lo, hi) = (l.position_lower.max(-3.0), l.position_upper.min(3.0));
            rng.random_range(lo..=hi)
        })
        .collect()
}

/// Largest |a − b| / max(1, |b|∞).
fn relative(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

/// On random states of `model`: the factor's solve against nalgebra's dense Cholesky, M⁻¹(M v) = v,
/// and the half solve against bᵀ M⁻¹ b.
fn check_solves(model: &RobotModel, seed: u64) -> (f64, f64, f64) {
    let n = model.dof_count();
    let mut data = RobotData::new(model);
    let mut rng = StdRng::seed_from_u64(seed);
    let (mut worst_dense, mut worst_round_trip, mut worst_half) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..500 {
        let q = random_q(model, &mut rng);
        let m: DMatrix<f64> = crba::mass_matrix(model, &mut data, &q).clone();
        assert!(!factor::is_factored(&data));
        assert!(factor::factor_mass_matrix(model, &mut data));
        assert!(factor::is_factored(&data));
        let b: Vec<f64> = (0..n).map(|_| rng.random_range(-10.0..10.0)).collect();

        let mut x = b.clone();
        factor::solve(&data, &mut x);
        let dense = m
            .clone()
            .cholesky()
            .unwrap()
            .solve(&DVector::from_column_slice(&b));
        worst_dense = worst_dense.max(relative(&x, dense.as_slice()));

        let mv = &m * DVector::from_column_slice(&b);
        let mut back = mv.as_slice().to_vec();
        factor::solve(&data, &mut back);
        worst_round_trip = worst_round_trip.max(relative(&back, &b));

        let mut y = b.clone();
        factor::half_solve(&data, &mut y);
        let yy: f64 = y.iter().map(|v| v * v).sum();
        let bmb = DVector::from_column_slice(&b).dot(&dense);
        worst_half = worst_half.max((yy - bmb).abs() / bmb.abs().max(1.0));
    }
    (worst_dense, worst_round_trip, worst_half)
}

#[test]
fn solves_agree_with_dense_cholesky_on_the_wam() {
    let (dense, round_trip, half) = check_solves(&wam::model().unwrap(), 16);
    println!("WAM: vs Cholesky {dense:.1e}, M⁻¹(Mv) − v {round_trip:.1e}, half solve {half:.1e}");
    assert!(dense < 1e-12, "against dense Cholesky: {dense:e}");
    assert!(round_trip < 1e-12, "M⁻¹(M v) − v: {round_trip:e}");
    assert!(half < 1e-12, "half solve: {half:e}");
}

#[test]
fn solves_agree_with_dense_cholesky_on_a_tree() {
    let (dense, round_trip, half) = check_solves(&tree(), 3);
    println!("tree: vs Cholesky {dense:.1e}, M⁻¹(Mv) − v {round_trip:.1e}, half solve {half:.1e}");
    assert!(dense < 1e-12, "against dense Cholesky: {dense:e}");
    assert!(round_trip < 1e-12, "M⁻¹(M v) − v: {round_trip:e}");
    assert!(half < 1e-12, "half solve: {half:e}");
}

#[test]
fn the_factor_reproduces_m() {
    // M = Lᵀ D L, rebuilt from the solves: column j of M⁻¹ from e_j, then (M⁻¹)⁻¹ against M.
    for model in [wam::model().unwrap(), tree()] {
        let n = model.dof_count();
        let mut data = RobotData::new(&model);
        let q = random_q(&model, &mut StdRng::seed_from_u64(7));
        let m = crba::mass_matrix(&model, &mut data, &q).clone();
        assert!(factor::factor_mass_matrix(&model, &mut data));
        let mut inv = DMatrix::zeros(n, n);
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            factor::solve(&data, &mut e);
            inv.set_column(j, &DVector::from_column_slice(&e));
        }
        let product = &m * &inv;
        let err = (product - DMatrix::<f64>::identity(n, n)).amax();
        assert!(err < 1e-11, "{}: M M⁻¹ − 1 = {err:e}", model.name());
    }
}

#[test]
fn the_tree_mass_matrix_is_rnea_column_by_column() {
    // M e_j = τ(q, 0, e_j) − τ(q, 0, 0): the CRBA's tree pattern (zeros across branches) and its
    // prismatic and fixed joints against the Newton-Euler recursion.
    let model = tree();
    let n = model.dof_count();
    let mut data = RobotData::new(&model);
    let mut rng = StdRng::seed_from_u64(11);
    for _ in 0..50 {
        let q = random_q(&model, &mut rng);
        let m = crba::mass_matrix(&model, &mut data, &q).clone();
        let zeros = vec![0.0; n];
        let g = rnea::rnea(&model, &mut data, &q, &zeros, &zeros).clone();
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            let tau = rnea::rnea(&model, &mut data, &q, &zeros, &e).clone();
            for i in 0..n {
                let column = tau[i] - g[i];
                assert!(
                    (m[(i, j)] - column).abs() < 1e-12,
                    "M[{i}][{j}] = {} against RNEA {column}",
                    m[(i, j)]
                );
            }
        }
        // Dofs on different branches do not couple.
        let mut across = 0;
        for i in 0..n {
            for j in 0..n {
                let (li, lj) = (model.dof_link(i), model.dof_link(j));
                if !model.is_ancestor(li, lj) && !model.is_ancestor(lj, li) {
                    assert_eq!(m[(i, j)], 0.0);
                    across += 1;
                }
            }
        }
        assert_eq!(across, 2 * 2 * 3);
    }
}

#[test]
fn a_matrix_that_is_not_positive_definite_is_refused() {
    // A massless chain without armature has M = 0.
    let urdf = r#"<robot name="ghost"><link name="a"/><link name="b"/>
<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint></robot>"#;
    let model = urdf::from_str(urdf, &ModelOptions::default()).unwrap();
    let mut data = RobotData::new(&model);
    crba::mass_matrix(&model, &mut data, &[0.3]);
    assert!(!factor::factor_mass_matrix(&model, &mut data));
    assert!(!factor::is_factored(&data));
    let mut x = [1.0];
    factor::solve(&data, &mut x);
    assert!(x[0].is_nan());
}
