//! One module per group of subcommands.
pub mod campaign;
pub mod demo;
pub mod figures;
pub mod head_udp;
pub mod render;
pub mod run;
pub mod sensitivity;
pub mod simulate;
pub mod skill;
pub mod study;
