//! Mutation fuzzing of the camera and pipeline descriptions: 2000 seeded mutants of the files
//! in `cameras/` per kind, each loaded and, when it loads, used once (a pipeline built and a
//! frame processed), with no panic, no abort and no case slower than a few seconds.

mod mutate;

use std::time::Duration;

use lane_vision::image::Rgb;
use lane_vision::synthetic::draw_lines;
use lane_vision::{Camera, LanePipeline, PipelineConfig};

use mutate::Outcome;

const CASES: usize = 2000;
const LIMIT: Duration = Duration::from_secs(10);

fn cameras_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cameras")
}

/// `(file name, text)` of the files in `cameras/` whose names end in `-pipeline.ron` (or not).
fn files(pipelines: bool) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = std::fs::read_dir(cameras_dir())
        .expect("cameras/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .filter(|p| p.display().to_string().ends_with("-pipeline.ron") == pipelines)
        .map(|p| {
            let name = p.file_name().expect("name").to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).expect("readable"))
        })
        .collect();
    out.sort();
    out
}

/// A frame of the camera's size: the synthetic road when the camera is `original`'s size (so
/// that lines are found and tracked), else black (a mutated size).
fn frame_for(camera: &Camera, original: &(Camera, Rgb)) -> Rgb {
    if camera.size() == original.0.size() {
        original.1.clone()
    } else {
        let (w, h) = camera.size();
        Rgb::new(w as usize, h as usize)
    }
}

/// A refusal whose message starts with the file's name (and so its line and column).
fn refused(file: &str, message: String) -> Outcome {
    if message.starts_with(&format!("{file}:")) {
        Outcome::Refused
    } else {
        Outcome::Unlocated(message)
    }
}

fn road(camera: &Camera) -> Rgb {
    draw_lines(camera, &|_| vec![-1.85, 0.0, 1.85])
}

#[test]
fn mutated_cameras_never_panic() {
    let seeds = files(false);
    assert!(seeds.len() >= 5, "{seeds:?}");
    let originals: Vec<(Camera, Rgb)> = seeds
        .iter()
        .map(|(name, text)| {
            let cam = Camera::from_ron(text, name).expect("the shipped camera loads");
            let img = road(&cam);
            (cam, img)
        })
        .collect();
    let seed = 0xCA3E_0001;
    let report = mutate::run(
        "camera",
        &seeds,
        CASES,
        seed,
        LIMIT,
        move |k, file, text| {
            let camera = match Camera::from_ron(text, file) {
                Ok(c) => c,
                Err(e) => return refused(file, e.to_string()),
            };
            // Every mapping of the corners and the centre, then the park pipeline on a frame.
            let (w, h) = camera.size();
            for (u, v) in [(0, 0), (w - 1, h - 1), (w / 2, h / 2), (0, h - 1)] {
                if let Some((x, y)) = camera.pixel_to_ground(f64::from(u), f64::from(v)) {
                    let _ = camera.ground_to_pixel(x, y);
                }
            }
            if let Ok(mut p) = LanePipeline::new(camera.clone(), PipelineConfig::default()) {
                let frame = frame_for(&camera, &originals[k]);
                p.process(&frame).expect("a frame of the camera's size");
                assert!(p.process(&Rgb::new(3, 2)).is_err(), "a wrong-size frame");
            }
            Outcome::Used
        },
    );
    mutate::assert_clean("camera", &report, &seeds, seed, CASES / 20);
}

#[test]
fn mutated_pipelines_never_panic() {
    let seeds = files(true);
    assert!(seeds.len() >= 3, "{seeds:?}");
    // Each pipeline file with the camera it is written for (the shuttle's for the park's).
    let originals: Vec<(Camera, Rgb)> = seeds
        .iter()
        .map(|(name, _)| {
            let cam_file = name.replace("-pipeline", "");
            let text = std::fs::read_to_string(cameras_dir().join(&cam_file)).expect("camera");
            let cam = Camera::from_ron(&text, &cam_file).expect("camera");
            let img = road(&cam);
            (cam, img)
        })
        .collect();
    for ((name, text), (cam, _)) in seeds.iter().zip(&originals) {
        let cfg = PipelineConfig::from_ron(text, name).expect("the shipped pipeline loads");
        LanePipeline::new(cam.clone(), cfg).expect("and builds");
    }
    let seed = 0x919E_0001;
    let report = mutate::run(
        "pipeline",
        &seeds,
        CASES,
        seed,
        LIMIT,
        move |k, file, text| {
            let cfg = match PipelineConfig::from_ron(text, file) {
                Ok(c) => c,
                Err(e) => return refused(file, e.to_string()),
            };
            let (camera, frame) = &originals[k];
            // A view the camera cannot give is refused here, not when loading.
            if let Ok(mut p) = LanePipeline::new(camera.clone(), cfg) {
                let m = p.process(frame).expect("frame").measurement;
                assert!(m.eod_m.is_finite() && m.eoa_deg.is_finite(), "{m:?}");
            }
            Outcome::Used
        },
    );
    mutate::assert_clean("pipeline", &report, &seeds, seed, CASES / 20);
}
