//! Camera calibration from labelled lane lines over many frames (issue 13, item 3).
//!
//! Each frame's labelled lines are fitted with straight image lines `u = a + b v` over the
//! rows near the car (the lower part of each label, where the road is close to straight);
//! the frame's vanishing point is their least-squares intersection, and the common vanishing
//! point is the per-coordinate median over frames (a few bad lines or frames do not move it).
//! That point fixes the horizon and so the pitch and yaw. The camera height (the metric
//! scale) is then chosen so that the ego lane measures a given constant width near the car,
//! and the distance scale (focal length of a pinhole, which lane lines alone cannot observe:
//! any focal length keeps straight parallel lines parallel) is kept from the camera the fit
//! starts from, at one reference row.
//!
//! Two forms are fitted, the form of the starting camera:
//! - [`CameraConfig::Homography`]: a pinhole camera with its principal point at the image
//!   centre and no roll (image `u` right, `v` down; pitch > 0 looks below the horizon, yaw > 0
//!   looks right, as in [`crate::camera`]), written as the image points of the starting
//!   camera's four ground points;
//! - [`CameraConfig::Mounted`]: the paper's angle-linear model; pitch and yaw from the
//!   vanishing point, the half fields of view kept, the height from the lane width.
//!
//! The mask of the starting camera is kept. Everything here is hand-written: it is a few
//! dozen lines of least squares on 2x2 and 3x3 systems (nalgebra) and medians.

use crate::camera::{Camera, CameraConfig, CameraError, HomographyCamera, MountedCamera};

/// An image point `(u, v)`, pixels.
pub type Point = (f64, f64);

/// One labelled frame: its name (file stem or TuSimple `raw_file`) and its lane lines, each
/// a polyline of `(u, v)` image points, pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledFrame {
    /// The frame's name, as reports print it.
    pub name: String,
    /// The labelled lines, each a list of `(u, v)` pixels.
    pub lines: Vec<Vec<(f64, f64)>>,
}

/// A label file that cannot be read: where and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}:{column}: {message}")]
pub struct LabelError {
    /// The file.
    pub file: String,
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

/// Reads a CULane `.lines.txt`: one lane line a text line, as `u v u v ...` pixel pairs.
/// `file` names it in errors, `name` is the frame's name.
///
/// # Errors
/// A value that is not a finite number, or an odd count of values, located by line and
/// column.
pub fn parse_culane_lines(text: &str, file: &str, name: &str) -> Result<LabelledFrame, LabelError> {
    let mut lines = Vec::new();
    for (k, row) in text.lines().enumerate() {
        let mut values = Vec::new();
        let mut last_col = 1;
        for (col, word) in words(row) {
            last_col = col;
            let v: f64 = word
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| LabelError {
                    file: file.to_string(),
                    line: k + 1,
                    column: col,
                    message: format!("expected a finite pixel coordinate, got `{word}`"),
                })?;
            values.push(v);
        }
        if values.is_empty() {
            continue;
        }
        if values.len() % 2 != 0 {
            return Err(LabelError {
                file: file.to_string(),
                line: k + 1,
                column: last_col,
                message: format!(
                    "a line is `u v` pairs, got an odd count of {} values",
                    values.len()
                ),
            });
        }
        lines.push(values.chunks(2).map(|p| (p[0], p[1])).collect());
    }
    Ok(LabelledFrame {
        name: name.to_string(),
        lines,
    })
}

/// The whitespace-separated words of `row` with their 1-based columns.
fn words(row: &str) -> impl Iterator<Item = (usize, &str)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in row.char_indices() {
        match (c.is_whitespace(), start) {
            (false, None) => start = Some(i),
            (true, Some(s)) => {
                out.push((s + 1, &row[s..i]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s + 1, &row[s..]));
    }
    out.into_iter()
}

/// A straight image line `u = a + b v` (pixels), fitted to a label's rows near the car.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageLine {
    /// Column at row 0, pixels.
    pub a: f64,
    /// Columns per row.
    pub b: f64,
}

impl ImageLine {
    /// The column at row `v`.
    #[must_use]
    pub fn u_at(&self, v: f64) -> f64 {
        self.a + self.b * v
    }
}

/// Fraction of a label's row span, from its nearest (lowest) point, that the straight fit
/// uses: the near part, where a curve has bent least.
const NEAR_FRACTION: f64 = 0.6;

/// The least-squares straight line through the near part of `points`; `None` with fewer than
/// 3 points there or no row span.
#[must_use]
pub fn fit_near_line(points: &[(f64, f64)]) -> Option<ImageLine> {
    let (vmin, vmax) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(_, v)| {
            (lo.min(v), hi.max(v))
        });
    if vmax - vmin <= 1.0 || vmax.is_nan() || vmin.is_nan() {
        return None;
    }
    let cut = vmax - NEAR_FRACTION * (vmax - vmin);
    let near: Vec<_> = points.iter().filter(|p| p.1 >= cut).collect();
    if near.len() < 3 {
        return None;
    }
    let n = near.len() as f64;
    let mv = near.iter().map(|p| p.1).sum::<f64>() / n;
    let mu = near.iter().map(|p| p.0).sum::<f64>() / n;
    let svv: f64 = near.iter().map(|p| (p.1 - mv).powi(2)).sum();
    let suv: f64 = near.iter().map(|p| (p.1 - mv) * (p.0 - mu)).sum();
    if svv <= 1e-9 {
        return None;
    }
    let b = suv / svv;
    Some(ImageLine { a: mu - b * mv, b })
}

/// The least-squares intersection of `lines` (perpendicular distances, pixels), and the
/// largest distance of a line from it. A line farther than `max_px` from the point is dropped
/// and the point refitted, worst first, while 2 lines remain.
fn intersect(lines: &[ImageLine], max_px: f64) -> Option<((f64, f64), f64)> {
    let mut kept: Vec<ImageLine> = lines.to_vec();
    loop {
        if kept.len() < 2 {
            return None;
        }
        // Each line as n . p = c with |n| = 1: u - b v = a.
        let mut ata = nalgebra::Matrix2::<f64>::zeros();
        let mut atb = nalgebra::Vector2::<f64>::zeros();
        for l in &kept {
            let s = (1.0 + l.b * l.b).sqrt();
            let nrm = nalgebra::Vector2::new(1.0 / s, -l.b / s);
            ata += nrm * nrm.transpose();
            atb += nrm * (l.a / s);
        }
        let p = ata.try_inverse()? * atb;
        let dist = |l: &ImageLine| (p.x - l.u_at(p.y)).abs() / (1.0 + l.b * l.b).sqrt();
        let (worst, d) = kept
            .iter()
            .enumerate()
            .map(|(k, l)| (k, dist(l)))
            .fold((0, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        if d > max_px && kept.len() > 2 {
            kept.remove(worst);
            continue;
        }
        return Some(((p.x, p.y), d));
    }
}

/// The ego lane's two lines of a frame: the nearest fitted lines left and right of the image
/// centre column at the bottom row.
#[must_use]
pub fn ego_pair(
    fits: &[ImageLine],
    width_px: u32,
    height_px: u32,
) -> Option<(ImageLine, ImageLine)> {
    let (cu, vb) = (f64::from(width_px) / 2.0, f64::from(height_px - 1));
    let left = fits
        .iter()
        .filter(|l| l.u_at(vb) < cu)
        .max_by(|x, y| x.u_at(vb).total_cmp(&y.u_at(vb)))?;
    let right = fits
        .iter()
        .filter(|l| l.u_at(vb) >= cu)
        .min_by(|x, y| x.u_at(vb).total_cmp(&y.u_at(vb)))?;
    Some((*left, *right))
}

/// The median of `v` (sorted in place); `None` when empty.
fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The ego lane's width a fit assumes unless told, metres: 3.75, the lane `culane-pipeline.ron`'s
/// lines start on (-1.875 and 1.875 m), whose metre settings (window widths, lane-width tests,
/// the prior beside the other line) were chosen through a camera reading such a lane. A camera
/// fitted for a 3.6 m lane reads the same lane 4% narrower: through it the CULane sequence
/// scored 67/76 and 72/80 lines against 70/76 and 75/80 fitted for 3.75 m (docs/lane-vision.md,
/// twenty-first session). Give the road's own width where it is known.
pub const DEFAULT_LANE_WIDTH_M: f64 = 3.75;

/// What the fit needs besides the labels.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationSettings {
    /// The ego lane's width, metres (constant along the road).
    pub lane_width_m: f64,
    /// The nearest and farthest distance ahead, metres, over which the width is matched.
    pub width_range_m: (f64, f64),
    /// A line farther than this from its frame's vanishing point is dropped, pixels.
    pub max_line_distance_px: f64,
}

impl Default for CalibrationSettings {
    fn default() -> Self {
        Self {
            lane_width_m: DEFAULT_LANE_WIDTH_M,
            width_range_m: (10.0, 30.0),
            max_line_distance_px: 10.0,
        }
    }
}

/// A fitted camera and what the fit saw.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The fitted description (the starting camera's form and mask).
    pub config: CameraConfig,
    /// The common vanishing point, `(u, v)` pixels.
    pub vanishing_point_px: (f64, f64),
    /// Median distance of the frames' vanishing points from the common one, pixels.
    pub vanishing_spread_px: f64,
    /// Frames that gave a vanishing point.
    pub frames_used: usize,
    /// Pitch below the horizon and yaw (> 0 right), degrees, of the fitted camera.
    pub pitch_deg: f64,
    /// Yaw (> 0 looks right), degrees.
    pub yaw_deg: f64,
    /// Camera height, metres.
    pub height_m: f64,
}

/// Lane-width and parallelism residuals of a camera on labelled frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Residuals {
    /// `(distance ahead m, median ego-lane width m, frames measured)`.
    pub width_at_m: Vec<(f64, f64, usize)>,
    /// Median angle between the ego lane's two lines in the bird's-eye view, degrees.
    pub parallel_deg: f64,
    /// Frames with both ego lines.
    pub frames: usize,
}

impl Residuals {
    /// Largest minus smallest median width over the distances, metres.
    #[must_use]
    pub fn width_spread_m(&self) -> f64 {
        let w = self.width_at_m.iter().map(|r| r.1);
        w.clone().fold(f64::NEG_INFINITY, f64::max) - w.fold(f64::INFINITY, f64::min)
    }
}

/// Distances at which residuals report the lane width, metres.
pub const RESIDUAL_DISTANCES_M: [f64; 5] = [10.0, 15.0, 20.0, 25.0, 30.0];

/// The ego lines of a frame as labelled polylines (not their straight fits).
fn ego_labels(frame: &LabelledFrame, w: u32, h: u32) -> Option<(&[Point], &[Point])> {
    let fits: Vec<(usize, ImageLine)> = frame
        .lines
        .iter()
        .enumerate()
        .filter_map(|(k, l)| fit_near_line(l).map(|f| (k, f)))
        .collect();
    let only: Vec<ImageLine> = fits.iter().map(|f| f.1).collect();
    let (l, r) = ego_pair(&only, w, h)?;
    let find = |x: ImageLine| {
        fits.iter()
            .find(|f| f.1 == x)
            .map(|f| frame.lines[f.0].as_slice())
    };
    Some((find(l)?, find(r)?))
}

/// `x` of a ground polyline at distance `y` (linear between its points); `None` outside it.
fn x_at(ground: &[(f64, f64)], y: f64) -> Option<f64> {
    ground.windows(2).find_map(|s| {
        let ((x0, y0), (x1, y1)) = (s[0], s[1]);
        ((y0 - y) * (y1 - y) <= 0.0 && (y1 - y0).abs() > 1e-9)
            .then(|| x0 + (x1 - x0) * (y - y0) / (y1 - y0))
    })
}

/// Straight ground line `x = a + b y` through `ground` points with `y` in `range`; slope b.
fn ground_slope(ground: &[(f64, f64)], range: (f64, f64)) -> Option<f64> {
    let pts: Vec<_> = ground
        .iter()
        .filter(|p| p.1 >= range.0 && p.1 <= range.1)
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    (syy > 1e-9).then(|| pts.iter().map(|p| (p.1 - my) * (p.0 - mx)).sum::<f64>() / syy)
}

/// The ego lane's width at [`RESIDUAL_DISTANCES_M`] and the angle between its lines, as
/// `camera` maps the labelled frames to the ground (`range_m`: where the angle is fitted).
#[must_use]
pub fn residuals(camera: &Camera, frames: &[LabelledFrame], range_m: (f64, f64)) -> Residuals {
    let (w, h) = camera.size();
    let mut widths: Vec<Vec<f64>> = vec![Vec::new(); RESIDUAL_DISTANCES_M.len()];
    let mut angles = Vec::new();
    let mut count = 0;
    for f in frames {
        let Some((l, r)) = ego_labels(f, w, h) else {
            continue;
        };
        let to_ground = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
            pts.iter()
                .filter_map(|&(u, v)| camera.pixel_to_ground(u, v))
                .collect()
        };
        let (gl, gr) = (to_ground(l), to_ground(r));
        count += 1;
        for (k, &y) in RESIDUAL_DISTANCES_M.iter().enumerate() {
            if let (Some(xl), Some(xr)) = (x_at(&gl, y), x_at(&gr, y)) {
                widths[k].push(xr - xl);
            }
        }
        if let (Some(bl), Some(br)) = (ground_slope(&gl, range_m), ground_slope(&gr, range_m)) {
            angles.push((br.atan() - bl.atan()).to_degrees().abs());
        }
    }
    Residuals {
        width_at_m: RESIDUAL_DISTANCES_M
            .iter()
            .zip(&mut widths)
            .filter_map(|(&y, ws)| {
                let n = ws.len();
                median(ws).map(|m| (y, m, n))
            })
            .collect(),
        parallel_deg: median(&mut angles).unwrap_or(f64::NAN),
        frames: count,
    }
}

/// The pinhole camera of focal `f` px, pitch `theta`, yaw `psi` (radians), height `h` m and
/// principal point `(cu, cv)`: where ground point `(x, y)` appears; `None` behind it.
fn pinhole(
    f: f64,
    theta: f64,
    psi: f64,
    h: f64,
    c: (f64, f64),
    x: f64,
    y: f64,
) -> Option<(f64, f64)> {
    // Yaw turns the camera right: world forward appears left of centre.
    let xp = x * psi.cos() - y * psi.sin();
    let yp = x * psi.sin() + y * psi.cos();
    let zc = yp * theta.cos() + h * theta.sin();
    let yc = h * theta.cos() - yp * theta.sin();
    (zc > 1e-9).then(|| (c.0 + f * xp / zc, c.1 + f * yc / zc))
}

/// Fits a camera of `start`'s form, image size and mask to the labelled `frames`.
///
/// # Errors
/// Fewer than 1 frame with a vanishing point or an ego lane, or a fitted camera that does not
/// validate ([`CameraError::Invalid`]).
pub fn calibrate(
    start: &Camera,
    frames: &[LabelledFrame],
    settings: &CalibrationSettings,
) -> Result<Calibration, CameraError> {
    let (w, h) = start.size();
    let mut us = Vec::new();
    let mut vs = Vec::new();
    for f in frames {
        let fits: Vec<ImageLine> = f.lines.iter().filter_map(|l| fit_near_line(l)).collect();
        if let Some(((u, v), _)) = intersect(&fits, settings.max_line_distance_px) {
            us.push(u);
            vs.push(v);
        }
    }
    let frames_used = us.len();
    let (Some(u0), Some(v0)) = (median(&mut us.clone()), median(&mut vs.clone())) else {
        return Err(CameraError::Invalid(
            "no frame has two labelled lines that meet".to_string(),
        ));
    };
    let mut spread: Vec<f64> = us
        .iter()
        .zip(&vs)
        .map(|(u, v)| (u - u0).hypot(v - v0))
        .collect();
    let vanishing_spread_px = median(&mut spread).unwrap_or(0.0);
    let (cu, cv) = (f64::from(w - 1) / 2.0, f64::from(h - 1) / 2.0);

    // A camera of this form from (focal or FOV kept, pitch and yaw from the point, height).
    let build =
        |f_px: f64, height: f64, dpitch: f64| -> Result<(CameraConfig, f64, f64), CameraError> {
            match start {
                Camera::Homography { config, .. } => {
                    let theta = ((cv - v0) / f_px).atan();
                    let psi = ((cu - u0) * theta.cos() / f_px).atan();
                    let image_points = config
                        .ground_points
                        .iter()
                        .map(|&(x, y)| pinhole(f_px, theta, psi, height, (cu, cv), x, y))
                        .collect::<Option<Vec<_>>>()
                        .ok_or_else(|| {
                            CameraError::Invalid(
                                "a ground point of the starting camera is behind the fitted one"
                                    .to_string(),
                            )
                        })?;
                    Ok((
                        CameraConfig::Homography(HomographyCamera {
                            image_points,
                            // The fitted homography's own vanishing point is the camera's.
                            vanishing_point_px: None,
                            ..config.clone()
                        }),
                        theta.to_degrees(),
                        psi.to_degrees(),
                    ))
                }
                Camera::Mounted { config, .. } => {
                    let (au, av) = (config.half_fov_u_deg, config.half_fov_v_deg);
                    // Eqs 3-1/3-2 at the vanishing point: depression 0, azimuth 0.
                    let pitch = av - 2.0 * av * v0 / f64::from(h - 1) + dpitch;
                    let yaw = au - 2.0 * au * u0 / f64::from(w - 1);
                    Ok((
                        CameraConfig::Mounted(MountedCamera {
                            pitch_deg: pitch,
                            yaw_deg: yaw,
                            h_m: height,
                            ..config.clone()
                        }),
                        pitch,
                        yaw,
                    ))
                }
            }
        };
    // The median ego width near the car of a candidate: everything on the ground scales with
    // the height, so one measurement at a unit height fixes it.
    let width_of = |cam: &Camera| -> Option<f64> {
        let r = residuals(cam, frames, settings.width_range_m);
        let mut ws: Vec<f64> = r
            .width_at_m
            .iter()
            .filter(|x| x.0 >= settings.width_range_m.0 && x.0 <= settings.width_range_m.1)
            .map(|x| x.1)
            .collect();
        median(&mut ws)
    };
    let f_px = match start {
        Camera::Homography { config, .. } => {
            // Keep the starting camera's distance at its first image point's row: the focal
            // length lane lines cannot observe. Bisection: the distance grows with f.
            let (u_ref, v_ref) = config.image_points[0];
            let (_, y_ref) = start.pixel_to_ground(u_ref, v_ref).ok_or_else(|| {
                CameraError::Invalid(
                    "the starting camera's first image point sees no ground".into(),
                )
            })?;
            let dist = |f: f64| -> f64 {
                let theta = ((cv - v0) / f).atan();
                // Centre-column ground distance at row v_ref for a unit-height camera.
                let depression = theta + ((v_ref - cv) / f).atan();
                if depression <= 0.0 {
                    f64::INFINITY
                } else {
                    1.0 / depression.tan()
                }
            };
            // Height from the lane width is found below; the reference distance scales with
            // it, so match the ratio distance / lane-width-height jointly by iteration.
            let mut f = f64::from(w);
            for _ in 0..4 {
                let (cfg, _, _) = build(f, 1.0, 0.0)?;
                let cam = Camera::new(cfg)?;
                let unit_w = width_of(&cam).ok_or_else(|| {
                    CameraError::Invalid("no frame has both ego lines near the car".into())
                })?;
                let height = settings.lane_width_m / unit_w;
                // Solve height * dist(f) = y_ref for f.
                let (mut lo, mut hi) = (10.0, 100.0 * f64::from(w));
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    if height * dist(mid) < y_ref {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                f = 0.5 * (lo + hi);
            }
            f
        }
        Camera::Mounted { .. } => 0.0,
    };
    // The height that gives the lane its width, for a pitch offset.
    let fitted = |dpitch: f64| -> Result<(CameraConfig, f64, f64, f64), CameraError> {
        let (cfg, _, _) = build(f_px, 1.0, dpitch)?;
        let unit_w = width_of(&Camera::new(cfg)?).ok_or_else(|| {
            CameraError::Invalid("no frame has both ego lines near the car".into())
        })?;
        let height_m = settings.lane_width_m / unit_w;
        let (config, pitch, yaw) = build(f_px, height_m, dpitch)?;
        Ok((config, pitch, yaw, height_m))
    };
    let mut dpitch = 0.0;
    if matches!(start, Camera::Mounted { .. }) {
        // The angle-linear model images a ground line as a curve, so straight fits place the
        // vanishing point a little off: refine the pitch within 1 deg of it to the most
        // constant lane width (a grid of 0.02 deg, then the best of it).
        let spread = |d: f64| -> f64 {
            fitted(d)
                .ok()
                .and_then(|c| Camera::new(c.0).ok())
                .map_or(f64::INFINITY, |cam| {
                    residuals(&cam, frames, settings.width_range_m).width_spread_m()
                })
        };
        let mut best = (f64::INFINITY, 0.0);
        for k in -50..=50 {
            let d = 0.02 * f64::from(k);
            let s = spread(d);
            if s < best.0 {
                best = (s, d);
            }
        }
        dpitch = best.1;
    }
    let (config, pitch_deg, yaw_deg, height_m) = fitted(dpitch)?;
    Camera::new(config.clone())?;
    Ok(Calibration {
        config,
        vanishing_point_px: (u0, v0),
        vanishing_spread_px,
        frames_used,
        pitch_deg,
        yaw_deg,
        height_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: u32 = 1640;
    const H: u32 = 590;

    /// A pinhole camera as a homography (the form the CULane camera has).
    fn true_camera(f: f64, pitch_deg: f64, yaw_deg: f64, h: f64) -> Camera {
        let c = (f64::from(W - 1) / 2.0, f64::from(H - 1) / 2.0);
        let ground = vec![(-1.875, 8.0), (1.875, 8.0), (1.875, 21.1), (-1.875, 21.1)];
        let image = ground
            .iter()
            .map(|&(x, y)| {
                pinhole(f, pitch_deg.to_radians(), yaw_deg.to_radians(), h, c, x, y).unwrap()
            })
            .collect();
        Camera::new(CameraConfig::Homography(HomographyCamera {
            width_px: W,
            height_px: H,
            image_points: image,
            ground_points: ground,
            mask: vec![vec![(0.0, 589.0), (10.0, 589.0), (5.0, 580.0)]],
            vanishing_point_px: None,
        }))
        .unwrap()
    }

    /// Frames of a straight road through `cam`: lines at `offsets` (m), the car `shift` m off
    /// centre; labels every 10 rows from the bottom to where the line is 60 m away.
    fn frames(cam: &Camera, lane_m: f64, n: usize) -> Vec<LabelledFrame> {
        (0..n)
            .map(|k| {
                let shift = 0.4 * ((k as f64) * 0.7).sin();
                let lines = [-1.5, -0.5, 0.5, 1.5]
                    .iter()
                    .map(|&m| {
                        let x = m * lane_m - shift;
                        (0..200)
                            .filter_map(|i| cam.ground_to_pixel(x, 5.0 + 0.3 * f64::from(i)))
                            .filter(|&(u, v)| {
                                (0.0..f64::from(W)).contains(&u) && (0.0..f64::from(H)).contains(&v)
                            })
                            .collect::<Vec<_>>()
                    })
                    .filter(|l| l.len() > 3)
                    .collect();
                LabelledFrame {
                    name: format!("{k:05}"),
                    lines,
                }
            })
            .collect()
    }

    /// `truth` with its far image points moved by `(du, dv)` px: a one-frame calibration
    /// that got the near row right (so the distance scale, which lane lines cannot observe)
    /// but the horizon wrong.
    fn perturbed(truth: &Camera, du: f64, dv: f64) -> Camera {
        let Camera::Homography { config, .. } = truth else {
            unreachable!()
        };
        let mut c = config.clone();
        c.image_points[2].0 += du;
        c.image_points[3].0 += du;
        c.image_points[2].1 += dv;
        c.image_points[3].1 += dv;
        Camera::new(CameraConfig::Homography(c)).unwrap()
    }

    #[test]
    fn recovers_a_pitched_and_yawed_camera_from_a_wrong_start() {
        let truth = true_camera(1100.0, 4.0, 1.5, 1.6);
        // A lane of the width the fit assumes by default.
        let data = frames(&truth, DEFAULT_LANE_WIDTH_M, 20);
        // The start: the near row right, the far row 6 px low and 8 px right, so its horizon
        // is off and its lanes change width with distance.
        let start = perturbed(&truth, 8.0, 6.0);
        let before = residuals(&start, &data, (10.0, 30.0));
        assert!(before.width_spread_m() > 0.3, "{before:?}");
        let fit = calibrate(&start, &data, &CalibrationSettings::default()).unwrap();
        assert!((fit.pitch_deg - 4.0).abs() < 0.2, "{fit:?}");
        assert!((fit.yaw_deg - 1.5).abs() < 0.2, "{fit:?}");
        let cam = Camera::new(fit.config.clone()).unwrap();
        let after = residuals(&cam, &data, (10.0, 30.0));
        assert!(after.width_spread_m() < 0.05, "{after:?}");
        assert!(after.parallel_deg < 0.2, "{after:?}");
        for r in &after.width_at_m {
            assert!((r.1 - DEFAULT_LANE_WIDTH_M).abs() < 0.05, "{after:?}");
        }
        // The mask of the start is kept.
        let CameraConfig::Homography(h) = &fit.config else {
            panic!("form changed")
        };
        assert_eq!(h.mask.len(), 1);
    }

    #[test]
    fn a_few_bad_lines_and_a_bad_frame_do_not_move_the_fit() {
        let truth = true_camera(1100.0, 4.0, 0.0, 1.6);
        let mut data = frames(&truth, DEFAULT_LANE_WIDTH_M, 20);
        // A stray line (a crack, a kerb across the road) in three frames.
        for f in data.iter_mut().take(3) {
            f.lines.push(
                (0..20)
                    .map(|i| (100.0 + 40.0 * f64::from(i), 400.0 + 5.0 * f64::from(i)))
                    .collect(),
            );
        }
        // A frame whose labels are nonsense.
        data.push(LabelledFrame {
            name: "bad".into(),
            lines: vec![
                (0..10)
                    .map(|i| (800.0 + f64::from(i), 300.0 + 20.0 * f64::from(i)))
                    .collect(),
                (0..10)
                    .map(|i| (100.0 + 60.0 * f64::from(i), 589.0 - 5.0 * f64::from(i)))
                    .collect(),
            ],
        });
        let start = perturbed(&truth, -5.0, -4.0);
        let fit = calibrate(&start, &data, &CalibrationSettings::default()).unwrap();
        assert!((fit.pitch_deg - 4.0).abs() < 0.2, "{fit:?}");
        assert!(fit.yaw_deg.abs() < 0.2, "{fit:?}");
    }

    #[test]
    fn recovers_a_mounted_camera() {
        let truth = Camera::new(CameraConfig::Mounted(MountedCamera {
            d_m: 0.0,
            l_m: 0.0,
            h_m: 1.4,
            yaw_deg: 1.0,
            pitch_deg: 8.0,
            half_fov_u_deg: 30.0,
            half_fov_v_deg: 12.0,
            width_px: W,
            height_px: H,
            mask: vec![],
        }))
        .unwrap();
        let data = frames(&truth, 3.5, 10);
        let Camera::Mounted { config, .. } = &truth else {
            unreachable!()
        };
        let start = Camera::new(CameraConfig::Mounted(MountedCamera {
            h_m: 1.0,
            yaw_deg: 0.0,
            pitch_deg: 10.0,
            ..config.clone()
        }))
        .unwrap();
        let settings = CalibrationSettings {
            lane_width_m: 3.5,
            ..CalibrationSettings::default()
        };
        let fit = calibrate(&start, &data, &settings).unwrap();
        // The angle-linear model's lines are not straight in the image: the near-part fit
        // leaves a small bias.
        assert!((fit.pitch_deg - 8.0).abs() < 0.3, "{fit:?}");
        assert!((fit.yaw_deg - 1.0).abs() < 0.3, "{fit:?}");
        assert!((fit.height_m - 1.4).abs() < 0.1, "{fit:?}");
    }

    #[test]
    fn culane_label_errors_are_located() {
        let e = parse_culane_lines("1 2 3 4\n5 6 x 8\n", "a.lines.txt", "a").unwrap_err();
        assert_eq!((e.line, e.column), (2, 5), "{e}");
        assert!(e.to_string().starts_with("a.lines.txt:2:5:"), "{e}");
        let e = parse_culane_lines("1 2 3\n", "b", "b").unwrap_err();
        assert_eq!((e.line, e.column), (1, 5), "{e}");
        let f = parse_culane_lines("1 2 3 4\n\n5 6 7 8 9 10\n", "c", "c").unwrap();
        assert_eq!(f.lines.len(), 2);
        assert_eq!(f.lines[1][2], (9.0, 10.0));
    }
}
