//! The loop on the vehicle (`vpt run`): per frame measure, control, send.
//!
//! - A lost lane holds the last command for `lost_hold_frames` frames while the Kalman filters
//!   predict, then commands straight wheels with the stop-request signal set, until the lane is
//!   seen again (the controller is then reset, so that no stale PID state kicks).
//! - A frame whose processing exceeds the control period is counted as a deadline miss.
//! - The ruleset is watched off the control path: a changed file is loaded and validated in a
//!   thread; a valid one replaces the old one between two frames, an invalid one is reported and
//!   the old one stays.
//! - A stop request (Ctrl-C) ends the loop with a straight-wheels frame and a flushed log.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, TryRecvError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use lane_vision::image::Rgb;
use lane_vision::{LaneMeasurement, LanePipeline};
use serde::{Deserialize, Serialize};

use crate::can::sink::{send_within, CanSink, SendStats};
use crate::can::{CanFrame, FrameSpec};
use crate::plugins::{LateralController, Observation, Pose, ReferencePath};
use crate::steering::{SteeringLimits, SteeringStage};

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
}

impl Default for LoopConfig {
    /// 20 Hz, hold 5 frames (0.25 s), 10 km/h.
    fn default() -> Self {
        Self {
            rate_hz: 20.0,
            lost_hold_frames: 5,
            speed_mps: 10.0 / 3.6,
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
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| format!("{}: {e}", dir.display()))?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| {
                p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                    matches!(e.to_ascii_lowercase().as_str(), "jpg" | "jpeg" | "png")
                })
            })
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(format!("{}: no .jpg or .png frames", dir.display()));
        }
        Ok(Self {
            files,
            next: 0,
            repeat: repeat.max(1),
        })
    }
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

/// A V4L2 camera (a webcam at /dev/video0) delivering MJPEG frames (feature `v4l2`).
#[cfg(feature = "v4l2")]
pub struct V4l2Source {
    stream: linuxvideo::stream::ReadStream,
}

#[cfg(feature = "v4l2")]
impl V4l2Source {
    /// Opens `device` and asks for MJPEG frames of `width x height`.
    ///
    /// # Errors
    /// A device that does not open or does not stream MJPEG.
    pub fn open(device: &Path, width: u32, height: u32) -> Result<Self, String> {
        use linuxvideo::format::{PixFormat, PixelFormat};
        let err = |e: std::io::Error| format!("{}: {e}", device.display());
        let dev = linuxvideo::Device::open(device).map_err(err)?;
        let capture = dev
            .video_capture(PixFormat::new(width, height, PixelFormat::MJPG))
            .map_err(err)?;
        let stream = capture.into_stream().map_err(err)?;
        Ok(Self { stream })
    }
}

#[cfg(feature = "v4l2")]
impl FrameSource for V4l2Source {
    fn next_frame(&mut self) -> Option<Result<Rgb, String>> {
        let mut bytes = Vec::new();
        if let Err(e) = self.stream.dequeue(|buf| {
            bytes.extend_from_slice(&buf);
            Ok(())
        }) {
            return Some(Err(format!("camera: {e}")));
        }
        Some(
            image::load_from_memory_with_format(&bytes, image::ImageFormat::Jpeg)
                .map(|img| {
                    let img = img.to_rgb8();
                    Rgb {
                        width: img.width() as usize,
                        height: img.height() as usize,
                        data: img.into_raw(),
                    }
                })
                .map_err(|e| format!("camera frame: {e}")),
        )
    }
}

/// Watches a ruleset file and loads it off the control path when its contents change.
#[derive(Debug)]
pub struct RulesetWatcher {
    updates: Receiver<Result<Arc<fuzzy_engine::Engine>, String>>,
    stop: Arc<AtomicBool>,
}

impl RulesetWatcher {
    /// Starts a thread polling `path` every `every`.
    #[must_use]
    pub fn start(path: PathBuf, every: Duration) -> Self {
        let (tx, rx) = mpsc::channel();
        let stop = Arc::new(AtomicBool::new(false));
        let stop_thread = Arc::clone(&stop);
        std::thread::spawn(move || {
            let mut last = std::fs::read(&path).ok();
            while !stop_thread.load(Ordering::Relaxed) {
                std::thread::sleep(every);
                let now = std::fs::read(&path).ok();
                if now.is_some() && now != last {
                    last.clone_from(&now);
                    let result = fuzzy_engine::load_path(&path)
                        .map(|l| l.engine)
                        .map_err(|e| e.to_string());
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
    /// Frames that could not be read or measured.
    pub bad_frames: u64,
    /// Frames whose processing exceeded the period.
    pub deadline_misses: u64,
    /// Frames the lane was lost.
    pub lost_frames: u64,
    /// Frames sent with the stop request.
    pub stop_frames: u64,
    /// Rulesets replaced while running.
    pub reloads: u64,
    /// Rulesets refused while running (the old one stayed).
    pub reload_errors: u64,
    /// CAN send counters.
    pub can: SendStats,
    /// Per-frame times.
    pub timings: Timings,
}

impl RunSummary {
    /// The exit summary as text.
    #[must_use]
    pub fn report(&self) -> String {
        let mut s = format!(
            "frames {} (bad {}, lost {}, stop {}), deadline misses {}, reloads {} (refused {}), CAN sent {} retried {} failed {}\n",
            self.frames, self.bad_frames, self.lost_frames, self.stop_frames, self.deadline_misses, self.reloads, self.reload_errors, self.can.sent, self.can.retries, self.can.failed
        );
        s.push_str("stage        median ms   p99 ms   max ms\n");
        for (name, v) in [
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

/// The parts of the loop, assembled by `vpt run` or a test.
pub struct Loop<'a> {
    /// Lane pipeline.
    pub pipeline: LanePipeline,
    /// The controller plugin.
    pub controller: Box<dyn LateralController>,
    /// Steering limits.
    pub steering: SteeringStage,
    /// Steering ratio (for the steering-wheel angle).
    pub limits: SteeringLimits,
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
    /// Wait for each period (a camera does); off, frames from a folder run back to back.
    pub pace: bool,
}

impl Loop<'_> {
    fn encode(&self, road_wheel_deg: f64, stop: bool, counter: u64) -> Result<CanFrame, String> {
        let angle = match self.command.angle {
            AngleKind::SteeringWheel => road_wheel_deg * self.limits.steering_ratio,
            AngleKind::RoadWheel => road_wheel_deg,
        } / self.command.degrees_per_unit;
        let mut values: Vec<(&str, f64)> = vec![(self.command.angle_signal.as_str(), angle)];
        if let Some((signal, normal, stopping)) = &self.command.stop_signal {
            values.push((signal.as_str(), if stop { *stopping } else { *normal }));
        }
        self.frame
            .encode(&values, counter)
            .map_err(|e| e.to_string())
    }

    /// Runs until the source ends or `stop` is set; always ends with a straight-wheels frame.
    pub fn run(&mut self, source: &mut dyn FrameSource, stop: &AtomicBool) -> RunSummary {
        let mut summary = RunSummary::default();
        let period = 1.0 / self.config.rate_hz.max(1e-3);
        let deadline = Duration::from_secs_f64(period);
        let mut lost_for = 0u32;
        let mut last_cmd = 0.0;
        let mut counter = 0u64;
        let mut last_status = Instant::now();
        let mut frames_since_status = 0u32;
        let mut last_lane: Option<LaneMeasurement> = None;
        while !stop.load(Ordering::Relaxed) {
            let Some(frame) = source.next_frame() else {
                break;
            };
            let start = Instant::now();
            if let Some(w) = &mut self.watcher {
                match w.take() {
                    Some(Ok(engine)) => match self.controller.replace_ruleset(engine) {
                        Ok(()) => {
                            summary.reloads += 1;
                            (self.log)("ruleset reloaded");
                        }
                        Err(e) => {
                            summary.reload_errors += 1;
                            (self.log)(&format!("ruleset refused, the old one stays: {e}"));
                        }
                    },
                    Some(Err(e)) => {
                        summary.reload_errors += 1;
                        (self.log)(&format!("ruleset refused, the old one stays: {e}"));
                    }
                    None => {}
                }
            }
            summary.frames += 1;
            let measurement = match frame
                .map_err(|e| e.to_string())
                .and_then(|img| self.pipeline.process(&img).map_err(|e| e.to_string()))
            {
                Ok(r) => Some(r.measurement),
                Err(e) => {
                    summary.bad_frames += 1;
                    (self.log)(&format!("bad frame: {e}"));
                    None
                }
            };
            let measurement = source.ideal_lane().or(measurement);
            let vision = start.elapsed().as_secs_f64();
            let t = Instant::now();
            let lane = measurement.filter(|m| !m.lost);
            let mut stopping = false;
            let located = if self.controller.needs_lane() {
                None
            } else {
                source.pose().zip(source.path())
            };
            let request = if let Some((pose, path)) = located {
                // Localization-based: the camera's lane does not matter.
                let obs = Observation {
                    lane: lane.as_ref(),
                    pose: Some(pose),
                    speed_mps: self.config.speed_mps,
                    path: Some(path),
                };
                match self.controller.update(&obs, period) {
                    Ok(deg) => deg,
                    Err(e) => {
                        (self.log)(&format!("controller: {e}"));
                        last_cmd
                    }
                }
            } else {
                match lane {
                    Some(m) => {
                        if lost_for > self.config.lost_hold_frames {
                            // Back from a stop: start the controller afresh.
                            self.controller.reset();
                        }
                        lost_for = 0;
                        last_lane = Some(m);
                        let obs = Observation {
                            lane: Some(&m),
                            speed_mps: self.config.speed_mps,
                            ..Observation::default()
                        };
                        match self.controller.update(&obs, period) {
                            Ok(deg) => deg,
                            Err(e) => {
                                (self.log)(&format!("controller: {e}"));
                                last_cmd
                            }
                        }
                    }
                    None => {
                        summary.lost_frames += 1;
                        lost_for += 1;
                        if lost_for <= self.config.lost_hold_frames {
                            last_cmd
                        } else {
                            stopping = true;
                            0.0
                        }
                    }
                }
            };
            let cmd = self.steering.apply(request, period);
            last_cmd = cmd.road_wheel_deg;
            let control = t.elapsed().as_secs_f64();
            let t = Instant::now();
            if stopping {
                summary.stop_frames += 1;
            }
            match self.encode(cmd.road_wheel_deg, stopping, counter) {
                Ok(f) => {
                    if let Err(e) = send_within(self.sink, &f, deadline, &mut summary.can) {
                        (self.log)(&e.to_string());
                    }
                }
                Err(e) => (self.log)(&format!("cannot encode the command: {e}")),
            }
            counter += 1;
            source.observe(&FrameRecord {
                measurement,
                cte: self.controller.last_cte(),
                command_deg: cmd.road_wheel_deg,
                stopping,
                vision_s: vision,
                control_s: control,
            });
            let send = t.elapsed().as_secs_f64();
            let total = start.elapsed().as_secs_f64();
            if total > period {
                summary.deadline_misses += 1;
            }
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
                    "{fps:.1} fps  EOD {eod:+.3} m  EOA {eoa:+.2} deg  CTE {}  steer {:+.2} deg  {:.2} ms",
                    self.controller.last_cte().map_or_else(|| "-".to_string(), |c| format!("{c:+.3}")),
                    cmd.road_wheel_deg,
                    total * 1e3
                ));
            }
            let left = period - start.elapsed().as_secs_f64();
            if left > 0.0 && self.pace {
                std::thread::sleep(Duration::from_secs_f64(left));
            }
        }
        // The last word is straight wheels: a command the actuator can safely hold.
        if let Ok(f) = self.encode(0.0, true, counter) {
            if let Err(e) = send_within(self.sink, &f, deadline, &mut summary.can) {
                (self.log)(&e.to_string());
            }
        }
        if let Err(e) = self.sink.flush() {
            (self.log)(&format!("flushing the CAN log: {e}"));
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
        format!(
            "{}:{}:{}: {}",
            file.display(),
            e.span.start.line,
            e.span.start.col,
            e.code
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
        parse_ron(text, file)
    }

    /// Loads everything the configuration names, relative to `base`.
    ///
    /// # Errors
    /// Any part that does not load, with its file.
    pub fn assemble(self, base: &Path) -> Result<Assembled, String> {
        let at = |p: &Path| {
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                base.join(p)
            }
        };
        let read = |p: &Path| {
            std::fs::read_to_string(at(p)).map_err(|e| format!("{}: {e}", at(p).display()))
        };
        let camera = lane_vision::Camera::from_ron(
            &read(&self.camera)?,
            &at(&self.camera).display().to_string(),
        )
        .map_err(|e| e.to_string())?;
        let pipeline_config = match &self.pipeline {
            Some(p) => ron::Options::default()
                .from_str(&read(p)?)
                .map_err(|e| format!("{}: {e}", at(p).display()))?,
            None => lane_vision::PipelineConfig::default(),
        };
        let pipeline = LanePipeline::new(camera, pipeline_config).map_err(|e| e.to_string())?;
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
        Ok(Assembled {
            pipeline,
            controller,
            frame,
            config: self,
        })
    }
}
