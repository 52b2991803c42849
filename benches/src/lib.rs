//! Benchmarks live in this folder as criterion targets; see `Cargo.toml`.
