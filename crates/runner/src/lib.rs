//! The grdf experiment runner: image files, flux measurement, metrics (MSE, relMSE, trimmed relMSE, HDR-ꟻLIP,
//! SSIM), statistics, plots and the CLI's commands.
//! May depend on every grdf crate.

pub mod atomic;
pub mod cli;
pub mod experiment;
pub mod figure;
pub mod figure_cmd;
pub mod flip;
pub mod flux;
pub mod image;
pub mod inputs;
pub mod limits;
pub mod merge;
pub mod metrics;
pub mod paper;
pub mod plot;
pub mod plot_cmd;
pub mod progress;
pub mod provenance;
pub mod ratios;
pub mod reference;
pub mod render_cmd;
pub mod results;
pub mod ssim;
pub mod stats;
pub mod sweep;
