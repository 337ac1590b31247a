//! Points the linker at the MuJoCo library that `scripts/fetch-mujoco` installs, or stops the build with
//! one sentence that names that command.
use std::path::PathBuf;

const MUJOCO_VERSION: &str = "3.17.0";

fn main() {
    println!("cargo::rerun-if-env-changed=TACT_MUJOCO_DIR");
    let dir = std::env::var_os("TACT_MUJOCO_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../.mujoco"));
    let lib_dir = dir.join("lib");
    let lib = lib_dir.join(format!("libmujoco.so.{MUJOCO_VERSION}"));
    println!("cargo::rerun-if-changed={}", lib.display());
    if !lib.is_file() {
        println!(
            "cargo::error=MuJoCo {MUJOCO_VERSION} is not installed at {}: run `scripts/fetch-mujoco` first.",
            lib.display()
        );
        std::process::exit(1);
    }
    println!("cargo::rustc-link-search=native={}", lib_dir.display());
}
