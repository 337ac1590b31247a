//! Bad URDFs are refused with an error that names the element, its line and what was expected.
use tact_robot::{ModelErrorKind, ModelOptions, urdf};

const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

fn chain(extra_links: &str, joints: &str) -> String {
    format!(
        "<robot name=\"r\">\n<link name=\"base\"/>\n<link name=\"a\">{INERTIAL}</link>\n<link name=\"b\">{INERTIAL}</link>\n{extra_links}\n{joints}\n</robot>\n"
    )
}

fn revolute(name: &str, parent: &str, child: &str) -> String {
    format!(
        "<joint name=\"{name}\" type=\"revolute\">\n  <parent link=\"{parent}\"/>\n  <child link=\"{child}\"/>\n  <axis xyz=\"0 0 1\"/>\n  <limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/>\n</joint>"
    )
}

fn error_of(text: &str) -> tact_robot::ModelError {
    urdf::from_str(text, &ModelOptions::default()).expect_err("the model must be refused")
}

#[test]
fn a_valid_chain_loads() {
    let text = chain(
        "",
        &(revolute("j1", "base", "a") + &revolute("j2", "a", "b")),
    );
    let model = urdf::from_str(&text, &ModelOptions::default()).unwrap();
    assert_eq!(model.dof_count(), 2);
    assert_eq!(model.link_count(), 3);
}

#[test]
fn missing_parent_link_is_named() {
    let text = chain(
        "",
        &(revolute("j1", "base", "a") + &revolute("j2", "nowhere", "b")),
    );
    let e = error_of(&text);
    assert_eq!(
        e.kind,
        ModelErrorKind::MissingLink {
            link: "nowhere".into()
        }
    );
    assert_eq!(e.element, "joint 'j2'");
    let line = text
        .lines()
        .position(|l| l.contains("name=\"j2\""))
        .unwrap()
        + 1;
    assert_eq!(e.line, Some(line));
    assert!(e.to_string().contains("<string>:"), "{e}");
    assert!(
        e.to_string()
            .contains("link 'nowhere', which is not defined"),
        "{e}"
    );
}

#[test]
fn a_link_with_two_parents_is_a_loop() {
    let joints =
        revolute("j1", "base", "a") + &revolute("j2", "a", "b") + &revolute("j3", "base", "b");
    let e = error_of(&chain("", &joints));
    assert!(
        matches!(e.kind, ModelErrorKind::KinematicLoop { .. }),
        "{e}"
    );
    assert_eq!(e.element, "joint 'j3'");
    assert!(
        e.to_string()
            .contains("child of both joint 'j2' and joint 'j3'"),
        "{e}"
    );
}

#[test]
fn a_cycle_of_joints_is_a_loop() {
    // base is the root; a and b form a cycle that the root cannot reach.
    let joints = revolute("j1", "a", "b") + &revolute("j2", "b", "a");
    let e = error_of(&chain("", &joints));
    assert!(
        matches!(e.kind, ModelErrorKind::KinematicLoop { .. }),
        "{e}"
    );
}

#[test]
fn floating_joint_is_refused() {
    let floating =
        "<joint name=\"free\" type=\"floating\"><parent link=\"a\"/><child link=\"b\"/></joint>";
    let e = error_of(&chain("", &(revolute("j1", "base", "a") + floating)));
    assert_eq!(
        e.kind,
        ModelErrorKind::UnsupportedJoint {
            joint_type: "floating".into()
        }
    );
    assert_eq!(e.element, "joint 'free'");
    assert!(
        e.to_string()
            .contains("expected revolute, continuous, prismatic or fixed"),
        "{e}"
    );
}

#[test]
fn nan_in_an_inertia_is_refused() {
    let bad = r#"<link name="c"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="NaN" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>"#;
    let text = chain(
        bad,
        &(revolute("j1", "base", "a") + &revolute("j2", "a", "b") + &revolute("j3", "b", "c")),
    );
    let e = error_of(&text);
    assert_eq!(
        e.kind,
        ModelErrorKind::NotFinite {
            field: "inertial inertia ixz".into()
        }
    );
    assert_eq!(e.element, "link 'c'");
    let line = text.lines().position(|l| l.contains("name=\"c\"")).unwrap() + 1;
    assert_eq!(e.line, Some(line));
}

#[test]
fn an_inertia_that_is_not_positive_definite_is_refused() {
    // Eigenvalues of [[0.1, 0.2, 0], [0.2, 0.1, 0], [0, 0, 0.1]] are 0.3, 0.1 and -0.1.
    let bad = r#"<link name="c"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0.2" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>"#;
    let text = chain(
        bad,
        &(revolute("j1", "base", "a") + &revolute("j2", "a", "b") + &revolute("j3", "b", "c")),
    );
    let e = error_of(&text);
    assert!(matches!(e.kind, ModelErrorKind::BadInertia { .. }), "{e}");
    assert_eq!(e.element, "link 'c'");
    assert!(e.to_string().contains("positive definite"), "{e}");
}

#[test]
fn a_negative_mass_is_refused() {
    let bad = r#"<link name="c"><inertial><mass value="-2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>"#;
    let text = chain(
        bad,
        &(revolute("j1", "base", "a") + &revolute("j2", "a", "b") + &revolute("j3", "b", "c")),
    );
    assert!(matches!(
        error_of(&text).kind,
        ModelErrorKind::BadInertia { .. }
    ));
}

#[test]
fn malformed_xml_names_the_file() {
    let dir = std::env::temp_dir().join(format!("tact-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("broken.urdf");
    std::fs::write(&path, "<robot name=\"r\"><link name=\"a\"></robot>").unwrap();
    let e = urdf::from_file(&path, &ModelOptions::default()).unwrap_err();
    assert!(matches!(e.kind, ModelErrorKind::Parse(_)), "{e}");
    assert!(
        e.to_string().starts_with(&path.display().to_string()),
        "{e}"
    );
    let missing = urdf::from_file(dir.join("absent.urdf"), &ModelOptions::default()).unwrap_err();
    assert!(matches!(missing.kind, ModelErrorKind::Io(_)), "{missing}");
}

#[test]
fn limits_with_lower_above_upper_are_refused() {
    let j = "<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/><limit lower=\"1\" upper=\"-1\" effort=\"1\" velocity=\"1\"/></joint>";
    let e = error_of(&chain("", &(j.to_string() + &revolute("j2", "a", "b"))));
    assert!(matches!(e.kind, ModelErrorKind::BadLimit { .. }), "{e}");
}

#[test]
fn wrong_armature_length_is_refused() {
    let text = chain(
        "",
        &(revolute("j1", "base", "a") + &revolute("j2", "a", "b")),
    );
    let options = ModelOptions {
        armature: Some(vec![0.1; 3]),
        ..ModelOptions::default()
    };
    let e = urdf::from_str(&text, &options).unwrap_err();
    assert!(
        e.to_string().contains("armature has 3 entries, expected 2"),
        "{e}"
    );
}

#[test]
fn mesh_collision_is_refused_unless_ignored() {
    let mesh = r#"<link name="c"><collision><geometry><mesh filename="c.stl"/></geometry></collision></link>"#;
    let text = chain(
        mesh,
        &(revolute("j1", "base", "a") + &revolute("j2", "a", "b") + &revolute("j3", "b", "c")),
    );
    let e = error_of(&text);
    assert!(
        matches!(e.kind, ModelErrorKind::UnsupportedGeometry { .. }),
        "{e}"
    );
    let ignore = ModelOptions {
        mesh_collision: tact_robot::MeshCollision::Ignore,
        ..ModelOptions::default()
    };
    let model = urdf::from_str(&text, &ignore).unwrap();
    assert_eq!(model.collision_shapes().len(), 0);
}

/// Found by tact-fuzz (issue 14): a finite inertia near f64::MAX whose rotated tensor is ∞, and an
/// origin whose kinematics overflow, are refused by name.
#[test]
fn magnitudes_that_overflow_the_dynamics_are_refused() {
    let huge = r#"<inertial><origin rpy="0 1.57 0.3"/><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="1e308" iyz="0" izz="0.1"/></inertial>"#;
    let text = chain(
        &format!("<link name=\"c\">{huge}</link>"),
        &(revolute("j1", "base", "a") + &revolute("j2", "a", "b") + &revolute("j3", "b", "c")),
    );
    let e = error_of(&text);
    assert!(
        matches!(&e.kind, ModelErrorKind::TooLarge { field, .. } if field == "inertial inertia iyy"),
        "{e}"
    );
    assert_eq!(e.element, "link 'c'");
    let far = revolute("j1", "base", "a").replace("<axis", "<origin xyz=\"1e300 0 0\"/>\n  <axis");
    let e = error_of(&chain("", &(far + &revolute("j2", "a", "b"))));
    assert!(matches!(e.kind, ModelErrorKind::TooLarge { .. }), "{e}");
    assert!(e.to_string().contains("beyond ±1e9"), "{e}");
}
