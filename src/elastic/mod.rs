//! The elastic-ribbon, fixed-base model of thesis Ch. 5 (assumed modes).
pub mod basis;
pub mod bubble;
mod model;
pub mod modes;
mod modes_report;
pub mod policy;
pub mod run;
pub use model::{ElasticModel, ModeSet};
