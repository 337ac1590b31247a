//! The controller interface and control mode (a), force superposition (SPEC.md section 3).
