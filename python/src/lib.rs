//! The native module of the `tact` Python package (python/tact/__init__.py re-exports it;
//! python/tact/_tact.pyi types it): the Rust crates of the workspace from Python. It is built twice:
//! without the `sim` feature as `tact._tact` (the control parts: robot, skill, risk, controllers; no
//! MuJoCo), with it as `_tact_sim` (all of it, the simulation parts too; it links MuJoCo's native
//! library). `tact` imports the second when it loads, else the first, so that every object of one
//! process comes from one module.
//!
//! | Python | Rust |
//! | --- | --- |
//! | `Robot` | tact-robot: URDF model, RNEA, CRBA, kinematics, closest point |
//! | `Demonstration`, `read_demos`, `synthetic_demos`, `learn`, `Skill` | tact-skill, as `tact learn` / `tact reproduce` / `tact demos` |
//! | `Controller`, `Superposition`, `Prioritized` | tact-control (mode (a)) and tact-qp (mode (b)), sized to their robot |
//! | `TaskSetup`, `ScenarioPlan`, `simulate`, `study` | tact-sim and tact-study, as `tact simulate` / `tact study` |
//! | a Python class in `study(controllers=[...])` | tact-study's `StudyController::custom` (src/custom.rs) |
use pyo3::prelude::*;

mod arrays;
#[cfg(feature = "sim")]
mod cluster;
mod control;
#[cfg(feature = "sim")]
mod custom;
mod errors;
mod params;
mod robot;
#[cfg(feature = "sim")]
mod sim;
mod skill;
#[cfg(feature = "sim")]
mod study;
mod testing;

/// Counts the Rust heap allocations of each thread (`_allocations()`), so that the test suite can
/// check that a control step allocates nothing; it forwards every call to the system allocator.
#[global_allocator]
static ALLOCATOR: tact_alloc_count::CountingAllocator = tact_alloc_count::CountingAllocator;

#[pymodule]
#[cfg_attr(feature = "sim", pyo3(name = "_tact_sim"))]
fn _tact(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<robot::PyRobot>()?;
    skill::register(m)?;
    control::register(m)?;
    let testing = PyModule::new(m.py(), "_testing")?;
    testing::register(&testing)?;
    #[cfg(feature = "sim")]
    {
        sim::register(m)?;
        cluster::register(m)?;
        sim::testing::register(&testing)?;
        custom::register_testing(&testing)?;
        add_sim_constants(m)?;
    }
    m.add_submodule(&testing)?;
    m.add("SIMULATION", cfg!(feature = "sim"))?;
    m.add("WAM_ARMATURE", tact_robot::wam::ARMATURE.to_vec())?;
    m.add("WAM_HOME", tact_robot::wam::HOME.to_vec())?;
    // The shipped robots' URDFs, embedded, by the file a run records for them (`models/wam7.urdf`).
    let urdfs = pyo3::types::PyDict::new(m.py());
    for name in tact_robot::description::NAMES {
        if let Some(d) = tact_robot::RobotDescription::by_name(name) {
            urdfs.set_item(
                d.urdf.file().display().to_string(),
                d.urdf.text().map_err(errors::model)?.as_ref(),
            )?;
        }
    }
    m.add("URDFS", urdfs)?;
    m.add("TASKS", vec!["tray", "ironing"])?;
    m.add(
        "CONTROLLERS",
        vec![
            "superposition",
            "qp-strict",
            "qp-weighted",
            "qp-strict+barrier",
            "qp-weighted+barrier",
        ],
    )?;
    m.add(
        "WAM_SIZING",
        robot::sizing_dict(m.py(), &tact_control::sizing::WAM)?,
    )?;
    m.add(
        "PANDA_SIZING",
        robot::sizing_dict(m.py(), &tact_control::sizing::PANDA)?,
    )?;
    m.add(
        "FR3_SIZING",
        robot::sizing_dict(m.py(), &tact_control::sizing::FR3)?,
    )?;
    m.add("ROBOTS", tact_robot::description::NAMES.to_vec())?;
    m.add("MUJOCO_VERSION", "3.17.0")?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

/// The constants of the simulation parts (`tact.sim`).
#[cfg(feature = "sim")]
fn add_sim_constants(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SCENARIOS", tact_study::scenarios::names())?;
    m.add(
        "RATES",
        (*tact_sim::run::RATES.start(), *tact_sim::run::RATES.end()),
    )?;
    m.add("DEFAULT_RATE", tact_sim::run::DEFAULT_RATE)?;
    let mocap = tact_sim::mocap::MocapSettings::default();
    let d = pyo3::types::PyDict::new(m.py());
    d.set_item("rate", mocap.rate)?;
    d.set_item("latency", mocap.latency)?;
    d.set_item("jitter", mocap.jitter)?;
    m.add("MOCAP", d)
}
