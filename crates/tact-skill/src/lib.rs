//! Learning the task constraints from demonstrations (SPEC.md section 1).
