//! The run path of the simulation extension (`_tact_sim`, the `sim` feature), which links MuJoCo's
//! native library: the installed `mujoco` package's folder, found relative to the extension
//! (`$ORIGIN/../mujoco` beside `site-packages/_tact_sim/`), never by an absolute path, so that the
//! wheel works wherever it is installed. `tact/__init__.py` loads the same library from the `mujoco`
//! package first in any case. The control extension (`tact._tact`) links no MuJoCo.
fn main() {
    if std::env::var_os("CARGO_FEATURE_SIM").is_some() {
        println!("cargo::rustc-cdylib-link-arg=-Wl,-rpath,$ORIGIN/../mujoco:$ORIGIN/mujoco");
    }
}
