//! The engine's integration tests as one binary: verification against closed forms and the
//! paper, properties, the docking test and its loop stability, calibration, identification, the
//! file pipeline and energy totals.

mod adequacy;
mod calibrate;
mod compensation;
mod dispersion;
mod docking;
mod energy_totals;
mod honest_loop;
mod loop_stability;
mod loops;
mod pieces;
mod pipeline;
mod properties;
mod reference;
mod sysid;
mod verification;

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
