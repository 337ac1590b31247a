//! The run path of the extension: the repository's `.mujoco/lib` (where `scripts/fetch-mujoco` puts the
//! MuJoCo library that tact-sim links), by its absolute path, so that the module finds libmujoco
//! wherever the wheel is installed on this machine. `tact/__init__.py` loads the same library from the
//! `mujoco` package first when that is installed, so a wheel moved elsewhere still imports.
use std::path::PathBuf;

fn main() {
    println!("cargo::rerun-if-env-changed=TACT_MUJOCO_DIR");
    let dir = std::env::var_os("TACT_MUJOCO_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../.mujoco"));
    let dir = dir.canonicalize().unwrap_or(dir);
    println!(
        "cargo::rustc-cdylib-link-arg=-Wl,-rpath,{}",
        dir.join("lib").display()
    );
}
