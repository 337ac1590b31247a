//! solver-bench: what a control cycle of tact costs in each mode, where that time goes, and how
//! Clarabel compares with OSQP on exactly the same QPs, all measured in one run on recorded
//! closed-loop cycles. See `solver-bench/README.md` for the recording format and the output.
pub mod bench;
pub mod checkpoints;
pub mod closed_loop;
pub mod deadline;
pub mod format;
pub mod machine;
pub mod record;
pub mod report;
pub mod results;
pub mod solvers;
pub mod stats;

/// Whether heap allocations are counted (`tact_alloc_count::CountingAllocator` is the global
/// allocator): an allocation moves this thread's counter.
pub fn allocations_counted() -> bool {
    let before = tact_alloc_count::allocations();
    drop(std::hint::black_box(Box::new([0u8; 16])));
    tact_alloc_count::allocations() > before
}

/// The resolution an example's argument names: `weighted`, else strict.
pub fn resolution_arg(arg: Option<&str>) -> tact_qp::Resolution {
    if arg == Some("weighted") {
        tact_qp::Resolution::Weighted
    } else {
        tact_qp::Resolution::Strict
    }
}
