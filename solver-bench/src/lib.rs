//! solver-bench: what a control cycle of tact costs in each mode, where that time goes, and how
//! Clarabel compares with OSQP on exactly the same QPs, all measured in one run on recorded
//! closed-loop cycles. See `solver-bench/README.md` for the recording format and the output.
pub mod alloc;
pub mod bench;
pub mod format;
pub mod machine;
pub mod record;
pub mod report;
pub mod stats;
