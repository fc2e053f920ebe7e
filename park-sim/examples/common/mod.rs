//! Set-up shared by the renderer's examples (`render_check`, `render_count`): the shuttle
//! camera, a scenario's track and renderer, and the poses spread over the track.

use lane_vision::Camera;
use park_sim::{Renderer, Scenario, Track};

/// The shuttle's camera description (`lane-vision/cameras/shuttle.ron`).
pub fn shuttle_camera() -> Result<Camera, String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = root.join("../lane-vision/cameras/shuttle.ron");
    let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    Camera::from_ron(&text, "shuttle.ron").map_err(|e| e.to_string())
}

/// The pixels of the shuttle camera's frame that the shuttle pipeline's bird's-eye view reads
/// (`lane-vision/cameras/shuttle-pipeline.ron`, the simulator's vehicle).
#[allow(dead_code)]
pub fn shuttle_read_pixels(camera: &Camera) -> Result<park_sim::DrawnPixels, String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = root.join("../lane-vision/cameras/shuttle-pipeline.ron");
    let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
    let config: lane_vision::PipelineConfig = ron::Options::default()
        .from_str(&text)
        .map_err(|e| format!("{}: {e}", file.display()))?;
    let view =
        lane_vision::ipm::BirdsEye::new(camera, config.birdseye).map_err(|e| e.to_string())?;
    let (w, h) = camera.size();
    Ok(park_sim::DrawnPixels::new(
        &view.source_pixels(),
        w as usize,
        h as usize,
    ))
}

/// The scenario at `path`, its track, and a renderer of it through `camera`.
pub fn load(path: &str, camera: &Camera) -> Result<(Scenario, Track, Renderer), String> {
    let scenario = Scenario::load(std::path::Path::new(path)).map_err(|e| e.to_string())?;
    let track = Track::load(&scenario.track).map_err(|e| e.to_string())?;
    let renderer = Renderer::new(
        camera,
        scenario.vehicle.camera_ahead_m,
        &track,
        &scenario.appearance,
    )?;
    Ok((scenario, track, renderer))
}

/// Pose `k` of `frames` spread evenly over `track`: weaving +-0.3 m and +-4 deg about the
/// centre line (rear axle x, y in metres, yaw in radians).
pub fn weaving_pose(track: &Track, k: usize, frames: usize) -> (f64, f64, f64) {
    let s = track.length_m() * (k as f64 + 0.5) / frames.max(1) as f64;
    let (x, y, h) = track.pose_at(s);
    let w = (k as f64 * 0.37).sin();
    let (o, dh) = (0.3 * w, (4.0 * (k as f64 * 0.23).cos()).to_radians());
    (x - o * h.sin(), y + o * h.cos(), h + dh)
}
