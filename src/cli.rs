//! The command line: one `#[derive(Args)]` struct per command. Parsing here
//! only checks what the user typed; the work is done by the library crates.

use clap::{Args, Parser, Subcommand, ValueEnum};
use hst_campaign::tune::{CostWeights, TuneStart};
use std::path::PathBuf;

/// `hst`: simulation and robust control of hydrostatic drive trains.
#[derive(Parser)]
#[command(
    name = "hst",
    version,
    about = "Simulation and robust control of hydrostatic drive trains"
)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Subcommand)]
pub enum Command {
    /// Run a scenario (a built-in name or a TOML file) and write its outputs.
    Run(RunArgs),
    /// List the built-in scenarios and controller kinds.
    List,
    /// Print a scenario as complete TOML with every key, ready to copy and edit.
    Show(ShowArgs),
    /// Tune a controller's gains (Nelder–Mead) against the cost over one or more scenarios.
    Tune(TuneArgs),
    /// Run controllers on scenarios with the same seed and compare them.
    Compare(CompareArgs),
    /// Run a campaign: Monte Carlo draws and grids over scenario keys, metrics of every run.
    Sweep(SweepArgs),
    /// Combine the folders of `hst sweep --shard K/N`, K = 1..N, into one campaign.
    Merge(MergeArgs),
    /// Replay a test-rig log through a scenario's plant: measured against simulated, NRMSE per output.
    Replay(ReplayArgs),
    /// Fit [plant] keys of a scenario to a test-rig log (Levenberg–Marquardt, 95 % intervals).
    Fit(FitArgs),
    /// Export the plant, the controller or the closed loop of a scenario as an FMI 2.0 Co-Simulation FMU.
    Fmu(FmuArgs),
}

/// The part of the drive an FMU holds.
#[derive(Clone, Copy, ValueEnum)]
pub enum PartArg {
    /// The truth plant with its sensors: u_p, u_m in; line pressures, encoder, angles out.
    Plant,
    /// The deployable controller: the measurements (and a reference) in; u_p, u_m and its status out.
    Controller,
    /// The whole `hst run`: the loop closed inside, the trace columns out.
    ClosedLoop,
}

/// `hst fmu`.
#[derive(Args)]
pub struct FmuArgs {
    /// What the FMU holds.
    #[arg(long, value_enum)]
    pub part: PartArg,
    /// The scenario: a built-in name or a TOML file.
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    #[command(flatten)]
    pub overrides: Overrides,
    /// The FMU to write (replaced if it exists).
    #[arg(long)]
    pub out: PathBuf,
    /// The shared library to pack (default: libhst_fmu beside hst, where cargo builds it).
    #[arg(long)]
    pub library: Option<PathBuf>,
}

/// What a log is replayed or fitted with: the scenario, what drives the
/// plant, the window.
#[derive(Args)]
pub struct LogArgs {
    /// The log: a CSV with `t_s`, inputs, pressures and speed (README, "Measured data").
    pub log: PathBuf,
    /// The scenario whose [plant] (and [engine], [[disturbance]]) the log drives: a built-in name or a TOML file.
    #[arg(long, default_value = "nominal")]
    pub scenario: String,
    #[command(flatten)]
    pub overrides: Overrides,
    /// What drives the plant (default: the angles where the log has them, else the commands).
    #[arg(long, value_enum)]
    pub drive: Option<DriveArg>,
    /// Use the rows from this time on, s.
    #[arg(long)]
    pub from_s: Option<f64>,
    /// Use the rows up to this time, s.
    #[arg(long)]
    pub to_s: Option<f64>,
}

/// `--drive`.
#[derive(Clone, Copy, ValueEnum)]
pub enum DriveArg {
    /// The valve commands `u_p`, `u_m` through the actuators.
    Commands,
    /// The measured angles `alpha_p`, `alpha_m`.
    Angles,
}

/// `hst replay`.
#[derive(Args)]
pub struct ReplayArgs {
    #[command(flatten)]
    pub log: LogArgs,
    /// Output directory (default: out/replay-<log name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `hst fit`.
#[derive(Args)]
pub struct FitArgs {
    #[command(flatten)]
    pub log: LogArgs,
    /// The [plant] keys to fit, comma-separated, each `KEY` (bounds: a tenth to ten times the scenario's value) or `KEY=LO:HI`.
    #[arg(long, required = true)]
    pub params: Vec<String>,
    /// Shooting segments: 1 is single shooting; N > 1 cuts the log into N, each from its own fitted initial state, continuity as residuals.
    #[arg(long, default_value_t = 1)]
    pub segments: usize,
    /// Output directory (default: out/fit-<log name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `--set KEY=VALUE`, repeatable: scenario keys overridden on top of the file.
#[derive(Args)]
pub struct Overrides {
    /// Override a key: --set controller.sample_time_s=0.002 (value parsed as TOML, a bare word as a string).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `hst run`.
#[derive(Args)]
pub struct RunArgs {
    /// Built-in scenario name or path to a TOML file.
    #[arg(default_value = "paper")]
    pub scenario: String,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Output directory (default: out/<name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `hst show`.
#[derive(Args)]
pub struct ShowArgs {
    /// Built-in scenario name or path to a TOML file.
    pub scenario: String,
    #[command(flatten)]
    pub overrides: Overrides,
}

/// Where `hst tune` starts its search.
#[derive(Clone, Copy, ValueEnum)]
pub enum StartArg {
    /// The kind's shipped tuned gains (gains/<kind>.toml).
    Shipped,
    /// The scenarios' own gains (for the built-ins: the defaults of `hst show`); the shipped gains are tuned from here.
    Scenario,
}

impl From<StartArg> for TuneStart {
    fn from(s: StartArg) -> Self {
        match s {
            StartArg::Shipped => TuneStart::Shipped,
            StartArg::Scenario => TuneStart::Scenario,
        }
    }
}

/// `hst tune`.
#[derive(Args)]
pub struct TuneArgs {
    /// Scenarios the cost is averaged over (built-in names or files).
    #[arg(required = true)]
    pub scenarios: Vec<String>,
    /// Controller kind to tune.
    #[arg(long)]
    pub controller: String,
    /// Where the search starts.
    #[arg(long, value_enum, default_value = "shipped")]
    pub start: StartArg,
    /// Gain sets to evaluate (each runs every scenario once).
    #[arg(long, default_value_t = 400)]
    pub budget: usize,
    /// Weight of the chattering indices in the cost, s.
    #[arg(long, default_value_t = CostWeights::default().chatter_weight_s)]
    pub chatter_weight: f64,
    /// Weight of the RMS of e_Δp in the cost, 1/bar (0: IAE only).
    #[arg(long, default_value_t = CostWeights::default().dp_rms_weight_per_bar)]
    pub dp_rms_weight: f64,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Where to write the TOML fragment (default: out/tune/<kind>.toml).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `hst compare`.
#[derive(Args)]
pub struct CompareArgs {
    /// Scenarios (default: every built-in closed-loop study).
    pub scenarios: Vec<String>,
    /// Comma-separated controller kinds (default: every closed-loop kind).
    #[arg(long, value_delimiter = ',')]
    pub controllers: Vec<String>,
    #[command(flatten)]
    pub overrides: Overrides,
    /// Output directory.
    #[arg(long, default_value = "out/compare")]
    pub out: PathBuf,
}

/// `hst sweep`.
#[derive(Args)]
pub struct SweepArgs {
    /// A built-in sweep (see --list) or a sweep spec file (TOML).
    #[arg(required_unless_present = "list")]
    pub spec: Option<String>,
    /// Output directory (default: out/sweep/<name>, or out/sweep/<name>.shard-K-of-N).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the campaign in --out where it stopped (starts it if --out is new or empty).
    #[arg(long)]
    pub resume: bool,
    /// Run only the runs i with i mod N = K-1 (K = 1..N); `hst merge` combines the N folders.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Worker threads (default and at most: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// List the built-in sweeps.
    #[arg(long)]
    pub list: bool,
    /// Print the scenario of run INDEX as complete TOML (for `hst run`) and run nothing.
    #[arg(long, value_name = "INDEX")]
    pub show_run: Option<u64>,
}

/// `hst merge`.
#[derive(Args)]
pub struct MergeArgs {
    /// Output directory (new or empty).
    #[arg(long)]
    pub out: PathBuf,
    /// The shard folders, all N of them, in any order.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
}
