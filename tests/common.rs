#![allow(dead_code)]
use std::path::PathBuf;

/// The crate root (where `models/`, `experiments/`, `tests/data/` live).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fixture under `tests/data/`.
pub fn data(name: &str) -> PathBuf {
    root().join("tests/data").join(name)
}

/// The PR2 model.
pub fn pr2() -> PathBuf {
    root().join("models/pr2_right_arm.xml")
}
