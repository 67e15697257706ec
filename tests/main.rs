//! The single integration-test binary; each module names its kind of reference.

mod common;
mod fe;
mod model;
