//! The camera model and inverse perspective mapping (paper eqs 3-1..3-4).
//!
//! World frame W (IPM only): x lateral to the right, y forward, z up; the camera at (d, l, h),
//! yaw gamma from the y axis (> 0 towards +x), pitch theta below the horizon. Image: u to the
//! right, v downwards, `R_u x R_v` pixels, half fields of view alpha_u, alpha_v.
//!
//! The paper's model is linear in angle: pixel column u looks at the azimuth
//! `2 alpha_u u / (R_u - 1) - alpha_u + gamma`, row v at the depression
//! `2 alpha_v v / (R_v - 1) - alpha_v + theta` (eqs 3-1/3-2); eqs 3-3/3-4 invert it. A camera whose
//! mounting is not measured is described instead by a ground homography from four image/ground
//! point pairs.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::span::{Problem, Seg};

/// Errors of camera descriptions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CameraError {
    /// The RON text does not describe a camera.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// File name.
        file: String,
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// ron's message.
        message: String,
    },
    /// A value that makes no camera (or pipeline), in a description not read from a file.
    #[error("{0}")]
    Invalid(String),
    /// A value that makes no camera or pipeline, where its file has it.
    #[error(transparent)]
    Value(crate::span::Located),
}

impl CameraError {
    /// `problem` located in `text`, the RON it was read from (`file` names it).
    #[must_use]
    pub fn located(text: &str, file: &str, problem: &Problem) -> Self {
        Self::Value(problem.locate(text, file))
    }

    /// RON's error about `text`, with its position and the field it lies in.
    pub(crate) fn syntax(text: &str, file: &str, e: &ron::error::SpannedError) -> Self {
        let (line, column) = (e.span.start.line, e.span.start.col);
        let mut message = crate::span::name_position(text, line, column, &e.code);
        // RON reads an option's pair without its own parentheses here (the files' newtype
        // extension unwraps `Some` too): the natural spelling fails at its inner `(`.
        let written = text.lines().nth(line.saturating_sub(1)).unwrap_or("");
        if written.contains("vanishing_point_px") && written.contains("Some((") {
            message.push_str(" (write the point as `Some(u, v)`, one pair of parentheses)");
        }
        Self::Syntax {
            file: file.to_string(),
            line,
            column,
            message,
        }
    }
}

/// Largest image side a camera may have, pixels: the remap tables and the simulator's
/// renderer are per pixel, and a mistyped size would allocate gigabytes.
pub const MAX_IMAGE_SIDE_PX: u32 = 4096;

/// `name` finite, or the problem naming it.
pub(crate) fn finite(name: &'static str, v: f64) -> Result<(), Problem> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Problem::new(
            vec![Seg::Field(name)],
            format!("must be finite, got {v}"),
        ))
    }
}

/// `name` within `lo..=hi` (finite), or the problem naming it.
pub(crate) fn within(name: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), Problem> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(Problem::new(
            vec![Seg::Field(name)],
            format!("must lie in [{lo}, {hi}], got {v}"),
        ))
    }
}

fn image_size(width_px: u32, height_px: u32) -> Result<(), Problem> {
    for (name, v) in [("width_px", width_px), ("height_px", height_px)] {
        if v < 2 {
            return Err(Problem::new(
                vec![Seg::Field(name)],
                format!("image must be at least 2x2 pixels, got {width_px}x{height_px}"),
            ));
        }
        if v > MAX_IMAGE_SIDE_PX {
            return Err(Problem::new(
                vec![Seg::Field(name)],
                format!(
                    "image must be at most {MAX_IMAGE_SIDE_PX}x{MAX_IMAGE_SIDE_PX} pixels, got {width_px}x{height_px}"
                ),
            ));
        }
    }
    Ok(())
}

impl MountedCamera {
    /// Checks the numbers: finite, a height of (0, 50] m, positions within 100 m, yaw and
    /// pitch within 90 deg, half fields of view in (0, 90) deg that see some ground, and an
    /// image of 2..=4096 pixels a side, and a mask whose polygons have 3 or more points near the
    /// image.
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        let c = self;
        for (name, v) in [
            ("d_m", c.d_m),
            ("l_m", c.l_m),
            ("h_m", c.h_m),
            ("yaw_deg", c.yaw_deg),
            ("pitch_deg", c.pitch_deg),
            ("half_fov_u_deg", c.half_fov_u_deg),
            ("half_fov_v_deg", c.half_fov_v_deg),
        ] {
            finite(name, v)?;
        }
        within("d_m", c.d_m, -100.0, 100.0)?;
        within("l_m", c.l_m, -100.0, 100.0)?;
        if c.h_m <= 0.0 {
            return Err(Problem::new(
                vec![Seg::Field("h_m")],
                format!("camera height must be > 0 m, got {}", c.h_m),
            ));
        }
        within("h_m", c.h_m, 0.0, 50.0)?;
        within("yaw_deg", c.yaw_deg, -90.0, 90.0)?;
        within("pitch_deg", c.pitch_deg, -90.0, 90.0)?;
        for (name, v) in [
            ("half_fov_u_deg", c.half_fov_u_deg),
            ("half_fov_v_deg", c.half_fov_v_deg),
        ] {
            if !(0.0 < v && v < 90.0) {
                return Err(Problem::new(
                    vec![Seg::Field(name)],
                    format!(
                        "half fields of view must lie in (0, 90) deg, got {} and {}",
                        c.half_fov_u_deg, c.half_fov_v_deg
                    ),
                ));
            }
        }
        image_size(c.width_px, c.height_px)?;
        check_mask(&c.mask, c.width_px, c.height_px)?;
        if c.pitch_deg + c.half_fov_v_deg <= 0.0 {
            return Err(Problem::new(
                vec![Seg::Field("pitch_deg")],
                format!(
                    "pitch {} deg and half vertical FOV {} deg see no ground",
                    c.pitch_deg, c.half_fov_v_deg
                ),
            ));
        }
        Ok(())
    }
}

impl HomographyCamera {
    /// The camera turned by the small angle that moves its image by `(du, dv)` pixels: its
    /// four image points moved so, and its `vanishing_point_px` where the file gives one (the
    /// homography's own moves with the points). For a degree or two, turning a camera moves
    /// the picture by nearly the same pixels everywhere ([`crate::online`]).
    #[must_use]
    pub fn turned_by(&self, du: f64, dv: f64) -> Self {
        Self {
            image_points: self
                .image_points
                .iter()
                .map(|&(u, v)| (u + du, v + dv))
                .collect(),
            vanishing_point_px: self.vanishing_point_px.map(|(u, v)| (u + du, v + dv)),
            ..self.clone()
        }
    }

    /// Checks the numbers: an image of 2..=4096 pixels a side, exactly four finite points of
    /// each kind, a mask whose polygons have 3 or more points near the image, and a finite
    /// vanishing point within 1e6 px where one is given.
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        image_size(self.width_px, self.height_px)?;
        check_mask(&self.mask, self.width_px, self.height_px)?;
        for (name, points) in [
            ("image_points", &self.image_points),
            ("ground_points", &self.ground_points),
        ] {
            if points.len() != 4 {
                return Err(Problem::new(
                    vec![Seg::Field(name)],
                    format!("needs exactly 4 points, got {}", points.len()),
                ));
            }
            for (k, &(x, y)) in points.iter().enumerate() {
                // Points far outside any image or park make a homography of no precision.
                if !(x.abs() <= 1e6 && y.abs() <= 1e6) {
                    return Err(Problem::new(
                        vec![Seg::Field(name), Seg::Index(k)],
                        format!("must be finite and within 1e6, got ({x}, {y})"),
                    ));
                }
            }
        }
        if let Some((u, v)) = self.vanishing_point_px {
            if !(u.abs() <= 1e6 && v.abs() <= 1e6) {
                return Err(Problem::new(
                    vec![Seg::Field("vanishing_point_px")],
                    format!("must be finite and within 1e6, got ({u}, {v})"),
                ));
            }
        }
        Ok(())
    }
}

/// Image regions of a camera that show no road (the car's hood, the dark border outside the
/// lens): polygons of `(u, v)` image points, pixels; a pixel inside any of them (even-odd rule)
/// is no evidence of a line, and its edge is no edge of the view ([`crate::ipm::BirdsEye`]).
pub type ImageMask = Vec<Vec<(f64, f64)>>;

/// Checks a mask of a `width` x `height` image: each polygon has at least 3 points, each
/// finite and within one image size of the image (a polygon may reach past the border to
/// cover it). Paths are relative to the camera (`mask[0][2]`).
fn check_mask(mask: &ImageMask, width: u32, height: u32) -> Result<(), Problem> {
    let (w, h) = (f64::from(width), f64::from(height));
    for (k, polygon) in mask.iter().enumerate() {
        if polygon.len() < 3 {
            return Err(Problem::new(
                vec![Seg::Field("mask"), Seg::Index(k)],
                format!("a polygon needs at least 3 points, got {}", polygon.len()),
            ));
        }
        for (j, &(u, v)) in polygon.iter().enumerate() {
            if !((-w..=2.0 * w).contains(&u) && (-h..=2.0 * h).contains(&v)) {
                return Err(Problem::new(
                    vec![Seg::Field("mask"), Seg::Index(k), Seg::Index(j)],
                    format!(
                        "must be finite and within one image size of the {width}x{height} image, got ({u}, {v})"
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Whether `(u, v)` lies inside any polygon of `mask` (even-odd rule).
fn in_mask(mask: &ImageMask, u: f64, v: f64) -> bool {
    mask.iter().any(|poly| {
        let mut inside = false;
        let n = poly.len();
        for k in 0..n {
            let ((u0, v0), (u1, v1)) = (poly[k], poly[(k + 1) % n]);
            if (v0 > v) != (v1 > v) && u < u0 + (u1 - u0) * (v - v0) / (v1 - v0) {
                inside = !inside;
            }
        }
        inside
    })
}

/// A camera mounted as the paper describes it (degrees and metres, as written in RON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountedCamera {
    /// Lateral position d, metres (W frame x).
    pub d_m: f64,
    /// Longitudinal position l, metres (W frame y).
    pub l_m: f64,
    /// Height h above the ground, metres.
    pub h_m: f64,
    /// Yaw gamma, degrees (> 0 looks right).
    pub yaw_deg: f64,
    /// Pitch theta below the horizon, degrees.
    pub pitch_deg: f64,
    /// Half horizontal field of view alpha_u, degrees.
    pub half_fov_u_deg: f64,
    /// Half vertical field of view alpha_v, degrees.
    pub half_fov_v_deg: f64,
    /// Image width R_u, pixels.
    pub width_px: u32,
    /// Image height R_v, pixels.
    pub height_px: u32,
    /// Regions that show no road ([`ImageMask`]); none by default.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mask: ImageMask,
}

/// A camera known only by where four image points lie on the ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HomographyCamera {
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Four `(u, v)` image points, pixels.
    pub image_points: Vec<(f64, f64)>,
    /// The same four points on the ground, `(x, y)` metres in the W frame.
    pub ground_points: Vec<(f64, f64)>,
    /// Regions that show no road ([`ImageMask`]); none by default.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub mask: ImageMask,
    /// Where the lines along a straight road met in the camera's image, `(u, v)` pixels, when
    /// the four points were taken (what `vpt calibrate` measures from labelled lines): the
    /// online calibration ([`crate::online`]) moves the points with the camera's vanishing
    /// point from there. Left out: the homography's own vanishing point
    /// ([`Camera::vanishing_point_px`]), right for a homography fitted to the camera's
    /// geometry; a hand-made one (four points read off one frame) may put its own elsewhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vanishing_point_px: Option<(f64, f64)>,
}

/// A camera description, as `cameras/*.ron` write it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum CameraConfig {
    /// Measured mounting (the paper's model).
    Mounted(MountedCamera),
    /// A ground homography.
    Homography(HomographyCamera),
}

/// A validated camera, ready for the two mappings.
#[derive(Debug, Clone, PartialEq)]
pub enum Camera {
    /// The paper's angle-linear model, angles in radians.
    Mounted {
        /// The description.
        config: MountedCamera,
        /// (gamma, theta, alpha_u, alpha_v) in radians.
        angles: (f64, f64, f64, f64),
    },
    /// Image to ground and ground to image homographies.
    Homography {
        /// The description.
        config: HomographyCamera,
        /// Maps (u, v, 1) to (x, y, 1) up to scale.
        to_ground: Matrix3<f64>,
        /// Maps (x, y, 1) to (u, v, 1) up to scale.
        to_image: Matrix3<f64>,
    },
}

fn homography(from: &[(f64, f64)], to: &[(f64, f64)]) -> Option<Matrix3<f64>> {
    // The direct linear transform with h33 = 1: eight equations in eight unknowns.
    if from.len() != 4 || to.len() != 4 {
        return None;
    }
    let mut a = SMatrix::<f64, 8, 8>::zeros();
    let mut b = SVector::<f64, 8>::zeros();
    for (k, (&(x, y), &(u, v))) in from.iter().zip(to).enumerate() {
        let r = 2 * k;
        a.row_mut(r)
            .copy_from_slice(&[x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y]);
        a.row_mut(r + 1)
            .copy_from_slice(&[0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y]);
        b[r] = u;
        b[r + 1] = v;
    }
    let h = a.lu().solve(&b)?;
    let m = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0);
    m.iter().all(|v| v.is_finite()).then_some(m)
}

impl Camera {
    /// Reads a camera description from RON and checks it; `file` names it in messages.
    ///
    /// # Errors
    /// ron's message with its position, or the value that makes no camera with its file,
    /// line, column and field ([`CameraError::Value`]).
    pub fn from_ron(text: &str, file: &str) -> Result<Self, CameraError> {
        let options = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
        let config: CameraConfig = options
            .from_str(text)
            .map_err(|e| CameraError::syntax(text, file, &e))?;
        Self::build(config).map_err(|p| CameraError::located(text, file, &p))
    }

    /// Validates a description.
    ///
    /// # Errors
    /// Non-finite or impossible values, named.
    pub fn new(config: CameraConfig) -> Result<Self, CameraError> {
        Self::build(config).map_err(|p| CameraError::Invalid(p.to_string()))
    }

    fn build(config: CameraConfig) -> Result<Self, Problem> {
        match config {
            CameraConfig::Mounted(c) => {
                c.check()?;
                let angles = (
                    c.yaw_deg.to_radians(),
                    c.pitch_deg.to_radians(),
                    c.half_fov_u_deg.to_radians(),
                    c.half_fov_v_deg.to_radians(),
                );
                Ok(Self::Mounted { config: c, angles })
            }
            CameraConfig::Homography(c) => {
                c.check()?;
                let points = || vec![Seg::Field("image_points")];
                let to_ground = homography(&c.image_points, &c.ground_points).ok_or_else(|| {
                    Problem::new(
                        points(),
                        "the four point pairs do not define a homography (three of them in a line?)",
                    )
                })?;
                let to_image = to_ground
                    .try_inverse()
                    .ok_or_else(|| Problem::new(points(), "the homography is singular"))?;
                let (gx, gy) = c.ground_points[0];
                let camera = Self::Homography {
                    config: c,
                    to_ground,
                    to_image,
                };
                // A camera on a vehicle sees the ground to its right on the image's right and
                // farther ground higher up; two image points swapped make a mirror image,
                // which maps every line to the wrong side (and the lane's width to nonsense).
                let step = 0.01 * (1.0 + gx.abs().max(gy.abs()));
                let pixel = |x, y| camera.ground_to_pixel(x, y);
                let upright = match (pixel(gx, gy), pixel(gx + step, gy), pixel(gx, gy + step)) {
                    (Some(here), Some(right), Some(farther)) => {
                        right.0 > here.0 && farther.1 < here.1
                    }
                    _ => false,
                };
                if !upright {
                    return Err(Problem::new(
                        points(),
                        "the points make a mirrored or upside-down view: ground to the right must appear to the right, and farther ground higher up (two points swapped?)",
                    ));
                }
                Ok(camera)
            }
        }
    }

    /// Whether image point `(u, v)` (pixels) lies in the camera's mask: it shows no road.
    #[must_use]
    pub fn masked(&self, u: f64, v: f64) -> bool {
        match self {
            Self::Mounted { config, .. } => in_mask(&config.mask, u, v),
            Self::Homography { config, .. } => in_mask(&config.mask, u, v),
        }
    }

    /// Where lines along the vehicle's axis (ground `x` constant) meet in the image, `(u, v)`
    /// pixels: a Homography's `vanishing_point_px` when its file gives one, else where its
    /// homography maps the direction straight ahead; a Mounted camera's horizon straight
    /// ahead. `None` where that direction maps to infinity in the image.
    #[must_use]
    pub fn vanishing_point_px(&self) -> Option<(f64, f64)> {
        match self {
            Self::Mounted {
                config: c,
                angles: (gamma, theta, au, av),
            } => Some((
                f64::from(c.width_px - 1) * (au - gamma) / (2.0 * au),
                f64::from(c.height_px - 1) * (av - theta) / (2.0 * av),
            )),
            Self::Homography {
                config, to_image, ..
            } => config.vanishing_point_px.or_else(|| {
                let p = to_image * Vector3::new(0.0, 1.0, 0.0);
                (p.z.abs() > 1e-12).then(|| (p.x / p.z, p.y / p.z))
            }),
        }
    }

    /// Image size `(width, height)` in pixels.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        match self {
            Self::Mounted { config, .. } => (config.width_px, config.height_px),
            Self::Homography { config, .. } => (config.width_px, config.height_px),
        }
    }

    /// Eqs 3-1/3-2: the ground point `(x, y)` in metres seen at pixel `(u, v)`; `None` at or
    /// above the horizon.
    #[must_use]
    pub fn pixel_to_ground(&self, u: f64, v: f64) -> Option<(f64, f64)> {
        match self {
            Self::Mounted {
                config: c,
                angles: (gamma, theta, au, av),
            } => {
                let depression = 2.0 * av / f64::from(c.height_px - 1) * v - av + theta;
                if depression <= 1e-9 || depression >= FRAC_PI_2 {
                    return None;
                }
                let azimuth = 2.0 * au / f64::from(c.width_px - 1) * u - au + gamma;
                let range = c.h_m / depression.tan();
                if range <= 0.0 {
                    return None;
                }
                Some((range * azimuth.sin() + c.d_m, range * azimuth.cos() + c.l_m))
            }
            Self::Homography {
                config, to_ground, ..
            } => {
                // Pixels above the vanishing line map with the other sign of w: sky.
                let (iu, iv) = config.image_points[0];
                let w0 = (to_ground * Vector3::new(iu, iv, 1.0)).z;
                let p = to_ground * Vector3::new(u, v, 1.0);
                (p.z.abs() > 1e-12 && p.z.signum() == w0.signum()).then(|| (p.x / p.z, p.y / p.z))
            }
        }
    }

    /// Eqs 3-3/3-4: the pixel `(u, v)` where ground point `(x, y)` appears (possibly outside the
    /// image); `None` for points the camera cannot see (behind it).
    #[must_use]
    pub fn ground_to_pixel(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        match self {
            Self::Mounted {
                config: c,
                angles: (gamma, theta, au, av),
            } => {
                let (dx, dy) = (x - c.d_m, y - c.l_m);
                let range = dx.hypot(dy);
                if range <= 0.0 || dy <= 0.0 {
                    return None;
                }
                let v =
                    f64::from(c.height_px - 1) * ((c.h_m / range).atan() + av - theta) / (2.0 * av);
                let u = f64::from(c.width_px - 1) * ((dx / dy).atan() + au - gamma) / (2.0 * au);
                Some((u, v))
            }
            Self::Homography {
                config, to_image, ..
            } => {
                // Points beyond the vanishing line map with the other sign of w: not seen.
                let w = |x: f64, y: f64| (to_image * Vector3::new(x, y, 1.0)).z;
                let (gx, gy) = config.ground_points[0];
                let p = to_image * Vector3::new(x, y, 1.0);
                (p.z.abs() > 1e-12 && p.z.signum() == w(gx, gy).signum())
                    .then(|| (p.x / p.z, p.y / p.z))
            }
        }
    }

    /// The image row of the horizon (rows above it see no ground), for mounted cameras.
    #[must_use]
    pub fn horizon_row(&self) -> Option<f64> {
        match self {
            Self::Mounted {
                config: c,
                angles: (_, theta, _, av),
            } => Some((av - theta) * f64::from(c.height_px - 1) / (2.0 * av)),
            Self::Homography { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn park() -> Camera {
        Camera::new(CameraConfig::Mounted(MountedCamera {
            d_m: 0.0,
            l_m: 0.0,
            h_m: 0.8,
            yaw_deg: 0.0,
            pitch_deg: 20.0,
            half_fov_u_deg: 30.0,
            half_fov_v_deg: 22.5,
            width_px: 320,
            height_px: 240,
            mask: Vec::new(),
        }))
        .expect("valid camera")
    }

    #[test]
    fn the_two_mappings_are_inverse() {
        let cam = park();
        let horizon = cam.horizon_row().expect("mounted");
        let mut worst: f64 = 0.0;
        for v in (0..240).step_by(7) {
            for u in (0..320).step_by(9) {
                let (u, v) = (f64::from(u), f64::from(v));
                if v <= horizon + 1.0 {
                    assert!(
                        cam.pixel_to_ground(u, v).is_none() || v > horizon,
                        "row {v} above the horizon {horizon}"
                    );
                    continue;
                }
                let (x, y) = cam.pixel_to_ground(u, v).expect("ground");
                let (u2, v2) = cam.ground_to_pixel(x, y).expect("pixel");
                worst = worst.max((u2 - u).abs()).max((v2 - v).abs());
            }
        }
        assert!(worst < 1e-9, "{worst}");
    }

    #[test]
    fn centre_pixel_looks_along_the_optical_axis() {
        let cam = park();
        // The image centre looks straight ahead at the pitch angle: range h / tan(theta).
        let (x, y) = cam.pixel_to_ground(159.5, 119.5).expect("ground");
        assert!(x.abs() < 1e-12);
        assert!((y - 0.8 / 20f64.to_radians().tan()).abs() < 1e-12, "{y}");
        // Right of the axis is +x, the bottom row is nearest.
        let (xr, _) = cam.pixel_to_ground(300.0, 200.0).expect("ground");
        assert!(xr > 0.0);
        let (_, near) = cam.pixel_to_ground(159.5, 239.0).expect("ground");
        let (_, far) = cam.pixel_to_ground(159.5, 130.0).expect("ground");
        assert!(near < far);
    }

    #[test]
    fn agrees_with_a_pinhole_camera_where_the_models_coincide() {
        // A pinhole camera with the same pose: along the centre column and row the two models
        // give the same ray at the centre and the image edges (where the angles match the fields
        // of view), and differ in between by the angle-linear model's compression.
        let cam = park();
        let (theta, av) = (20f64.to_radians(), 22.5f64.to_radians());
        let f_v = 119.5 / av.tan();
        let mut worst: f64 = 0.0;
        for y in [2.5, 3.0, 4.0, 6.0, 10.0] {
            let (_, v) = cam.ground_to_pixel(0.0, y).expect("pixel");
            let depression = (0.8 / y).atan();
            let v_pinhole = 119.5 + f_v * (depression - theta).tan();
            worst = worst.max((v - v_pinhole).abs());
        }
        // For a 22.5 deg half FOV the two differ by under 3 px along the column.
        assert!(worst < 3.0, "{worst}");
        let edge = theta + av;
        let (_, v_edge) = cam.ground_to_pixel(0.0, 0.8 / edge.tan()).expect("pixel");
        assert!((v_edge - 239.0).abs() < 1e-9);
    }

    #[test]
    fn homography_from_four_points() {
        let cam = park();
        let px = [
            (40.0, 230.0),
            (280.0, 230.0),
            (200.0, 140.0),
            (120.0, 140.0),
        ];
        let ground = px.map(|(u, v)| cam.pixel_to_ground(u, v).expect("ground"));
        let h = Camera::new(CameraConfig::Homography(HomographyCamera {
            width_px: 320,
            height_px: 240,
            image_points: px.to_vec(),
            ground_points: ground.to_vec(),
            mask: Vec::new(),
            vanishing_point_px: None,
        }))
        .expect("homography");
        for (u, v) in px {
            let (x, y) = h.pixel_to_ground(u, v).expect("ground");
            let (u2, v2) = h.ground_to_pixel(x, y).expect("pixel");
            assert!((u2 - u).abs() < 1e-6 && (v2 - v).abs() < 1e-6);
        }
        let e = Camera::new(CameraConfig::Homography(HomographyCamera {
            width_px: 320,
            height_px: 240,
            image_points: vec![(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 3.0)],
            ground_points: ground.to_vec(),
            mask: Vec::new(),
            vanishing_point_px: None,
        }));
        assert!(e.is_err());
        // Two image points swapped: the left and right of the ground, or near and far,
        // mirrored. Refused by name (they were taken, and lines came out on the wrong side).
        for (a, b) in [(0, 1), (0, 3)] {
            let mut swapped = px.to_vec();
            swapped.swap(a, b);
            let e = Camera::new(CameraConfig::Homography(HomographyCamera {
                width_px: 320,
                height_px: 240,
                image_points: swapped,
                ground_points: ground.to_vec(),
                mask: Vec::new(),
                vanishing_point_px: None,
            }))
            .expect_err("mirrored");
            assert!(e.to_string().contains("mirrored"), "{e}");
        }
    }

    #[test]
    fn lines_straight_ahead_meet_at_the_vanishing_point() {
        // Far along the vehicle's axis, any line x = const is seen at the point.
        let mounted = park();
        let homography = {
            let px = [
                (40.0, 230.0),
                (280.0, 230.0),
                (200.0, 140.0),
                (120.0, 140.0),
            ];
            let ground = px.map(|(u, v)| mounted.pixel_to_ground(u, v).expect("ground"));
            Camera::new(CameraConfig::Homography(HomographyCamera {
                width_px: 320,
                height_px: 240,
                image_points: px.to_vec(),
                ground_points: ground.to_vec(),
                mask: Vec::new(),
                vanishing_point_px: None,
            }))
            .expect("homography")
        };
        for cam in [&mounted, &homography] {
            let (u, v) = cam.vanishing_point_px().expect("a point");
            for x in [-2.0, 0.0, 1.5] {
                let (fu, fv) = cam.ground_to_pixel(x, 1e6).expect("seen");
                assert!(
                    (fu - u).abs() < 0.01 && (fv - v).abs() < 0.01,
                    "{x}: {fu}, {fv}"
                );
            }
        }
        // Turned by 6 px right and 4 px down: its points and its own point move so; a point
        // the file gives moves with them.
        let Camera::Homography { config, .. } = &homography else {
            unreachable!()
        };
        let (u, v) = homography.vanishing_point_px().expect("a point");
        let turned = Camera::new(CameraConfig::Homography(config.turned_by(6.0, 4.0))).unwrap();
        let (tu, tv) = turned.vanishing_point_px().expect("a point");
        assert!((tu - u - 6.0).abs() < 1e-6 && (tv - v - 4.0).abs() < 1e-6);
        let given = HomographyCamera {
            vanishing_point_px: Some((150.0, 80.0)),
            ..config.clone()
        };
        assert_eq!(
            given.turned_by(6.0, 4.0).vanishing_point_px,
            Some((156.0, 84.0))
        );
    }

    #[test]
    fn impossible_cameras_are_refused() {
        let text = "Mounted(d_m: 0.0, l_m: 0.0, h_m: 0.8, yaw_deg: 0.0, pitch_deg: -30.0, half_fov_u_deg: 30.0, half_fov_v_deg: 22.5, width_px: 320, height_px: 240)";
        let e = Camera::from_ron(text, "bad.ron").expect_err("sees no ground");
        assert!(e.to_string().contains("see no ground"), "{e}");
        let e =
            Camera::from_ron(&text.replace("h_m: 0.8", "h_m: 0.0"), "bad.ron").expect_err("height");
        assert!(e.to_string().contains("height must be > 0"), "{e}");
        let e = Camera::from_ron(&text.replace("h_m", "hm"), "bad.ron").expect_err("syntax");
        assert!(e.to_string().starts_with("bad.ron:1:"), "{e}");
    }
}
