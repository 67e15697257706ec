//! The single integration-test binary; each module names its kind of reference.

// Matrix checks read best as explicit (row, column) loops.
#![allow(clippy::needless_range_loop)]

mod classify;
mod cli;
mod common;
mod confound;
mod context;
mod dataset;
mod diagnose;
mod diagnoser;
mod dynamics;
mod families;
mod fe;
mod features;
mod forcing;
mod identify;
mod linalg;
mod modal_reduced;
mod model;
mod optimize;
mod reduced;
mod reliability;
mod reproduce;
mod signal;
mod speed_options;
mod trend;
mod twin;
