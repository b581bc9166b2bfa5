//! The grdf experiment runner, in two layers.
//!
//! **Library** (every module but `cli` and `commands`): rendering with a budget through one
//! pass loop ([`render`]), flux measurement ([`flux`]), reference images
//! ([`reference`](mod@reference)), experiments and sweeps ([`experiment`], [`sweep`],
//! [`merge`], [`results`]), metrics (MSE, relMSE, trimmed relMSE, HDR-ꟻLIP, SSIM:
//! [`metrics`], [`flip`], [`ssim`]), statistics ([`stats`], [`ratios`]), images, plots and
//! figures ([`image`], [`plot`], [`noise_plots`], [`figure`]) and the paper's test A / B study
//! ([`paper`]). It may depend on every grdf crate and never on the front ends.
//!
//! **Front ends**: the `grdf` command line ([`cli`] and [`commands`], one file per command,
//! none importing another) and the Python package (`crates/python`), both thin over the
//! library.

pub mod atomic;
pub mod cli;
pub mod commands;
pub mod experiment;
pub mod figure;
pub mod flip;
pub mod flux;
pub mod image;
pub mod inputs;
pub mod limits;
pub mod merge;
pub mod metrics;
pub mod noise_plots;
pub mod paper;
pub mod plot;
pub mod progress;
pub mod provenance;
pub mod ratios;
pub mod reference;
pub mod render;
pub mod results;
pub mod ssim;
pub mod stats;
pub mod sweep;
