//! The `vpt` command line: argument types and dispatch, testable without a process.

pub mod calibrate;
pub mod can;
pub mod frame;
pub mod rules;
pub mod run;
#[cfg(feature = "sim")]
pub mod sim;
#[cfg(feature = "sim")]
pub mod tune;

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::Result;

// The features as text, for the version line.
#[cfg(feature = "sim")]
macro_rules! sim_feature {
    () => {
        " sim"
    };
}
#[cfg(not(feature = "sim"))]
macro_rules! sim_feature {
    () => {
        ""
    };
}
#[cfg(all(feature = "v4l2", target_os = "linux"))]
macro_rules! v4l2_feature {
    () => {
        " v4l2"
    };
}
#[cfg(not(all(feature = "v4l2", target_os = "linux")))]
macro_rules! v4l2_feature {
    () => {
        ""
    };
}

/// The version line: the crate's version and the cargo features this binary was built with
/// (a vehicle build without `v4l2` cannot read a camera).
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (features:",
    sim_feature!(),
    v4l2_feature!(),
    ")"
);

/// vpt: visual path tracking for the park shuttle.
#[derive(Debug, Parser)]
#[command(name = "vpt", version = VERSION, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The top-level commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Print a shell completion script: `vpt completions bash > /etc/bash_completion.d/vpt`
    /// (zsh: into a folder of `$fpath` as `_vpt`; fish: `~/.config/fish/completions/vpt.fish`).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Check, evaluate, plot and compare fuzzy rulesets.
    #[command(subcommand)]
    Rules(RulesCommand),
    /// Encode, decode and list CAN frames of a DBC file or a RON frame description.
    #[command(subcommand)]
    Can(CanCommand),
    /// Run the lane pipeline on one image and write its pictures (bird's-eye view, channels
    /// after CLAHE, votes, and the windows and fit over the view).
    Frame {
        /// The image.
        image: PathBuf,
        /// The camera description; by default the frames' own (`camera.ron` in their folder,
        /// written by `vpt synth` and `vpt run --record`), else lane-vision/cameras/park.ron.
        #[arg(long)]
        camera: Option<PathBuf>,
        /// Pipeline settings (lane-vision RON); the park defaults when absent.
        #[arg(long)]
        pipeline: Option<PathBuf>,
        /// Where to write the pictures.
        #[arg(long, default_value = "out/frame")]
        out: PathBuf,
    },
    /// Run the lane pipeline over a folder of frames in order: a CSV of measurements, the
    /// per-stage timing summary, and optionally TuSimple-format predictions.
    Frames {
        /// The folder of frames; or of folders of frames (a CULane-style tree), each a sequence
        /// run afresh, in name order.
        dir: PathBuf,
        /// The camera description; by default the frames' own (`camera.ron` in their folder,
        /// written by `vpt synth` and `vpt run --record`), else lane-vision/cameras/park.ron.
        #[arg(long)]
        camera: Option<PathBuf>,
        /// Pipeline settings (lane-vision RON); by default the built-in ones, made for the
        /// park shuttle's 320x240 camera (a road camera needs its own: lane-vision/cameras has
        /// culane-pipeline.ron and tusimple-pipeline.ron).
        #[arg(long)]
        pipeline: Option<PathBuf>,
        /// Where to write measurements.csv.
        #[arg(long, default_value = "out/frames")]
        out: PathBuf,
        /// Play the folder this many times (for timing; at least once).
        #[arg(long, default_value_t = 1, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
        repeat: usize,
        /// Write every fitted line in image coordinates, one TuSimple JSON object a frame.
        #[arg(long, value_name = "FILE.json")]
        lanes_out: Option<PathBuf>,
        /// The image rows of the predictions in `--lanes-out`, comma-separated, running down
        /// the image or up it (CULane lists its rows bottom-up); by default every 10th row,
        /// top-down.
        #[arg(long, requires = "lanes_out")]
        h_samples: Option<String>,
        /// Draw each line this far past its farthest seen window, metres, along its tangent
        /// past the view's far edge: labels draw lane lines on towards the horizon (what
        /// lane-vision's real-image test scores; chosen on TuSimple's tuning clip).
        #[arg(long, default_value_t = 100.0)]
        beyond_m: f64,
    },
    /// Write test frames drawn through a camera model: a straight line at a lateral offset (to
    /// bench-test `vpt run` and the CAN path without a camera).
    Synth {
        /// The camera description (the shuttle's, as `controller/configs/vehicle.ron` names).
        #[arg(long, default_value = "lane-vision/cameras/shuttle.ron")]
        camera: PathBuf,
        /// The folder to write PNG frames into.
        #[arg(long)]
        out: PathBuf,
        /// How many frames.
        #[arg(long, default_value_t = 10)]
        count: usize,
        /// The line's lateral offset, metres (> 0 right).
        #[arg(long, default_value_t = 0.3)]
        offset_m: f64,
    },
    /// Fit a camera to labelled lane lines over many frames (the labels' common vanishing
    /// point and a constant ego-lane width), print the lane-width and parallelism residuals
    /// before and after, and write the camera RON (the starting camera's form and mask).
    Calibrate {
        /// A CULane folder of `*.lines.txt` (or CULane's tree of such folders: frames are then
        /// named by their path below it), or a TuSimple label JSON file.
        labels: PathBuf,
        /// The starting camera: its form, image size, mask and distance scale are kept.
        #[arg(long)]
        camera: PathBuf,
        /// Frames to fit on: `FROM..TO` (names in text order, both included; `FROM..` or
        /// `..TO` leave an end open) or a name prefix
        /// (TuSimple: `clips/0313-1/`); all frames by default.
        #[arg(long)]
        tune: Option<String>,
        /// Frames to print residuals on only (not fitted on), as `--tune`.
        #[arg(long)]
        validate: Option<String>,
        /// The ego lane's width, metres (by default the lane the shipped CULane pipeline's lines
        /// start on).
        #[arg(long, default_value_t = lane_vision::calibrate::DEFAULT_LANE_WIDTH_M)]
        lane_width_m: f64,
        /// Where to write the fitted camera.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The loop on the vehicle: frames in, steering frames out on CAN (Ctrl-C stops cleanly).
    Run {
        /// The vehicle configuration (see controller/configs/vehicle.ron).
        #[arg(long)]
        config: PathBuf,
        /// A folder of frames (.jpg, .png) played in name order at the configured rate.
        #[arg(long, required_unless_present = "device", conflicts_with = "device")]
        frames: Option<PathBuf>,
        /// A V4L2 camera (`/dev/video0`): MJPEG, YUYV or RGB at the camera description's size,
        /// or at the smallest larger size of its aspect ratio, scaled down (Linux, the default
        /// `v4l2` cargo feature).
        #[arg(long)]
        device: Option<PathBuf>,
        /// Play the folder this many times (at least once).
        #[arg(long, default_value_t = 1, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
        repeat: usize,
        /// Send on this SocketCAN interface (can0, vcan0).
        #[arg(long, conflicts_with = "log")]
        can: Option<String>,
        /// Write the frames to this candump log file instead.
        #[arg(long)]
        log: Option<PathBuf>,
        /// The interface name written in the log.
        #[arg(long, default_value = "can0")]
        log_iface: String,
        /// How to pace the frames: `rate` (time-triggered at the configured rate, the read
        /// included) or `none` (back to back, as fast as possible).
        #[arg(long, value_enum, default_value = "rate")]
        pace: run::PaceArg,
        /// The same as `--pace none`.
        #[arg(long, conflicts_with = "pace")]
        fast: bool,
        /// Record the run into this new folder: the frames (PNG), `camera.ron`, `run.csv` and
        /// `run.mcap`; `vpt run --frames DIR` replays it.
        #[arg(long)]
        record: Option<PathBuf>,
    },
    /// Run the paper's Table 2 experiments in the virtual park scene through the vehicle's own
    /// loop: a table beside the paper's figures, per-frame CSVs and pictures.
    #[cfg(feature = "sim")]
    Experiments {
        /// The experiments file.
        #[arg(long, default_value = "controller/experiments/table2.ron")]
        file: PathBuf,
        /// Only these experiments, comma-separated (`SET-V,SET-PP`); with --robustness, only
        /// these controllers.
        #[arg(long)]
        only: Option<String>,
        /// Run the robustness matrix instead: every controller under each condition (a
        /// dynamic bicycle, actuator lag, camera pitch error, vision latency, night), written
        /// as robustness.txt, .csv, .json and .png beside Table 2's outputs.
        #[arg(long, value_name = "FILE", num_args = 0..=1,
              default_missing_value = "controller/experiments/robustness.ron")]
        robustness: Option<PathBuf>,
        /// Outputs and how to run.
        #[command(flatten)]
        run: SimRunArgs,
    },
    /// Run one scenario with one controller in the virtual park scene, or sweep one parameter.
    #[cfg(feature = "sim")]
    Sim {
        /// The park-sim scenario (park-sim/scenarios/*.ron).
        #[arg(long)]
        scenario: PathBuf,
        /// The controller (controller/configs/*.ron).
        #[arg(long)]
        controller: PathBuf,
        /// The vehicle configuration (camera, steering, CAN frame, loop).
        #[arg(long, default_value = "controller/configs/vehicle.ron")]
        vehicle: PathBuf,
        /// Runs over a grid of one parameter, in parallel: `PARAM=V1,V2,...` with PARAM one of
        /// kp, ki, kd, speed (km/h), radius (m, every arc), lookahead (m).
        #[arg(long, value_name = "PARAM=V1,V2,...")]
        sweep: Option<String>,
        /// Outputs and how to run.
        #[command(flatten)]
        run: SimRunArgs,
    },
    /// Tune a controller's parameters (PID gains, look-ahead, membership peaks) by CMA-ES on
    /// training scenarios, evaluate start and best on validation scenarios, write the tuned RON
    /// files (see controller/experiments/tune-set-v.ron).
    #[cfg(feature = "sim")]
    Tune {
        /// The tuning file.
        file: PathBuf,
        /// Where to write the tuned files, the report and every run's result (default:
        /// out/tune/NAME).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at the same time (default: the cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Run only shard K of N of the next stage's runs and write them to --json.
        #[arg(long, value_name = "K/N")]
        shard: Option<crate::shard::Shard>,
        /// A folder of results already made (`*.jsonl`: `vpt merge` outputs, shard files).
        #[arg(long, value_name = "DIR")]
        cache: Option<PathBuf>,
        /// With --shard: the file the shard's results go to.
        #[arg(long, value_name = "FILE.jsonl")]
        json: Option<PathBuf>,
    },
    /// Put the results of `--shard K/N` runs (a sweep's, a tuning stage's) back together: the
    /// lines the unsharded run writes, in its order.
    #[cfg(feature = "sim")]
    Merge {
        /// The shard files, every one of the N.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Where to write the merged lines (stdout when absent).
        #[arg(long, short, value_name = "FILE.jsonl")]
        output: Option<PathBuf>,
    },
}

/// Outputs and options shared by `vpt experiments` and `vpt sim`.
#[cfg(feature = "sim")]
#[derive(Debug, Clone, clap::Args)]
pub struct SimRunArgs {
    /// Where to write the CSVs and pictures (default: out/experiments, or out/sim for `vpt sim`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the results, one JSON object a run, to this file.
    #[arg(long, value_name = "FILE.json")]
    pub json: Option<PathBuf>,
    /// Runs at the same time (default: the cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Ideal perception: the controllers get the true EOD and EOA at the far point instead
    /// of the pipeline's, to tell perception errors from control errors.
    #[arg(long)]
    pub ideal_perception: bool,
    /// Record each run into DIR/NAME (its camera frames, `camera.ron`, `run.csv` and
    /// `run.mcap`, as `vpt run --record`); `vpt run --frames DIR/NAME` replays its frames.
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// Run only shard K of N of the runs (run i when i % N == K - 1) and write their results
    /// to --json as a shard file for `vpt merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<crate::shard::Shard>,
    /// Pitch the simulated camera this many degrees further down than the vehicle's camera
    /// file says (the scenarios' `vehicle.camera_pitch_error_deg`): a bumped camera.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub camera_pitch_error_deg: Option<f64>,
    /// Run the pipeline's online calibration of the camera's pitch (its default settings),
    /// whatever the pipeline file says, and print its estimate after the table.
    #[arg(long)]
    pub online_calibration: bool,
    /// Draw every pixel of every camera frame. By default the simulator draws a frame only
    /// where the pipeline's bird's-eye view samples it (the results are the same; kept
    /// pictures are drawn whole); this is for timing the renderer or checking that claim.
    #[arg(long)]
    pub full_frames: bool,
}

/// Where a frame's description comes from (one of the two).
#[derive(Debug, Clone, clap::Args)]
pub struct FrameSource {
    /// A DBC file (`vpt can encode` needs --message; decode finds each frame's message by
    /// its identifier).
    #[arg(long, conflicts_with = "frame")]
    pub dbc: Option<PathBuf>,
    /// The message's name in the DBC (for decode: only this message's frames are decoded).
    #[arg(long)]
    pub message: Option<String>,
    /// A RON frame description (as controller/frames/*.ron).
    #[arg(long)]
    pub frame: Option<PathBuf>,
    /// The checksum field and kind, for a DBC (which does not say): `CHECKSUM=toyota` or
    /// `CHECKSUM=xor`; decode checks it in every message that has that signal.
    #[arg(long, value_name = "SIGNAL=KIND")]
    pub checksum: Option<String>,
}

/// `vpt can ...`.
#[derive(Debug, Subcommand)]
pub enum CanCommand {
    /// Print the frame for the given signal values, as candump writes it (`2E4#81FA24008D000000`).
    ///
    /// A value may be a number or one of the signal's value names (`GEAR=D`). A signal left out
    /// is filled from a constant of the description, the counter, the checksum or the DBC's
    /// start value (GenSigStartValue); any other is refused, by name.
    Encode {
        /// The frame description.
        #[command(flatten)]
        source: FrameSource,
        /// The alive counter's value, when the description names a counter.
        #[arg(long, default_value_t = 0)]
        count: u64,
        /// Physical signal values, or value names.
        #[arg(value_name = "SIGNAL=VALUE")]
        values: Vec<String>,
    },
    /// Decode frames as cantools does (`candump -L can0 | vpt can decode --dbc car.dbc`).
    ///
    /// Frames are given as arguments, or read from candump log files or from standard input.
    /// Each frame is found in the DBC by its identifier; lines that are not frames of a known
    /// message are echoed unchanged. Values are printed at the signal's resolution, with units
    /// and value names.
    Decode {
        /// The frame description.
        #[command(flatten)]
        source: FrameSource,
        /// Print each message on one line.
        #[arg(short = 's', long)]
        single_line: bool,
        /// A candump log file (`candump -l`, `-L` or the default format); may be repeated.
        #[arg(long, value_name = "FILE")]
        log: Vec<PathBuf>,
        /// Frames as candump or cansend write them (`2E4#81FA24008D000000`); standard input
        /// when neither frames nor --log are given.
        #[arg(value_name = "FRAME")]
        frames: Vec<String>,
    },
    /// List a DBC's messages (or a RON frame description) with their signals.
    ///
    /// Each signal's start bit, length, byte order, type, scale, offset, range, unit, start
    /// value and value names; a message that cannot be a frame is listed with the reason.
    Dump {
        /// The DBC file, or a RON frame description (`.ron`).
        file: PathBuf,
        /// Only this message.
        #[arg(long)]
        message: Option<String>,
    },
}

/// `vpt rules ...`.
#[derive(Debug, Subcommand)]
pub enum RulesCommand {
    /// Validate a ruleset; print its summary and its formal properties (coverage,
    /// consistency, continuity, completeness, monotonicity, symmetry, gain), or every error
    /// with file, line and column.
    Check {
        /// The ruleset (RON).
        file: PathBuf,
        /// Exit 1 when a property is violated (coverage, conflicts, continuity, completeness,
        /// and the monotonicity or symmetry the ruleset promises): for CI on rule edits.
        #[arg(long)]
        strict: bool,
        /// Points per input axis of the analysis grids.
        #[arg(long, default_value_t = 101)]
        grid: usize,
    },
    /// Evaluate a ruleset: CSV rows on stdin (header: input names) to CSV on stdout, or one
    /// point given with --input.
    Eval {
        /// The ruleset (RON).
        file: PathBuf,
        /// One point, as NAME=VALUE pairs separated by commas: `EOD=0.3,EOA=-2`.
        #[arg(long, value_name = "NAME=VALUE,...")]
        input: Option<String>,
        /// Print how every rule fired and the aggregated output set (with --input).
        #[arg(long, requires = "input")]
        explain: bool,
    },
    /// Print the inference surface as a table, and optionally draw it and the membership
    /// functions as PNG pictures.
    Surface {
        /// The ruleset (RON).
        file: PathBuf,
        /// Grid points per input axis.
        #[arg(long, default_value_t = 21)]
        n: usize,
        /// Input along the columns (default: the first).
        #[arg(long)]
        x: Option<String>,
        /// Input along the rows (default: the second).
        #[arg(long)]
        y: Option<String>,
        /// Output to show (default: the first).
        #[arg(long)]
        output: Option<String>,
        /// Decimals in the table.
        #[arg(long, default_value_t = 3)]
        decimals: usize,
        /// Write the surface as a heat map to this PNG, and the membership functions of every
        /// variable beside it (`NAME.memberships.png`).
        #[arg(long, value_name = "OUT.png")]
        png: Option<PathBuf>,
        /// How to print the surface: a table, CSV (one grid point a row) or JSON.
        #[arg(long, value_enum, default_value = "text")]
        format: TableFormat,
    },
    /// Show where two rulesets' surfaces differ, and by how much, and which rules changed.
    Diff {
        /// The reference ruleset.
        a: PathBuf,
        /// The changed ruleset.
        b: PathBuf,
        /// Grid points per input axis.
        #[arg(long, default_value_t = 21)]
        n: usize,
        /// Differences at or below this are reported as equal.
        #[arg(long, default_value_t = 1e-9)]
        tolerance: f64,
        /// How to print the difference: words and a table, CSV (per output and grid point: A,
        /// B and B - A) or JSON (rules on one side only, and per output both surfaces).
        #[arg(long, value_enum, default_value = "text")]
        format: TableFormat,
        /// Draw A, B and B - A side by side into this PNG (`OUT.OUTPUT.png` per output when
        /// there are several).
        #[arg(long, value_name = "OUT.png")]
        png: Option<PathBuf>,
    },
    /// Read a fuzzylite (.fll), MATLAB (.fis) or IEC 61131-7 (.fcl) system and write it as a
    /// vpt RON ruleset.
    Import {
        /// The system to read (format from the extension).
        file: PathBuf,
        /// Where to write the RON ruleset (stdout when absent).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Replace the format's defuzzification semantics.
        #[arg(long, value_enum)]
        semantics: Option<SemanticsArg>,
    },
    /// Write a ruleset (any readable format) as fuzzylite FLL or MATLAB FIS.
    Export {
        /// The ruleset.
        file: PathBuf,
        /// The target format.
        #[arg(long, value_enum)]
        to: ExportFormat,
        /// Where to write (stdout when absent).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Compare a system's outputs with a reference engine's dataset (fuzzylite .fld: a header of
    /// variable names, inputs then outputs, and rows of values; `nan` where no rule fired).
    Verify {
        /// The system (.ron, .fll, .fis or .fcl).
        file: PathBuf,
        /// The reference dataset.
        #[arg(long)]
        against: PathBuf,
        /// Replace the system's defuzzification semantics.
        #[arg(long, value_enum)]
        semantics: Option<SemanticsArg>,
        /// Replace every integral defuzzifier's resolution.
        #[arg(long)]
        resolution: Option<usize>,
    },
}

/// How `vpt rules surface` and `diff` print.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TableFormat {
    /// Words and aligned tables, for a person.
    Text,
    /// Comma-separated values, one grid point a row, for a spreadsheet or pandas.
    Csv,
    /// JSON, for a program.
    Json,
}

/// `--semantics` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SemanticsArg {
    /// fuzzylite 7+: midpoint sampling at the file's resolution.
    Fuzzylite,
    /// MATLAB evalfis: 101 points, ends included.
    Matlab,
    /// The integral itself.
    Exact,
}

impl From<SemanticsArg> for fuzzy_engine::Semantics {
    fn from(s: SemanticsArg) -> Self {
        match s {
            SemanticsArg::Fuzzylite => Self::Fuzzylite,
            SemanticsArg::Matlab => Self::Matlab,
            SemanticsArg::Exact => Self::Exact,
        }
    }
}

/// `--to` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// fuzzylite language.
    Fll,
    /// MATLAB Fuzzy Logic Toolbox.
    Fis,
}

/// Runs a parsed command; `input` and `out` stand for stdin and stdout.
///
/// # Errors
/// Any failure of the command, with a message for the user.
pub fn run(cli: Cli, input: &mut dyn BufRead, out: &mut dyn Write) -> Result<ExitCode> {
    match cli.command {
        Command::Completions { shell } => {
            let mut cmd = <Cli as clap::CommandFactory>::command();
            // Into memory first: the generator panics on a failed write (a closed pipe).
            let mut script = Vec::new();
            clap_complete::generate(shell, &mut cmd, "vpt", &mut script);
            out.write_all(&script).map_err(crate::Error::stdio)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Rules(cmd) => rules::run(cmd, input, out),
        Command::Can(cmd) => can::run(cmd, input, out),
        Command::Frame {
            image,
            camera,
            pipeline,
            out: dir,
        } => frame::frame(&image, camera.as_deref(), pipeline.as_deref(), &dir, out),
        Command::Frames {
            dir,
            camera,
            pipeline,
            out: out_dir,
            repeat,
            lanes_out,
            h_samples,
            beyond_m,
        } => frame::frames(
            &dir,
            camera.as_deref(),
            pipeline.as_deref(),
            &out_dir,
            repeat,
            (lanes_out.as_deref(), h_samples.as_deref(), beyond_m),
            out,
        ),
        Command::Calibrate {
            labels,
            camera,
            tune,
            validate,
            lane_width_m,
            out: path,
        } => calibrate::run(
            &calibrate::Options {
                labels,
                camera,
                tune,
                validate,
                lane_width_m,
                out: path,
            },
            out,
        ),
        Command::Synth {
            camera,
            out: dir,
            count,
            offset_m,
        } => run::synth(&camera, &dir, count, offset_m, out),
        Command::Run {
            config,
            frames,
            device,
            repeat,
            can,
            log,
            log_iface,
            pace,
            fast,
            record,
        } => run::vehicle(
            &config,
            frames.as_deref(),
            device.as_deref(),
            repeat,
            can.as_deref(),
            log.as_deref(),
            &log_iface,
            if fast { run::PaceArg::None } else { pace },
            record.as_deref(),
            out,
        ),
        #[cfg(feature = "sim")]
        Command::Experiments {
            file,
            only,
            robustness,
            run,
        } => match robustness {
            Some(matrix) => crate::robustness::experiments(&matrix, only.as_deref(), &run, out),
            None => sim::experiments(&file, only.as_deref(), &run, out),
        },
        #[cfg(feature = "sim")]
        Command::Sim {
            scenario,
            controller,
            vehicle,
            sweep,
            run,
        } => sim::sim(
            &scenario,
            &controller,
            &vehicle,
            sweep.as_deref(),
            &run,
            out,
        ),
        #[cfg(feature = "sim")]
        Command::Tune {
            file,
            out: dir,
            jobs,
            shard,
            cache,
            json,
        } => tune::tune(
            &file,
            &tune::TuneOptions {
                out: dir,
                jobs,
                shard,
                cache,
                json,
            },
            out,
        ),
        #[cfg(feature = "sim")]
        Command::Merge { files, output } => tune::merge(&files, output.as_deref(), out),
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_well_formed() {
        super::Cli::command().debug_assert();
    }
}
