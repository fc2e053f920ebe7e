//! The loop on the vehicle (`vpt run`): per frame measure, control, send.
//!
//! - Every command passes the [`Supervisor`]: a lost lane, a bad frame, a controller error or a
//!   caught panic holds the last command for `lost_hold_frames` frames while the Kalman filters
//!   predict, then commands straight wheels with the stop-request signal set, until a good frame
//!   comes back (the controller is then reset, so that no stale PID state kicks).
//! - The loop is time-triggered ([`Pace::Rate`]): frame k starts at start + k x period, the
//!   frame's read inside the period; a frame whose whole cycle (read to send) exceeds the period
//!   is counted as a deadline miss, and how late each frame started is reported.
//! - The ruleset is watched off the control path: a changed file is loaded and validated in a
//!   thread; a valid one replaces the old one between two frames, an invalid one is reported and
//!   the old one stays.
//! - A stop request (the `vpt` command sets it on SIGINT, SIGTERM, SIGHUP and SIGQUIT) ends
//!   the loop with a straight-wheels frame with the stop request, and a flushed sink.

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, TryRecvError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use lane_vision::image::Rgb;
use lane_vision::ipm::BirdsEye;
use lane_vision::{LaneMeasurement, LanePipeline};
use serde::{Deserialize, Serialize};

use crate::can::sink::{send_within, CanSink, SendStats};
use crate::can::{CanFrame, FrameSpec};
use crate::plugins::{LateralController, Observation, Pose, ReferencePath};
use crate::steering::SteeringLimits;
use crate::supervisor::{Fault, FaultCounts, Supervisor};
use fuzzy_engine::span::{Problem, Seg};

/// Which angle the CAN signal carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AngleKind {
    /// The steering-wheel angle (road-wheel angle x steering ratio).
    SteeringWheel,
    /// The road-wheel angle.
    RoadWheel,
}

/// How steering commands map onto a CAN frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CanCommandConfig {
    /// The frame description (RON), relative to the vehicle file.
    pub frame: PathBuf,
    /// The signal that carries the angle.
    pub angle_signal: String,
    /// Which angle it is.
    pub angle: AngleKind,
    /// Degrees per signal unit: the signal gets angle / scale (1 when the signal is in degrees;
    /// a DBC's own factor is applied by the frame description).
    #[serde(default = "one")]
    pub degrees_per_unit: f64,
    /// The stop-request signal and its value when stopping (e.g. a request flag cleared).
    #[serde(default)]
    pub stop_signal: Option<(String, f64, f64)>,
}

fn one() -> f64 {
    1.0
}

impl CanCommandConfig {
    /// The frame that commands `road_wheel_deg` (and the stop request when `stop`).
    ///
    /// # Errors
    /// A value the frame cannot carry (its bits or its declared range).
    pub fn encode(
        &self,
        frame: &FrameSpec,
        steering_ratio: f64,
        road_wheel_deg: f64,
        stop: bool,
        counter: u64,
    ) -> Result<CanFrame, crate::can::CanError> {
        let angle = match self.angle {
            AngleKind::SteeringWheel => road_wheel_deg * steering_ratio,
            AngleKind::RoadWheel => road_wheel_deg,
        } / self.degrees_per_unit;
        let mut values: Vec<(&str, f64)> = vec![(self.angle_signal.as_str(), angle)];
        if let Some((signal, normal, stopping)) = &self.stop_signal {
            values.push((signal.as_str(), if stop { *stopping } else { *normal }));
        }
        frame.encode(&values, counter)
    }
}

/// Loop timing and safety parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopConfig {
    /// Control rate (the camera rate), Hz.
    pub rate_hz: f64,
    /// Frames the last command is held while the lane is lost.
    pub lost_hold_frames: u32,
    /// Vehicle speed given to the plugins, m/s (the shuttle runs at a set speed).
    pub speed_mps: f64,
    /// The least [`LaneMeasurement::confidence`] (share of the windows that saw the line and
    /// agree with its fit, 0..=1) the loop steers on; a measurement below it is a fault like a
    /// lost lane (hold, then straight with the stop request), counted as `low confidence`. 0
    /// (the default) steers on every measurement that is not lost.
    #[serde(default)]
    pub min_confidence: f64,
}

impl Default for LoopConfig {
    /// 20 Hz, hold 5 frames (0.25 s), 10 km/h.
    fn default() -> Self {
        Self {
            rate_hz: 20.0,
            lost_hold_frames: 5,
            speed_mps: 10.0 / 3.6,
            min_confidence: 0.0,
        }
    }
}

/// What the loop did with one frame, for sources that keep a record (the simulator).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameRecord {
    /// The lane measurement (`None` for a bad frame).
    pub measurement: Option<LaneMeasurement>,
    /// The combined error the plugin acted on, when it has one.
    pub cte: Option<f64>,
    /// The road-wheel angle sent, degrees, > 0 left.
    pub command_deg: f64,
    /// Whether the stop request was sent.
    pub stopping: bool,
    /// Lane pipeline time, seconds.
    pub vision_s: f64,
    /// Controller and steering-limit time, seconds.
    pub control_s: f64,
}

/// A source of camera frames.
pub trait FrameSource {
    /// The next frame, `None` at the end.
    fn next_frame(&mut self) -> Option<Result<Rgb, String>>;

    /// The vehicle's pose from localization at this frame, when the source has one (the
    /// simulator's true pose, at the localization rate).
    fn pose(&self) -> Option<Pose> {
        None
    }

    /// The reference path for localization-based plugins, when the source has one.
    fn path(&self) -> Option<&ReferencePath> {
        None
    }

    /// A perfect lane measurement for this frame, when the source knows the truth (the
    /// simulator's ideal-perception mode): the loop then uses it instead of the pipeline's,
    /// which still runs and is timed. Real sources have none.
    fn ideal_lane(&self) -> Option<LaneMeasurement> {
        None
    }

    /// Told what the loop did with the frame just taken.
    fn observe(&mut self, record: &FrameRecord) {
        let _ = record;
    }

    /// Told, before the first frame and again whenever the lane pipeline's view changes (the
    /// online calibration corrects the camera), which pixels of a frame the pipeline reads
    /// ([`BirdsEye::source_pixels`]): a source that draws its frames (the simulator) may leave
    /// the others undrawn. Real cameras ignore it.
    fn reads(&mut self, view: &BirdsEye) {
        let _ = view;
    }

    /// Told the CAN frame the loop just encoded for the sink: once per camera frame, before
    /// [`FrameSource::observe`], and once more for the final safe frame after the last.
    fn sent(&mut self, frame: &CanFrame) {
        let _ = frame;
    }
}

/// A folder of image files played in name order.
#[derive(Debug, Clone)]
pub struct FolderSource {
    files: Vec<PathBuf>,
    next: usize,
    repeat: usize,
}

impl FolderSource {
    /// The JPEG and PNG files of `dir`, sorted by name, played `repeat` times.
    ///
    /// # Errors
    /// An unreadable folder, or one without images.
    pub fn new(dir: &Path, repeat: usize) -> Result<Self, String> {
        let files = image_files(dir)?;
        Ok(Self {
            files,
            next: 0,
            repeat: repeat.max(1),
        })
    }
}

/// The regular `.jpg`, `.jpeg` and `.png` files of `dir` (not hidden ones), sorted by name:
/// the frames of a folder, for `vpt run --frames` and `vpt frames`.
///
/// # Errors
/// An unreadable folder, or one without images.
pub fn image_files(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        // Only regular files: a FIFO or a device named .png would block the reader for ever.
        .filter(|p| p.is_file())
        // Nor hidden ones: a write cut short leaves `.vpt-...-overlay.png`, macOS copies
        // leave `._00000.jpg`; neither is a frame, and `.` sorts before the frames' digits.
        .filter(|p| !hidden(p) && named_as_frame(p))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(format!("{}: no .jpg or .png frames", dir.display()));
    }
    Ok(files)
}

/// The extensions a frame's file is named with, in any case.
pub(crate) const FRAME_EXTENSIONS: [&str; 3] = ["jpg", "jpeg", "png"];

/// Whether the file is named as a frame ([`FRAME_EXTENSIONS`]).
fn named_as_frame(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| FRAME_EXTENSIONS.iter().any(|f| e.eq_ignore_ascii_case(f)))
}

/// Whether the file's name starts with a dot (hidden, and never a frame).
fn hidden(p: &Path) -> bool {
    p.file_name()
        .is_some_and(|n| n.to_string_lossy().starts_with('.'))
}

/// The entries of `dir` named as frames (`.jpg`, `.jpeg`, `.png`) that are not regular files
/// and so are not played ([`image_files`]): a FIFO or a device, a folder, a broken link. A
/// command reports them rather than pass them by without a word.
#[must_use]
pub fn named_but_not_frames(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| named_as_frame(p) && !p.is_file() && !hidden(p))
        .collect();
    out.sort();
    out
}

impl FrameSource for FolderSource {
    fn next_frame(&mut self) -> Option<Result<Rgb, String>> {
        if self.next >= self.files.len() * self.repeat {
            return None;
        }
        let path = &self.files[self.next % self.files.len()];
        self.next += 1;
        Some(Rgb::load(path).map_err(|e| e.to_string()))
    }
}

/// Watches a ruleset file and loads it off the control path when its contents change.
#[derive(Debug)]
pub struct RulesetWatcher {
    updates: Receiver<Result<Arc<fuzzy_engine::Engine>, String>>,
    stop: Arc<AtomicBool>,
}

/// A check a reloaded ruleset must pass before it reaches the controller (see
/// [`LateralController::ruleset_check`]).
pub type RulesetCheck = fn(&fuzzy_engine::Loaded) -> Result<(), String>;

impl RulesetWatcher {
    /// Starts a thread polling `path` every `every`; a changed file must load.
    #[must_use]
    pub fn start(path: PathBuf, every: Duration) -> Self {
        Self::start_checked(path, every, |_| Ok(()))
    }

    /// Starts a thread polling `path` every `every`; a changed file must load and pass `check`
    /// (run in the thread, off the control path). A change is loaded once the file's contents
    /// have stayed the same for one more poll, so a file caught half-written is never loaded.
    /// A panic while loading is caught and reported as a refusal, so the watcher goes on
    /// watching.
    #[must_use]
    pub fn start_checked(path: PathBuf, every: Duration, check: RulesetCheck) -> Self {
        let (tx, rx) = mpsc::channel();
        let stop = Arc::new(AtomicBool::new(false));
        let stop_thread = Arc::clone(&stop);
        std::thread::spawn(move || {
            let mut last =
                ron_span::input::read_bounded(&path, ron_span::input::MAX_TEXT_BYTES).ok();
            // Contents seen changed at the last poll, loaded once they stay so for one more:
            // an editor writing in place (truncate, then write) is then never read half-way.
            let mut pending: Option<Vec<u8>> = None;
            while !stop_thread.load(Ordering::Relaxed) {
                std::thread::sleep(every);
                // An empty file is an editor's truncation caught before its write (two polls
                // can each catch one, when the writes come as far apart as the polls): no
                // ruleset is empty, so it is waited out, not loaded and refused.
                let now = ron_span::input::read_bounded(&path, ron_span::input::MAX_TEXT_BYTES)
                    .ok()
                    .filter(|b| !b.is_empty());
                if now.is_none() || now == last {
                    pending = None;
                    continue;
                }
                if pending != now {
                    pending = now;
                    continue;
                }
                pending = None;
                {
                    last.clone_from(&now);
                    let result = std::panic::catch_unwind(|| {
                        let loaded = fuzzy_engine::load_path(&path).map_err(|e| e.to_string())?;
                        check(&loaded)?;
                        Ok(loaded.engine)
                    })
                    .unwrap_or_else(|p| {
                        Err(format!(
                            "{}: panic while loading: {}",
                            path.display(),
                            panic_text(&*p)
                        ))
                    });
                    if tx.send(result).is_err() {
                        return;
                    }
                }
            }
        });
        Self { updates: rx, stop }
    }

    /// The newest update, if one arrived since the last call.
    pub fn take(&mut self) -> Option<Result<Arc<fuzzy_engine::Engine>, String>> {
        let mut latest = None;
        loop {
            match self.updates.try_recv() {
                Ok(u) => latest = Some(u),
                Err(TryRecvError::Empty | TryRecvError::Disconnected) => return latest,
            }
        }
    }
}

impl Drop for RulesetWatcher {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// Per-frame times of one run, seconds, for the summary.
#[derive(Debug, Clone, Default)]
pub struct Timings {
    /// Reading (and decoding) the camera frame.
    pub read_s: Vec<f64>,
    /// How late each frame started against its slot (start + k x period), when time-triggered.
    pub start_error_s: Vec<f64>,
    /// Lane pipeline per frame.
    pub vision_s: Vec<f64>,
    /// Controller and limits per frame.
    pub control_s: Vec<f64>,
    /// CAN send per frame.
    pub send_s: Vec<f64>,
    /// Whole frame.
    pub total_s: Vec<f64>,
}

/// `(median, p99, max)` of `v`, seconds.
#[must_use]
pub fn stats(v: &[f64]) -> (f64, f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let at = |q: f64| s[((q * (s.len() - 1) as f64).round() as usize).min(s.len() - 1)];
    (at(0.5), at(0.99), s[s.len() - 1])
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    /// Frames processed.
    pub frames: u64,
    /// Frames whose processing exceeded the period.
    pub deadline_misses: u64,
    /// Rulesets replaced while running.
    pub reloads: u64,
    /// Rulesets refused while running (the old one stayed).
    pub reload_errors: u64,
    /// CAN send counters.
    pub can: SendStats,
    /// Commands that could not be encoded into the frame (not sent).
    pub encode_errors: u64,
    /// Whether flushing the sink at the end failed (frames may be lost).
    pub flush_failed: bool,
    /// The supervisor's faults in this run, by kind.
    pub faults: FaultCounts,
    /// How the frames were paced.
    pub pace: Pace,
    /// Slots of the time-triggered schedule skipped after an overrun.
    pub skipped_slots: u64,
    /// Seconds from the first frame's start to the last's.
    pub wall_s: f64,
    /// Per-frame times.
    pub timings: Timings,
}

impl RunSummary {
    /// Frames that could not be read or measured (a caught panic included).
    #[must_use]
    pub fn bad_frames(&self) -> u64 {
        self.faults.bad_frame + self.faults.panic
    }

    /// Frames without a lane (lost, or a bad frame).
    #[must_use]
    pub fn lost_frames(&self) -> u64 {
        self.faults.lane_lost + self.faults.bad_frame
    }

    /// Frames sent with the stop request.
    #[must_use]
    pub fn stop_frames(&self) -> u64 {
        self.faults.stop_frames
    }

    /// The frame rate achieved, Hz, from the first frame's start to the last's.
    #[must_use]
    pub fn rate_hz(&self) -> f64 {
        if self.frames < 2 || self.wall_s <= 0.0 {
            return f64::NAN;
        }
        (self.frames - 1) as f64 / self.wall_s
    }

    /// Whether every frame reached the sink: nothing failed to send or encode, the flush
    /// succeeded.
    #[must_use]
    pub fn all_sent(&self) -> bool {
        self.can.failed == 0 && self.encode_errors == 0 && !self.flush_failed
    }

    /// The exit summary as text.
    #[must_use]
    pub fn report(&self) -> String {
        let f = &self.faults;
        let mut s = format!(
            "frames {} (bad {}, lost {}, stop {}), deadline misses {}, reloads {} (refused {}), CAN sent {} retried {} failed {}\n",
            self.frames, self.bad_frames(), self.lost_frames(), self.stop_frames(), self.deadline_misses, self.reloads, self.reload_errors, self.can.sent, self.can.retries, self.can.failed
        );
        s.push_str(&format!(
            "faults: bad frame {}, lane lost {}, low confidence {}, controller {}, non-finite {}, panic {}; encode errors {}{}\n",
            f.bad_frame, f.lane_lost, f.low_confidence, f.controller, f.non_finite, f.panic, self.encode_errors,
            if self.flush_failed { ", flush FAILED" } else { "" }
        ));
        let (m, p, x) = stats(&self.timings.start_error_s);
        match self.pace {
            Pace::Rate => s.push_str(&format!(
                "pace: rate, {:.2} Hz over {:.2} s, start jitter median {:.3} ms p99 {:.3} ms max {:.3} ms, skipped slots {}\n",
                self.rate_hz(), self.wall_s, m * 1e3, p * 1e3, x * 1e3, self.skipped_slots
            )),
            Pace::None => s.push_str(&format!(
                "pace: none (as fast as possible), {:.2} Hz over {:.2} s\n",
                self.rate_hz(),
                self.wall_s
            )),
        }
        s.push_str("stage        median ms   p99 ms   max ms\n");
        for (name, v) in [
            ("read", &self.timings.read_s),
            ("vision", &self.timings.vision_s),
            ("control", &self.timings.control_s),
            ("send", &self.timings.send_s),
            ("total", &self.timings.total_s),
        ] {
            let (m, p, x) = stats(v);
            s.push_str(&format!(
                "{name:<10} {:>10.3} {:>8.3} {:>8.3}\n",
                m * 1e3,
                p * 1e3,
                x * 1e3
            ));
        }
        s
    }
}

/// How the loop paces its frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pace {
    /// Time-triggered at the configured rate: frame k starts at start + k x period, the read
    /// included (a camera, or a folder replayed as the camera would deliver it).
    #[default]
    Rate,
    /// Back to back, as fast as the frames can be processed (a folder, the simulator).
    None,
}

impl Pace {
    /// The name the summary and the command line use.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Rate => "rate",
            Self::None => "none",
        }
    }
}

/// The parts of the loop, assembled by `vpt run` or a test.
pub struct Loop<'a> {
    /// Lane pipeline.
    pub pipeline: LanePipeline,
    /// The controller plugin.
    pub controller: Box<dyn LateralController>,
    /// The last word on every frame: limits, holds and stops (see [`Supervisor`]).
    pub supervisor: Supervisor,
    /// The CAN frame and how the command fills it.
    pub frame: FrameSpec,
    /// How the command fills the frame.
    pub command: CanCommandConfig,
    /// Where frames go.
    pub sink: &'a mut dyn CanSink,
    /// Timing and safety.
    pub config: LoopConfig,
    /// Ruleset hot reload, when the plugin has a ruleset.
    pub watcher: Option<RulesetWatcher>,
    /// Messages (status lines, reload reports) go here.
    pub log: &'a mut dyn FnMut(&str),
    /// Time-triggered at the configured rate, or back to back.
    pub pace: Pace,
}

/// The text of a caught panic's payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".to_string())
}

impl Loop<'_> {
    fn encode(&self, road_wheel_deg: f64, stop: bool, counter: u64) -> Result<CanFrame, String> {
        self.command
            .encode(
                &self.frame,
                self.supervisor.limits().steering_ratio,
                road_wheel_deg,
                stop,
                counter,
            )
            .map_err(|e| e.to_string())
    }

    /// Encodes and sends one command; the frame, when it encoded (sent or not).
    fn send(
        &mut self,
        road_wheel_deg: f64,
        stop: bool,
        counter: u64,
        summary: &mut RunSummary,
    ) -> Option<CanFrame> {
        let deadline = Duration::from_secs_f64(self.period_s());
        match self.encode(road_wheel_deg, stop, counter) {
            Ok(f) => {
                if let Err(e) = send_within(self.sink, &f, deadline, &mut summary.can) {
                    (self.log)(&e.to_string());
                }
                Some(f)
            }
            Err(e) => {
                summary.encode_errors += 1;
                (self.log)(&format!("cannot encode the command: {e}"));
                None
            }
        }
    }

    fn period_s(&self) -> f64 {
        // Configurations are validated on load (rate in (0, 1000] Hz); a loop assembled in
        // code with a rate that is not positive runs at 1 mHz rather than dividing by zero.
        1.0 / self.config.rate_hz.max(1e-3)
    }

    fn reload(&mut self, summary: &mut RunSummary) {
        let Some(w) = &mut self.watcher else {
            return;
        };
        let Some(update) = w.take() else {
            return;
        };
        let result = update.and_then(|engine| {
            std::panic::catch_unwind(AssertUnwindSafe(|| self.controller.replace_ruleset(engine)))
                .map_err(|p| format!("panic while replacing the ruleset: {}", panic_text(&*p)))?
                .map_err(|e| e.to_string())
        });
        match result {
            Ok(()) => {
                summary.reloads += 1;
                (self.log)("ruleset reloaded");
            }
            Err(e) => {
                summary.reload_errors += 1;
                (self.log)(&format!("ruleset refused, the old one stays: {e}"));
            }
        }
    }

    /// The frame's lane measurement, or the fault that stands for it.
    fn measure(&mut self, frame: Result<Rgb, String>) -> Result<LaneMeasurement, (Fault, String)> {
        let img = frame.map_err(|e| (Fault::BadFrame, format!("bad frame: {e}")))?;
        match std::panic::catch_unwind(AssertUnwindSafe(|| self.pipeline.process(&img))) {
            Ok(Ok(r)) => Ok(r.measurement),
            Ok(Err(e)) => Err((Fault::BadFrame, format!("bad frame: {e}"))),
            Err(p) => {
                self.pipeline.reset();
                Err((
                    Fault::Panic,
                    format!("panic in the lane pipeline (reset): {}", panic_text(&*p)),
                ))
            }
        }
    }

    /// The controller's request for `obs`, a caught panic resetting it.
    fn control(&mut self, obs: &Observation<'_>) -> Result<f64, (Fault, String)> {
        let period = self.period_s();
        match std::panic::catch_unwind(AssertUnwindSafe(|| self.controller.update(obs, period))) {
            Ok(Ok(deg)) => Ok(deg),
            Ok(Err(e)) => Err((Fault::Controller, format!("controller: {e}"))),
            Err(p) => {
                self.controller.reset();
                Err((
                    Fault::Panic,
                    format!("panic in the controller (reset): {}", panic_text(&*p)),
                ))
            }
        }
    }

    /// Sleeps until `until`, waking early when `stop` is set.
    fn sleep_until(until: Instant, stop: &AtomicBool) {
        loop {
            let now = Instant::now();
            if now >= until || stop.load(Ordering::Relaxed) {
                return;
            }
            std::thread::sleep((until - now).min(Duration::from_millis(20)));
        }
    }

    /// Runs until the source ends or `stop` is set; always ends with a straight-wheels frame
    /// with the stop request, and a flushed sink.
    pub fn run(&mut self, source: &mut dyn FrameSource, stop: &AtomicBool) -> RunSummary {
        let mut summary = RunSummary {
            pace: self.pace,
            ..RunSummary::default()
        };
        let period_s = self.period_s();
        let mut counter = 0u64;
        let mut last_status = Instant::now();
        let mut frames_since_status = 0u32;
        let mut last_lane: Option<LaneMeasurement> = None;
        let faults_before = self.supervisor.counts();
        let t0 = Instant::now();
        let mut slot = 0u64;
        let mut first_last_start: Option<(Instant, Instant)> = None;
        let mut view_told: Option<u64> = None;
        while !stop.load(Ordering::Relaxed) {
            let generation = self.pipeline.view_generation();
            if view_told != Some(generation) {
                source.reads(self.pipeline.next_view());
                view_told = Some(generation);
            }
            let start = Instant::now();
            if self.pace == Pace::Rate {
                let scheduled = t0 + Duration::from_secs_f64(period_s * slot as f64);
                summary
                    .timings
                    .start_error_s
                    .push(start.saturating_duration_since(scheduled).as_secs_f64());
            }
            let Some(frame) = source.next_frame() else {
                break;
            };
            first_last_start = Some((first_last_start.map_or(start, |(f, _)| f), start));
            let read = start.elapsed().as_secs_f64();
            self.reload(&mut summary);
            summary.frames += 1;
            let t = Instant::now();
            let measured = self.measure(frame);
            let measurement = source.ideal_lane().or(measured.as_ref().ok().copied());
            let vision = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let located = if self.controller.needs_lane() {
                None
            } else {
                source.pose().zip(source.path())
            };
            let proposal = if let Some((pose, path)) = located {
                // Localization-based: the camera's lane does not matter.
                let lane = measurement.filter(|m| !m.lost);
                let obs = Observation {
                    lane: lane.as_ref(),
                    pose: Some(pose),
                    speed_mps: self.config.speed_mps,
                    path: Some(path),
                };
                self.control(&obs)
            } else {
                match (measurement, measured) {
                    (Some(m), _) if !m.lost && m.confidence < self.config.min_confidence => {
                        Err((Fault::LowConfidence, String::new()))
                    }
                    (Some(m), _) if !m.lost => {
                        if self.supervisor.stopped() {
                            // Back from a stop: start the controller afresh.
                            self.controller.reset();
                        }
                        last_lane = Some(m);
                        let obs = Observation {
                            lane: Some(&m),
                            speed_mps: self.config.speed_mps,
                            ..Observation::default()
                        };
                        self.control(&obs)
                    }
                    (Some(_), _) | (None, Ok(_)) => Err((Fault::LaneLost, String::new())),
                    (None, Err(fault)) => Err(fault),
                }
            };
            let proposal = proposal.map_err(|(fault, message)| {
                if !message.is_empty() {
                    (self.log)(&message);
                }
                fault
            });
            let decision = self.supervisor.decide(proposal, period_s);
            let cmd = decision.command;
            let control = t.elapsed().as_secs_f64();
            let t = Instant::now();
            if let Some(f) = self.send(cmd.road_wheel_deg, decision.stopping, counter, &mut summary)
            {
                source.sent(&f);
            }
            counter += 1;
            source.observe(&FrameRecord {
                measurement,
                cte: self.controller.last_cte(),
                command_deg: cmd.road_wheel_deg,
                stopping: decision.stopping,
                vision_s: vision,
                control_s: control,
            });
            let send = t.elapsed().as_secs_f64();
            let total = start.elapsed().as_secs_f64();
            if total > period_s {
                summary.deadline_misses += 1;
            }
            summary.timings.read_s.push(read);
            summary.timings.vision_s.push(vision);
            summary.timings.control_s.push(control);
            summary.timings.send_s.push(send);
            summary.timings.total_s.push(total);
            frames_since_status += 1;
            if last_status.elapsed() >= Duration::from_secs(1) {
                let fps = f64::from(frames_since_status) / last_status.elapsed().as_secs_f64();
                frames_since_status = 0;
                last_status = Instant::now();
                let (eod, eoa) = last_lane.map_or((f64::NAN, f64::NAN), |m| (m.eod_m, m.eoa_deg));
                (self.log)(&format!(
                    "{fps:.1} fps  EOD {eod:+.3} m  EOA {eoa:+.2} deg  CTE {}  steer {:+.2} deg{}  {:.2} ms",
                    self.controller.last_cte().map_or_else(|| "-".to_string(), |c| format!("{c:+.3}")),
                    cmd.road_wheel_deg,
                    if decision.stopping { " STOP" } else { "" },
                    total * 1e3
                ));
            }
            slot += 1;
            if self.pace == Pace::Rate {
                let next = t0 + Duration::from_secs_f64(period_s * slot as f64);
                let now = Instant::now();
                if now > next {
                    // Overran: start the next frame now, in the slot it falls in, rather than
                    // bursting through the missed slots to catch up.
                    let behind = ((now - t0).as_secs_f64() / period_s).floor() as u64;
                    summary.skipped_slots += behind.saturating_sub(slot);
                    slot = behind.max(slot);
                } else {
                    Self::sleep_until(next, stop);
                }
            }
        }
        if let Some((first, last)) = first_last_start {
            summary.wall_s = (last - first).as_secs_f64();
        }
        let faults = self.supervisor.counts();
        summary.faults = FaultCounts {
            bad_frame: faults.bad_frame - faults_before.bad_frame,
            lane_lost: faults.lane_lost - faults_before.lane_lost,
            low_confidence: faults.low_confidence - faults_before.low_confidence,
            controller: faults.controller - faults_before.controller,
            non_finite: faults.non_finite - faults_before.non_finite,
            panic: faults.panic - faults_before.panic,
            stop_frames: faults.stop_frames - faults_before.stop_frames,
        };
        // The last word is straight wheels with the stop request: a command the actuator can
        // safely hold, whatever ended the run.
        let last = Supervisor::final_command();
        if let Some(f) = self.send(last.road_wheel_deg, true, counter, &mut summary) {
            source.sent(&f);
        }
        if let Err(e) = self.sink.flush() {
            summary.flush_failed = true;
            (self.log)(&format!("flushing the CAN sink: {e}"));
        }
        summary
    }
}

/// RON text (with the project's options) as `T`, or a message with file, line and column.
pub(crate) fn parse_ron<T: serde::de::DeserializeOwned>(
    text: &str,
    file: &Path,
) -> Result<T, String> {
    fuzzy_engine::ron_options().from_str(text).map_err(|e| {
        let (line, column) = (e.span.start.line, e.span.start.col);
        format!(
            "{}:{line}:{column}: {}",
            file.display(),
            fuzzy_engine::span::name_position(text, line, column, &e.code)
        )
    })
}

/// A vehicle's configuration for `vpt run`, as `controller/configs/vehicle.ron` writes it; paths
/// are relative to the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleConfig {
    /// The camera description (lane-vision RON).
    pub camera: PathBuf,
    /// The lane pipeline's settings (lane-vision RON); the park defaults when absent.
    #[serde(default)]
    pub pipeline: Option<PathBuf>,
    /// The lateral controller.
    pub controller: crate::plugins::ControllerConfig,
    /// Steering limits.
    pub steering: SteeringLimits,
    /// The steering CAN frame.
    pub can: CanCommandConfig,
    /// Timing and safety.
    #[serde(default, rename = "loop")]
    pub loop_config: LoopConfig,
}

/// The parts `vpt run` assembles from a [`VehicleConfig`].
pub struct Assembled {
    /// The pipeline.
    pub pipeline: LanePipeline,
    /// The controller.
    pub controller: Box<dyn LateralController>,
    /// The frame.
    pub frame: FrameSpec,
    /// The configuration.
    pub config: VehicleConfig,
}

impl VehicleConfig {
    /// Reads a vehicle configuration; `file` names it in messages.
    ///
    /// # Errors
    /// ron's message with its position.
    pub fn from_ron(text: &str, file: &Path) -> Result<Self, String> {
        let config: Self = parse_ron(text, file)?;
        config
            .check()
            .map_err(|p| p.locate(text, &file.display().to_string()).to_string())?;
        Ok(config)
    }

    /// Checks the values that parsing cannot: rates, limits, ratios and speeds that a vehicle
    /// can run with. Returns the offending field's path and why.
    fn check(&self) -> Result<(), Problem> {
        let at = |fields: &[&'static str], message: String| {
            Problem::new(fields.iter().map(|f| Seg::Field(f)).collect(), message)
        };
        let l = &self.loop_config;
        // At least one steering command a second: at 1e-300 Hz the first angle was held until
        // a signal came, longer than any hold or stop allows.
        if !(l.rate_hz.is_finite() && (1.0..=1000.0).contains(&l.rate_hz)) {
            return Err(at(
                &["loop", "rate_hz"],
                format!("{} is not a control rate in [1, 1000] Hz", l.rate_hz),
            ));
        }
        if !(l.speed_mps.is_finite() && (0.0..=50.0).contains(&l.speed_mps)) {
            return Err(at(
                &["loop", "speed_mps"],
                format!("{} is not a speed in [0, 50] m/s", l.speed_mps),
            ));
        }
        if !(l.min_confidence.is_finite() && (0.0..=1.0).contains(&l.min_confidence)) {
            return Err(at(
                &["loop", "min_confidence"],
                format!("{} is not a share of windows in [0, 1]", l.min_confidence),
            ));
        }
        if l.lost_hold_frames > 1000 {
            return Err(at(
                &["loop", "lost_hold_frames"],
                format!(
                    "{} frames is too long to hold a command blind (at most 1000)",
                    l.lost_hold_frames
                ),
            ));
        }
        self.steering
            .check()
            .map_err(|(field, message)| at(&["steering", field], message))?;
        let d = self.can.degrees_per_unit;
        if !(d.is_finite() && d > 0.0) {
            return Err(at(
                &["can", "degrees_per_unit"],
                format!("{d} must be a finite number > 0 (a negative one would invert steering)"),
            ));
        }
        if let Some((signal, normal, stopping)) = &self.can.stop_signal {
            if !(normal.is_finite() && stopping.is_finite()) || normal == stopping {
                return Err(at(
                    &["can", "stop_signal"],
                    format!(
                        "{signal}: the normal ({normal}) and stopping ({stopping}) values must be finite and differ"
                    ),
                ));
            }
        }
        if let crate::plugins::ControllerConfig::FuzzyPid(c) = &self.controller {
            c.pid
                .validate()
                .map_err(|m| at(&["controller", "pid"], m))?;
        }
        Ok(())
    }

    /// A path the configuration names, as it is read: relative paths from `base`, the vehicle
    /// file's folder.
    #[must_use]
    pub fn resolve(base: &Path, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        }
    }

    /// Loads everything the configuration names, relative to `base`.
    ///
    /// # Errors
    /// Any part that does not load, with its file.
    pub fn assemble(self, base: &Path) -> Result<Assembled, String> {
        let at = |p: &Path| Self::resolve(base, p);
        let read = |p: &Path| {
            ron_span::input::read_text(at(p)).map_err(|e| format!("{}: {e}", at(p).display()))
        };
        let camera = lane_vision::Camera::from_ron(
            &read(&self.camera)?,
            &at(&self.camera).display().to_string(),
        )
        .map_err(|e| e.to_string())?;
        let pipeline_config = match &self.pipeline {
            Some(p) => {
                lane_vision::PipelineConfig::from_ron(&read(p)?, &at(p).display().to_string())
                    .map_err(|e| e.to_string())?
            }
            None => lane_vision::PipelineConfig::default(),
        };
        let pipeline =
            LanePipeline::new(camera, pipeline_config).map_err(|e| match &self.pipeline {
                Some(p) => format!("{}: {e}", at(p).display()),
                None => e.to_string(),
            })?;
        let controller =
            crate::plugins::build(&self.controller, base).map_err(|e| e.to_string())?;
        let frame = FrameSpec::from_ron(&read(&self.can.frame)?)
            .map_err(|e| format!("{}: {e}", at(&self.can.frame).display()))?;
        let names: Vec<&str> = frame.signals.iter().map(|s| s.name.as_str()).collect();
        if !names.contains(&self.can.angle_signal.as_str()) {
            return Err(format!(
                "the CAN frame {} has no signal {}",
                frame.name, self.can.angle_signal
            ));
        }
        if let Some((stop, _, _)) = &self.can.stop_signal {
            if !names.contains(&stop.as_str()) {
                return Err(format!("the CAN frame {} has no signal {stop}", frame.name));
            }
        }
        // Every command the supervisor can let through must be a frame: the steering limit
        // either way, with and without the stop request, and the safe frame. A limit beyond the
        // signal's range would otherwise surface only on the road, as failed sends.
        let limit = self.steering.max_road_wheel_deg;
        for (angle, stop) in [(limit, false), (-limit, false), (0.0, false), (0.0, true)] {
            self.can
                .encode(&frame, self.steering.steering_ratio, angle, stop, 0)
                .map_err(|e| {
                    format!(
                        "{}: the command {angle} deg road-wheel (ratio {}){} does not encode in \
                         the CAN frame: {e}",
                        at(&self.can.frame).display(),
                        self.steering.steering_ratio,
                        if stop { " with the stop request" } else { "" }
                    )
                })?;
        }
        Ok(Assembled {
            pipeline,
            controller,
            frame,
            config: self,
        })
    }
}
