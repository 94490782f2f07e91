//! Criterion benches of decimation (filled in below).
fn main() {}
