//! Renders the park camera at one point of a scenario's track into a PNG:
//! `cargo run --release -p park-sim --example render -- SCENARIO.ron S_M OFFSET_M OUT.png [CAMERA.ron]`
//! (the park camera by default).

use lane_vision::image::Rgb;
use lane_vision::Camera;
use park_sim::{Renderer, Scenario, Track};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let (scenario, s, offset, out, camera_file) = match args.as_slice() {
        [_, a, b, c, d] => (a, b, c, d, root.join("../lane-vision/cameras/park.ron")),
        [_, a, b, c, d, e] => (a, b, c, d, std::path::PathBuf::from(e)),
        _ => return Err("usage: render SCENARIO.ron S_M OFFSET_M OUT.png [CAMERA.ron]".into()),
    };
    let text = std::fs::read_to_string(&camera_file).map_err(|e| e.to_string())?;
    let camera = Camera::from_ron(&text, "park.ron").map_err(|e| e.to_string())?;
    let scenario = Scenario::load(std::path::Path::new(scenario)).map_err(|e| e.to_string())?;
    let track = Track::load(&scenario.track).map_err(|e| e.to_string())?;
    let r = Renderer::new(
        &camera,
        scenario.vehicle.camera_ahead_m,
        &track,
        &scenario.appearance,
    )?;
    let s: f64 = s.parse().map_err(|e| format!("{e}"))?;
    let o: f64 = offset.parse().map_err(|e| format!("{e}"))?;
    let (x, y, h) = track.pose_at(s);
    let mut img = Rgb::default();
    r.render((x - o * h.sin(), y + o * h.cos(), h), 0, &mut img);
    img.save_png(std::path::Path::new(out))
        .map_err(|e| e.to_string())
}
