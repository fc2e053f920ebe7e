//! The fast renderer against the reference one on a scenario's track, through the shuttle
//! camera: `cargo run --release -p park-sim --example render_check -- FRAMES SCENARIO.ron...`
//! renders FRAMES poses spread over each track (weaving +-0.3 m and +-4 deg about the centre
//! line) with both, and prints the largest and mean per-pixel difference (grey levels, over
//! every channel) and each one's time per frame.

use std::time::Instant;

use lane_vision::image::Rgb;
use lane_vision::Camera;
use park_sim::{Renderer, Scenario, Track};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((frames, scenarios)) = args.split_first() else {
        return Err("usage: render_check FRAMES SCENARIO.ron...".into());
    };
    let frames: usize = frames.parse().map_err(|e| format!("FRAMES: {e}"))?;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = root.join("../lane-vision/cameras/shuttle.ron");
    let text = std::fs::read_to_string(&file).map_err(|e| e.to_string())?;
    let camera = Camera::from_ron(&text, "shuttle.ron").map_err(|e| e.to_string())?;
    for path in scenarios {
        let scenario = Scenario::load(std::path::Path::new(path)).map_err(|e| e.to_string())?;
        let track = Track::load(&scenario.track).map_err(|e| e.to_string())?;
        let r = Renderer::new(
            &camera,
            scenario.vehicle.camera_ahead_m,
            &track,
            &scenario.appearance,
        )?;
        let (mut fast, mut reference) = (Rgb::default(), Rgb::default());
        let (mut max, mut sum, mut count, mut differ) = (0u8, 0u64, 0u64, 0u64);
        let (mut t_fast, mut t_ref) = (0.0, 0.0);
        for k in 0..frames {
            let s = track.length_m() * (k as f64 + 0.5) / frames.max(1) as f64;
            let (x, y, h) = track.pose_at(s);
            let w = (k as f64 * 0.37).sin();
            let (o, dh) = (0.3 * w, (4.0 * (k as f64 * 0.23).cos()).to_radians());
            let pose = (x - o * h.sin(), y + o * h.cos(), h + dh);
            let t = Instant::now();
            r.render(pose, k as u64, &mut fast);
            t_fast += t.elapsed().as_secs_f64();
            let t = Instant::now();
            r.render_reference(pose, k as u64, &mut reference);
            t_ref += t.elapsed().as_secs_f64();
            for (a, b) in fast.data.iter().zip(&reference.data) {
                let d = a.abs_diff(*b);
                max = max.max(d);
                sum += u64::from(d);
                differ += u64::from(d > 0);
            }
            count += fast.data.len() as u64;
        }
        println!(
            "{}: {frames} frames, {count} channel values: max difference {max}, mean {:.6}, {differ} differ; fast {:.3} ms/frame, reference {:.3} ms/frame ({} threads)",
            scenario.name,
            sum as f64 / count.max(1) as f64,
            1e3 * t_fast / frames.max(1) as f64,
            1e3 * t_ref / frames.max(1) as f64,
            rayon::current_num_threads()
        );
    }
    Ok(())
}
