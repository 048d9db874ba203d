//! `stewart fit`: vector fitting of a rational model to response data or to records (estimated
//! first), through the engine's one identification pipeline (`sysid::Session`).

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use stewart_model::sysid::vectfit::{FitSettings, OriginPole, StartingPoles, Weighting};
use stewart_model::sysid::welch::Selection;
use stewart_model::sysid::{EstimateWeighting, FitReport, InputKind, Session, SysidSettings};

use crate::args::{WelchArgs, read_file};
use crate::error::CliError;
use crate::output;

/// `--input-kind`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum InputKindArg {
    /// By the header.
    Auto,
    /// `t,input,output`.
    Records,
    /// `frequency_hz,...`.
    Response,
}

/// `--weight`.
#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum WeightArg {
    /// 1/|H|.
    Relative,
    /// Every sample alike.
    Uniform,
    /// 1/sqrt|H|.
    Sqrt,
    /// From the estimate's coherence (records only).
    Coherence,
    /// A fourth CSV column `weight`.
    User,
}

/// `--origin-pole`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum OriginArg {
    /// Free like the others.
    Fitted,
    /// The same as fitted.
    #[value(alias = "free")]
    None,
    /// Fixed at s = 0.
    Prescribed,
}

/// `--starting`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum StartingArg {
    /// Complex pairs, log spaced.
    ComplexLog,
    /// Complex pairs, linearly spaced.
    ComplexLinear,
    /// Real poles, log spaced.
    RealLog,
}

/// Arguments of `stewart fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// The CSV file.
    #[arg(long, value_name = "FILE.csv")]
    input: PathBuf,
    /// What the file holds: auto (by its header: `t,input,output` is records, `frequency_hz,...`
    /// response data; a file without a header is read as response data), records or response.
    #[arg(long = "input-kind", value_enum, default_value = "auto")]
    input_kind: InputKindArg,
    /// Number of poles in all (conjugates and a prescribed origin pole included).
    #[arg(long, value_name = "N")]
    poles: usize,
    /// relative (1/|H|, default for response data), uniform, sqrt (1/sqrt|H|), coherence
    /// (records only, their default), user (a fourth CSV column `weight`).
    #[arg(long, value_enum)]
    weight: Option<WeightArg>,
    /// The pole at s = 0: fitted like the others (default; `none` is the same) or prescribed.
    #[arg(long = "origin-pole", value_enum, default_value = "fitted")]
    origin_pole: OriginArg,
    /// Starting poles.
    #[arg(long, value_enum, default_value = "complex-log")]
    starting: StartingArg,
    /// Do not fit the constant term d.
    #[arg(long)]
    no_constant: bool,
    /// Fit the proportional term e (s e).
    #[arg(long)]
    proportional: bool,
    /// Keep unstable poles (no reflection into the left half plane).
    #[arg(long)]
    allow_unstable: bool,
    /// Most pole-relocation iterations.
    #[arg(long, default_value_t = 100)]
    max_iterations: usize,
    /// Convergence: largest relative pole move.
    #[arg(long, default_value_t = 1e-10)]
    tolerance: f64,
    /// Keep samples from this frequency [Hz].
    #[arg(
        long = "f-min-hz",
        alias = "f-min",
        value_name = "HZ",
        allow_negative_numbers = true
    )]
    f_min_hz: Option<f64>,
    /// Keep samples up to this frequency [Hz].
    #[arg(
        long = "f-max-hz",
        alias = "f-max",
        value_name = "HZ",
        allow_negative_numbers = true
    )]
    f_max_hz: Option<f64>,
    /// Records only: drop estimate samples below this coherence.
    #[arg(long, default_value_t = 0.9)]
    min_coherence: f64,
    #[command(flatten)]
    welch: WelchArgs,
    /// Also fit 1..=MAX poles and print the error against the order (the model-order aid).
    #[arg(long, value_name = "MAX")]
    scan: Option<usize>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

impl FitArgs {
    /// The pipeline's settings (the band given explicitly, the weighting by flag or by source).
    fn settings(&self) -> SysidSettings {
        SysidSettings {
            welch: self.welch.settings(),
            selection: Some(Selection {
                f_min_hz: self.f_min_hz.unwrap_or(0.0),
                f_max_hz: self.f_max_hz.unwrap_or(f64::INFINITY),
                min_coherence: self.min_coherence,
                max_points: Selection::default().max_points,
            }),
            weighting: match self.weight {
                None => EstimateWeighting::Auto,
                Some(WeightArg::Relative) => EstimateWeighting::Relative,
                Some(WeightArg::Uniform) => EstimateWeighting::Uniform,
                Some(WeightArg::Sqrt) => EstimateWeighting::Sqrt,
                Some(WeightArg::Coherence) => EstimateWeighting::Coherence,
                Some(WeightArg::User) => EstimateWeighting::User,
            },
            fit: FitSettings {
                poles: self.poles,
                weighting: Weighting::Relative,
                origin: match self.origin_pole {
                    OriginArg::Fitted | OriginArg::None => OriginPole::Fitted,
                    OriginArg::Prescribed => OriginPole::Prescribed,
                },
                starting: match self.starting {
                    StartingArg::ComplexLog => StartingPoles::ComplexLog,
                    StartingArg::ComplexLinear => StartingPoles::ComplexLinear,
                    StartingArg::RealLog => StartingPoles::RealLog,
                },
                fit_constant: !self.no_constant,
                fit_proportional: self.proportional,
                enforce_stability: !self.allow_unstable,
                max_iterations: self.max_iterations,
                tolerance: self.tolerance,
            },
            ..SysidSettings::default()
        }
    }
}

/// Reads the data, fits, and prints the report.
pub fn run(a: &FitArgs) -> Result<(), CliError> {
    let settings = a.settings();
    settings.fit.validate()?;
    let text = read_file(&a.input)?;
    let kind = match a.input_kind {
        InputKindArg::Auto => InputKind::Auto,
        InputKindArg::Records => InputKind::Records,
        InputKindArg::Response => InputKind::Response,
    };
    let user = a.weight == Some(WeightArg::User);
    let session = Session::from_csv(&text, kind, &settings.welch, user)
        .map_err(CliError::in_file(&a.input))?;
    let fit = session.fit(&settings)?;
    let scan = a.scan.map(|max| Session::order_scan(&fit, max));
    let report = FitReport::new(&session, &fit, scan.as_deref());
    if a.json {
        println!("{}", report.to_json());
    } else {
        output::fit_text(&report);
    }
    Ok(())
}
