//! What the CULane scenes of `failure_classes.rs` and `adversarial.rs` share: the shipped
//! camera and pipeline files, the hood of the CULane car in its images, and the lane lines of
//! a lane change.

use std::path::Path;

use lane_vision::camera::{CameraConfig, HomographyCamera};
use lane_vision::{Camera, LanePipeline, PipelineConfig};

/// A file of `cameras/`, as shipped.
pub fn read(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("cameras")
            .join(name),
    )
    .expect("shipped file")
}

/// The CULane camera (`cameras/culane.ron`) as the scenes are drawn through it: its
/// homography alone, without the point where the real sequence's lines meet
/// (`vanishing_point_px`). A scene drawn through the homography has its lines meet where the
/// homography puts them; kept, the point would have the online calibration turn the camera by
/// the 15 px the homography and the real camera differ by.
pub fn camera() -> Camera {
    let Camera::Homography { config, .. } =
        Camera::from_ron(&read("culane.ron"), "culane.ron").expect("camera")
    else {
        panic!("culane.ron is a homography");
    };
    Camera::new(CameraConfig::Homography(HomographyCamera {
        vanishing_point_px: None,
        ..config
    }))
    .expect("camera")
}

/// The CULane camera through its shipped pipeline (`cameras/culane-pipeline.ron`).
pub fn pipeline() -> LanePipeline {
    let cfg = PipelineConfig::from_ron(&read("culane-pipeline.ron"), "culane-pipeline.ron")
        .expect("pipeline");
    LanePipeline::new(camera(), cfg).expect("pipeline")
}

/// The hood of the CULane car in its images: below this polyline (pixels), drawn 8 px under
/// the edge `culane.ron`'s mask traces, so that all of it lies in the mask.
pub const HOOD: [(f64, f64); 14] = [
    (240.0, 599.0),
    (300.0, 563.0),
    (400.0, 520.0),
    (500.0, 490.0),
    (600.0, 471.0),
    (700.0, 460.0),
    (800.0, 455.0),
    (1000.0, 455.0),
    (1100.0, 463.0),
    (1200.0, 473.0),
    (1300.0, 488.0),
    (1400.0, 510.0),
    (1500.0, 535.0),
    (1640.0, 563.0),
];

/// Whether image pixel `(u, v)` lies on the hood.
pub fn in_hood(u: f64, v: f64) -> bool {
    if u < HOOD[0].0 {
        return v >= 590.0;
    }
    HOOD.windows(2).any(|s| {
        let ((u0, v0), (u1, v1)) = (s[0], s[1]);
        u >= u0 && u <= u1 && v >= v0 + (v1 - v0) * (u - u0) / (u1 - u0)
    })
}

/// Lines at `xs` (metres across, car frame) after the car moved `d_m` to the right.
pub fn shifted(xs: &[f64], d_m: f64) -> Vec<f64> {
    xs.iter().map(|x| x - d_m).collect()
}

/// The ego lane's lines among lines at `xs` (metres across at the car): the nearest left of
/// the car and the nearest right of it.
pub fn ego_lines(xs: &[f64]) -> (f64, f64) {
    let left = xs
        .iter()
        .copied()
        .filter(|&x| x < 0.0)
        .fold(f64::MIN, f64::max);
    let right = xs
        .iter()
        .copied()
        .filter(|&x| x > 0.0)
        .fold(f64::MAX, f64::min);
    (left, right)
}
