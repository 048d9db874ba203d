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
