//! Control mode (b): prioritised quadratic programs over joint torques, solved with Clarabel (SPEC.md section 4).
