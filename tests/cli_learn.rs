//! `tact learn`'s regularisation flags: `--reg R` is the authors' absolute ρ, `--reg-rel R` the relative one
//! (the default), they exclude each other, and the model records which was used.
mod common;
use common::*;

fn learn_with(name: &str, extra: &[&str]) -> serde_json::Value {
    let dir = out_dir("cli_learn", name);
    std::fs::create_dir_all(&dir).unwrap();
    let demos = dir.join("tray.csv");
    let model = dir.join("model.json");
    let o = tact(&[
        "demos",
        "--task",
        "tray",
        "--count",
        "4",
        "--seed",
        "2",
        "--out",
        demos.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let mut args = vec![
        "learn",
        "--demos",
        demos.to_str().unwrap(),
        "--states",
        "5",
        "--out",
        model.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = tact(&args);
    assert!(o.status.success(), "{}", text(&o));
    serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap()
}

#[test]
fn the_model_records_the_regularisation_it_was_learned_with() {
    let relative = learn_with("default", &[]);
    assert_eq!(relative["params"]["reg_scale"], "relative");
    assert_eq!(relative["params"]["reg"], 3e-5);
    let rho = relative["reg_absolute"].as_f64().unwrap();
    // ρ_rel·s²: the tray's positions have a per-axis variance of a few hundredths of a square metre.
    assert!(rho > 1e-7 && rho < 1e-5, "{rho}");
    let authors = learn_with("authors", &["--reg", "1e-3"]);
    assert_eq!(authors["params"]["reg_scale"], "absolute");
    assert_eq!(authors["reg_absolute"], 1e-3);
    let explicit = learn_with("relative", &["--reg-rel", "1e-4"]);
    assert_eq!(explicit["params"]["reg_scale"], "relative");
    assert!((explicit["reg_absolute"].as_f64().unwrap() / rho - 1e-4 / 3e-5).abs() < 1e-9);
}

#[test]
fn reg_and_reg_rel_exclude_each_other() {
    fails_with(
        &[
            "learn",
            "--demos",
            "x.csv",
            "--states",
            "3",
            "--out",
            "m.json",
            "--reg",
            "1e-3",
            "--reg-rel",
            "1e-4",
        ],
        &["--reg", "--reg-rel", "cannot be used with"],
    );
}

#[test]
fn the_stiffness_range_is_the_authors_by_default_and_the_wams_on_request() {
    let authors = learn_with("range_authors", &[]);
    assert_eq!(authors["params"]["kp_min"], 100.0);
    assert_eq!(authors["params"]["kp_max"], 200.0);
    let wam = learn_with("range_wam", &["--range", "wam"]);
    assert_eq!(wam["params"]["kp_min"], 125.0);
    assert_eq!(wam["params"]["kp_max"], 1875.0);
    let mixed = learn_with("range_override", &["--range", "wam", "--kp-max", "1000"]);
    assert_eq!(mixed["params"]["kp_min"], 125.0);
    assert_eq!(mixed["params"]["kp_max"], 1000.0);
}
