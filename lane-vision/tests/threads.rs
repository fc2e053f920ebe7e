//! With [`LanePipeline::set_parallel`], the pipeline's parallel stages (the warp's and the
//! channels' blocks, CLAHE's channels, rows of tiles and bands of rows, the ridge votes' blocks
//! of rows) give the serial pipeline's bytes and measurements, on one thread as on several:
//! real CULane frames in order (the filters carried from frame to frame) and the park and
//! shuttle cameras' drawn frames. So do the pixel loops' copies for each instruction set this
//! CPU runs ([`LanePipeline::set_isa`]), serial and parallel.

use lane_vision::image::Rgb;
use lane_vision::isa::Isa;
use lane_vision::synthetic::draw_lines;
use lane_vision::{Camera, LanePipeline, PipelineConfig};

fn camera(file: &str) -> Camera {
    let path = format!("{}/cameras/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("camera file");
    Camera::from_ron(&text, &path).expect("camera")
}

fn settings(file: &str) -> PipelineConfig {
    let path = format!("{}/cameras/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("settings file");
    PipelineConfig::from_ron(&text, &path).expect("settings")
}

/// Everything a frame leaves in the pipeline: the view, the equalised channels, the votes and
/// the measurement, per frame.
type Trace = Vec<(Vec<u8>, [Vec<u8>; 3], Vec<u8>, lane_vision::LaneMeasurement)>;

/// The trace of `frames` on a pool of `threads` threads, with the parallel stages or not,
/// the pixel loops on `isa`.
fn run(
    threads: usize,
    parallel: bool,
    isa: Isa,
    camera: &Camera,
    config: &PipelineConfig,
    frames: &[Rgb],
) -> Trace {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let mut p = LanePipeline::new(camera.clone(), config.clone()).expect("pipeline");
        p.set_parallel(parallel);
        p.set_isa(isa);
        frames
            .iter()
            .map(|f| {
                let m = p.process(f).expect("frame").measurement;
                let eq = p.equalized().clone().map(|g| g.data);
                (p.birdseye().data.clone(), eq, p.votes().data.clone(), m)
            })
            .collect()
    })
}

fn assert_same_on_1_and_3_threads(camera: &Camera, config: &PipelineConfig, frames: &[Rgb]) {
    let serial = run(1, false, Isa::BASELINE, camera, config, frames);
    assert_eq!(serial.len(), frames.len());
    let others = Isa::all().flat_map(|isa| {
        [(1, false), (1, true), (3, true)]
            .into_iter()
            .filter(move |&run| isa != Isa::BASELINE || run != (1, false))
            .map(move |(threads, parallel)| (threads, parallel, isa))
    });
    for (threads, parallel, isa) in others {
        let other = run(threads, parallel, isa, camera, config, frames);
        let how = format!("{threads} threads, parallel {parallel}, {isa:?}");
        for (k, (a, b)) in serial.iter().zip(&other).enumerate() {
            assert!(a.0 == b.0, "{how}, frame {k}: bird's-eye view");
            assert!(a.1 == b.1, "{how}, frame {k}: equalised channels");
            assert!(a.2 == b.2, "{how}, frame {k}: votes");
            assert_eq!(a.3, b.3, "{how}, frame {k}: measurement");
        }
    }
}

#[test]
fn real_culane_frames_are_the_same_on_one_thread_and_three() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/lanes/culane-seq/");
    let frames: Vec<Rgb> = ["00000", "00030", "00060", "00090"]
        .iter()
        .map(|n| Rgb::load(std::path::Path::new(&format!("{dir}{n}.jpg"))).expect("frame"))
        .collect();
    assert_same_on_1_and_3_threads(
        &camera("culane.ron"),
        &settings("culane-pipeline.ron"),
        &frames,
    );
}

#[test]
fn drawn_frames_are_the_same_on_one_thread_and_three() {
    for (cam, config) in [
        (camera("park.ron"), PipelineConfig::default()),
        (camera("shuttle.ron"), settings("shuttle-pipeline.ron")),
    ] {
        let frames: Vec<Rgb> = [0.0, 0.3, -0.4]
            .iter()
            .map(|&c| draw_lines(&cam, &|_| vec![c, c - 1.75, c + 1.75]))
            .collect();
        assert_same_on_1_and_3_threads(&cam, &config, &frames);
    }
}
