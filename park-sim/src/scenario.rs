//! A scenario (track, speed, appearance, vehicle, start) and the simulation that runs it one
//! control period at a time: render the camera at the current pose, then take the steering
//! command and step the physics at a finer step.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use lane_vision::image::Rgb;
use lane_vision::Camera;

use crate::metrics::{Metrics, Sample};
use crate::render::{Appearance, DrawnPixels, Renderer};
use crate::track::Track;
use crate::vehicle::{Vehicle, VehicleParams};
use crate::{within, SimError};
use lane_vision::span::{Problem, Seg};

/// Where the vehicle starts, relative to the track's centre line.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Start {
    /// Arc length of the rear axle along the track, metres.
    pub s_m: f64,
    /// Lateral offset, metres, > 0 left.
    pub offset_m: f64,
    /// Heading relative to the track, degrees, > 0 left.
    pub yaw_deg: f64,
}

/// A scenario as written in RON (`park-sim/scenarios/*.ron`); paths relative to the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name shown in reports.
    pub name: String,
    /// The track file.
    pub track: PathBuf,
    /// Constant speed, km/h.
    pub speed_kmh: f64,
    /// How the scene looks.
    #[serde(default)]
    pub appearance: Appearance,
    /// The vehicle.
    #[serde(default)]
    pub vehicle: VehicleParams,
    /// Where the vehicle starts.
    #[serde(default)]
    pub start: Start,
    /// Physics step, seconds.
    #[serde(default = "physics_step")]
    pub physics_step_s: f64,
    /// An open track ends this far before its end (the camera must still see road), metres;
    /// a loop ends after one lap.
    #[serde(default = "end_margin")]
    pub end_margin_m: f64,
    /// Laps of a closed track.
    #[serde(default = "one")]
    pub laps: f64,
    /// Vision latency, seconds: the measurement the controller gets is that of a camera frame
    /// this old. The simulated loop delays what the controller senses (the camera frame, and
    /// the pose of a localization-based plugin) by [`Scenario::latency_frames`] whole
    /// control periods; until that many frames exist, the run's first frame stands in. 0 by
    /// default, at most [`MAX_VISION_LATENCY_S`].
    #[serde(default)]
    pub vision_latency_s: f64,
}

fn physics_step() -> f64 {
    0.001
}
fn end_margin() -> f64 {
    10.0
}
fn one() -> f64 {
    1.0
}

/// Slowest speed a scenario may ask for, km/h: slower runs last hours.
pub const MIN_SPEED_KMH: f64 = 1.0;
/// Fastest speed, km/h.
pub const MAX_SPEED_KMH: f64 = 60.0;
/// Most laps of a closed track.
pub const MAX_LAPS: f64 = 100.0;
/// Longest run, simulated seconds: [`Simulation::with_track`] refuses a track and speed
/// that would take longer.
pub const MAX_RUN_S: f64 = 3600.0;
/// Longest control period [`Simulation::step`] takes, seconds.
pub const MAX_PERIOD_S: f64 = 1.0;
/// Largest camera pitch error a scenario may ask for, degrees either way: beyond it the
/// shuttle camera sees sky or its own bumper.
pub const MAX_PITCH_ERROR_DEG: f64 = 10.0;
/// Longest vision latency a scenario may ask for, seconds.
pub const MAX_VISION_LATENCY_S: f64 = 1.0;

/// Checks the sensing errors a scenario (or a robustness condition) may add: a camera pitch
/// error within [`MAX_PITCH_ERROR_DEG`] either way and a vision latency of 0 to
/// [`MAX_VISION_LATENCY_S`]. Paths are the fields' own names (`vision_latency_s`).
///
/// # Errors
/// The first value out of range, with its field.
pub fn check_sensing_errors(
    camera_pitch_error_deg: f64,
    vision_latency_s: f64,
) -> Result<(), Problem> {
    within(
        "camera_pitch_error_deg",
        camera_pitch_error_deg,
        -MAX_PITCH_ERROR_DEG,
        MAX_PITCH_ERROR_DEG,
    )?;
    within(
        "vision_latency_s",
        vision_latency_s,
        0.0,
        MAX_VISION_LATENCY_S,
    )
}

impl Scenario {
    /// Reads a scenario from RON and checks it; `file` names it in messages (the track path
    /// is left as written).
    ///
    /// # Errors
    /// A RON error with its position, or a value out of range with its file, line, column
    /// and field ([`SimError::Value`]).
    pub fn from_ron(text: &str, file: &str) -> Result<Self, SimError> {
        let s: Self = crate::parse_ron(text, file)?;
        s.check().map_err(|p| SimError::located(text, file, &p))?;
        Ok(s)
    }

    /// Reads a scenario file; a relative track path is taken relative to it.
    ///
    /// # Errors
    /// An unreadable file, a RON error with its position, or values out of range with
    /// theirs.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let file = path.display().to_string();
        let mut s = Self::from_ron(&crate::read(path)?, &file)?;
        if s.track.is_relative() {
            s.track = path.parent().unwrap_or(Path::new(".")).join(&s.track);
        }
        Ok(s)
    }

    /// The speed, m/s.
    #[must_use]
    pub fn speed_mps(&self) -> f64 {
        self.speed_kmh / 3.6
    }

    /// The vision latency in whole control periods at `rate_hz`: `vision_latency_s x
    /// rate_hz` rounded to the nearest integer, halves away from zero (50 ms at 20 Hz is 1
    /// frame, 20 ms is 0, 25 ms is 1, 0.2 s is 4). A rate that is not positive and finite
    /// gives 0.
    #[must_use]
    pub fn latency_frames(&self, rate_hz: f64) -> usize {
        let n = self.vision_latency_s * rate_hz;
        if n.is_finite() && n > 0.0 {
            n.round() as usize
        } else {
            0
        }
    }

    /// Checks the numbers: a speed of [`MIN_SPEED_KMH`] to [`MAX_SPEED_KMH`], a physics step
    /// of [1e-4, 0.01] s, 0 to [`MAX_LAPS`] laps (not 0), an end margin of [0, 1000] m, the
    /// sensing errors of [`check_sensing_errors`], a
    /// finite start on the road (at most [`crate::track::MAX_TRACK_LENGTH_M`] along, 12 m
    /// aside, 180 deg), and the appearance's and vehicle's own checks.
    ///
    /// # Errors
    /// The first value out of range, with its path (`vehicle.wheelbase_m`).
    pub fn check(&self) -> Result<(), Problem> {
        let at = |name| vec![Seg::Field(name)];
        if !(MIN_SPEED_KMH..=MAX_SPEED_KMH).contains(&self.speed_kmh) {
            return Err(Problem::new(
                at("speed_kmh"),
                format!(
                    "speed_kmh must be in [{MIN_SPEED_KMH}, {MAX_SPEED_KMH}] (got {})",
                    self.speed_kmh
                ),
            ));
        }
        if !(1e-4..=0.01).contains(&self.physics_step_s) {
            return Err(Problem::new(
                at("physics_step_s"),
                format!(
                    "physics_step_s must be in [0.0001, 0.01] (got {})",
                    self.physics_step_s
                ),
            ));
        }
        if !(self.laps > 0.0 && self.laps <= MAX_LAPS) {
            return Err(Problem::new(
                at("laps"),
                format!("laps must be in (0, {MAX_LAPS}] (got {})", self.laps),
            ));
        }
        within("end_margin_m", self.end_margin_m, 0.0, 1000.0)?;
        within(
            "vision_latency_s",
            self.vision_latency_s,
            0.0,
            MAX_VISION_LATENCY_S,
        )?;
        let start = [Seg::Field("start")];
        within("s_m", self.start.s_m, 0.0, crate::track::MAX_TRACK_LENGTH_M)
            .map_err(|p| p.under(&start))?;
        within(
            "offset_m",
            self.start.offset_m,
            -crate::track::NEAR_ROAD_M,
            crate::track::NEAR_ROAD_M,
        )
        .map_err(|p| p.under(&start))?;
        within("yaw_deg", self.start.yaw_deg, -180.0, 180.0).map_err(|p| p.under(&start))?;
        self.appearance
            .check()
            .map_err(|p| p.under(&at("appearance")))?;
        self.vehicle.check().map_err(|p| p.under(&at("vehicle")))
    }

    /// [`Scenario::check`] as a message.
    ///
    /// # Errors
    /// A value out of range, named.
    pub fn validate(&self) -> Result<(), String> {
        self.check().map_err(|p| p.to_string())
    }
}

/// The camera as the simulated vehicle really has it mounted: `camera` (its file) with the
/// pitch and yaw errors added ([`VehicleParams::camera_pitch_error_deg`]).
///
/// # Errors
/// An error on a camera that is not `Mounted`, or angles that make no camera.
pub fn mounted_camera(
    camera: &Camera,
    pitch_error_deg: f64,
    yaw_error_deg: f64,
) -> Result<Camera, String> {
    if pitch_error_deg == 0.0 && yaw_error_deg == 0.0 {
        return Ok(camera.clone());
    }
    let Camera::Mounted { config, .. } = camera else {
        return Err(
            "vehicle: camera_pitch_error_deg and camera_yaw_error_deg need a Mounted camera"
                .to_string(),
        );
    };
    Camera::new(lane_vision::camera::CameraConfig::Mounted(
        lane_vision::camera::MountedCamera {
            pitch_deg: config.pitch_deg + pitch_error_deg,
            yaw_deg: config.yaw_deg + yaw_error_deg,
            ..config.clone()
        },
    ))
    .map_err(|e| format!("vehicle: the camera with its mounting errors: {e}"))
}

/// The moment a camera frame is taken: the vehicle's pose (rear axle `x_m`, `y_m`, `yaw_rad`)
/// and the frame's number, from which the frame is drawn (it depends on nothing else).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shot {
    /// Rear axle x, y (metres) and yaw (radians).
    pub pose: (f64, f64, f64),
    /// The frame's number in the run.
    pub frame: u64,
}

/// A running simulation.
#[derive(Debug, Clone)]
pub struct Simulation {
    scenario: Scenario,
    renderer: Renderer,
    vehicle: Vehicle,
    time_s: f64,
    frame: u64,
    travelled_m: f64,
    distance_m: f64,
    metrics: Metrics,
    far_point_m: f64,
    /// Why the run ended early (a control period it could not step).
    fault: Option<String>,
}

impl Simulation {
    /// Builds the scene for `scenario` seen through `camera`.
    ///
    /// # Errors
    /// The track does not load, or the appearance is out of range.
    pub fn new(scenario: Scenario, camera: &Camera) -> Result<Self, SimError> {
        let track = Track::load(&scenario.track)?;
        Self::with_track(scenario, track, camera)
    }

    /// Builds the scene with a track already loaded.
    ///
    /// # Errors
    /// Values out of range.
    pub fn with_track(scenario: Scenario, track: Track, camera: &Camera) -> Result<Self, SimError> {
        let invalid = |message| SimError::Invalid {
            file: scenario.name.clone(),
            message,
        };
        scenario.validate().map_err(invalid)?;
        let mounted = mounted_camera(
            camera,
            scenario.vehicle.camera_pitch_error_deg,
            scenario.vehicle.camera_yaw_error_deg,
        )
        .map_err(invalid)?;
        let renderer = Renderer::new(
            &mounted,
            scenario.vehicle.camera_ahead_m,
            &track,
            &scenario.appearance,
        )
        .map_err(invalid)?;
        let (x, y, h) = track.pose_at(scenario.start.s_m);
        let o = scenario.start.offset_m;
        let vehicle = Vehicle::new(
            scenario.vehicle,
            x - o * h.sin(),
            y + o * h.cos(),
            h + scenario.start.yaw_deg.to_radians(),
        );
        let distance_m = if track.closed() {
            scenario.laps * track.length_m()
        } else {
            (track.length_m() - scenario.end_margin_m - scenario.start.s_m).max(0.0)
        };
        let run_s = distance_m / scenario.speed_mps();
        if !(0.0..=MAX_RUN_S).contains(&run_s) {
            return Err(invalid(format!(
                "{distance_m:.1} m of {} at {} km/h take {run_s:.0} s, more than {MAX_RUN_S} s",
                track.config().name,
                scenario.speed_kmh
            )));
        }
        let mut sim = Self {
            scenario,
            renderer,
            vehicle,
            time_s: 0.0,
            frame: 0,
            travelled_m: 0.0,
            distance_m,
            metrics: Metrics::default(),
            far_point_m: 4.0,
            fault: None,
        };
        sim.measure();
        Ok(sim)
    }

    /// Sets the distance ahead of the camera where the samples' true EOD and EOA are read
    /// (the lane pipeline's far point; 4 m by default).
    pub fn set_far_point(&mut self, far_m: f64) {
        self.far_point_m = far_m;
    }

    /// The scenario.
    #[must_use]
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The track.
    #[must_use]
    pub fn track(&self) -> &Track {
        self.renderer.track()
    }

    /// The vehicle.
    #[must_use]
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// Simulated time, seconds.
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The fraction of the run done, 0..1.
    #[must_use]
    pub fn progress(&self) -> f64 {
        (self.travelled_m / self.distance_m.max(1e-9)).min(1.0)
    }

    /// Whether the run has covered its distance, or ended on a fault ([`Simulation::fault`]).
    #[must_use]
    pub fn finished(&self) -> bool {
        self.travelled_m >= self.distance_m || self.fault.is_some()
    }

    /// Why the run ended before covering its distance: a control period [`Simulation::step`]
    /// could not take. `None` while it runs normally.
    #[must_use]
    pub fn fault(&self) -> Option<&str> {
        self.fault.as_deref()
    }

    /// The rear axle's pose `(x_m, y_m, yaw_rad)`.
    #[must_use]
    pub fn pose(&self) -> (f64, f64, f64) {
        let s = &self.vehicle.state;
        (s.x_m, s.y_m, s.yaw_rad)
    }

    /// The metrics so far.
    #[must_use]
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// What a perfect lane measurement would say now: where the centre line crosses the
    /// ground row `far_m` ahead of the camera, as `(x_m, tangent_deg)` in the camera's ground
    /// frame (x > 0 right, angle > 0 turning right, as lane-vision's EOD and EOA); `None` when
    /// the line does not cross that row within 40 m of track.
    #[must_use]
    pub fn true_line(&self, far_m: f64) -> Option<(f64, f64)> {
        let v = &self.vehicle;
        let (x, y, yaw) = self.pose();
        let (sy, cy) = yaw.sin_cos();
        let ahead = v.params.camera_ahead_m;
        let to_camera = |(px, py): (f64, f64)| {
            let (dx, dy) = (px - x, py - y);
            (-(-sy * dx + cy * dy), cy * dx + sy * dy - ahead)
        };
        let track = self.track();
        let s0 = track.locate(x, y)?.s_m;
        let step = 0.02;
        let mut prev = to_camera({
            let p = track.pose_at(s0);
            (p.0, p.1)
        });
        let mut s = s0;
        while s < s0 + 40.0 {
            s += step;
            let (px, py, h) = track.pose_at(s);
            let cur = to_camera((px, py));
            if (prev.1 - far_m) * (cur.1 - far_m) <= 0.0 && cur.1 != prev.1 {
                let t = (far_m - prev.1) / (cur.1 - prev.1);
                // The path's heading relative to the vehicle, as a turn to the right.
                let rel = (yaw - h + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                return Some((prev.0 + t * (cur.0 - prev.0), rel.to_degrees()));
            }
            prev = cur;
        }
        None
    }

    /// Renders the camera frame at the current pose.
    pub fn render(&self, out: &mut Rgb) {
        self.renderer.render(self.pose(), self.frame, out);
    }

    /// The pixels `flags` sets (one a pixel of the camera frame, row by row), ready for
    /// [`Simulation::render_shot`].
    #[must_use]
    pub fn drawn_pixels(&self, flags: &[bool]) -> DrawnPixels {
        let (w, h) = self.renderer.size();
        DrawnPixels::new(flags, w, h)
    }

    /// What the camera frame is drawn from now: the pose and the frame's number (which seeds
    /// its sensor noise). A delayed camera keeps it and draws the frame when it is delivered
    /// ([`Simulation::render_shot`]).
    #[must_use]
    pub fn shot(&self) -> Shot {
        Shot {
            pose: self.pose(),
            frame: self.frame,
        }
    }

    /// The camera frame of `shot`, drawn whole or, with `read`, only where it flags pixels
    /// (the others black, [`Renderer::render_read`]): the bytes [`Simulation::render`] gave
    /// when `shot` was taken.
    ///
    /// Drawn for `read`, the next frame's sensor noise is started meanwhile on rayon's pool
    /// ([`Renderer::draw_noise_ahead`]): a run's shots mostly come one frame after another.
    /// Where they do not (a latency's first frames repeat frame 0; a frame kept as a picture
    /// is drawn whole; the view's pixels change), the frame draws its own noise, with the
    /// same bytes.
    pub fn render_shot(&self, shot: Shot, out: &mut Rgb, read: Option<&DrawnPixels>) {
        match read {
            Some(read) => {
                self.renderer.render_read(shot.pose, shot.frame, out, read);
                self.renderer
                    .draw_noise_ahead(shot.frame.wrapping_add(1), read);
            }
            None => self.renderer.render(shot.pose, shot.frame, out),
        }
    }

    fn errors(&self) -> ([f64; 3], f64) {
        let p = &self.vehicle.params;
        let d = |(x, y): (f64, f64)| {
            self.track()
                .locate(x, y)
                .map_or(super::track::NEAR_ROAD_M, |t| t.d_m)
        };
        let e = [
            d(self.vehicle.point(p.wheelbase_m, 0.0)),
            d(self.vehicle.point(0.0, 0.0)),
            d(self.vehicle.point(p.wheelbase_m / 2.0, 0.0)),
        ];
        let corner = self
            .vehicle
            .corners()
            .iter()
            .map(|&c| d(c).abs())
            .fold(0.0, f64::max);
        (e, corner)
    }

    fn measure(&mut self) {
        let (e, corner) = self.errors();
        let half = self.track().config().road_width_m / 2.0;
        self.metrics.step(e, corner, half, self.time_s);
    }

    /// Applies `command_deg` (road-wheel, > 0 left) for one control period of `period_s`,
    /// stepping the physics at the scenario's step, and records the period. A period that is
    /// not in (0, [`MAX_PERIOD_S`]] (a control rate of 0, negative or not a number) moves
    /// nothing and ends the run with a [`Simulation::fault`]: run backwards, the actuator's
    /// rate limit is no range, and a period of hours would step for hours.
    pub fn step(&mut self, command_deg: f64, period_s: f64) {
        if !(period_s > 0.0 && period_s <= MAX_PERIOD_S) {
            self.fault.get_or_insert_with(|| {
                format!("a control period of {period_s} s is not in (0, {MAX_PERIOD_S}] s")
            });
            return;
        }
        let truth = self.true_line(self.far_point_m);
        let v = self.scenario.speed_mps();
        let dt = self.scenario.physics_step_s;
        let steps = (period_s / dt).round().max(1.0) as usize;
        let dt = period_s / steps as f64;
        let (e0, _) = self.errors();
        let s0 = &self.vehicle.state;
        let sample = Sample {
            time_s: self.time_s,
            x_m: s0.x_m,
            y_m: s0.y_m,
            yaw_deg: s0.yaw_rad.to_degrees(),
            s_m: self
                .track()
                .locate(s0.x_m, s0.y_m)
                .map_or(f64::NAN, |t| t.s_m),
            front_m: e0[0],
            rear_m: e0[1],
            mid_m: e0[2],
            steer_deg: s0.steer_rad.to_degrees(),
            command_deg,
            true_eod_m: truth.map_or(f64::NAN, |t| t.0),
            true_eoa_deg: truth.map_or(f64::NAN, |t| t.1),
        };
        self.metrics.frame(sample);
        for _ in 0..steps {
            self.vehicle.step(command_deg, v, dt);
            self.time_s += dt;
            self.travelled_m += v * dt;
            self.measure();
        }
        self.frame += 1;
    }
}
