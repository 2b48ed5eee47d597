//! The elastic-ribbon, fixed-base model of thesis Ch. 5 (assumed modes).
pub mod basis;
mod model;
pub mod modes;
pub mod run;
pub use model::{ElasticModel, ModeSet};
