//! Mode (b)'s whole robot cycle (placeholder; the bench comes next).
fn main() {}
