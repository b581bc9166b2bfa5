//! The grdf experiment runner: image files, metrics, statistics, plots and the CLI's commands.
//! May depend on every grdf crate.

pub mod atomic;
pub mod cli;
pub mod figure;
pub mod image;
pub mod metrics;
pub mod plot;
pub mod progress;
pub mod provenance;
pub mod render_cmd;
pub mod stats;
pub mod experiment;
pub mod merge;
pub mod paper;
pub mod plot_cmd;
pub mod reference;
pub mod results;
pub mod sweep;
