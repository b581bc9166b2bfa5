//! The commands of `grdf`, one file each: a command's options (clap) and how it maps them
//! onto the library layer (`crate::render`, `crate::sweep`, `crate::reference`, …) and prints
//! what it did. Commands depend on the library, never on one another.

pub mod figure;
pub mod flux;
pub mod merge;
pub mod paper;
pub mod plot;
pub mod reference;
pub mod render;
pub mod schemes;
pub mod sweep;
