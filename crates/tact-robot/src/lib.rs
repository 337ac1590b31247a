//! Rigid-body model of a serial-chain robot read from URDF: kinematics, Jacobians, dynamics and collision
//! geometry (SPEC.md section 5, and the inverse dynamics of section 3).
