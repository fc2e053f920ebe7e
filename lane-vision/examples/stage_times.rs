//! Per-stage time of the pipeline on the bench's 320x240 park frame, over many frames: the
//! minimum and the median, which a noisy machine disturbs less than a mean.
//! `cargo run --release -p lane-vision --example stage_times [FRAMES [CAMERA PIPELINE [IMAGE]]] [--parallel] [--baseline]`
//! (camera and pipeline settings as RON files; the park camera and the defaults otherwise; a
//! JPEG or PNG frame of the camera's size instead of the drawn curve). With FRAMES 0 it only
//! sets up, so that `valgrind --tool=cachegrind` of N frames minus that of 0 counts the
//! frames' instructions alone.

use lane_vision::pipeline::StageTimes;
use lane_vision::{Camera, LanePipeline, PipelineConfig};

fn main() {
    // `--parallel` anywhere: the parallel stages on rayon's pool.
    let parallel = std::env::args().any(|a| a == "--parallel");
    // `--baseline` anywhere: the pixel loops' baseline copy, not the best this CPU runs.
    let baseline = std::env::args().any(|a| a == "--baseline");
    let args: Vec<String> = std::env::args()
        .filter(|a| a != "--parallel" && a != "--baseline")
        .collect();
    let frames: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(3000);
    let camera = args.get(2).map_or(
        concat!(env!("CARGO_MANIFEST_DIR"), "/cameras/park.ron"),
        String::as_str,
    );
    let text = std::fs::read_to_string(camera).expect("camera");
    let cam = Camera::from_ron(&text, camera).expect("camera");
    let cfg: PipelineConfig = match args.get(3) {
        Some(path) => ron::Options::default()
            .from_str(&std::fs::read_to_string(path).expect("pipeline settings"))
            .expect("pipeline settings"),
        None => PipelineConfig::default(),
    };
    // The bench's frame (unless one is given): a left curve of 20 m radius with both edge lines.
    let img = match args.get(4) {
        Some(path) => lane_vision::image::Rgb::load(std::path::Path::new(path)).expect("frame"),
        None => lane_vision::synthetic::draw_lines(&cam, &|y| {
            let c = -(20.0 - (400.0 - y * y).max(0.0).sqrt());
            vec![c, c - 1.75, c + 1.75]
        }),
    };
    let mut p = LanePipeline::new(cam, cfg).expect("pipeline");
    p.set_parallel(parallel);
    if baseline {
        p.set_isa(lane_vision::isa::Isa::BASELINE);
    }
    let mut t: [Vec<f64>; 6] = Default::default();
    for _ in 0..frames {
        let s = p.process(&img).expect("frame").times;
        for (k, v) in s.seconds().into_iter().enumerate() {
            t[k].push(v * 1e6);
        }
    }
    if frames == 0 {
        return;
    }
    println!("stage        min us  median us");
    for (name, v) in StageTimes::NAMES.iter().zip(&mut t) {
        v.sort_by(f64::total_cmp);
        println!("{name:<10} {:>8.1} {:>10.1}", v[0], v[v.len() / 2]);
    }
}
