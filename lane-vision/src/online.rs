//! Online calibration (issue 13, item 3): the camera's pitch (and yaw) from the lane lines the
//! pipeline detects over a sequence, so that a camera that was bumped, or one mounted on a new
//! car, works without labelled frames.
//!
//! Each frame, every line the pipeline fitted confidently (enough seen windows, straight, along
//! the vehicle) gives the image points of its seen windows: the pipeline's ground points mapped
//! back through the camera it warped with, so they are where the paint was in the image whatever
//! that camera's error. In the paper's angle-linear model (eqs 3-1/3-2) a pixel is an azimuth
//! `a` and a depression `e` below the horizon; with `P = tan a` and `Q = tan e / cos a`
//! (= x/y and h/y for the ground point `(x, y)`) every straight ground line is a straight line
//! `P = (x0 / h) Q + s`, and lines along the road meet at their vanishing point `(s, 0)`: on
//! the horizon. So the pitch that puts the lines' least-squares crossing on `Q = 0` is the
//! camera's (a few fixed-point iterations, since the mapping itself depends on the pitch), and
//! the crossing's azimuth is the road's heading relative to the camera: on average, with the
//! car following its lane, minus the camera's yaw error. Frames on curves or with the car
//! turning hard fail the straightness and heading gates and are not used.
//!
//! The per-frame estimates go into a ring of the last [`OnlineConfig::window_frames`]; the
//! estimate is their median (a few frames with a wrong line do not move it). Once
//! [`OnlineConfig::min_frames`] frames have been used, [`LanePipeline`](crate::LanePipeline)
//! rebuilds its bird's-eye warp for the corrected camera whenever the estimate has moved more
//! than [`OnlineConfig::step_deg`] from the pitch it warps with (hysteresis: not every frame).
//!
//! A [`Camera::Homography`] has no angles. Each usable line gives the image points of its seen
//! windows' paint this frame ([`crate::track::Window::measured`]: where the paint lay in the
//! band, not the fit), fitted with a straight image line; the lines' least-squares crossing is
//! the frame's vanishing point in pixels. The median over frames is compared with the
//! vanishing point the file was made at ([`Camera::vanishing_point_px`]), and the file's four
//! image points are moved by the difference: its row once [`OnlineConfig::min_frames`] frames
//! are used, its column too with [`OnlineConfig::correct_yaw`] once
//! [`OnlineConfig::min_yaw_frames`] are; each axis only past [`OnlineConfig::step_px`] from
//! what is applied and while its frames agree within [`OnlineConfig::max_spread_px`]. For the small
//! angles a bumped camera or another car's mounting differs by, turning the camera moves the
//! image by nearly the same pixels everywhere (a degree of pitch moves CULane's row 330 by
//! 31.7 px and its row 580 by 32.5 px, through its focal length of about 1813 px), so moving
//! the points is turning the camera, its height kept.
//!
//! Hand-written: a 2x2 least-squares solve, a line fit and a median; no crate does this.

use serde::{Deserialize, Serialize};

use crate::camera::{
    finite, within, Camera, CameraConfig, CameraError, HomographyCamera, MountedCamera,
};
use crate::ipm::BirdsEyeConfig;
use crate::span::{Problem, Seg};
use crate::track::{LineFit, LineTracker, Window};

/// Settings of the online calibration (`online: Some((...))` in a pipeline file; every field
/// may be left out).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OnlineConfig {
    /// Apply the estimate to the camera (rebuild the warp); `false` only estimates and reports.
    pub apply: bool,
    /// Also correct the camera's yaw (the vanishing point's azimuth): right only where the car
    /// follows its lane on average, so off by default.
    pub correct_yaw: bool,
    /// Frames whose estimates the median is taken over (a ring of the latest).
    pub window_frames: usize,
    /// Frames used before the first correction.
    pub min_frames: usize,
    /// For a Homography camera with `correct_yaw`: frames used before the column (yaw) is
    /// corrected (checked only with `correct_yaw`). It may well be more than `min_frames`: the
    /// row lies on the horizon whatever the car's heading, the column only on average over a
    /// drive that follows its lane.
    pub min_yaw_frames: usize,
    /// A line takes part with at least this many seen windows.
    pub min_windows: usize,
    /// Ground farther than this ahead is not used, metres (the near parts of the lines).
    pub max_range_m: f64,
    /// A line is straight enough where its fit's curvature stays within this, 1/m.
    pub max_curvature_per_m: f64,
    /// A line is along the vehicle where its heading stays within this, degrees (the car is not
    /// turning hard).
    pub max_heading_deg: f64,
    /// A line is straight in the image where the RMS of its points about their straight line is
    /// within this, metres on the ground (about the lateral error at the point's distance).
    pub max_line_residual_m: f64,
    /// A frame's estimate farther than this from the camera file's pitch (or yaw) is refused,
    /// degrees: no correction goes farther.
    pub max_correction_deg: f64,
    /// The warp is rebuilt when the estimate has moved more than this from the applied pitch
    /// (or yaw), degrees.
    pub step_deg: f64,
    /// For a Homography camera: a frame's vanishing point farther than this from the file's,
    /// in either direction, is refused, pixels: no correction goes farther.
    pub max_correction_px: f64,
    /// For a Homography camera: the warp is rebuilt when the estimate has moved more than this
    /// from the applied one, pixels.
    pub step_px: f64,
    /// For a Homography camera: an axis is not corrected while the used frames' vanishing
    /// points spread more than this about their median along it (the median absolute
    /// deviation of their rows, or of their columns), pixels. The lane's lines meet at one
    /// point frame after frame; lines that are not the lane's, which a camera far off its file
    /// makes the pipeline take, meet anywhere.
    pub max_spread_px: f64,
}

impl Default for OnlineConfig {
    fn default() -> Self {
        Self {
            apply: true,
            correct_yaw: false,
            window_frames: 150,
            min_frames: 30,
            min_yaw_frames: 30,
            min_windows: 3,
            max_range_m: 30.0,
            max_curvature_per_m: 0.02,
            max_heading_deg: 10.0,
            max_line_residual_m: 0.05,
            max_correction_deg: 5.0,
            step_deg: 0.1,
            max_correction_px: 40.0,
            step_px: 5.0,
            max_spread_px: 4.0,
        }
    }
}

/// Points within this share of the image width of its left or right border are not used:
/// a line there is cut by the border, and its seen part's centre lies inwards of the line's.
const EDGE_MARGIN: f64 = 0.05;

/// Largest ring of per-frame estimates.
pub const MAX_WINDOW_FRAMES: usize = 10_000;

/// Two lines must lie at least this far apart (laterally, at the camera) to cross at a
/// well-defined point, metres.
const MIN_SPREAD_M: f64 = 1.0;

impl OnlineConfig {
    /// Checks the numbers: 1..=[`MAX_WINDOW_FRAMES`] frames in the ring, 1..=`window_frames`
    /// before the first correction (and before the first yaw correction, with `correct_yaw`),
    /// at least 3 windows a line, positive finite range, curvature, residual and step, a
    /// heading within (0, 45] deg, a correction within (0, 20] deg, and for a Homography a
    /// correction within (0, 10000] px, a step within (0, 100] px and a spread within (0,
    /// 10000] px.
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        let at = |name| vec![Seg::Field(name)];
        if !(1..=MAX_WINDOW_FRAMES).contains(&self.window_frames) {
            return Err(Problem::new(
                at("window_frames"),
                format!(
                    "must be 1..={MAX_WINDOW_FRAMES} frames, got {}",
                    self.window_frames
                ),
            ));
        }
        if !(1..=self.window_frames).contains(&self.min_frames) {
            return Err(Problem::new(
                at("min_frames"),
                format!(
                    "must be 1..=window_frames ({}), got {}",
                    self.window_frames, self.min_frames
                ),
            ));
        }
        if self.correct_yaw && !(1..=self.window_frames).contains(&self.min_yaw_frames) {
            return Err(Problem::new(
                at("min_yaw_frames"),
                format!(
                    "must be 1..=window_frames ({}), got {}",
                    self.window_frames, self.min_yaw_frames
                ),
            ));
        }
        if self.min_windows < 3 {
            return Err(Problem::new(
                at("min_windows"),
                format!(
                    "a line needs at least 3 windows to be straight, got {}",
                    self.min_windows
                ),
            ));
        }
        for (name, v) in [
            ("max_range_m", self.max_range_m),
            ("max_curvature_per_m", self.max_curvature_per_m),
            ("max_line_residual_m", self.max_line_residual_m),
            ("step_deg", self.step_deg),
        ] {
            finite(name, v)?;
            if v <= 0.0 {
                return Err(Problem::new(at(name), format!("must be > 0, got {v}")));
            }
        }
        within("max_range_m", self.max_range_m, 0.0, 1000.0)?;
        within("step_deg", self.step_deg, 0.0, 5.0)?;
        for (name, v, hi) in [
            ("max_correction_px", self.max_correction_px, 10_000.0),
            ("step_px", self.step_px, 100.0),
            ("max_spread_px", self.max_spread_px, 10_000.0),
        ] {
            finite(name, v)?;
            if !(v > 0.0 && v <= hi) {
                return Err(Problem::new(
                    at(name),
                    format!("must lie in (0, {hi}] px, got {v}"),
                ));
            }
        }
        for (name, v, hi) in [
            ("max_heading_deg", self.max_heading_deg, 45.0),
            ("max_correction_deg", self.max_correction_deg, 20.0),
        ] {
            if !(v > 0.0 && v <= hi) {
                return Err(Problem::new(
                    at(name),
                    format!("must lie in (0, {hi}] deg, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// What the online calibration says now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineEstimate {
    /// The camera file's pitch, degrees below the horizon.
    pub file_pitch_deg: f64,
    /// The camera file's yaw, degrees (> 0 looks right).
    pub file_yaw_deg: f64,
    /// The median of the used frames' pitch estimates, degrees; `None` before any frame was
    /// used.
    pub pitch_deg: Option<f64>,
    /// The median of the used frames' yaw estimates, degrees (the camera's yaw if the car
    /// followed its lane on average).
    pub yaw_deg: Option<f64>,
    /// Median absolute deviation of the pitch estimates in the ring, degrees.
    pub pitch_spread_deg: f64,
    /// The pitch the pipeline warps with now, degrees.
    pub applied_pitch_deg: f64,
    /// The yaw the pipeline warps with now, degrees.
    pub applied_yaw_deg: f64,
    /// Frames seen.
    pub frames_seen: u64,
    /// Frames whose lines gave an estimate.
    pub frames_used: u64,
    /// Times the warp was rebuilt for a corrected camera.
    pub rebuilds: u32,
    /// A Homography camera's vanishing point as its file puts it, pixels `(u, v)`
    /// ([`Camera::vanishing_point_px`]); `None` for a Mounted camera, whose angle fields say
    /// it all (a Homography's are NaN).
    pub reference_px: Option<(f64, f64)>,
    /// The median of the used frames' vanishing points, pixels (a Homography camera; `None`
    /// before any frame was used).
    pub vanishing_point_px: Option<(f64, f64)>,
    /// How far a Homography camera's image points are moved now, pixels `(u, v)`.
    pub applied_shift_px: (f64, f64),
}

impl OnlineEstimate {
    /// The pitch correction applied, degrees (applied minus file).
    #[must_use]
    pub fn pitch_correction_deg(&self) -> f64 {
        self.applied_pitch_deg - self.file_pitch_deg
    }

    /// One line for reports: the estimate, its spread and how many frames it rests on.
    #[must_use]
    pub fn summary(&self) -> String {
        let est = |v: Option<f64>| v.map_or_else(|| "none".to_string(), |v| format!("{v:.2}"));
        if let Some((ru, rv)) = self.reference_px {
            let vp = self
                .vanishing_point_px
                .map_or_else(|| "none".to_string(), |(u, v)| format!("({u:.1}, {v:.1})"));
            let (du, dv) = self.applied_shift_px;
            return format!(
                "online calibration: vanishing point {vp} px (file ({ru:.1}, {rv:.1})), image points moved ({du:+.1}, {dv:+.1}) px; {} of {} frames used, {} warp rebuilds",
                self.frames_used, self.frames_seen, self.rebuilds
            );
        }
        format!(
            "online calibration: pitch {} deg (file {:.2}, applied {:.2}, spread {:.2}), yaw {} deg (file {:.2}, applied {:.2}); {} of {} frames used, {} warp rebuilds",
            est(self.pitch_deg),
            self.file_pitch_deg,
            self.applied_pitch_deg,
            self.pitch_spread_deg,
            est(self.yaw_deg),
            self.file_yaw_deg,
            self.applied_yaw_deg,
            self.frames_used,
            self.frames_seen,
            self.rebuilds
        )
    }
}

/// One frame's estimate of the camera's angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameAngles {
    /// Pitch, degrees below the horizon.
    pub pitch_deg: f64,
    /// Yaw, degrees, assuming the lines run along the vehicle.
    pub yaw_deg: f64,
    /// Lines used.
    pub lines: usize,
}

/// The state of the online calibration of one camera.
#[derive(Debug, Clone)]
pub struct OnlineCalibrator {
    config: OnlineConfig,
    file: FileCamera,
    /// The camera as its file describes it (the one the pipeline file's view was chosen for).
    file_camera: Camera,
    /// Per used frame: the pitch in degrees (a Mounted camera), the vanishing point's row in
    /// pixels (a Homography).
    pitches: Vec<f64>,
    /// Per used frame: the yaw in degrees, or the vanishing point's column in pixels.
    yaws: Vec<f64>,
    next: usize,
    scratch: Vec<f64>,
    /// The frame's usable lines' image points, as angles from the optical axis (azimuth,
    /// depression), radians; pixels `(u, v)` for a Homography camera.
    points: Vec<(f64, f64)>,
    /// One line's (P, Q) points (reused).
    pq: Vec<(f64, f64)>,
    /// The pitch and yaw applied, degrees; for a Homography the image points' shift `(u, v)`,
    /// pixels.
    applied: (f64, f64),
    frames_seen: u64,
    frames_used: u64,
    rebuilds: u32,
}

/// The camera as its file describes it, in the form the calibration corrects.
#[derive(Debug, Clone)]
enum FileCamera {
    /// Its pitch and yaw are corrected.
    Mounted(MountedCamera),
    /// Its image points are moved with the vanishing point from `reference_px`
    /// ([`Camera::vanishing_point_px`]).
    Homography {
        config: HomographyCamera,
        reference_px: (f64, f64),
    },
}

/// The median of `v` (reordered); `None` when empty.
fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    let m = *m;
    if v.len() % 2 == 1 {
        Some(m)
    } else {
        let below = v[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(0.5 * (m + below))
    }
}

/// `(slope, intercept, rms)` of the least-squares line `p = slope q + intercept` through
/// `pts` (`(p, q)`), or `None` with no spread in `q`.
fn fit_line(pts: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let mp = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let mq = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sqq: f64 = pts.iter().map(|p| (p.1 - mq).powi(2)).sum();
    let sqp: f64 = pts.iter().map(|p| (p.1 - mq) * (p.0 - mp)).sum();
    if sqq <= 1e-12 {
        return None;
    }
    let m = sqp / sqq;
    let c = mp - m * mq;
    let rms = (pts.iter().map(|p| (p.0 - m * p.1 - c).powi(2)).sum::<f64>() / n).sqrt();
    Some((m, c, rms))
}

/// Whether the fit `f` is straight and along the vehicle at `y` metres ahead (the curvature
/// and heading gates of `c`).
fn straight_ahead_at(c: &OnlineConfig, f: &LineFit, y: f64) -> bool {
    let slope = f.slope_at(y);
    let curvature = f.second_at(y) / (1.0 + slope * slope).powf(1.5);
    curvature.abs() <= c.max_curvature_per_m && slope.atan().to_degrees().abs() <= c.max_heading_deg
}

/// The seen windows of `tracker` within `max_range_m` that a frame's estimate takes from the
/// line fitted `f`; `None` for a line seen in fewer than `min_windows` windows, or not
/// straight and along the vehicle at one of them.
fn usable_windows<'a>(
    c: &OnlineConfig,
    f: &LineFit,
    tracker: &'a LineTracker,
) -> Option<impl Iterator<Item = &'a Window> + 'a> {
    let max_range_m = c.max_range_m;
    let near = move |w: &&Window| w.seen && w.y_m <= max_range_m;
    let straight = tracker
        .windows()
        .iter()
        .filter(near)
        .all(|w| straight_ahead_at(c, f, w.y_m));
    (f.windows_seen >= c.min_windows && straight).then(|| tracker.windows().iter().filter(near))
}

/// Whether image point `(u, v)` lies inside the image of `w1 + 1` x `h1 + 1` pixels and
/// away from its left and right borders by [`EDGE_MARGIN`]: paint cut by the border has its
/// centre pulled inwards.
fn inside(u: f64, v: f64, w1: f64, h1: f64) -> bool {
    let margin = EDGE_MARGIN * w1;
    (margin..=w1 - margin).contains(&u) && (0.0..=h1).contains(&v)
}

/// The median absolute deviation of `values` about `centre`; 0 for none. `scratch` is reused.
fn spread_about(values: &[f64], centre: f64, scratch: &mut Vec<f64>) -> f64 {
    scratch.clear();
    scratch.extend(values.iter().map(|v| (v - centre).abs()));
    median(scratch).unwrap_or(0.0)
}

/// The point `(P, Q)` nearest all the lines `P = m Q + c` of `lines` (`(m, c, _)`), by least
/// squares in `P`; `None` where they are parallel.
fn crossing(lines: &[(f64, f64, f64)]) -> Option<(f64, f64)> {
    let (mut s11, mut s12, mut s22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(m, c, _) in lines {
        // r = P* - m Q* - c
        s11 += 1.0;
        s12 += -m;
        s22 += m * m;
        b1 += c;
        b2 += -m * c;
    }
    let det = s11 * s22 - s12 * s12;
    if det.abs() < 1e-12 {
        return None;
    }
    Some(((s22 * b1 - s12 * b2) / det, (s11 * b2 - s12 * b1) / det))
}

impl OnlineCalibrator {
    /// The calibration of `camera`, the camera as its file describes it.
    ///
    /// # Errors
    /// Settings [`OnlineConfig::check`] refuses, or a Homography camera whose homography maps
    /// the direction straight ahead to infinity and whose file gives no vanishing point.
    pub fn new(config: OnlineConfig, camera: &Camera) -> Result<Self, CameraError> {
        config
            .check()
            .map_err(|p| CameraError::Invalid(p.under(&[Seg::Field("online")]).to_string()))?;
        let (file, applied) = match camera {
            Camera::Mounted { config: file, .. } => (
                FileCamera::Mounted(file.clone()),
                (file.pitch_deg, file.yaw_deg),
            ),
            Camera::Homography { config: file, .. } => {
                let reference_px = camera.vanishing_point_px().ok_or_else(|| {
                    CameraError::Invalid(
                        "online: the homography's lines straight ahead never meet in the image; give the camera's vanishing_point_px".to_string(),
                    )
                })?;
                (
                    FileCamera::Homography {
                        config: file.clone(),
                        reference_px,
                    },
                    (0.0, 0.0),
                )
            }
        };
        Ok(Self {
            config,
            applied,
            file,
            file_camera: camera.clone(),
            pitches: Vec::with_capacity(config.window_frames),
            yaws: Vec::with_capacity(config.window_frames),
            next: 0,
            scratch: Vec::with_capacity(config.window_frames),
            points: Vec::with_capacity(256),
            pq: Vec::with_capacity(64),
            frames_seen: 0,
            frames_used: 0,
            rebuilds: 0,
        })
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &OnlineConfig {
        &self.config
    }

    /// One frame's estimate of the camera's pitch and yaw from the lines `fits` (with their
    /// trackers' windows) that the pipeline found through `camera`; `None` when fewer than two
    /// lines at least `MIN_SPREAD_M` (1 m) apart pass the gates, or the estimate lies beyond
    /// [`OnlineConfig::max_correction_deg`] of the file's.
    pub fn frame_angles(
        &mut self,
        camera: &Camera,
        fits: &[Option<LineFit>],
        trackers: &[LineTracker],
    ) -> Option<FrameAngles> {
        let c = self.config;
        let Camera::Mounted {
            config: cam,
            angles: (_, _, au, av),
        } = camera
        else {
            return None;
        };
        let (w1, h1) = (f64::from(cam.width_px - 1), f64::from(cam.height_px - 1));
        // Each usable line's image points as angles relative to the optical axis.
        self.points.clear();
        let mut spans: [(usize, usize); crate::pipeline::MAX_LINES] =
            [(0, 0); crate::pipeline::MAX_LINES];
        let mut n_lines = 0;
        for (fit, tracker) in fits.iter().zip(trackers) {
            let Some(f) = fit else { continue };
            if n_lines >= spans.len() {
                continue;
            }
            let Some(windows) = usable_windows(&c, f, tracker) else {
                continue;
            };
            let start = self.points.len();
            for win in windows {
                let y = win.y_m;
                let Some((u, v)) = camera.ground_to_pixel(f.x_at(y), y) else {
                    continue;
                };
                if inside(u, v, w1, h1) {
                    self.points
                        .push((2.0 * au * u / w1 - au, 2.0 * av * v / h1 - av));
                }
            }
            if self.points.len() - start >= 3 {
                spans[n_lines] = (start, self.points.len());
                n_lines += 1;
            } else {
                self.points.truncate(start);
            }
        }
        self.solve(camera, &spans[..n_lines])
    }

    /// One frame's vanishing point, pixels `(u, v)`, from the lines `fits` (with their
    /// trackers' windows) that the pipeline found through `camera`, a Homography: each line
    /// that passes the gates of [`OnlineCalibrator::frame_angles`] gives the image points of
    /// its seen windows' paint ([`crate::track::Window::measured`]), fitted with a straight
    /// image line; a line farther than `max_line_residual_m` from straight in the image
    /// (metres across at its points) is left out. The point is the lines' least-squares
    /// crossing. `None` with fewer than two lines `MIN_SPREAD_M` (1 m) apart, or a crossing
    /// more than [`OnlineConfig::max_correction_px`] from the file's vanishing point.
    pub fn frame_vanishing_point(
        &mut self,
        camera: &Camera,
        fits: &[Option<LineFit>],
        trackers: &[LineTracker],
    ) -> Option<(f64, f64)> {
        let c = self.config;
        let FileCamera::Homography { reference_px, .. } = self.file else {
            return None;
        };
        let (w, h) = camera.size();
        let (w1, h1) = (f64::from(w - 1), f64::from(h - 1));
        let mut lines: [(f64, f64, f64); crate::pipeline::MAX_LINES] =
            [(0.0, 0.0, 0.0); crate::pipeline::MAX_LINES];
        let mut nearest_x = [0.0; crate::pipeline::MAX_LINES];
        let mut n_lines = 0;
        for (fit, tracker) in fits.iter().zip(trackers) {
            let Some(f) = fit else { continue };
            if n_lines >= lines.len() {
                continue;
            }
            let Some(windows) = usable_windows(&c, f, tracker) else {
                continue;
            };
            self.points.clear();
            let mut near = (f64::INFINITY, 0.0);
            for win in windows {
                // The paint this frame, where it lay in the band.
                let (x, y) = win.measured.unwrap_or((win.x_m, win.y_m));
                let Some((u, v)) = camera.ground_to_pixel(x, y) else {
                    continue;
                };
                if !inside(u, v, w1, h1) {
                    continue;
                }
                if y < near.0 {
                    near = (y, f.x_at(y));
                }
                self.points.push((u, v));
            }
            if self.points.len() < 3 {
                continue;
            }
            let Some((m, b, _)) = fit_line(&self.points) else {
                continue;
            };
            // Straight in the image, in metres across at the points' distances.
            let mut ok = true;
            let mut sum = 0.0;
            for &(u, v) in &self.points {
                let across = |u: f64| camera.pixel_to_ground(u, v).map(|g| g.0);
                let (Some(at), Some(on)) = (across(u), across(m * v + b)) else {
                    ok = false;
                    break;
                };
                sum += (at - on).powi(2);
            }
            if !ok || (sum / self.points.len() as f64).sqrt() > c.max_line_residual_m {
                continue;
            }
            lines[n_lines] = (m, b, 0.0);
            nearest_x[n_lines] = near.1;
            n_lines += 1;
        }
        if n_lines < 2 {
            return None;
        }
        let (lo, hi) = nearest_x[..n_lines]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                (lo.min(x), hi.max(x))
            });
        if hi - lo < MIN_SPREAD_M {
            return None;
        }
        let (u, v) = crossing(&lines[..n_lines])?;
        let max = c.max_correction_px;
        ((u - reference_px.0).abs() <= max && (v - reference_px.1).abs() <= max).then_some((u, v))
    }

    /// The pitch and yaw that put the crossing of the lines of `self.points` (one `spans` each)
    /// on the horizon, from `camera`'s angles on.
    fn solve(&mut self, camera: &Camera, spans: &[(usize, usize)]) -> Option<FrameAngles> {
        let c = self.config;
        let Camera::Mounted {
            config: cam,
            angles: (gamma0, theta0, _, _),
        } = camera
        else {
            return None;
        };
        let FileCamera::Mounted(file) = &self.file else {
            return None;
        };
        let (file_pitch_deg, file_yaw_deg) = (file.pitch_deg, file.yaw_deg);
        let n_lines = spans.len();
        if n_lines < 2 {
            return None;
        }
        let h = cam.h_m;
        let (mut theta, gamma) = (*theta0, *gamma0);
        let mut azimuth = 0.0;
        let mut pq = std::mem::take(&mut self.pq);
        let mut lines: [(f64, f64, f64); crate::pipeline::MAX_LINES] =
            [(0.0, 0.0, 0.0); crate::pipeline::MAX_LINES];
        for _ in 0..6 {
            for (k, &(s, e)) in spans.iter().enumerate() {
                pq.clear();
                for &(a_rel, e_rel) in &self.points[s..e] {
                    let (a, d) = (a_rel + gamma, e_rel + theta);
                    if d <= 1e-6 {
                        continue;
                    }
                    pq.push((a.tan(), d.tan() / a.cos()));
                }
                match fit_line(&pq) {
                    Some(l) => lines[k] = l,
                    None => {
                        self.pq = pq;
                        return None;
                    }
                }
            }
            let (lo, hi) = lines[..n_lines]
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), l| {
                    (lo.min(l.0 * h), hi.max(l.0 * h))
                });
            if hi - lo < MIN_SPREAD_M {
                self.pq = pq;
                return None;
            }
            let Some((p_star, q_star)) = crossing(&lines[..n_lines]) else {
                self.pq = pq;
                return None;
            };
            azimuth = p_star.atan();
            let depression = (q_star * azimuth.cos()).atan();
            theta -= depression;
            if depression.abs() < 1e-7 {
                break;
            }
        }
        self.pq = pq;
        // Straightness at the final pitch: each line's RMS about its straight fit, in metres
        // at its points' distances (P residual x y, with y = h / Q).
        for (k, &(s, e)) in spans.iter().enumerate() {
            let (m, cc, _) = lines[k];
            let mut sum = 0.0;
            let mut n = 0.0;
            for &(a_rel, e_rel) in &self.points[s..e] {
                let (a, d) = (a_rel + gamma, e_rel + theta);
                if d <= 1e-6 {
                    continue;
                }
                let (p, q) = (a.tan(), d.tan() / a.cos());
                let r = (p - m * q - cc) * h / q;
                sum += r * r;
                n += 1.0;
            }
            if n == 0.0 || (sum / n).sqrt() > c.max_line_residual_m {
                return None;
            }
        }
        let pitch_deg = theta.to_degrees();
        let yaw_deg = (gamma - azimuth).to_degrees();
        let max = c.max_correction_deg;
        if !pitch_deg.is_finite()
            || !yaw_deg.is_finite()
            || (pitch_deg - file_pitch_deg).abs() > max
            || (yaw_deg - file_yaw_deg).abs() > max
        {
            return None;
        }
        Some(FrameAngles {
            pitch_deg,
            yaw_deg,
            lines: n_lines,
        })
    }

    /// Takes one frame's lines (as [`OnlineCalibrator::frame_angles`]) into the estimate, and
    /// returns the corrected camera when the pipeline should rebuild its warp: the estimate
    /// rests on [`OnlineConfig::min_frames`] frames and has moved more than
    /// [`OnlineConfig::step_deg`] from the angles applied ([`OnlineConfig::apply`] on).
    pub fn observe(
        &mut self,
        camera: &Camera,
        fits: &[Option<LineFit>],
        trackers: &[LineTracker],
    ) -> Option<Camera> {
        self.frames_seen += 1;
        let (row, column) = match self.file {
            FileCamera::Mounted(_) => {
                let f = self.frame_angles(camera, fits, trackers)?;
                (f.pitch_deg, f.yaw_deg)
            }
            FileCamera::Homography { .. } => {
                let (u, v) = self.frame_vanishing_point(camera, fits, trackers)?;
                (v, u)
            }
        };
        self.frames_used += 1;
        if self.pitches.len() < self.config.window_frames {
            self.pitches.push(row);
            self.yaws.push(column);
        } else {
            self.pitches[self.next] = row;
            self.yaws[self.next] = column;
        }
        self.next = (self.next + 1) % self.config.window_frames;
        if !self.config.apply || self.pitches.len() < self.config.min_frames {
            return None;
        }
        let row = self.median_of(false)?;
        let column = self.median_of(true)?;
        // Only a Homography's axes wait for their frames to agree.
        let spread = match self.file {
            FileCamera::Mounted(_) => (0.0, 0.0),
            FileCamera::Homography { .. } => (
                spread_about(&self.pitches, row, &mut self.scratch),
                spread_about(&self.yaws, column, &mut self.scratch),
            ),
        };
        match &self.file {
            FileCamera::Mounted(file) => {
                let (pitch, yaw) = (
                    row,
                    if self.config.correct_yaw {
                        column
                    } else {
                        file.yaw_deg
                    },
                );
                let step = self.config.step_deg;
                if (pitch - self.applied.0).abs() <= step && (yaw - self.applied.1).abs() <= step {
                    return None;
                }
                Camera::new(CameraConfig::Mounted(MountedCamera {
                    pitch_deg: pitch,
                    yaw_deg: yaw,
                    ..file.clone()
                }))
                .ok()
            }
            FileCamera::Homography {
                config: file,
                reference_px: (ru, rv),
            } => {
                // Each axis moves only past the step, and only while its estimates agree: the
                // other keeps its applied shift, so that a column past the step does not carry
                // the row's estimate noise with it.
                let (step, most) = (self.config.step_px, self.config.max_spread_px);
                let moved = |to: f64, applied: f64, spread: f64| {
                    ((to - applied).abs() > step && spread <= most).then_some(to)
                };
                let du = if self.config.correct_yaw
                    && self.pitches.len() >= self.config.min_yaw_frames
                {
                    moved(column - ru, self.applied.0, spread.1)
                } else {
                    None
                };
                let dv = moved(row - rv, self.applied.1, spread.0);
                if du.is_none() && dv.is_none() {
                    return None;
                }
                let (du, dv) = (du.unwrap_or(self.applied.0), dv.unwrap_or(self.applied.1));
                Camera::new(CameraConfig::Homography(file.turned_by(du, dv))).ok()
            }
        }
    }

    /// The bird's-eye view `config`, chosen for the file's camera, for the corrected `camera`:
    /// the file's view in metres and at its resolution, its near and far edges clipped to the
    /// ground that the file view's edge rows (straight ahead) see through `camera`; its sides
    /// kept. A pipeline file places the view's edges for its camera, just inside the image's
    /// bottom row and short of its top one: a camera pitched 2 deg further down than its file
    /// sees the ground only to 4.8 m of the shuttle view's 5.5 m (the windows beyond would see
    /// nothing), one pitched 2 deg up not before 0.70 m. Clipped, the view holds only ground
    /// the image shows, and where the corrected camera sees the file's view it is that view:
    /// the bands, distances and pixel size the pipeline file was tuned with. (Moving the
    /// edges onto the same image rows instead, with the resolution scaled to keep as many view
    /// rows, gave the -2 deg park loop a 0.70-7.27 m view of 6.8 cm pixels and 0.153 m at the
    /// midpoint against 0.138 m clipped: docs/lane-vision.md.) `None` where an edge's row sees
    /// no ground through `camera`, or nothing is left between the clipped edges.
    #[must_use]
    pub fn view_for(&self, config: &BirdsEyeConfig, camera: &Camera) -> Option<BirdsEyeConfig> {
        let Camera::Mounted { config: cam, .. } = &self.file_camera else {
            return Self::homography_view_for(config, camera);
        };
        let moved = |y_m: f64| {
            let (u, v) = self.file_camera.ground_to_pixel(cam.d_m, y_m)?;
            let (_, y) = camera.pixel_to_ground(u, v)?;
            (y.is_finite() && y > 0.0).then_some(y)
        };
        // A nanometre of slack: the file's own camera gives its edges back through a pixel
        // and a ray, within rounding, and must get the file's view itself.
        const SLACK_M: f64 = 1e-9;
        let near = moved(config.near_m)?;
        let near_m = if near > config.near_m + SLACK_M {
            near
        } else {
            config.near_m
        };
        let far = moved(config.far_m)?;
        let far_m = if far < config.far_m - SLACK_M {
            far
        } else {
            config.far_m
        };
        (near_m < far_m).then_some(BirdsEyeConfig {
            near_m,
            far_m,
            ..*config
        })
    }

    /// [`OnlineCalibrator::view_for`] for a Homography camera: the file's view, its near edge
    /// moved out to the ground the image's bottom row shows straight ahead and its far edge in
    /// to what its top row shows, where they lie beyond. A homography's file places its view
    /// well inside the image (CULane's 11-60 m lies between rows 501 and 329 of 590), so a
    /// turn of a degree or two leaves it whole; clipped to the file view's edge rows as a
    /// Mounted camera's is, a CULane camera turned 20 px and back would see 39.5 m of its 60.
    fn homography_view_for(config: &BirdsEyeConfig, camera: &Camera) -> Option<BirdsEyeConfig> {
        let (w, h) = camera.size();
        let centre = 0.5 * f64::from(w - 1);
        let ahead = |v: f64| {
            camera
                .pixel_to_ground(centre, v)
                .map(|(_, y)| y)
                .filter(|y| y.is_finite() && *y > 0.0)
        };
        let near_m = ahead(f64::from(h - 1)).map_or(config.near_m, |y| config.near_m.max(y));
        // Above the horizon the top row sees no ground: nothing to clip.
        let far_m = ahead(0.0).map_or(config.far_m, |y| config.far_m.min(y));
        (near_m < far_m).then_some(BirdsEyeConfig {
            near_m,
            far_m,
            ..*config
        })
    }

    /// Records that the pipeline now warps with `camera` (returned by
    /// [`OnlineCalibrator::observe`]).
    pub fn applied(&mut self, camera: &Camera) {
        match (camera, &self.file) {
            (Camera::Mounted { config, .. }, FileCamera::Mounted(_)) => {
                self.applied = (config.pitch_deg, config.yaw_deg);
            }
            (Camera::Homography { config, .. }, FileCamera::Homography { config: file, .. }) => {
                let (Some(now), Some(was)) =
                    (config.image_points.first(), file.image_points.first())
                else {
                    return;
                };
                self.applied = (now.0 - was.0, now.1 - was.1);
            }
            _ => return,
        }
        self.rebuilds += 1;
    }

    fn median_of(&mut self, yaw: bool) -> Option<f64> {
        self.scratch.clear();
        self.scratch
            .extend_from_slice(if yaw { &self.yaws } else { &self.pitches });
        median(&mut self.scratch)
    }

    /// What the calibration says now.
    #[must_use]
    pub fn estimate(&self) -> OnlineEstimate {
        let mut p = self.pitches.clone();
        let pitch = median(&mut p);
        let spread = pitch.map_or(0.0, |m| spread_about(&self.pitches, m, &mut Vec::new()));
        let yaw = median(&mut self.yaws.clone());
        let counts = (self.frames_seen, self.frames_used, self.rebuilds);
        match &self.file {
            FileCamera::Mounted(file) => OnlineEstimate {
                file_pitch_deg: file.pitch_deg,
                file_yaw_deg: file.yaw_deg,
                pitch_deg: pitch,
                yaw_deg: yaw,
                pitch_spread_deg: spread,
                applied_pitch_deg: self.applied.0,
                applied_yaw_deg: self.applied.1,
                frames_seen: counts.0,
                frames_used: counts.1,
                rebuilds: counts.2,
                reference_px: None,
                vanishing_point_px: None,
                applied_shift_px: (0.0, 0.0),
            },
            FileCamera::Homography { reference_px, .. } => OnlineEstimate {
                file_pitch_deg: f64::NAN,
                file_yaw_deg: f64::NAN,
                pitch_deg: None,
                yaw_deg: None,
                pitch_spread_deg: f64::NAN,
                applied_pitch_deg: f64::NAN,
                applied_yaw_deg: f64::NAN,
                frames_seen: counts.0,
                frames_used: counts.1,
                rebuilds: counts.2,
                reference_px: Some(*reference_px),
                vanishing_point_px: yaw.zip(pitch),
                applied_shift_px: self.applied,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ipm::BirdsEye;

    #[test]
    fn medians() {
        assert_eq!(median(&mut []), None);
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
    }

    fn mounted(pitch_deg: f64, yaw_deg: f64) -> Camera {
        Camera::new(CameraConfig::Mounted(MountedCamera {
            d_m: 0.0,
            l_m: 0.0,
            h_m: 0.8,
            yaw_deg,
            pitch_deg,
            half_fov_u_deg: 30.0,
            half_fov_v_deg: 22.5,
            width_px: 320,
            height_px: 240,
            mask: Vec::new(),
        }))
        .expect("camera")
    }

    /// One frame's angles from exact image points of the lines `x = x0 + s y` seen by `truth`,
    /// solved from `start`'s angles.
    fn solve_exact(truth: &Camera, start: &Camera, lines: &[(f64, f64)]) -> Option<FrameAngles> {
        let mut cal = OnlineCalibrator::new(OnlineConfig::default(), start).expect("calibrator");
        let mut spans = Vec::new();
        for &(x0, s) in lines {
            let first = cal.points.len();
            for k in 0..12 {
                let y = 0.7 + 0.4 * f64::from(k);
                let Some((u, v)) = truth.ground_to_pixel(x0 + s * y, y) else {
                    continue;
                };
                if !(0.0..=319.0).contains(&u) || !(0.0..=239.0).contains(&v) {
                    continue;
                }
                let (au, av) = (30f64.to_radians(), 22.5f64.to_radians());
                cal.points
                    .push((2.0 * au * u / 319.0 - au, 2.0 * av * v / 239.0 - av));
            }
            spans.push((first, cal.points.len()));
        }
        cal.solve(start, &spans)
    }

    #[test]
    fn exact_lines_give_the_true_pitch_and_yaw() {
        // The shuttle's lines: the centre one and the edges 1.75 m either side; the edges enter
        // the 60 deg view only 3 m ahead.
        let lines = [(0.0, 0.0), (-1.75, 0.0), (1.75, 0.0)];
        for (pitch, yaw) in [(32.0, 0.0), (28.0, 0.0), (30.0, 0.0), (31.0, 1.5)] {
            let f = solve_exact(&mounted(pitch, yaw), &mounted(30.0, 0.0), &lines)
                .expect("an estimate");
            assert!((f.pitch_deg - pitch).abs() < 1e-3, "{pitch}: {f:?}");
            assert!((f.yaw_deg - yaw).abs() < 1e-3, "{yaw}: {f:?}");
            assert_eq!(f.lines, 3);
        }
        // A road at 3 deg to the car: the yaw estimate is off by it (why it is not corrected by
        // default), the pitch is not.
        let s = 3f64.to_radians().tan();
        let f = solve_exact(
            &mounted(32.0, 0.0),
            &mounted(30.0, 0.0),
            &[(0.0, s), (1.75, s)],
        )
        .expect("an estimate");
        assert!((f.pitch_deg - 32.0).abs() < 1e-3, "{f:?}");
        assert!((f.yaw_deg + 3.0).abs() < 1e-3, "{f:?}");
        // One line, or two lines too close together, say nothing.
        let one = solve_exact(&mounted(32.0, 0.0), &mounted(30.0, 0.0), &[(0.0, 0.0)]);
        assert!(one.is_none());
        let close = solve_exact(
            &mounted(32.0, 0.0),
            &mounted(30.0, 0.0),
            &[(0.0, 0.0), (0.5, 0.0)],
        );
        assert!(close.is_none());
    }

    #[test]
    fn the_corrected_view_is_the_files_view_clipped_to_what_the_image_shows() {
        let file = mounted(30.0, 0.0);
        let cal = OnlineCalibrator::new(OnlineConfig::default(), &file).expect("calibrator");
        let view = BirdsEyeConfig {
            left_m: -3.5,
            right_m: 3.5,
            near_m: 0.65,
            far_m: 5.5,
            m_per_px: 0.05,
            samples: 1,
        };
        // The file's own camera: the same view.
        let same = cal.view_for(&view, &file).expect("a view");
        assert_eq!(same, view);
        let row = |c: &Camera, y: f64| c.ground_to_pixel(0.0, y).expect("seen").1;
        // Pitched 2 deg further down, the camera's top row sees the ground 4.8 m ahead: the
        // file's far edge (5.5 m) lies outside the image; the clipped one on the file's far row.
        let down = mounted(32.0, 0.0);
        let v = cal.view_for(&view, &down).expect("a view");
        assert!(row(&down, 5.5) < 0.0 && row(&down, v.far_m) > 0.0, "{v:?}");
        assert!(
            (row(&down, v.far_m) - row(&file, 5.5)).abs() < 1e-6,
            "{v:?}"
        );
        assert!(v.far_m < 5.0 && v.far_m > 4.0, "{v:?}");
        assert_eq!((v.near_m, v.m_per_px), (0.65, 0.05), "{v:?}");
        assert!(BirdsEye::new(&down, v).is_ok());
        // Pitched 2 deg up, it sees farther but not as near: the near edge moves out to the
        // file's near row, the far edge stays at the file's 5.5 m.
        let up = mounted(28.0, 0.0);
        let v = cal.view_for(&view, &up).expect("a view");
        assert!(
            (row(&up, v.near_m) - row(&file, 0.65)).abs() < 1e-6,
            "{v:?}"
        );
        assert!(v.near_m > 0.65 && v.near_m < 0.8, "{v:?}");
        assert_eq!((v.far_m, v.m_per_px), (5.5, 0.05), "{v:?}");
        assert_eq!((v.left_m, v.right_m), (-3.5, 3.5));
        assert!(BirdsEye::new(&up, v).is_ok());
    }

    /// A homography of `image_points` for the ground rectangle x -1..1 m, y 2..6 m, with
    /// `vanishing_point_px`.
    fn homography(
        image_points: Vec<(f64, f64)>,
        vanishing_point_px: Option<(f64, f64)>,
    ) -> Result<Camera, CameraError> {
        Camera::new(CameraConfig::Homography(HomographyCamera {
            width_px: 320,
            height_px: 240,
            image_points,
            ground_points: vec![(-1.0, 2.0), (1.0, 2.0), (1.0, 6.0), (-1.0, 6.0)],
            mask: Vec::new(),
            vanishing_point_px,
        }))
    }

    #[test]
    fn a_homography_is_held_at_its_vanishing_point() {
        let perspective = vec![
            (40.0, 230.0),
            (280.0, 230.0),
            (200.0, 140.0),
            (120.0, 140.0),
        ];
        // Its own: where the lines x = -1 and x = 1 meet (u = 160 by symmetry).
        let h = homography(perspective.clone(), None).expect("homography");
        let (u, v) = h.vanishing_point_px().expect("a vanishing point");
        let (a, b) = (h.ground_to_pixel(-1.0, 50.0), h.ground_to_pixel(1.0, 50.0));
        let (a, b) = (a.expect("seen"), b.expect("seen"));
        assert!((u - 160.0).abs() < 1e-9, "{u}");
        assert!(v < a.1.min(b.1) && (a.1 - v) < 10.0, "{v} against {a:?}");
        let cal = OnlineCalibrator::new(OnlineConfig::default(), &h).expect("calibrator");
        let est = cal.estimate();
        assert_eq!(est.reference_px, Some((u, v)));
        assert_eq!((est.frames_used, est.applied_shift_px), (0, (0.0, 0.0)));
        assert!(
            est.summary().contains("vanishing point none px"),
            "{}",
            est.summary()
        );
        // The file's own point, where it gives one.
        let given = homography(perspective, Some((150.0, 80.0))).expect("homography");
        let cal = OnlineCalibrator::new(OnlineConfig::default(), &given).expect("calibrator");
        assert_eq!(cal.estimate().reference_px, Some((150.0, 80.0)));
        // Straight down on the ground the lines never meet: it must say where they do.
        let top_down = vec![(60.0, 200.0), (260.0, 200.0), (260.0, 40.0), (60.0, 40.0)];
        let flat = homography(top_down.clone(), None).expect("homography");
        assert_eq!(flat.vanishing_point_px(), None);
        let e = OnlineCalibrator::new(OnlineConfig::default(), &flat).expect_err("no point");
        assert!(e.to_string().contains("vanishing_point_px"), "{e}");
        let flat = homography(top_down, Some((160.0, -500.0))).expect("homography");
        assert!(OnlineCalibrator::new(OnlineConfig::default(), &flat).is_ok());
        // A point that is no number is refused where it is written.
        let text = "Homography(width_px: 320, height_px: 240,\n    image_points: [(40, 230), (280, 230), (200, 140), (120, 140)],\n    ground_points: [(-1, 2), (1, 2), (1, 6), (-1, 6)],\n    vanishing_point_px: Some(160.0, inf),\n)";
        let e = Camera::from_ron(text, "c.ron").expect_err("infinite");
        assert!(
            e.to_string().starts_with("c.ron:4:") && e.to_string().contains("vanishing_point_px"),
            "{e}"
        );
        // The pair in its own parentheses, as tuples are written elsewhere: told how to write it.
        let doubled = text.replace("Some(160.0, inf)", "Some((160.0, 80.0))");
        let e = Camera::from_ron(&doubled, "c.ron").expect_err("doubled");
        assert!(
            e.to_string().starts_with("c.ron:4:") && e.to_string().contains("`Some(u, v)`"),
            "{e}"
        );
        let single = text.replace("Some(160.0, inf)", "Some(160.0, 80.0)");
        assert!(Camera::from_ron(&single, "c.ron").is_ok());
    }

    #[test]
    fn a_bad_value_in_a_pipeline_file_is_located() {
        let text =
            "(\n    online: Some((\n        min_frames: 20,\n        step_deg: -1.0,\n    )),\n)";
        let e = crate::PipelineConfig::from_ron(text, "p.ron").expect_err("bad step");
        let m = e.to_string();
        assert!(m.starts_with("p.ron:4:19: online.step_deg:"), "{m}");
        let ok = crate::PipelineConfig::from_ron("(online: Some(()))", "p.ron").expect("defaults");
        assert_eq!(ok.online, Some(OnlineConfig::default()));
    }

    #[test]
    fn bad_settings_are_named() {
        let bad = OnlineConfig {
            min_frames: 0,
            ..OnlineConfig::default()
        };
        assert!(bad.check().unwrap_err().to_string().contains("min_frames"));
        let bad = OnlineConfig {
            step_deg: f64::NAN,
            ..OnlineConfig::default()
        };
        assert!(bad.check().unwrap_err().to_string().contains("step_deg"));
        for (bad, name) in [
            (
                OnlineConfig {
                    step_px: 0.0,
                    ..OnlineConfig::default()
                },
                "step_px",
            ),
            (
                OnlineConfig {
                    max_correction_px: f64::INFINITY,
                    ..OnlineConfig::default()
                },
                "max_correction_px",
            ),
            (
                OnlineConfig {
                    max_spread_px: -1.0,
                    ..OnlineConfig::default()
                },
                "max_spread_px",
            ),
        ] {
            assert!(
                bad.check().unwrap_err().to_string().contains(name),
                "{name}"
            );
        }
        // The yaw's frames are checked only where the yaw is corrected: a short ring with the
        // default 30 is a pitch-only calibration's business.
        let short = OnlineConfig {
            window_frames: 20,
            min_frames: 10,
            ..OnlineConfig::default()
        };
        assert!(short.check().is_ok());
        let yawing = OnlineConfig {
            correct_yaw: true,
            ..short
        };
        let e = yawing.check().unwrap_err().to_string();
        assert!(e.contains("min_yaw_frames") && e.contains("got 30"), "{e}");
        assert!(OnlineConfig::default().check().is_ok());
    }
}
