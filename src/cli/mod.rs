//! Argument structs (one per subcommand) and the dispatch to library calls.

mod modal;

use clap::{Args, Parser, Subcommand};
use rotordx::model::{self, Model, RotorSpec};
use std::fmt;
use std::path::PathBuf;

/// Pedestal-looseness simulation and diagnosis for rotating machinery.
#[derive(Debug, Parser)]
#[command(name = "rotordx", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Natural frequencies, Campbell diagram and 1X critical speeds.
    Modal(modal::ModalArgs),
}

/// Where the rotor model comes from (shared by every subcommand that simulates).
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Built-in rotor preset (`ma2011`).
    #[arg(long, conflicts_with = "model")]
    pub preset: Option<String>,
    /// Rotor model file (TOML, see models/rotors/README.md).
    #[arg(long)]
    pub model: Option<PathBuf>,
}

impl ModelArgs {
    /// The raw spec (preset `ma2011` when neither option is given).
    pub fn spec(&self) -> Result<RotorSpec, CliError> {
        match (&self.preset, &self.model) {
            (_, Some(path)) => Ok(RotorSpec::load(path)?),
            (Some(name), None) => Ok(model::presets::spec(name)?),
            (None, None) => Ok(model::presets::spec("ma2011")?),
        }
    }

    /// The validated model.
    #[allow(dead_code)]
    pub fn load(&self) -> Result<Model, CliError> {
        Ok(self.spec()?.validate()?)
    }
}

/// A CLI error: bad input (exit 2) or an internal failure (exit 1).
#[derive(Debug)]
pub enum CliError {
    /// Bad input or usage: exit code 2.
    Input(anyhow::Error),
    /// Internal failure: exit code 1.
    Internal(anyhow::Error),
}

impl CliError {
    /// Process exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Internal(_) => 1,
        }
    }

    /// Wrap a user-input error.
    pub fn input(e: impl Into<anyhow::Error>) -> Self {
        CliError::Input(e.into())
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Input(e) | CliError::Internal(e) => write!(f, "{e:#}"),
        }
    }
}

impl From<rotordx::model::ModelError> for CliError {
    fn from(e: rotordx::model::ModelError) -> Self {
        CliError::Input(e.into())
    }
}

impl From<rotordx::modal::ModalError> for CliError {
    fn from(e: rotordx::modal::ModalError) -> Self {
        match e {
            rotordx::modal::ModalError::Invalid(_) | rotordx::modal::ModalError::Model(_) => {
                CliError::Input(e.into())
            }
            other => CliError::Internal(other.into()),
        }
    }
}

impl From<std::io::Error> for CliError {
    fn from(e: std::io::Error) -> Self {
        CliError::Input(e.into())
    }
}

/// Parse `LO:HI:STEP` (or `LO:HI` with a default step).
pub fn parse_range(s: &str, default_step: f64) -> Result<(f64, f64, f64), String> {
    let parts: Vec<&str> = s.split(':').collect();
    let num = |p: &str| -> Result<f64, String> {
        p.trim()
            .parse::<f64>()
            .map_err(|_| format!("`{p}` is not a number in range `{s}` (expected LO:HI[:STEP])"))
    };
    match parts.as_slice() {
        [a, b] => Ok((num(a)?, num(b)?, default_step)),
        [a, b, c] => Ok((num(a)?, num(b)?, num(c)?)),
        _ => Err(format!("range `{s}` must be LO:HI or LO:HI:STEP")),
    }
}

/// Dispatch.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Modal(a) => modal::run(a),
    }
}
