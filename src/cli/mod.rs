//! Argument structs (one per subcommand) and the dispatch to library calls.

// File and option data reach the CLI (and its submodules): no panicking shortcuts (RELIABILITY.md).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

pub(crate) mod diagnose;
mod generate;
mod identify;
mod modal;
mod reproduce;
mod simulate;
mod train;
mod twin;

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
    /// Nonlinear time response with the loose pedestal (Newmark-β).
    Simulate(simulate::SimulateArgs),
    /// Linear unbalance response over speed (frequency domain), with a Bode plot.
    Response(simulate::ResponseArgs),
    /// Reproduce Ma et al. (2011): tables, figures, damping study.
    Reproduce(reproduce::ReproduceArgs),
    /// Parameter studies (`study damping`).
    Study(reproduce::StudyArgs),
    /// Bifurcation diagram: strobed node-6 y against a parameter.
    Bifurcation(reproduce::BifurcationArgs),
    /// Generate a labelled dataset from a spec (parallel, resumable, shardable).
    Generate(generate::GenerateArgs),
    /// Inspect, verify or merge datasets.
    Dataset(generate::DatasetArgs),
    /// Diagnose a measured left-bearing signal: severity, confidence, evidence, report.
    Diagnose(diagnose::DiagnoseArgs),
    /// Print the feature vector of a signal CSV (`--help` lists every feature).
    Features(diagnose::FeaturesArgs),
    /// Estimate k_b1/k_b, δ1 and c_bl of a measured signal (stage 1; `--refine` simulates).
    Identify(identify::IdentifyArgs),
    /// Train the stage-1 identification regressors on a dataset.
    TrainIdentify(identify::TrainIdentifyArgs),
    /// Train a severity classifier with grouped cross-validation (`--algo all` compares).
    Train(train::TrainArgs),
    /// Evaluate a model artifact on a dataset (also one it was not trained on).
    Evaluate(train::EvaluateArgs),
    /// Train a severity model for one machine from its rotor file (a twin), optionally
    /// calibrated on a tight record.
    Twin(twin::TwinArgs),
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
pub fn progress_bar(len: u64, what: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{msg:>14} [{bar:40}] {pos}/{len} ({per_sec}, ETA {eta})",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(what.to_string());
    pb
}

/// Loose-pedestal overrides (engineering units on the command line).
#[derive(Debug, Clone, Args)]
pub struct LooseArgs {
    /// k_b1/k_b of the loose pedestal.
    #[arg(long)]
    pub kb1_ratio: Option<f64>,
    /// Foundation stiffness k_b of the loose pedestal (N/m).
    #[arg(long)]
    pub kb: Option<f64>,
    /// Looseness clearance δ1 (µm).
    #[arg(long)]
    pub delta1_um: Option<f64>,
    /// Damping of the loose link c_bl (N·s/m).
    #[arg(long)]
    pub cbl: Option<f64>,
    /// Force law.
    #[arg(long, value_enum)]
    pub law: Option<rotordx::model::LooseLaw>,
}

impl LooseArgs {
    /// The typed overrides (SI).
    pub fn overrides(&self) -> Result<rotordx::dynamics::LooseOverrides, CliError> {
        Ok(rotordx::dynamics::LooseOverrides {
            kb: self.kb,
            kb1_ratio: self.kb1_ratio,
            kb1: None,
            delta1: self.delta1_um.map(|d| d * 1e-6),
            cbl: self.cbl,
            law: self.law,
        })
    }
}

/// Print to stdout, ignoring a closed pipe (`rotordx … | head` must not panic).
pub fn print(s: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(s.as_bytes());
    if !s.ends_with('\n') {
        let _ = out.write_all(b"\n");
    }
    let _ = out.flush();
}

/// Pretty JSON of an output value (a failure is internal: exit 1).
pub fn to_json<T: serde::Serialize>(value: &T) -> Result<String, CliError> {
    serde_json::to_string_pretty(value).map_err(|e| CliError::Internal(e.into()))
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
    /// The message and its chain of sources, `: `-separated; a source whose text the
    /// message already shows (a `{source}` in the message) is not repeated.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (CliError::Input(e) | CliError::Internal(e)) = self;
        f.write_str(&options_in(chain_text(e.chain()), e.chain()))
    }
}

/// The messages of an error chain, `: `-separated, a source the text already shows left out.
fn chain_text<'a>(chain: impl Iterator<Item = &'a (dyn std::error::Error + 'static)>) -> String {
    let mut text = String::new();
    for cause in chain {
        let s = cause.to_string();
        if text.is_empty() {
            text = s;
        } else if !text.contains(&s) {
            text.push_str(": ");
            text.push_str(&s);
        }
    }
    text
}

/// One exit-code rule: a library error is input (exit 2) or internal (exit 1) as its
/// stage decides ([`rotordx::Error::is_input`]).
impl<E: Into<rotordx::Error>> From<E> for CliError {
    fn from(e: E) -> Self {
        let e: rotordx::Error = e.into();
        let input = e.is_input();
        // The error keeps its chain: the display puts the options in (`options_in`).
        let e: anyhow::Error = e.into();
        if input {
            CliError::Input(e)
        } else {
            CliError::Internal(e)
        }
    }
}

/// The text of an error chain with the CLI's options in the library's words' place: a
/// parameter error ([`rotordx::error::ParamError`]) names its option (`--windows must be >
/// 0 s`), a library hint ([`rotordx::signal::SPEED_HINT`] and the like) the option that
/// does it. The hints are the library's constants; a wrapped or flattened error (a window
/// of a trend, a file name put in front) keeps them in its text, so the text is what is
/// matched. Every replacement is made once, on the final text.
fn options_in<'a>(
    mut text: String,
    chain: impl Iterator<Item = &'a (dyn std::error::Error + 'static)>,
) -> String {
    for p in chain.filter_map(|c| c.downcast_ref::<rotordx::error::ParamError>()) {
        if let Some(option) = option_of(p.param) {
            text = text.replace(&p.to_string(), &format!("{option} {}", p.message));
        }
    }
    let no_speed = format!("; {}", rotordx::signal::SPEED_HINT);
    if text.contains("cannot estimate the rotor speed: ") && text.contains(&no_speed) {
        text = text.replace(&no_speed, &format!("{no_speed} (--rpm)"));
    }
    let hints = [
        (
            format!("({})", rotordx::diagnose::UNIT_HINT),
            "(check the unit suffix or --unit)".to_string(),
        ),
        (
            format!("({})", rotordx::signal::MAX_ROWS_HINT),
            "(raise the limit with --max-rows)".to_string(),
        ),
        (
            format!("{} but", rotordx::signal::FS_GIVEN),
            "--fs given but".to_string(),
        ),
        (
            rotordx::signal::FS_HINT.to_string(),
            format!("{} (`--fs <Hz>`)", rotordx::signal::FS_HINT),
        ),
        (
            format!("({})", rotordx::features::ESTIMATED_SPEED_HINT),
            "(give --rpm if that is not the speed)".to_string(),
        ),
        (
            format!("({})", rotordx::diagnose::PAIR_MODEL_HINT),
            "(train one with `rotordx train --pairs`)".to_string(),
        ),
    ];
    for (library, cli) in hints {
        text = text.replace(&library, &cli);
    }
    text
}

/// The command-line option of a library parameter ([`rotordx::error::ParamError::param`]).
fn option_of(param: &str) -> Option<&'static str> {
    Some(match param {
        "window_s" => "--windows",
        "rpm_range" => "--rpm-range",
        "signals" => "--signals",
        "threads" => "--threads",
        "rpm" => "--rpm",
        "speeds" => "--speeds",
        "values" => "--values",
        "shard" => "--shard",
        "last_revs" => "--last-revs",
        "fs_hz" => "--fs",
        _ => return None,
    })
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
        Command::Simulate(a) => simulate::run(a),
        Command::Response(a) => simulate::run_response(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Study(a) => reproduce::run_study(a),
        Command::Bifurcation(a) => reproduce::run_bifurcation(a),
        Command::Generate(a) => generate::run(a),
        Command::Dataset(a) => generate::run_dataset(a),
        Command::Features(a) => diagnose::run_features(a),
        Command::Diagnose(a) => diagnose::run_with_model(a),
        Command::Identify(a) => identify::run(a),
        Command::TrainIdentify(a) => identify::run_train(a),
        Command::Train(a) => train::run_train(a),
        Command::Evaluate(a) => train::run_evaluate(a),
        Command::Twin(a) => twin::run(a),
    }
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;
    use std::collections::BTreeMap;

    /// Every long option name and alias, and every short one, names one argument of its
    /// (sub)command. clap checks this only in debug builds (`debug_assert`); the tests run
    /// in release too, where two arguments claiming `--model` would silently take one's
    /// values for the other's (as `identify --identify-model`'s alias once hid the rotor
    /// file of `--refine`).
    #[test]
    fn every_option_name_belongs_to_one_argument() {
        fn check(cmd: &clap::Command, path: &str, clashes: &mut Vec<String>) {
            let mut owner: BTreeMap<String, String> = BTreeMap::new();
            for arg in cmd.get_arguments() {
                let id = arg.get_id().to_string();
                let longs = (arg.get_long().into_iter())
                    .chain(arg.get_all_aliases().unwrap_or_default())
                    .map(|l| format!("--{l}"));
                let shorts = (arg.get_short().into_iter())
                    .chain(arg.get_all_short_aliases().unwrap_or_default())
                    .map(|c| format!("-{c}"));
                for n in longs.chain(shorts) {
                    if let Some(other) = owner.insert(n.clone(), id.clone()) {
                        if other != id {
                            clashes.push(format!("{path}: {n} is both `{other}` and `{id}`"));
                        }
                    }
                }
            }
            for sub in cmd.get_subcommands() {
                check(sub, &format!("{path} {}", sub.get_name()), clashes);
            }
        }
        let cmd = Cli::command();
        let mut clashes = Vec::new();
        check(&cmd, "rotordx", &mut clashes);
        assert!(clashes.is_empty(), "{clashes:?}");
        cmd.debug_assert();
    }
}
