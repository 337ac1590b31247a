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
    // Cargo puts the link-search folders inside the target directory on the library path of what it
    // runs, doc tests included (they run from a temporary folder that the binaries' rpath misses): a
    // link to the library in OUT_DIR is found there. The folder holds no `libmujoco.so`, so linking
    // still goes through `native/`.
    if let Some(out) = std::env::var_os("OUT_DIR").map(PathBuf::from) {
        let link = out.join(format!("libmujoco.so.{MUJOCO_VERSION}"));
        let _ = std::fs::remove_file(&link);
        if std::os::unix::fs::symlink(&lib, &link).is_ok() {
            println!("cargo::rustc-link-search=native={}", out.display());
        }
    }
}
