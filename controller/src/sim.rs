//! The virtual park scene in the vehicle's own loop (feature `sim`): the simulator is one more
//! frame source (the rendered camera, and the true pose for localization-based plugins) and one
//! more CAN sink (the steering actuator decodes the very frame the vehicle would get), so
//! [`Loop::run`] is the loop `vpt run` runs on the car. Experiments (which scenario, which
//! controller, the paper's figures) are data: `controller/experiments/table2.ron`.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::sync::atomic::AtomicBool;

use lane_vision::image::Rgb;
use lane_vision::LaneMeasurement;
use park_sim::latency::DelayLine;
use park_sim::metrics::Summary;
use park_sim::{Sample, Scenario, Shot, Simulation};
use serde::{Deserialize, Serialize};

use crate::can::sink::CanSink;
use crate::can::{CanFrame, FrameSpec};
use crate::plugins::{ControllerConfig, Pose, ReferencePath};
use crate::run::{
    stats, AngleKind, CanCommandConfig, FrameRecord, FrameSource, Loop, Pace, VehicleConfig,
};
use crate::supervisor::Supervisor;

/// The camera of the simulated vehicle, with the true pose at the localization rate.
pub struct SimSource {
    sim: Rc<RefCell<Simulation>>,
    path: ReferencePath,
    pose: Option<Pose>,
    pose_every: u64,
    frame: u64,
    stopped: Rc<RefCell<Option<f64>>>,
    /// What the loop did with each frame.
    pub records: Vec<FrameRecord>,
    /// Frames to keep (indices) and the frames kept.
    keep: Vec<u64>,
    /// Kept camera frames with their index.
    pub kept: Vec<(u64, Rgb)>,
    /// The frame taken where the midpoint's cross-track error was largest so far: its index,
    /// that error (metres) and what it was drawn from (drawn whole once, at the end:
    /// `SimSource::worst_frame`).
    pub worst: Option<(u64, f64, Shot)>,
    progress: Option<Box<dyn FnMut(f64)>>,
    ideal: bool,
    far_point_m: f64,
    /// The pose at the last localization sample, before the latency's delay.
    pose_now: Option<Pose>,
    /// The ideal lane delivered with the frame (delayed with it).
    ideal_lane: Option<LaneMeasurement>,
    /// The scenario's vision latency: what the controller senses (the frame, the pose, the
    /// ideal lane) comes out of this line whole control periods after it was taken.
    delay: DelayLine<Sensed>,
    /// The pixels the pipeline's view reads, when only those are drawn
    /// ([`FrameSource::reads`]); `None`: every pixel.
    read: Option<park_sim::DrawnPixels>,
    /// Draw every pixel of every frame (see [`RunOptions::full_frames`]).
    full_frames: bool,
}

/// What the controller senses in one frame: the camera frame (as the moment it is drawn from:
/// a delayed frame is drawn when delivered, for the view that then reads it), the pose and the
/// ideal lane.
type Sensed = (Shot, Option<Pose>, Option<LaneMeasurement>);

impl FrameSource for SimSource {
    fn next_frame(&mut self) -> Option<Result<Rgb, String>> {
        let sim = self.sim.borrow();
        if sim.finished() || self.stopped.borrow().is_some() {
            return None;
        }
        if let Some(p) = &mut self.progress {
            p(sim.progress());
        }
        if self.frame % self.pose_every == 0 {
            let (x_m, y_m, yaw_rad) = sim.pose();
            self.pose_now = Some(Pose { x_m, y_m, yaw_rad });
        }
        let ideal = if self.ideal {
            sim.true_line(self.far_point_m)
                .map(|(eod, eoa)| LaneMeasurement::ideal(eod, eoa, 0.0))
        } else {
            None
        };
        let (shot, pose, ideal) = self.delay.push((sim.shot(), self.pose_now, ideal));
        self.pose = pose;
        self.ideal_lane = ideal;
        // A frame kept as a picture is drawn whole; the others only where the pipeline's view
        // reads them, which gives the pipeline the same bytes.
        let kept = self.keep.binary_search(&self.frame).is_ok();
        let mut img = Rgb::default();
        let read = self.read.as_ref().filter(|_| !kept);
        sim.render_shot(shot, &mut img, read);
        if kept {
            self.kept.push((self.frame, img.clone()));
        }
        // The error at the pose just reached (the last control period's sample): the frame
        // delivered now is the one that shows what the camera saw when it was worst.
        if let Some(e) = sim.metrics().samples.last().map(|s| s.mid_m.abs()) {
            if e.is_finite() && self.worst.as_ref().is_none_or(|w| e > w.1) {
                self.worst = Some((self.frame, e, shot));
            }
        }
        self.frame += 1;
        Some(Ok(img))
    }

    fn pose(&self) -> Option<Pose> {
        self.pose
    }

    fn path(&self) -> Option<&ReferencePath> {
        Some(&self.path)
    }

    fn ideal_lane(&self) -> Option<LaneMeasurement> {
        self.ideal_lane
    }

    fn observe(&mut self, record: &FrameRecord) {
        self.records.push(*record);
    }

    fn reads(&mut self, view: &lane_vision::ipm::BirdsEye) {
        self.read =
            (!self.full_frames).then(|| self.sim.borrow().drawn_pixels(&view.source_pixels()));
    }
}

impl SimSource {
    /// The worst frame ([`SimSource::worst`]) drawn whole: the bytes it had in the run.
    fn worst_frame(&self, sim: &Simulation) -> Option<(u64, f64, Rgb)> {
        self.worst.map(|(frame, e, shot)| {
            let mut img = Rgb::default();
            sim.render_shot(shot, &mut img, None);
            (frame, e, img)
        })
    }
}

/// The simulated steering actuator behind the CAN frame.
pub struct SimSink {
    sim: Rc<RefCell<Simulation>>,
    frame: FrameSpec,
    command: CanCommandConfig,
    steering_ratio: f64,
    period_s: f64,
    stopped: Rc<RefCell<Option<f64>>>,
    /// Frames that did not decode (none is expected: the loop encodes them).
    pub decode_errors: u64,
}

impl CanSink for SimSink {
    fn try_send(&mut self, frame: &CanFrame) -> std::io::Result<()> {
        let decoded = match self.frame.decode(frame) {
            Ok(d) if d.checksum_ok != Some(false) => d,
            _ => {
                self.decode_errors += 1;
                return Ok(());
            }
        };
        let Some(raw) = decoded.get(&self.command.angle_signal) else {
            self.decode_errors += 1;
            return Ok(());
        };
        let angle = raw * self.command.degrees_per_unit;
        let road_wheel_deg = match self.command.angle {
            AngleKind::SteeringWheel => angle / self.steering_ratio,
            AngleKind::RoadWheel => angle,
        };
        let stop = self
            .command
            .stop_signal
            .as_ref()
            .is_some_and(|(name, _, stopping)| decoded.get(name) == Some(*stopping));
        let mut sim = self.sim.borrow_mut();
        if sim.finished() || self.stopped.borrow().is_some() {
            return Ok(());
        }
        if stop {
            // The shuttle brakes to a halt: the run ends here.
            *self.stopped.borrow_mut() = Some(sim.time_s());
            return Ok(());
        }
        sim.step(road_wheel_deg, self.period_s);
        Ok(())
    }
}

/// The paper's figures for one experiment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperFigures {
    /// Minimal turning radius, metres.
    pub radius_m: f64,
    /// Maximal cross-track error, metres.
    pub max_cte_m: f64,
    /// The paper gives only a lower bound ("> 1.022").
    #[serde(default)]
    pub at_least: bool,
    /// Average processing time per frame, ms.
    pub time_ms: f64,
}

/// One experiment: a scenario and a controller, paths relative to the experiments file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Name (`SET-V`).
    pub name: String,
    /// The park-sim scenario.
    pub scenario: PathBuf,
    /// The controller (a `ControllerConfig` RON file).
    pub controller: PathBuf,
    /// The paper's figures.
    pub paper: Option<PaperFigures>,
}

/// A list of experiments run on one vehicle configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    /// The vehicle configuration (camera, steering, CAN frame, loop).
    pub vehicle: PathBuf,
    /// The experiments, in order.
    pub experiments: Vec<Experiment>,
    /// Also print the steering fluctuation table ([`fluctuation_table`]) after the Table 2
    /// one (the paper's first claim, `claims.ron`).
    #[serde(default)]
    pub fluctuation_table: bool,
}

fn read(path: &Path) -> Result<String, String> {
    ron_span::input::read_text(path).map_err(|e| format!("{}: {e}", path.display()))
}

fn relative(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}

impl ExperimentFile {
    /// Names become output file names: each must be non-empty, of letters, digits, `-`, `_`
    /// and `.` (no path), and unique without regard to case, so that no run overwrites
    /// another's output.
    fn check_names(&self) -> Result<(), fuzzy_engine::span::Problem> {
        use fuzzy_engine::span::{Problem, Seg};
        let at = |k: usize, message: String| {
            Problem::new(
                vec![Seg::Field("experiments"), Seg::Index(k), Seg::Field("name")],
                message,
            )
        };
        for (k, e) in self.experiments.iter().enumerate() {
            let n = &e.name;
            if n.is_empty()
                || n.starts_with('.')
                || !n
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
            {
                return Err(at(
                    k,
                    format!(
                        "'{n}' must be letters, digits, '-', '_' or '.' (it names output files)"
                    ),
                ));
            }
            if let Some(j) = self.experiments[..k]
                .iter()
                .position(|o| o.name.eq_ignore_ascii_case(n))
            {
                return Err(at(
                    k,
                    format!("'{n}' is already the name of experiments[{j}]; their outputs would overwrite each other"),
                ));
            }
        }
        Ok(())
    }

    /// Reads an experiments file, resolving its paths against its folder.
    ///
    /// # Errors
    /// An unreadable file or a RON error with its position.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = read(path)?;
        let mut f: Self = crate::run::parse_ron(&text, path)?;
        f.check_names()
            .map_err(|p| p.locate(&text, &path.display().to_string()).to_string())?;
        let base = path.parent().unwrap_or(Path::new("."));
        f.vehicle = relative(base, &f.vehicle);
        for e in &mut f.experiments {
            e.scenario = relative(base, &e.scenario);
            e.controller = relative(base, &e.controller);
        }
        Ok(f)
    }
}

/// What a simulated run gives.
#[derive(Debug, Clone)]
pub struct SimRun {
    /// Experiment or scenario name.
    pub name: String,
    /// The plugin's name.
    pub controller: String,
    /// The track's name.
    pub track: String,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// The tracking metrics.
    pub summary: Summary,
    /// When the loop stopped the shuttle (lane lost too long), seconds.
    pub stopped_at_s: Option<f64>,
    /// Frames in which the lane was lost.
    pub lost_frames: u64,
    /// Steering frames the simulated actuator could not decode (none is expected: the loop
    /// encodes them; a count here means the frame description and the command disagree).
    pub decode_errors: u64,
    /// Per-frame processing time (pipeline and controller): median, p99, max, ms.
    pub time_ms: (f64, f64, f64),
    /// Per control period.
    pub samples: Vec<Sample>,
    /// What the loop did with each frame.
    pub records: Vec<FrameRecord>,
    /// Kept camera frames.
    pub kept: Vec<(u64, Rgb)>,
    /// The frame where the midpoint's error was largest: index, error in metres, image.
    pub worst: Option<(u64, f64, Rgb)>,
    /// The track (for pictures).
    pub track_geometry: park_sim::Track,
    /// The camera the pipeline warped with at the end of the run (corrected, where the online
    /// calibration ran and applied a pitch), for overlays.
    pub camera: lane_vision::Camera,
    /// Far point distance of the pipeline, metres.
    pub far_point_m: f64,
    /// The bird's-eye view's near and far edges at the end of the run, metres.
    pub view_m: (f64, f64),
    /// What the recording wrote, when the run was recorded.
    pub recorded: Option<String>,
    /// The online calibration's estimate at the end, when the pipeline ran it.
    pub online: Option<lane_vision::online::OnlineEstimate>,
}

/// Options of a simulated run.
#[derive(Default)]
pub struct RunOptions {
    /// Localization rate for pose-based plugins, Hz (the control rate when absent).
    pub pose_rate_hz: Option<f64>,
    /// Frames to keep as pictures (indices, any order).
    pub keep_frames: Vec<u64>,
    /// Called with the fraction done before each frame.
    pub progress: Option<Box<dyn FnMut(f64)>>,
    /// Ideal perception: the controller gets the true EOD and EOA at the far point instead of
    /// the pipeline's (which still runs), to tell perception errors from control errors.
    pub ideal_perception: bool,
    /// Record the run into this new folder (see [`crate::record`]).
    pub record: Option<std::path::PathBuf>,
    /// Run the pipeline's online calibration with these settings (whatever its file says).
    pub online_calibration: Option<lane_vision::online::OnlineConfig>,
    /// Draw every pixel of every frame. By default a frame is drawn only where the lane
    /// pipeline's bird's-eye view reads it (a fifth of the shuttle camera's pixels), which
    /// changes nothing the loop computes; kept pictures, the worst frame (drawn again at the
    /// end) and recordings are whole either way.
    pub full_frames: bool,
}

/// Runs `scenario` with `controller` (built relative to `controller_dir`) on the vehicle
/// configuration `vehicle` (read from `vehicle_file`).
///
/// # Errors
/// A configuration that does not assemble or a scenario that does not build.
pub fn run(
    name: &str,
    vehicle_file: &Path,
    scenario: Scenario,
    controller: &ControllerConfig,
    controller_dir: &Path,
    options: RunOptions,
) -> Result<SimRun, String> {
    let vehicle = VehicleConfig::from_ron(&read(vehicle_file)?, vehicle_file)?;
    let base = vehicle_file.parent().unwrap_or(Path::new("."));
    let mut parts = vehicle.assemble(base)?;
    let plugin = crate::plugins::build(controller, controller_dir)
        .map_err(|e| format!("{}: {e}", controller_dir.display()))?;
    let controller_name = plugin.name().to_string();
    parts.controller = plugin;
    if let Some(online) = options.online_calibration {
        let mut config = parts.pipeline.config().clone();
        config.online = Some(online);
        parts.pipeline = lane_vision::LanePipeline::new(parts.pipeline.camera().clone(), config)
            .map_err(|e| format!("{}: {e}", vehicle_file.display()))?;
    }
    // The warp, the channels and CLAHE on rayon's pool, as the renderer's rows: the same bytes
    // as the serial stages (lane-vision's tests/threads.rs), a fifth off an E-V run's wall
    // time on two cores. The per-frame vision times of a simulated run are this mode's.
    parts.pipeline.set_parallel(true);
    let far_point_m = parts.pipeline.config().far_point_m;
    let mut loop_config = parts.config.loop_config;
    loop_config.speed_mps = scenario.speed_mps();
    let period_s = 1.0 / loop_config.rate_hz;
    let speed_kmh = scenario.speed_kmh;
    let latency_frames = scenario.latency_frames(loop_config.rate_hz);
    let mut sim = Simulation::new(scenario, parts.pipeline.camera()).map_err(|e| e.to_string())?;
    sim.set_far_point(far_point_m);
    let track_name = sim.track().config().name.clone();
    let path = ReferencePath::new(sim.track().polyline(0.25)).map_err(|e| e.to_string())?;
    let track_geometry = sim.track().clone();
    let sim = Rc::new(RefCell::new(sim));
    let stopped = Rc::new(RefCell::new(None));
    let pose_every = options
        .pose_rate_hz
        .map_or(1, |hz| (loop_config.rate_hz / hz).round().max(1.0) as u64);
    let mut keep = options.keep_frames;
    keep.sort_unstable();
    let mut source = SimSource {
        sim: Rc::clone(&sim),
        path,
        pose: None,
        pose_every,
        frame: 0,
        stopped: Rc::clone(&stopped),
        records: Vec::new(),
        keep,
        kept: Vec::new(),
        worst: None,
        progress: options.progress,
        ideal: options.ideal_perception,
        far_point_m,
        pose_now: None,
        ideal_lane: None,
        delay: DelayLine::new(latency_frames),
        read: None,
        full_frames: options.full_frames,
    };
    let mut sink = SimSink {
        sim: Rc::clone(&sim),
        frame: parts.frame.clone(),
        command: parts.config.can.clone(),
        steering_ratio: parts.config.steering.steering_ratio,
        period_s,
        stopped: Rc::clone(&stopped),
        decode_errors: 0,
    };
    let mut log = |_: &str| {};
    let mut recorded = None;
    let (summary, online, camera, view_m) = {
        let mut l = Loop {
            pipeline: parts.pipeline,
            controller: parts.controller,
            supervisor: Supervisor::new(parts.config.steering, loop_config.lost_hold_frames),
            frame: parts.frame,
            command: parts.config.can.clone(),
            sink: &mut sink,
            config: loop_config,
            watcher: None,
            log: &mut log,
            pace: Pace::None,
        };
        let summary = match &options.record {
            Some(dir) => {
                let camera_file = if parts.config.camera.is_absolute() {
                    parts.config.camera.clone()
                } else {
                    base.join(&parts.config.camera)
                };
                let mut rec =
                    crate::record::Recording::start(&mut source, dir, &read(&camera_file)?)?;
                let summary = l.run(&mut rec, &AtomicBool::new(false));
                recorded = Some(rec.finish().report(dir));
                summary
            }
            None => l.run(&mut source, &AtomicBool::new(false)),
        };
        // The camera and view the pipeline warps with at the end: the file's, or the online
        // calibration's correction of them (applied within the first seconds), so that the
        // overlays draw through the geometry the measurements were made in.
        let view = l.pipeline.view().config();
        (
            summary,
            l.pipeline.online(),
            l.pipeline.camera().clone(),
            (view.near_m, view.far_m),
        )
    };
    let times: Vec<f64> = source
        .records
        .iter()
        .map(|r| r.vision_s + r.control_s)
        .collect();
    let (median, p99, max) = stats(&times);
    let sim = sim.borrow();
    if let Some(fault) = sim.fault() {
        return Err(format!("{name}: the simulation ended on a fault: {fault}"));
    }
    let stopped_at_s = *stopped.borrow();
    Ok(SimRun {
        name: name.to_string(),
        controller: controller_name,
        track: track_name,
        speed_kmh,
        summary: sim
            .metrics()
            .summary(loop_config.rate_hz, loop_config.speed_mps),
        stopped_at_s,
        lost_frames: summary.lost_frames(),
        decode_errors: sink.decode_errors,
        time_ms: (median * 1e3, p99 * 1e3, max * 1e3),
        samples: sim.metrics().samples.clone(),
        records: std::mem::take(&mut source.records),
        kept: std::mem::take(&mut source.kept),
        worst: source.worst_frame(&sim),
        track_geometry,
        camera,
        far_point_m,
        view_m,
        recorded,
        online,
    })
}

/// Reads a controller file.
///
/// # Errors
/// An unreadable file or a RON error with its position.
pub fn load_controller(path: &Path) -> Result<ControllerConfig, String> {
    ControllerConfig::from_ron(&read(path)?, &path.display().to_string()).map_err(|e| e.to_string())
}

impl SimRun {
    /// Whether the run covered its whole distance (not stopped).
    #[must_use]
    pub fn completed(&self) -> bool {
        self.stopped_at_s.is_none()
    }

    /// The per-frame CSV: time, pose, true errors, EOD, EOA, CTE, steering, processing time.
    #[must_use]
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "frame,time_s,x_m,y_m,yaw_deg,s_m,front_error_m,rear_error_m,mid_error_m,true_eod_m,true_eoa_deg,eod_m,eoa_deg,curvature_per_m,windows_seen,line,lost,cte,command_deg,steer_deg,vision_ms,control_ms\n",
        );
        for (i, (p, r)) in self.samples.iter().zip(&self.records).enumerate() {
            let (eod, eoa, kappa, seen, line, lost) =
                r.measurement
                    .map_or((f64::NAN, f64::NAN, f64::NAN, 0, 0, true), |m| {
                        (
                            m.eod_m,
                            m.eoa_deg,
                            m.curvature_per_m,
                            m.windows_seen,
                            m.line,
                            m.lost,
                        )
                    });
            s.push_str(&format!(
                "{i},{:.3},{:.4},{:.4},{:.3},{:.3},{:.4},{:.4},{:.4},{:.4},{:.3},{eod:.4},{eoa:.3},{kappa:.4},{seen},{line},{},{},{:.3},{:.3},{:.4},{:.4}\n",
                p.time_s,
                p.x_m,
                p.y_m,
                p.yaw_deg,
                p.s_m,
                p.front_m,
                p.rear_m,
                p.mid_m,
                p.true_eod_m,
                p.true_eoa_deg,
                u8::from(lost),
                r.cte.map_or_else(String::new, |c| format!("{c:.4}")),
                r.command_deg,
                p.steer_deg,
                r.vision_s * 1e3,
                r.control_s * 1e3
            ));
        }
        s
    }

    /// The machine-readable result (one object per experiment).
    #[must_use]
    pub fn json(&self, paper: Option<&PaperFigures>) -> serde_json::Value {
        let s = &self.summary;
        let num = |v: f64| {
            if v.is_finite() {
                serde_json::json!(v)
            } else {
                serde_json::Value::Null
            }
        };
        serde_json::json!({
            "name": self.name,
            "controller": self.controller,
            "track": self.track,
            "speed_kmh": self.speed_kmh,
            "front": {"max_m": s.front_max_m, "rms_m": s.front_rms_m},
            "rear": {"max_m": s.rear_max_m, "rms_m": s.rear_rms_m},
            "mid": {"max_m": s.mid_max_m, "rms_m": s.mid_rms_m},
            "left_road": s.left_road,
            "left_road_at_s": s.left_road_at_s,
            "max_corner_offset_m": s.max_corner_m,
            "stopped_at_s": self.stopped_at_s,
            "lost_frames": self.lost_frames,
            "decode_errors": self.decode_errors,
            "steer_fluctuation_deg": s.steer_fluctuation_deg,
            "steer_change_rms_deg": s.steer_change_rms_deg,
            "steer_second_diff_rms_deg": s.steer_second_diff_rms_deg,
            "tightest_radius_m": num(s.tightest_radius_m),
            "frames": s.frames,
            "time_ms": {"median": self.time_ms.0, "p99": self.time_ms.1, "max": self.time_ms.2},
            "online": self.online.map(|o| serde_json::json!({
                "pitch_deg": o.pitch_deg.map(num), "yaw_deg": o.yaw_deg.map(num),
                "file_pitch_deg": o.file_pitch_deg, "applied_pitch_deg": o.applied_pitch_deg,
                "applied_yaw_deg": o.applied_yaw_deg, "frames_used": o.frames_used,
                "frames_seen": o.frames_seen, "rebuilds": o.rebuilds,
                "vanishing_point_px": o.vanishing_point_px.map(|(u, v)| [num(u), num(v)]),
                "reference_px": o.reference_px.map(|(u, v)| [num(u), num(v)]),
                "applied_shift_px": [num(o.applied_shift_px.0), num(o.applied_shift_px.1)],
            })),
            "paper": paper.map(|p| serde_json::json!({
                "radius_m": p.radius_m, "max_cte_m": p.max_cte_m, "at_least": p.at_least, "time_ms": p.time_ms
            })),
        })
    }
}

/// The names an `--only A,B` list picks out of a file's `names` (`what` says what they name:
/// "experiment", "controller"); `None` when there is no list. A name the file does not have is
/// refused with the names it does have, so a typo never runs an empty selection.
///
/// # Errors
/// A listed name that is not among `names`.
pub fn pick_names<'a>(
    only: Option<&'a str>,
    names: &[&str],
    what: &str,
    file: &Path,
) -> std::result::Result<Option<Vec<&'a str>>, String> {
    let Some(only) = only else { return Ok(None) };
    let wanted: Vec<&str> = only.split(',').map(str::trim).collect();
    for w in &wanted {
        if !names.contains(w) {
            return Err(format!(
                "no {what} {w} in {} (there are: {})",
                file.display(),
                names.join(", ")
            ));
        }
    }
    Ok(Some(wanted))
}

/// The table in the shape of the paper's Table 2, ours beside the paper's.
#[must_use]
pub fn table(runs: &[(SimRun, Option<PaperFigures>)]) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "{:<8} {:<11} {:>5} | {:>6} {:>6} {:>6} {:>6} | {:>5} {:>6} {:>7} {:>11} | {:>6} {:>7} {:>6}\n",
        "", "", "", "max CTE (m)", "", "", "RMS", "left", "fluct", "tightest", "time (ms)", "paper", "", ""
    ));
    s.push_str(&format!(
        "{:<8} {:<11} {:>5} | {:>6} {:>6} {:>6} {:>6} | {:>5} {:>6} {:>7} {:>11} | {:>6} {:>7} {:>6}\n",
        "name", "controller", "km/h", "front", "mid", "rear", "mid", "road", "(deg)", "R (m)", "median/p99", "R (m)", "max CTE", "ms"
    ));
    for (r, p) in runs {
        let m = &r.summary;
        let left = if let Some(t) = r.stopped_at_s {
            format!("stop {t:.0}s")
        } else if m.left_road {
            "yes".into()
        } else {
            "no".into()
        };
        let (pr, pc, pt) = p.map_or(("-".into(), "-".into(), "-".into()), |p| {
            (
                format!("{:.0}", p.radius_m),
                format!("{}{:.3}", if p.at_least { ">" } else { "" }, p.max_cte_m),
                format!("{:.2}", p.time_ms),
            )
        });
        s.push_str(&format!(
            "{:<8} {:<11} {:>5.0} | {:>6.3} {:>6.3} {:>6.3} {:>6.3} | {:>5} {:>6.3} {:>7.1} {:>5.2}/{:<5.2} | {:>6} {:>7} {:>6}\n",
            r.name,
            r.controller,
            r.speed_kmh,
            m.front_max_m,
            m.mid_max_m,
            m.rear_max_m,
            m.mid_rms_m,
            left,
            m.steer_fluctuation_deg,
            m.tightest_radius_m,
            r.time_ms.0,
            r.time_ms.1,
            pr,
            pc,
            pt
        ));
    }
    s
}

/// The steering fluctuation table of the paper's first claim ("fuzzy control makes the
/// fluctuation of steering angle smaller"): per run, the midpoint's max and RMS error, and the
/// three fluctuation measures of [`park_sim::metrics::Summary`] — the standard deviation and
/// the RMS of the frame-to-frame change of the command, and the RMS of its second difference
/// (its high-frequency energy), all in degrees.
#[must_use]
pub fn fluctuation_table(runs: &[(SimRun, Option<PaperFigures>)]) -> String {
    let mut s = format!(
        "{:<14} {:<10} | {:>8} {:>8} | {:>9} {:>9} {:>9}\n",
        "name", "controller", "mid max", "mid RMS", "std dc", "RMS dc", "RMS d2c"
    );
    s.push_str(&format!(
        "{:<14} {:<10} | {:>8} {:>8} | {:>9} {:>9} {:>9}\n",
        "", "", "(m)", "(m)", "(deg)", "(deg)", "(deg)"
    ));
    for (r, _) in runs {
        let m = &r.summary;
        s.push_str(&format!(
            "{:<14} {:<10} | {:>8.3} {:>8.3} | {:>9.4} {:>9.4} {:>9.4}\n",
            r.name,
            r.controller,
            m.mid_max_m,
            m.mid_rms_m,
            m.steer_fluctuation_deg,
            m.steer_change_rms_deg,
            m.steer_second_diff_rms_deg
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::pick_names;
    use std::path::Path;

    #[test]
    fn only_lists_pick_known_names_and_refuse_unknown_ones() {
        let names = ["SE-FC", "SET-V", "E-V"];
        let f = Path::new("table2.ron");
        assert_eq!(pick_names(None, &names, "experiment", f), Ok(None));
        assert_eq!(
            pick_names(Some("E-V, SE-FC"), &names, "experiment", f),
            Ok(Some(vec!["E-V", "SE-FC"]))
        );
        // A typo and an empty name are refused by name, with the names the file has.
        let e = pick_names(Some("SE-FC,E-W"), &names, "controller", f).unwrap_err();
        assert_eq!(
            e,
            "no controller E-W in table2.ron (there are: SE-FC, SET-V, E-V)"
        );
        assert!(pick_names(Some("SE-FC,"), &names, "experiment", f)
            .unwrap_err()
            .starts_with("no experiment  in table2.ron"));
    }
}
