//! Benchmarks of the operator assembly (written below once the operators land).
fn main() {}
