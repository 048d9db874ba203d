//! One module per subcommand: its arguments and a `run` that calls the engine and the output module.

pub mod calibrate;
pub mod chirp;
pub mod derive;
pub mod dock;
pub mod estimate;
pub mod fit;
pub mod frf;
pub mod link;
pub mod modal;
pub mod motor;
pub mod simulate;
pub mod sweep;
pub mod timing;
