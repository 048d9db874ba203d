//! The `stewart` command-line tool: the engine's analyses for scripts and acceptance checks.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use serde_json::json;
use stewart_model::chirp::{ChirpTest, CsvKind, Records};
use stewart_model::derivation::Derivation;
use stewart_model::frf::{FrequencyGrid, FrequencyResponse};
use stewart_model::input::ChirpSweep;
use stewart_model::modal::{ComplexValue, ModalAnalysis};
use stewart_model::motor::{MotorReport, TransferFunction};
use stewart_model::scenario::Scenario;
use stewart_model::simulation::{EnergyTracking, Sample, SimulationSettings, Simulator};
use stewart_model::sweep::{Spacing, Sweep};
use stewart_model::system::DerivedOutputs;
use stewart_model::vectfit::{
    FitData, FitResult, FitSettings, OrderPoint, OriginPole, StartingPoles, Weighting, fit,
    order_scan,
};
use stewart_model::welch::{
    Detrend, Selection, WelchSettings, Window, coherence_weights, estimate_h1,
    frequency_data_from_csv,
};
use stewart_model::{InputSignal, ModelError, ParamName};

/// Largest input file read [bytes].
const MAX_FILE_BYTES: u64 = 512 * 1024 * 1024;

#[derive(Debug, Parser)]
#[command(
    name = "stewart",
    version,
    about = "Vertical dynamics of the Stewart platform used for spacecraft docking tests (three-mass model)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Args, Clone, Default)]
struct ModelArgs {
    /// A scenario JSON file (the app's "download scenario").
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Override a parameter: m1 m2 m3 [kg], k1 k2 k3 k4 [N/m], c1 [N s/m]. Repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
enum Format {
    Csv,
    Json,
    Summary,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The paper's derivation of k1..k4 and m1..m3, line by line, checked against the printed numbers.
    Derive {
        #[command(flatten)]
        model: ModelArgs,
        /// Use the standard inclined-strut projection instead of the paper's.
        #[arg(long)]
        inclined_strut: bool,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Natural frequencies, mode shapes, damping ratios, static deflection, sensitivities.
    Modal {
        #[command(flatten)]
        model: ModelArgs,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Time response to an input force, exact at the samples.
    Simulate {
        #[command(flatten)]
        model: ModelArgs,
        /// step:AMP_N, impulse:IMPULSE_NS, sine:AMP_N,FREQ_HZ, chirp:AMP_N,F0_HZ,F1_HZ,DURATION_S[,log],
        /// pulse:PEAK_N,DURATION_S, ramp:RATE_N_PER_S, none, file:PATH.csv (columns t,Fa).
        #[arg(long, value_name = "SPEC")]
        input: Option<String>,
        /// End time [s] (default: the scenario's).
        #[arg(long = "t-end", value_name = "S")]
        t_end: Option<f64>,
        /// Sample interval [s] (default: the scenario's).
        #[arg(long, value_name = "S")]
        dt: Option<f64>,
        /// csv (one row per sample), json (arrays) or summary (finals and peaks).
        #[arg(long, value_enum, default_value = "csv")]
        format: Format,
        /// Write to this file instead of standard output.
        #[arg(long, value_name = "PATH")]
        output: Option<PathBuf>,
    },
    /// Frequency response X1, X2, X3 per Fa and the base-reaction transmissibility.
    Frf {
        #[command(flatten)]
        model: ModelArgs,
        /// [Hz]
        #[arg(long = "f-min", value_name = "HZ")]
        f_min: f64,
        /// [Hz]
        #[arg(long = "f-max", value_name = "HZ")]
        f_max: f64,
        /// Number of log-spaced frequencies.
        #[arg(long, value_name = "N")]
        points: usize,
        /// Add this many points around each resonance (resolves the lightly damped modes).
        #[arg(long, value_name = "N", default_value_t = 0)]
        refine: usize,
        /// Print JSON (default: CSV).
        #[arg(long)]
        json: bool,
    },
    /// Sweep one parameter: natural frequencies, damping ratios, static deflection, peak receptance.
    Sweep {
        /// m1 m2 m3 k1 k2 k3 k4 c1
        name: String,
        /// First value [SI].
        #[arg(long, allow_negative_numbers = true)]
        from: f64,
        /// Last value [SI].
        #[arg(long, allow_negative_numbers = true)]
        to: f64,
        /// Number of values.
        #[arg(long)]
        points: usize,
        /// Logarithmic spacing.
        #[arg(long)]
        log: bool,
        #[command(flatten)]
        model: ModelArgs,
        /// Print JSON (default: CSV).
        #[arg(long)]
        json: bool,
    },
    /// The motor transfer function of Table III: poles, zeros, right-half-plane zeros.
    Motor {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// The motor's chirp test (Table III model): writes `t,input,output` CSV (torque [N m], encoder).
    Chirp {
        #[command(flatten)]
        chirp: ChirpArgs,
        /// Write to this file instead of standard output.
        #[arg(long, value_name = "PATH")]
        output: Option<PathBuf>,
    },
    /// H1 frequency response estimate (Welch) from `t,input,output` records: writes
    /// `frequency_hz,re,im,coherence` CSV.
    Estimate {
        /// Records CSV (`t,input,output`).
        #[arg(long, value_name = "FILE.csv")]
        input: PathBuf,
        #[command(flatten)]
        welch: WelchArgs,
        /// Write to this file instead of standard output.
        #[arg(long, value_name = "PATH")]
        output: Option<PathBuf>,
    },
    /// Vector fitting of a rational model to frequency response data (`frequency_hz,re,im` or
    /// `frequency_hz,magnitude,phase_deg`) or to records (`t,input,output`, estimated first).
    Fit {
        /// The CSV file.
        #[arg(long, value_name = "FILE.csv")]
        input: PathBuf,
        /// What the file holds: auto (by its header: `t,input,output` is records, `frequency_hz,...`
        /// response data; a file without a header is read as response data), records or response.
        #[arg(long = "input-kind", value_enum, default_value = "auto")]
        input_kind: InputKind,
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
        #[arg(long = "f-min", value_name = "HZ", allow_negative_numbers = true)]
        f_min: Option<f64>,
        /// Keep samples up to this frequency [Hz].
        #[arg(long = "f-max", value_name = "HZ")]
        f_max: Option<f64>,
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
    },
    /// A URL fragment that opens the browser app on this scenario.
    Link {
        #[command(flatten)]
        model: ModelArgs,
        /// The view to open (time, modes, frf, whatif, derive, motor, sysid).
        #[arg(long)]
        view: Option<String>,
    },
    /// Time the simulator in-process (used by the benchmark comparison script).
    #[command(hide = true)]
    Timing {
        /// Number of steps.
        #[arg(long)]
        steps: usize,
        /// Repetitions; the median is reported.
        #[arg(long, default_value_t = 5)]
        repeats: usize,
    },
}

#[derive(Debug, Args, Clone)]
struct ChirpArgs {
    /// linear or log frequency rise.
    #[arg(long, value_enum, default_value = "log")]
    sweep: SweepArg,
    /// Torque amplitude [N m].
    #[arg(
        long = "amplitude-nm",
        default_value_t = 10.0,
        allow_negative_numbers = true
    )]
    amplitude_nm: f64,
    /// Start frequency [Hz].
    #[arg(long = "f0-hz", default_value_t = 0.05, allow_negative_numbers = true)]
    f0_hz: f64,
    /// End frequency [Hz].
    #[arg(long = "f1-hz", default_value_t = 200.0, allow_negative_numbers = true)]
    f1_hz: f64,
    /// Duration [s].
    #[arg(
        long = "duration-s",
        default_value_t = 120.0,
        allow_negative_numbers = true
    )]
    duration_s: f64,
    /// Sample rate [Hz].
    #[arg(
        long = "sample-rate-hz",
        default_value_t = 2000.0,
        allow_negative_numbers = true
    )]
    sample_rate_hz: f64,
    /// Standard deviation of Gaussian noise on the encoder output (output units).
    #[arg(
        long = "noise-std",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    noise_std: f64,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

#[derive(Debug, Args, Clone)]
struct WelchArgs {
    /// Samples per Welch segment (default: the largest power of two at most half the record).
    #[arg(long = "segment-len", value_name = "N")]
    segment_len: Option<usize>,
    /// Segment overlap, a fraction.
    #[arg(long, default_value_t = 0.75, allow_negative_numbers = true)]
    overlap: f64,
    /// hann or rectangular.
    #[arg(long, value_enum, default_value = "hann")]
    window: WindowArg,
    /// none, mean or linear.
    #[arg(long, value_enum, default_value = "linear")]
    detrend: DetrendArg,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum InputKind {
    Auto,
    Records,
    Response,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum SweepArg {
    Linear,
    Log,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
enum WeightArg {
    Relative,
    Uniform,
    Sqrt,
    Coherence,
    User,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum OriginArg {
    Fitted,
    #[value(alias = "free")]
    None,
    Prescribed,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum StartingArg {
    ComplexLog,
    ComplexLinear,
    RealLog,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum WindowArg {
    Hann,
    Rectangular,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum DetrendArg {
    None,
    Mean,
    Linear,
}

impl ChirpArgs {
    fn test(&self) -> ChirpTest {
        ChirpTest {
            sweep: match self.sweep {
                SweepArg::Linear => ChirpSweep::Linear,
                SweepArg::Log => ChirpSweep::Logarithmic,
            },
            amplitude_nm: self.amplitude_nm,
            f0_hz: self.f0_hz,
            f1_hz: self.f1_hz,
            duration_s: self.duration_s,
            sample_rate_hz: self.sample_rate_hz,
            noise_std: self.noise_std,
            seed: self.seed,
        }
    }
}

impl WelchArgs {
    fn settings(&self) -> WelchSettings {
        WelchSettings {
            segment_len: self.segment_len.unwrap_or(0),
            overlap: self.overlap,
            window: match self.window {
                WindowArg::Hann => Window::Hann,
                WindowArg::Rectangular => Window::Rectangular,
            },
            detrend: match self.detrend {
                DetrendArg::None => Detrend::None,
                DetrendArg::Mean => Detrend::Mean,
                DetrendArg::Linear => Detrend::Linear,
            },
        }
    }
}

/// The one error type of the CLI: printed as one line, exit status 2.
#[derive(Debug, thiserror::Error)]
enum CliError {
    #[error("{0}")]
    Model(#[from] ModelError),
    #[error("{0}")]
    Io(String),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                print!("{e}");
                return ExitCode::SUCCESS;
            }
            let text = e.to_string();
            let line = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("invalid arguments");
            eprintln!("{}", line.trim());
            return ExitCode::from(2);
        }
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn read_file(path: &Path) -> Result<String, CliError> {
    let meta = std::fs::metadata(path)
        .map_err(|e| CliError::Io(format!("cannot read {}: {e}", path.display())))?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(CliError::Io(format!(
            "{} is larger than {MAX_FILE_BYTES} bytes",
            path.display()
        )));
    }
    std::fs::read_to_string(path)
        .map_err(|e| CliError::Io(format!("cannot read {}: {e}", path.display())))
}

fn load_scenario(args: &ModelArgs) -> Result<Scenario, CliError> {
    let mut scenario = match &args.scenario {
        Some(path) => Scenario::from_json(&read_file(path)?)
            .map_err(|e| CliError::Io(format!("{}: {e}", path.display())))?,
        None => Scenario::default(),
    };
    for item in &args.set {
        let Some((name, value)) = item.split_once('=') else {
            return Err(CliError::Io(format!(
                "--set '{item}' must look like NAME=VALUE, e.g. k4=60000"
            )));
        };
        let name = ParamName::parse(name)?;
        let value = stewart_model::input::parse_number(value)
            .ok_or_else(|| ModelError::out_of_range(name.as_str(), f64::NAN, name.allowed()))?;
        scenario.parameters = scenario.parameters.with(name, value)?;
    }
    scenario.parameters.validate()?;
    Ok(scenario)
}

fn print_json(value: &serde_json::Value) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| CliError::Io(e.to_string()))?;
    println!("{text}");
    Ok(())
}

fn run(command: Command) -> Result<(), CliError> {
    match command {
        Command::Derive {
            model,
            inclined_strut,
            json,
        } => {
            let scenario = load_scenario(&model)?;
            let mut inputs = scenario.derivation;
            if inclined_strut {
                inputs.projection = stewart_model::derivation::Projection::InclinedStrut;
            }
            let d = Derivation::new(&inputs, scenario.parameters.c1_n_s_per_m)?;
            if json {
                print_json(&serde_json::to_value(&d).map_err(|e| CliError::Io(e.to_string()))?)
            } else {
                for s in &d.steps {
                    let printed = s.printed.clone().unwrap_or_else(|| "-".to_owned());
                    let verdict = match s.agreement {
                        stewart_model::derivation::Agreement::Agrees => "agrees",
                        stewart_model::derivation::Agreement::Disagrees => "DISAGREES",
                        stewart_model::derivation::Agreement::LastDigit => "last digit off",
                        stewart_model::derivation::Agreement::Input => "input",
                        stewart_model::derivation::Agreement::NotPrinted => "",
                    };
                    println!(
                        "{:<28} {:>14.6e} {:<6} printed {:<12} {verdict}",
                        s.symbol, s.value, s.unit, printed
                    );
                }
                println!();
                for line in &d.discrepancies {
                    println!("! {line}");
                }
                Ok(())
            }
        }
        Command::Modal { model, json } => {
            let scenario = load_scenario(&model)?;
            let m = ModalAnalysis::new(&scenario.parameters)?;
            if json {
                let mut v = serde_json::to_value(&m).map_err(|e| CliError::Io(e.to_string()))?;
                v["parameters_sensitivity_order"] = json!(ParamName::ALL.map(ParamName::as_str));
                v["descriptions"] = json!((0..3).map(|i| m.describe(i)).collect::<Vec<_>>());
                v["c1_is_assumed"] = json!(true);
                print_json(&v)
            } else {
                println!("mode  f_n [Hz]      f_d [Hz]      zeta          shape (x1, x2, x3)");
                for i in 0..3 {
                    let s = m.mode_shapes[i];
                    println!(
                        "{}     {:<13.6} {:<13.6} {:<13.6e} ({:+.4}, {:+.4}, {:+.4})  {}",
                        i + 1,
                        m.natural_frequencies_hz[i],
                        m.damped_frequencies_hz[i],
                        m.damping_ratios[i],
                        s[0],
                        s[1],
                        s[2],
                        m.describe(i)
                    );
                }
                let x = m.static_deflection_m_per_n;
                println!(
                    "static deflection per N at m1: x1 {:.6e}, x2 {:.6e}, x3 {:.6e} m/N",
                    x[0], x[1], x[2]
                );
                Ok(())
            }
        }
        Command::Simulate {
            model,
            input,
            t_end,
            dt,
            format,
            output,
        } => {
            let mut scenario = load_scenario(&model)?;
            if let Some(spec) = input {
                scenario.input = match spec.strip_prefix("file:") {
                    Some(path) => {
                        let path = Path::new(path);
                        InputSignal::from_csv(&read_file(path)?)
                            .map_err(|e| CliError::Io(format!("{}: {e}", path.display())))?
                    }
                    None => InputSignal::parse_spec(&spec)?,
                };
            }
            let settings = SimulationSettings {
                t_end_s: t_end.unwrap_or(scenario.simulation.t_end_s),
                dt_s: dt.unwrap_or(scenario.simulation.dt_s),
            };
            simulate(&scenario, &settings, format, output.as_deref())
        }
        Command::Frf {
            model,
            f_min,
            f_max,
            points,
            refine,
            json,
        } => {
            let scenario = load_scenario(&model)?;
            let grid = if refine > 0 {
                FrequencyGrid::Refined {
                    f_min_hz: f_min,
                    f_max_hz: f_max,
                    points,
                    per_mode: refine,
                }
            } else {
                FrequencyGrid::Log {
                    f_min_hz: f_min,
                    f_max_hz: f_max,
                    points,
                }
            };
            let r = FrequencyResponse::on_grid(&scenario.parameters, &grid)?;
            if json {
                let part = |b: stewart_model::frf::Bode, unit_key: &str| {
                    let mut o = serde_json::Map::new();
                    o.insert(unit_key.to_owned(), json!(b.magnitude));
                    o.insert("magnitude_db".to_owned(), json!(b.magnitude_db));
                    o.insert("phase_deg".to_owned(), json!(b.phase_deg));
                    serde_json::Value::Object(o)
                };
                print_json(&json!({
                    "frequency_hz": r.frequency_hz,
                    "x1": part(r.bode(0), "magnitude_m_per_n"),
                    "x2": part(r.bode(1), "magnitude_m_per_n"),
                    "x3": part(r.bode(2), "magnitude_m_per_n"),
                    "transmissibility": part(r.bode_transmissibility(), "magnitude"),
                }))
            } else {
                let b = [r.bode(0), r.bode(1), r.bode(2), r.bode_transmissibility()];
                let mut out = BufWriter::new(std::io::stdout().lock());
                let io = |e: std::io::Error| CliError::Io(e.to_string());
                writeln!(out, "frequency_hz,x1_m_per_n,x1_phase_deg,x2_m_per_n,x2_phase_deg,x3_m_per_n,x3_phase_deg,transmissibility,transmissibility_phase_deg").map_err(io)?;
                for k in 0..r.frequency_hz.len() {
                    write!(out, "{}", r.frequency_hz[k]).map_err(io)?;
                    for bi in &b {
                        write!(out, ",{},{}", bi.magnitude[k], bi.phase_deg[k]).map_err(io)?;
                    }
                    writeln!(out).map_err(io)?;
                }
                out.flush().map_err(io)
            }
        }
        Command::Sweep {
            name,
            from,
            to,
            points,
            log,
            model,
            json,
        } => {
            let scenario = load_scenario(&model)?;
            let name = ParamName::parse(&name)?;
            let spacing = if log {
                Spacing::Logarithmic
            } else {
                Spacing::Linear
            };
            let s = Sweep::new(&scenario.parameters, name, from, to, points, spacing)?;
            if json {
                print_json(&serde_json::to_value(&s).map_err(|e| CliError::Io(e.to_string()))?)
            } else {
                println!(
                    "{},f1_hz,f2_hz,f3_hz,zeta1,zeta2,zeta3,x1_static_m_per_n,x3_peak_m_per_n",
                    name.as_str()
                );
                for k in 0..s.values.len() {
                    let f = s.natural_frequencies_hz[k];
                    let z = s.damping_ratios[k];
                    println!(
                        "{},{},{},{},{},{},{},{},{}",
                        s.values[k],
                        f[0],
                        f[1],
                        f[2],
                        z[0],
                        z[1],
                        z[2],
                        s.static_deflection_m_per_n[k][0],
                        s.peak_receptance_m_per_n[k][2]
                    );
                }
                Ok(())
            }
        }
        Command::Motor { json } => {
            let report = MotorReport::new(&TransferFunction::table_iii())?;
            if json {
                print_json(&serde_json::to_value(&report).map_err(|e| CliError::Io(e.to_string()))?)
            } else {
                let show = |v: &[ComplexValue]| {
                    v.iter()
                        .map(|c| format!("{:.6} {:+.6}j", c.re, c.im))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                println!("poles [rad/s]: {}", show(&report.poles));
                println!("zeros [rad/s]: {}", show(&report.zeros));
                println!(
                    "right-half-plane zeros: {}",
                    show(&report.right_half_plane_zeros)
                );
                println!("{}", report.note);
                Ok(())
            }
        }
        Command::Link { model, view } => {
            let scenario = load_scenario(&model)?;
            if let Some(v) = &view
                && !v.chars().all(|c| c.is_ascii_alphanumeric())
            {
                return Err(CliError::Io(format!(
                    "--view '{v}' must be a name such as time, modes or frf"
                )));
            }
            println!("{}", scenario.to_fragment(view.as_deref()));
            Ok(())
        }
        Command::Timing { steps, repeats } => timing(steps, repeats),
        Command::Chirp { chirp, output } => {
            let records = chirp.test().run(&TransferFunction::table_iii())?;
            write_text(&records.to_csv(), output.as_deref())
        }
        Command::Estimate {
            input,
            welch,
            output,
        } => {
            let records = Records::from_csv(&read_file(&input)?)
                .map_err(|e| CliError::Io(format!("{}: {e}", input.display())))?;
            let est = estimate_h1(&records, &welch.settings())?;
            let mut text = String::from("frequency_hz,re,im,coherence\n");
            for k in 0..est.frequency_hz.len() {
                let h = est.h1[k];
                // Bins without input power have no estimate: left out, so `fit` can read the file.
                if !(h.re.is_finite() && h.im.is_finite() && est.coherence[k].is_finite()) {
                    continue;
                }
                text.push_str(&format!(
                    "{},{},{},{}\n",
                    est.frequency_hz[k], h.re, h.im, est.coherence[k]
                ));
            }
            write_text(&text, output.as_deref())
        }
        Command::Fit {
            input,
            input_kind,
            poles,
            weight,
            origin_pole,
            starting,
            no_constant,
            proportional,
            allow_unstable,
            max_iterations,
            tolerance,
            f_min,
            f_max,
            min_coherence,
            welch,
            scan,
            json,
        } => {
            let settings = FitSettings {
                poles,
                weighting: Weighting::Relative,
                origin: match origin_pole {
                    OriginArg::Fitted | OriginArg::None => OriginPole::Fitted,
                    OriginArg::Prescribed => OriginPole::Prescribed,
                },
                starting: match starting {
                    StartingArg::ComplexLog => StartingPoles::ComplexLog,
                    StartingArg::ComplexLinear => StartingPoles::ComplexLinear,
                    StartingArg::RealLog => StartingPoles::RealLog,
                },
                fit_constant: !no_constant,
                fit_proportional: proportional,
                enforce_stability: !allow_unstable,
                max_iterations,
                tolerance,
            };
            settings.validate()?;
            let text = read_file(&input)?;
            let in_file = |e: ModelError| CliError::Io(format!("{}: {e}", input.display()));
            let band = (f_min.unwrap_or(0.0), f_max.unwrap_or(f64::INFINITY));
            let (data, weighting, kind) =
                fit_input(&text, input_kind, weight, band, min_coherence, &welch).map_err(|e| {
                    match e {
                        CliError::Model(m) => in_file(m),
                        other => other,
                    }
                })?;
            let settings = FitSettings {
                weighting,
                ..settings
            };
            let started = std::time::Instant::now();
            let result = fit(&data, &settings)?;
            let elapsed_ms = started.elapsed().as_secs_f64() * 1e3;
            let scan = scan.map(|max| order_scan(&data, &settings, max));
            fit_report(
                &result,
                &data,
                &settings,
                kind,
                elapsed_ms,
                scan.as_deref(),
                json,
            )
        }
    }
}

fn write_text(text: &str, output: Option<&Path>) -> Result<(), CliError> {
    match output {
        Some(path) => std::fs::write(path, text)
            .map_err(|e| CliError::Io(format!("cannot write {}: {e}", path.display()))),
        None => {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            lock.write_all(text.as_bytes())
                .map_err(|e| CliError::Io(e.to_string()))
        }
    }
}

/// Reads the fit's input: response data, or records (told apart by a `t`/`time` first header).
fn fit_input(
    text: &str,
    kind: InputKind,
    weight: Option<WeightArg>,
    band: (f64, f64),
    min_coherence: f64,
    welch: &WelchArgs,
) -> Result<(FitData, Weighting, &'static str), CliError> {
    let records = match kind {
        InputKind::Records => true,
        InputKind::Response => false,
        InputKind::Auto => stewart_model::chirp::csv_kind(text) == CsvKind::Records,
    };
    if records {
        let records = Records::from_csv(text)?;
        let est = estimate_h1(&records, &welch.settings())?;
        let data = est.select(&Selection {
            f_min_hz: band.0.max(est.lowest_resolved_hz()),
            f_max_hz: band.1,
            min_coherence,
            max_points: Selection::default().max_points,
        })?;
        let weighting = match weight.unwrap_or(WeightArg::Coherence) {
            WeightArg::Coherence => Weighting::User(coherence_weights(&data, &est)),
            WeightArg::Relative => Weighting::Relative,
            WeightArg::Uniform => Weighting::Uniform,
            WeightArg::Sqrt => Weighting::RelativeSqrt,
            WeightArg::User => {
                return Err(CliError::Io(
                    "--weight user needs response data with a fourth column `weight`, not records"
                        .to_owned(),
                ));
            }
        };
        return Ok((data, weighting, "records"));
    }
    let (mut data, _) = frequency_data_from_csv(text)?;
    let user = if weight == Some(WeightArg::User) {
        Some(user_weights(text, data.frequency_hz.len())?)
    } else {
        None
    };
    let keep = data.retain_band(band.0, band.1);
    let weighting = match weight.unwrap_or(WeightArg::Relative) {
        WeightArg::Relative => Weighting::Relative,
        WeightArg::Uniform => Weighting::Uniform,
        WeightArg::Sqrt => Weighting::RelativeSqrt,
        WeightArg::User => {
            let w = user.unwrap_or_default();
            Weighting::User(
                w.into_iter()
                    .zip(&keep)
                    .filter(|(_, k)| **k)
                    .map(|(w, _)| w)
                    .collect(),
            )
        }
        WeightArg::Coherence => {
            return Err(CliError::Io(
                "--weight coherence needs records (t,input,output), not response data".to_owned(),
            ));
        }
    };
    Ok((data, weighting, "response"))
}

/// The fourth column `weight` of a response CSV, one per data row.
fn user_weights(text: &str, rows: usize) -> Result<Vec<f64>, CliError> {
    let w = stewart_model::welch::column_of_csv(text, 3, "frequency_hz,re,im,weight")?;
    if w.len() != rows {
        return Err(CliError::Io(format!(
            "--weight user: {} weights for {rows} data rows",
            w.len()
        )));
    }
    Ok(w)
}

fn fit_report(
    result: &FitResult,
    data: &FitData,
    settings: &FitSettings,
    kind: &str,
    elapsed_ms: f64,
    scan: Option<&[OrderPoint]>,
    json: bool,
) -> Result<(), CliError> {
    let weight = match &settings.weighting {
        Weighting::Uniform => "uniform",
        Weighting::Relative => "relative",
        Weighting::RelativeSqrt => "sqrt",
        Weighting::User(_) => "user",
    };
    let layout = result.model.table_layout();
    if json {
        let v = json!({
            "poles": result.model.poles,
            "residues": result.model.residues,
            "d": result.model.d,
            "e": result.model.e,
            "rms_error": result.rms_error,
            "weighted_rms_error": result.weighted_rms_error,
            "iterations": result.iterations,
            "converged": result.converged,
            "error_history": result.error_history,
            "elapsed_ms": elapsed_ms,
            "samples": data.frequency_hz.len(),
            "input": kind,
            "weight": weight,
            "origin_pole": match settings.origin {
                OriginPole::Fitted => "fitted",
                OriginPole::Prescribed => "prescribed",
            },
            "state_space": result.model.state_space(),
            "transfer_function": result.model.transfer_function(),
            "table_iii_layout": layout,
            "order_scan": scan,
        });
        return print_json(&v);
    }
    println!(
        "{} poles fitted to {} samples ({kind}, {weight} weighting) in {} iterations{}",
        result.model.poles.len(),
        data.frequency_hz.len(),
        result.iterations,
        if result.converged {
            ""
        } else {
            " (not converged)"
        }
    );
    println!("relative RMS error: {:.3e}", result.rms_error);
    println!("pole [rad/s]                          residue");
    for (p, r) in result.model.poles.iter().zip(&result.model.residues) {
        println!(
            "{:>16.9e} {:+.9e}j   {:>16.9e} {:+.9e}j",
            p.re, p.im, r.re, r.im
        );
    }
    println!("d = {:.9e}, e = {:.9e}", result.model.d, result.model.e);
    let den = if layout.origin_factor { ") s" } else { ")" };
    println!(
        "Table III layout: num a0.. = {:?}; den (b0.. = {:?}{den}",
        layout.a, layout.b
    );
    if let Some(scan) = scan {
        println!("poles  relative RMS error");
        for p in scan {
            println!("{:>5}  {:.3e}", p.poles, p.rms_error);
        }
    }
    Ok(())
}

fn timing(steps: usize, repeats: usize) -> Result<(), CliError> {
    if steps == 0 || steps > 10_000_000 || repeats == 0 || repeats > 1000 {
        return Err(CliError::Io(
            "--steps must be 1..=1e7 and --repeats 1..=1000".to_owned(),
        ));
    }
    let scenario = Scenario::default();
    #[allow(clippy::cast_precision_loss)]
    let settings = SimulationSettings {
        t_end_s: steps as f64 * 1e-5,
        dt_s: 1e-5,
    };
    let input = InputSignal::Step {
        amplitude_n: 1000.0,
    };
    let mut stored = Vec::with_capacity(repeats);
    let mut reused = Vec::with_capacity(repeats);
    let mut streamed = Vec::with_capacity(repeats);
    let mut buffers = stewart_model::simulation::TimeSeries::default();
    let mut checksum = 0.0;
    let p = &scenario.parameters;
    for _ in 0..repeats {
        // Stored: every state at every sample kept in memory, as lsim returns it.
        let start = std::time::Instant::now();
        let sim = Simulator::new(p, &input, &scenario.initial, &settings, EnergyTracking::Off)?;
        let series = sim.run_collect()?;
        stored.push(start.elapsed().as_secs_f64());
        checksum += series.x_m[2].last().copied().unwrap_or(0.0);
        drop(series);
        // Stored into buffers kept from the previous run (what the app does on every edit).
        let start = std::time::Instant::now();
        let sim = Simulator::new(p, &input, &scenario.initial, &settings, EnergyTracking::Off)?;
        sim.run_into(&mut buffers)?;
        reused.push(start.elapsed().as_secs_f64());
        checksum += buffers.x_m[1].last().copied().unwrap_or(0.0);
        // Streamed: each sample handed to a consumer (as the CLI writes CSV), nothing stored.
        let start = std::time::Instant::now();
        let sim = Simulator::new(p, &input, &scenario.initial, &settings, EnergyTracking::Off)?;
        let mut peak = 0.0_f64;
        sim.run(|s| peak = peak.max(s.x_m[2].abs()))?;
        streamed.push(start.elapsed().as_secs_f64());
        checksum += peak;
    }
    stored.sort_by(f64::total_cmp);
    reused.sort_by(f64::total_cmp);
    streamed.sort_by(f64::total_cmp);
    print_json(&json!({
        "steps": steps,
        "median_s": stored[stored.len() / 2],
        "median_reused_s": reused[reused.len() / 2],
        "median_streamed_s": streamed[streamed.len() / 2],
        "checksum": checksum,
    }))
}

fn simulate(
    scenario: &Scenario,
    settings: &SimulationSettings,
    format: Format,
    output: Option<&Path>,
) -> Result<(), CliError> {
    let p = scenario.parameters;
    let sim = Simulator::new(
        &p,
        &scenario.input,
        &scenario.initial,
        settings,
        EnergyTracking::On,
    )?;
    let sink: Box<dyn Write> = match output {
        Some(path) => Box::new(
            std::fs::File::create(path)
                .map_err(|e| CliError::Io(format!("cannot write {}: {e}", path.display())))?,
        ),
        None => Box::new(std::io::stdout().lock()),
    };
    let mut out = BufWriter::new(sink);
    let io = |e: std::io::Error| CliError::Io(e.to_string());
    match format {
        Format::Csv => {
            writeln!(
                out,
                "t,x1,x2,x3,v1,v2,v3,fa,a1,a2,a3,base_reaction,kinetic,potential,dissipated,work"
            )
            .map_err(io)?;
            let mut failure = None;
            sim.run(|s| {
                if failure.is_some() {
                    return;
                }
                let d = DerivedOutputs::new(&p, &s.x_m, &s.v_m_per_s, s.fa_n);
                let a = d.acceleration_m_per_s2;
                if let Err(e) = writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    s.t_s,
                    s.x_m[0],
                    s.x_m[1],
                    s.x_m[2],
                    s.v_m_per_s[0],
                    s.v_m_per_s[1],
                    s.v_m_per_s[2],
                    s.fa_n,
                    a[0],
                    a[1],
                    a[2],
                    d.base_reaction_n,
                    d.kinetic_total_j(),
                    d.potential_total_j(),
                    s.dissipated_j,
                    s.work_j
                ) {
                    failure = Some(e);
                }
            })?;
            if let Some(e) = failure {
                return Err(io(e));
            }
        }
        Format::Json => {
            let series = sim.run_collect()?;
            let value = json!({
                "t": series.t_s, "x1": series.x_m[0], "x2": series.x_m[1], "x3": series.x_m[2],
                "v1": series.v_m_per_s[0], "v2": series.v_m_per_s[1], "v3": series.v_m_per_s[2],
                "fa": series.fa_n, "dissipated": series.dissipated_j, "work": series.work_j,
            });
            serde_json::to_writer(&mut out, &value).map_err(|e| CliError::Io(e.to_string()))?;
            writeln!(out).map_err(io)?;
        }
        Format::Summary => {
            let mut peaks = [(0.0_f64, 0.0_f64); 7]; // x1..x3, v1..v3, base reaction: (|peak| value, t)
            let mut last = Sample::default();
            let mut balance = 0.0_f64;
            let e0 = stewart_model::system::mechanical_energy_j(
                &p,
                &scenario.initial.x_m,
                &scenario.initial.v_m_per_s,
            );
            sim.run(|s| {
                let d = DerivedOutputs::new(&p, &s.x_m, &s.v_m_per_s, s.fa_n);
                let vals = [
                    s.x_m[0],
                    s.x_m[1],
                    s.x_m[2],
                    s.v_m_per_s[0],
                    s.v_m_per_s[1],
                    s.v_m_per_s[2],
                    d.base_reaction_n,
                ];
                for (slot, v) in peaks.iter_mut().zip(vals) {
                    if v.abs() > slot.0.abs() {
                        *slot = (v, s.t_s);
                    }
                }
                let e = d.kinetic_total_j() + d.potential_total_j();
                balance = balance.max((s.work_j - (e - e0) - s.dissipated_j).abs());
                last = *s;
            })?;
            let names = ["x1", "x2", "x3", "v1", "v2", "v3", "base_reaction"];
            let mut peak_obj = serde_json::Map::new();
            for (n, (v, t)) in names.iter().zip(peaks) {
                peak_obj.insert((*n).to_owned(), json!({"value": v, "t": t}));
            }
            let value = json!({
                "samples": sim.sample_count(),
                "t_end": last.t_s,
                "final": {"x1": last.x_m[0], "x2": last.x_m[1], "x3": last.x_m[2],
                          "v1": last.v_m_per_s[0], "v2": last.v_m_per_s[1], "v3": last.v_m_per_s[2], "fa": last.fa_n},
                "peaks": peak_obj,
                "dissipated_j": last.dissipated_j,
                "work_j": last.work_j,
                "max_energy_balance_error_j": balance,
            });
            let text =
                serde_json::to_string_pretty(&value).map_err(|e| CliError::Io(e.to_string()))?;
            writeln!(out, "{text}").map_err(io)?;
        }
    }
    out.flush().map_err(io)
}
