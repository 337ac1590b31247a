//! Every kind of bad input gives its own error variant, naming the file, the line and (where one column is at
//! fault) the column; nothing panics.
use std::path::PathBuf;

use tact_skill::demos_io::{parse_demos, read_demos, read_demos_files};
use tact_skill::{Demonstration, LearnParams, SkillError, SkillModel, learn};

const F: &str = "demos.csv";

fn parse_err(text: &str) -> SkillError {
    parse_demos(text, F).expect_err("must be refused")
}

fn tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tact-skill-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn empty_file() {
    for text in ["", "\n\n", "# only a comment\n"] {
        let e = parse_err(text);
        assert!(
            matches!(&e, SkillError::EmptyFile { file } if file == F),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("demos.csv:1:"), "{e}");
    }
    let p = tmp("empty.csv", "");
    let e = read_demos(&p).unwrap_err();
    assert!(
        matches!(&e, SkillError::EmptyFile { file } if file.ends_with("empty.csv")),
        "{e:?}"
    );
    let e = read_demos("/nonexistent/dir/demos.csv").unwrap_err();
    assert!(
        matches!(&e, SkillError::Io { file, .. } if file == "/nonexistent/dir/demos.csv"),
        "{e:?}"
    );
}

#[test]
fn header_without_samples() {
    let e = parse_err("demo,t,x,y\n");
    assert!(matches!(e, SkillError::NoSamples { line: 1, .. }), "{e:?}");
}

#[test]
fn single_sample() {
    let e = parse_err("demo,t,x,y\n1,0,0,0\n1,0.01,1,1\n2,0,0,0\n");
    assert!(
        matches!(&e, SkillError::SingleSample { file, line: 4, demo } if file == F && demo == "2"),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("demos.csv:4: demo `2` has a single sample"),
        "{e}"
    );
    let e = Demonstration::new("d", 2, 0.01, vec![0.0, 0.0]).unwrap_err();
    assert!(matches!(e, SkillError::SingleSample { .. }), "{e:?}");
}

#[test]
fn demos_of_different_dimensions() {
    // in one file: a 2-D row in a 3-D file
    let e = parse_err("demo,t,x,y,z\n1,0,0,0,0\n1,0.01,0,0,0\n2,0,0,0\n2,0.01,0,0\n");
    assert!(
        matches!(
            e,
            SkillError::FieldCount {
                line: 4,
                expected: 5,
                found: 4,
                ..
            }
        ),
        "{e:?}"
    );
    // across files
    let a = tmp("three.csv", "demo,t,x,y,z\n1,0,0,0,0\n1,0.01,0,0,0\n");
    let b = tmp("two.csv", "demo,t,x,y\n\n7,0,0,0\n7,0.01,0,0\n");
    let e = read_demos_files(&[a, b]).unwrap_err();
    assert!(
        matches!(&e, SkillError::DimensionMismatch { file, line: 3, expected: 3, found: 2, demo } if file.ends_with("two.csv") && demo == "7"),
        "{e:?}"
    );
    // in memory
    let d3 = Demonstration::new("a", 3, 0.01, vec![0.0; 9]).unwrap();
    let d2 = Demonstration::new("b", 2, 0.01, vec![0.0; 6]).unwrap();
    let e = learn(&[d3, d2], &LearnParams::with_states(1)).unwrap_err();
    assert!(
        matches!(
            e,
            SkillError::DimensionMismatch {
                expected: 3,
                found: 2,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn nan_and_inf() {
    let e = parse_err("demo,t,x,y\n1,0,0,0\n1,0.01,NaN,0\n");
    assert!(
        matches!(&e, SkillError::NonFinite { line: 3, column, position: 3, .. } if column == "x"),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("demos.csv:3: column `x` (position 3)"),
        "{e}"
    );
    let e = parse_err("demo,t,x,y,z,qw,qx,qy,qz\n1,0,0,0,0,1,0,0,0\n1,0.01,0,0,inf,1,0,0,0\n");
    assert!(
        matches!(&e, SkillError::NonFinite { line: 3, column, position: 5, .. } if column == "z"),
        "{e:?}"
    );
    let e = parse_err("demo,t,x,y\n1,-inf,0,0\n1,0.01,0,0\n");
    assert!(
        matches!(&e, SkillError::NonFinite { line: 2, column, .. } if column == "t"),
        "{e:?}"
    );
    let e = Demonstration::new("d", 2, 0.01, vec![0.0, 0.0, f64::NAN, 0.0]).unwrap_err();
    assert!(matches!(e, SkillError::NonFinite { .. }), "{e:?}");
}

#[test]
fn time_that_does_not_increase() {
    let e = parse_err("demo,t,x,y\n1,0,0,0\n1,0.01,0,0\n1,0.01,0,0\n");
    assert!(
        matches!(&e, SkillError::NonIncreasingTime { line: 4, demo, .. } if demo == "1"),
        "{e:?}"
    );
    let e = parse_err("demo,t,x,y\n1,0.02,0,0\n1,0.01,0,0\n");
    assert!(
        matches!(e, SkillError::NonIncreasingTime { line: 3, .. }),
        "{e:?}"
    );
}

#[test]
fn irregular_sampling_and_inconsistent_periods() {
    let e = parse_err("demo,t,x,y\n1,0,0,0\n1,0.01,0,0\n1,0.02,0,0\n1,0.1,0,0\n1,0.11,0,0\n");
    assert!(
        matches!(e, SkillError::IrregularSampling { line: 5, .. }),
        "{e:?}"
    );
    let demos = parse_demos(
        "demo,t,x,y\na,0,0,0\na,0.01,1,0\na,0.02,2,0\nb,0,0,0\nb,0.02,1,0\nb,0.04,2,0\n",
        F,
    )
    .unwrap();
    let e = learn(&demos, &LearnParams::with_states(2)).unwrap_err();
    assert!(
        matches!(&e, SkillError::InconsistentSamplePeriod { line: 2, demo, .. } if demo == "a"),
        "{e:?}"
    );
}

#[test]
fn k_below_one() {
    let demos = parse_demos("demo,t,x,y\n1,0,0,0\n1,0.01,1,0\n", F).unwrap();
    let e = learn(&demos, &LearnParams::with_states(0)).unwrap_err();
    assert!(
        matches!(&e, SkillError::TooFewStates { file, states: 0 } if file == F),
        "{e:?}"
    );
    assert!(e.to_string().starts_with("demos.csv: K = 0"), "{e}");
}

#[test]
fn k_larger_than_the_samples_of_a_demo() {
    let text = "demo,t,x,y\n1,0,0,0\n1,0.01,1,0\n1,0.02,2,0\n1,0.03,3,0\n# short one\nshort,0,0,0\nshort,0.01,1,0\nshort,0.02,2,0\n";
    let p = tmp("short.csv", text);
    let demos = read_demos(&p).unwrap();
    let e = learn(&demos, &LearnParams::with_states(4)).unwrap_err();
    assert!(
        matches!(&e, SkillError::TooManyStates { file, line: 7, demo, states: 4, samples: 3 } if file.ends_with("short.csv") && demo == "short"),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("short.csv:7: K = 4 states but demo `short` has only 3 samples"),
        "{e}"
    );
    assert!(learn(&demos, &LearnParams::with_states(3)).is_ok());
}

#[test]
fn unknown_missing_and_duplicate_columns() {
    let e = parse_err("demo,t,x,y,w\n");
    assert!(
        matches!(&e, SkillError::UnknownColumn { line: 1, column, position: 5, .. } if column == "w"),
        "{e:?}"
    );
    let e = parse_err("# comment\ndemo,t,x\n1,0,0\n");
    assert!(
        matches!(&e, SkillError::MissingColumn { line: 2, column, .. } if column == "y"),
        "{e:?}"
    );
    let e = parse_err("demo,t,x,y,z,vx,vy\n");
    assert!(
        matches!(&e, SkillError::MissingColumn { column, .. } if column == "vz"),
        "{e:?}"
    );
    let e = parse_err("demo,t,x,y,vz\n");
    assert!(
        matches!(&e, SkillError::MissingColumn { column, .. } if column == "z"),
        "{e:?}"
    );
    let e = parse_err("demo,t,x,y,qw,qx,qy\n");
    assert!(
        matches!(&e, SkillError::MissingColumn { column, .. } if column == "qz"),
        "{e:?}"
    );
    let e = parse_err("demo,t,x,y,x\n");
    assert!(
        matches!(&e, SkillError::DuplicateColumn { column, position: 5, .. } if column == "x"),
        "{e:?}"
    );
    let e = parse_err("run,demo,t,x,y\n");
    assert!(
        matches!(&e, SkillError::DuplicateColumn { position: 2, .. }),
        "{e:?}"
    );
}

#[test]
fn not_a_number_non_contiguous_and_not_unit_quaternion() {
    let e = parse_err("demo,t,x,y\n1,0,0,0\n1,0.01,abc,0\n");
    assert!(
        matches!(&e, SkillError::NotANumber { line: 3, column, position: 3, text, .. } if column == "x" && text == "abc"),
        "{e:?}"
    );
    let e = parse_err("demo,t,x,y\n1,0,0,0\n1,0.01,0,0\n2,0,0,0\n2,0.01,0,0\n1,0.02,0,0\n");
    assert!(
        matches!(&e, SkillError::DemoNotContiguous { line: 6, demo, .. } if demo == "1"),
        "{e:?}"
    );
    let e = parse_err("demo,t,x,y,qw,qx,qy,qz\n1,0,0,0,1,0,0,0\n1,0.01,0,0,0.5,0,0,0\n");
    assert!(
        matches!(e, SkillError::NotUnitQuaternion { line: 3, .. }),
        "{e:?}"
    );
}

#[test]
fn columns_in_any_order_and_recorded_derivatives_are_read() {
    let d = parse_demos(
        "t,y,x,demo,vy,vx,ay,ax\n0,1,2,a,0.5,0.25,9,8\n0.01,1,2,a,0.5,0.25,9,8\n0.02,1,2,a,0.5,0.25,9,8\n",
        F,
    )
    .unwrap();
    assert_eq!(d.len(), 1);
    assert_eq!(d[0].position(), &[2.0, 1.0, 2.0, 1.0, 2.0, 1.0]);
    assert_eq!(d[0].recorded_velocity().unwrap()[..2], [0.25, 0.5]);
    assert_eq!(d[0].recorded_acceleration().unwrap()[..2], [8.0, 9.0]);
    assert!((d[0].dt() - 0.01).abs() < 1e-15);
    assert_eq!(d[0].origin.line, 2);
}

fn model_json() -> serde_json::Value {
    let demos = tact_skill::synthetic::generate(tact_skill::Task::Tray, 3, 1).unwrap();
    let m = learn(&demos, &LearnParams::with_states(3)).unwrap();
    serde_json::from_str(&m.to_json()).unwrap()
}

fn load_err(v: &serde_json::Value) -> SkillError {
    SkillModel::from_json(&v.to_string(), "model.json").expect_err("must be refused")
}

#[test]
fn model_with_wrong_shapes() {
    let mut v = model_json();
    v["mu"][1] = serde_json::json!([0.1, 0.2]);
    let e = load_err(&v);
    assert!(
        matches!(&e, SkillError::ModelShape { file, field, .. } if file == "model.json" && field == "mu[1]"),
        "{e:?}"
    );
    assert!(
        e.to_string().starts_with("model.json: field `mu[1]`"),
        "{e}"
    );
    let mut v = model_json();
    v["sigma"].as_array_mut().unwrap().pop();
    assert!(matches!(&load_err(&v), SkillError::ModelShape { field, .. } if field == "sigma"));
    let mut v = model_json();
    v["stiffness"][0][2] = serde_json::json!("x");
    assert!(
        matches!(&load_err(&v), SkillError::ModelShape { field, .. } if field == "stiffness[0][2]")
    );
    let mut v = model_json();
    v["orientation"][2] = serde_json::json!([1.0, 0.0, 0.0]);
    assert!(
        matches!(&load_err(&v), SkillError::ModelShape { field, .. } if field == "orientation[2]")
    );
    let mut v = model_json();
    v.as_object_mut().unwrap().remove("time_centres");
    assert!(
        matches!(&load_err(&v), SkillError::ModelShape { field, .. } if field == "time_centres")
    );
    let mut v = model_json();
    v["dim"] = serde_json::json!(4);
    assert!(matches!(&load_err(&v), SkillError::ModelShape { field, .. } if field == "dim"));
}

#[test]
fn model_with_a_non_symmetric_covariance_or_non_finite_numbers() {
    let mut v = model_json();
    let x = v["sigma"][2][0][1].as_f64().unwrap();
    v["sigma"][2][0][1] = serde_json::json!(x + 1e-3);
    let e = load_err(&v);
    assert!(
        matches!(&e, SkillError::ModelNotSymmetric { field, state: 2, .. } if field == "sigma[2]"),
        "{e:?}"
    );
    let mut v = model_json();
    v["stiffness"][1][0][2] = serde_json::json!(17.0);
    assert!(
        matches!(&load_err(&v), SkillError::ModelNotSymmetric { field, .. } if field == "stiffness[1]")
    );
    let mut v = model_json();
    v["stiffness"][0][1][1] = serde_json::Value::Null; // how serde_json writes NaN
    let e = load_err(&v);
    assert!(
        matches!(&e, SkillError::ModelNonFinite { field, .. } if field == "stiffness[0][1][1]"),
        "{e:?}"
    );
    let mut v = model_json();
    v["sigma"][0] = serde_json::json!([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    assert!(matches!(&load_err(&v), SkillError::ModelInvalid { field, .. } if field == "sigma[0]"));
    let e = SkillModel::from_json("{ not json", "model.json").unwrap_err();
    assert!(
        matches!(&e, SkillError::ModelJson { file, .. } if file == "model.json"),
        "{e:?}"
    );
    let e = SkillModel::from_json("{\"mu\": 1e999}", "model.json").unwrap_err();
    assert!(matches!(e, SkillError::ModelJson { .. }), "{e:?}");
    let e = SkillModel::load("/nonexistent/model.json").unwrap_err();
    assert!(matches!(e, SkillError::Io { .. }), "{e:?}");
}

#[test]
fn bad_parameters() {
    let d = Demonstration::new("d", 2, 0.01, vec![0.0, 0.0, 1.0, 1.0, 2.0, 2.0]).unwrap();
    for p in [
        LearnParams {
            kp: 0.0,
            ..LearnParams::with_states(1)
        },
        LearnParams {
            kp_max: 50.0,
            ..LearnParams::with_states(1)
        },
        LearnParams {
            reg: -1.0,
            ..LearnParams::with_states(1)
        },
        LearnParams {
            alpha: 200.0,
            ..LearnParams::with_states(1)
        },
        LearnParams {
            kv: f64::NAN,
            ..LearnParams::with_states(1)
        },
    ] {
        let e = learn(std::slice::from_ref(&d), &p).unwrap_err();
        assert!(
            matches!(e, SkillError::InvalidParameter { .. }),
            "{p:?}: {e:?}"
        );
    }
    let e = learn(&[], &LearnParams::with_states(1)).unwrap_err();
    assert!(matches!(e, SkillError::NoDemonstrations));
}

/// Found by tact-fuzz (issue 14): files whose every number is finite but whose use is not.
#[test]
fn fuzz_found_models_and_demos_are_refused_or_stay_finite() {
    // α·dt ≥ 1: training refuses it, and the phase clock's rate would be NaN.
    let mut v = model_json();
    v["params"]["alpha"] = serde_json::json!(1e308);
    let e = load_err(&v);
    assert!(
        matches!(&e, SkillError::ModelInvalid { field, .. } if field == "params.alpha"),
        "{e:?}"
    );
    // A subnormal α: α·dt is 0 and the rate 0/0.
    v["params"]["alpha"] = serde_json::json!(5e-324);
    assert!(
        matches!(&load_err(&v), SkillError::ModelInvalid { field, .. } if field == "params.alpha")
    );
    // A phase time near f64::MAX: the basis's span overflows.
    let mut v = model_json();
    v["time_centres"][1] = serde_json::json!(1.7976931348623157e308);
    assert!(
        matches!(&load_err(&v), SkillError::ModelInvalid { field, .. } if field == "time_centres")
    );
    // A states count near usize::MAX used to overflow the buffer's size (a panic).
    let mut v = model_json();
    v["states"] = serde_json::json!(u64::MAX);
    assert!(matches!(&load_err(&v), SkillError::ModelShape { .. }));
    // A variance near 0 underflows every exponent of the basis: the weights go to the nearest state
    // instead of 0/0.
    let mut v = model_json();
    v["time_variance"] = serde_json::json!(1e-320);
    let m = SkillModel::from_json(&v.to_string(), "model.json").unwrap();
    let mut k = vec![0.0; 9];
    for t in [0.0, 1.1433, 2.0, 10.0] {
        m.stiffness_at(t, &mut k).unwrap();
        assert!(k.iter().all(|x| x.is_finite()), "t = {t}: {k:?}");
    }
    // Finite positions whose derivative overflows.
    let e = parse_err("demo,t,x,y\nd,0,0,0\nd,1,1e308,0\nd,2,-1e308,0\n");
    assert!(
        matches!(&e, SkillError::NonFinite { column, .. } if column.contains("derived")),
        "{e:?}"
    );
}
