//! The risk indicator, the repulsion and the phase clock (SPEC.md section 2).
