//! The app's tests, one binary (each links wgpu once): views driven natively with real clicks
//! and keys, figures and their files, layouts, lessons and rendered snapshots.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod access;
mod calibrate_view;
mod common;
mod docking_view;
mod figures;
mod layout;
mod lessons;
mod sysid_views;
mod ui;
mod views;
mod workers;

/// The seed every property test draws its cases from when `PROPTEST_RNG_SEED` is not set: CI
/// runs the same cases every time (`cargo xtask explore` draws a new seed and prints it).
pub(crate) const PROPTEST_CI_SEED: u64 = 0x5354_4557_2026;

/// Every property test's configuration: `cases` cases from a fixed seed (or from
/// `PROPTEST_RNG_SEED`), and the committed regressions read from beside each test file
/// (`NAME.proptest-regressions`; proptest's default looks in a `proptest-regressions` folder
/// beside the test binary's `main.rs`, where none is kept).
pub(crate) fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};
    let base = Config::default();
    Config {
        cases,
        rng_seed: match base.rng_seed {
            RngSeed::Random => RngSeed::Fixed(PROPTEST_CI_SEED),
            seed => seed,
        },
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..base
    }
}
