//! Stewart Dock's engine: the paper's three-mass model of the Stewart platform's vertical dynamics.
//!
//! `m1 x1'' + c1 x1' + k1 x1 + k2 (x1 - x2) = Fa`,
//! `m2 x2'' + k2 (x2 - x1) + k3 (x2 - x3) = 0`,
//! `m3 x3'' + k3 (x3 - x2) + k4 x3 = 0`.
//!
//! Pure Rust numerics (nalgebra, serde): no UI dependency; builds natively and for wasm32.

pub mod calibrate;
pub mod derivation;
pub mod docking;
pub mod error;
pub mod files;
pub mod frf;
pub mod input;
pub mod modal;
pub mod motor;
pub mod names;
pub mod numfmt;
pub mod params;
pub mod peaks;
pub mod scenario;
pub mod series_csv;
pub mod simulation;
pub mod sweep;
pub mod sysid;
pub mod system;

pub use error::ModelError;
pub use input::InputSignal;
pub use params::{ParamName, Parameters};
