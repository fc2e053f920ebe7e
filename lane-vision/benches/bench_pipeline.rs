//! The pipeline over a 320x240 frame of the park camera, per stage and whole; the whole frame
//! of the shuttle's camera and of the CULane camera (1640x590, drawn and real); the park and
//! the real CULane frame also with the parallel stages (`*_parallel`, rayon's pool) and with
//! the pixel loops' baseline copy (`*_baseline`: what a CPU without AVX2 runs; the others run
//! the best copy this CPU has, `lane_vision::isa`).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use lane_vision::clahe::{Clahe, ClaheConfig};
use lane_vision::color::{channels, ChannelTables};
use lane_vision::image::{Gray, Rgb};
use lane_vision::ipm::BirdsEye;
use lane_vision::isa::Isa;
use lane_vision::{Camera, LanePipeline, PipelineConfig};

fn frame(cam: &Camera) -> Rgb {
    // A left curve of 20 m radius with both edge lines.
    lane_vision::synthetic::draw_lines(cam, &|y| {
        let c = -(20.0 - (400.0 - y * y).max(0.0).sqrt());
        vec![c, c - 1.75, c + 1.75]
    })
}

fn bench(c: &mut Criterion) {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/cameras/park.ron"))
        .expect("camera");
    let cam = Camera::from_ron(&text, "park.ron").expect("camera");
    let img = frame(&cam);
    let cfg = PipelineConfig::default();
    let view = BirdsEye::new(&cam, cfg.birdseye).expect("view");
    // Each stage's input made beforehand, so that a filtered run (`cargo bench -- clahe`)
    // times a real frame, not the empty images of stages it skipped.
    let mut bird = Rgb::default();
    view.warp(&img, &mut bird).expect("warp");
    let mut g = c.benchmark_group("lane_pipeline");
    g.bench_function("warp", |b| {
        b.iter(|| view.warp(black_box(&img), &mut bird).expect("warp"))
    });
    let tables = ChannelTables::new(false);
    let (mut lb, mut hv, mut hl) = (Gray::default(), Gray::default(), Gray::default());
    channels(&bird, &mut lb, &mut hv, &mut hl, &tables);
    g.bench_function("channels", |b| {
        b.iter(|| channels(black_box(&bird), &mut lb, &mut hv, &mut hl, &tables))
    });
    let mut clahe = Clahe::new(ClaheConfig::default());
    let mut out = Gray::default();
    g.bench_function("clahe_one_channel", |b| {
        b.iter(|| clahe.apply(black_box(&hv), &mut out))
    });
    let eq = [hv.clone(), hv.clone(), hl.clone()];
    let mut votes = Gray::default();
    g.bench_function("votes", |b| {
        b.iter(|| {
            lane_vision::track::vote(
                black_box(&eq[0]),
                &eq[1],
                &eq[2],
                view.valid(),
                &cfg.thresholds,
                cfg.birdseye.m_per_px,
                &mut votes,
            );
        })
    });
    let mut p = LanePipeline::new(cam.clone(), cfg.clone()).expect("pipeline");
    g.bench_function("whole_frame", |b| {
        b.iter(|| p.process(black_box(&img)).expect("frame").measurement)
    });
    let mut p = LanePipeline::new(cam.clone(), cfg.clone()).expect("pipeline");
    p.set_isa(Isa::BASELINE);
    g.bench_function("whole_frame_baseline", |b| {
        b.iter(|| p.process(black_box(&img)).expect("frame").measurement)
    });
    // The same on rayon's pool (`RAYON_NUM_THREADS=1` for one thread).
    let mut p = LanePipeline::new(cam, cfg).expect("pipeline");
    p.set_parallel(true);
    g.bench_function("whole_frame_parallel", |b| {
        b.iter(|| p.process(black_box(&img)).expect("frame").measurement)
    });
    // The simulated shuttle's camera and settings (ridge votes, three lines).
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/cameras/");
    let text = std::fs::read_to_string(format!("{dir}shuttle.ron")).expect("camera");
    let cam = Camera::from_ron(&text, "shuttle.ron").expect("camera");
    let text = std::fs::read_to_string(format!("{dir}shuttle-pipeline.ron")).expect("settings");
    let cfg: PipelineConfig = ron::Options::default().from_str(&text).expect("settings");
    let img = frame(&cam);
    let mut p = LanePipeline::new(cam, cfg).expect("pipeline");
    g.bench_function("whole_frame_shuttle", |b| {
        b.iter(|| p.process(black_box(&img)).expect("frame").measurement)
    });
    // The CULane camera and settings (1640x590, the robust lane model), a frame of the ego
    // lane's two lines drawn through the camera.
    let text = std::fs::read_to_string(format!("{dir}culane.ron")).expect("camera");
    let cam = Camera::from_ron(&text, "culane.ron").expect("camera");
    let text = std::fs::read_to_string(format!("{dir}culane-pipeline.ron")).expect("settings");
    let cfg: PipelineConfig = ron::Options::default().from_str(&text).expect("settings");
    let img = lane_vision::synthetic::draw_lines(&cam, &|_| vec![-1.875, 1.875]);
    let mut p = LanePipeline::new(cam.clone(), cfg.clone()).expect("pipeline");
    let mut parallel = LanePipeline::new(cam, cfg).expect("pipeline");
    parallel.set_parallel(true);
    g.bench_function("whole_frame_culane", |b| {
        b.iter(|| p.process(black_box(&img)).expect("frame").measurement)
    });
    // A real CULane frame (testdata/lanes/culane-seq/00000.jpg), its warp alone and the
    // whole frame, the Kalman state carried from frame to frame as on a drive.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../testdata/lanes/culane-seq/00000.jpg"
    );
    let real = Rgb::load(std::path::Path::new(path)).expect("CULane frame");
    let view = p.view().clone();
    let mut bird = Rgb::default();
    g.bench_function("warp_culane_real", |b| {
        b.iter(|| view.warp(black_box(&real), &mut bird).expect("warp"))
    });
    g.bench_function("whole_frame_culane_real", |b| {
        b.iter(|| p.process(black_box(&real)).expect("frame").measurement)
    });
    // The same without the red light's gate (`red_light: None`): what its marks cost a frame
    // with no red in view; and the frame with two tail lights' streaks drawn in, painted over.
    let mut plain_cfg = p.config().clone();
    plain_cfg.red_light = None;
    let mut plain = LanePipeline::new(p.camera().clone(), plain_cfg).expect("pipeline");
    g.bench_function("whole_frame_culane_real_no_red_light", |b| {
        b.iter(|| plain.process(black_box(&real)).expect("frame").measurement)
    });
    let mut lit = real.clone();
    for v in 400..480 {
        for u in (760..768).chain(900..908) {
            let i = 3 * (v * lit.width + u);
            lit.data[i..i + 3].copy_from_slice(&[230, 40, 30]);
        }
    }
    g.bench_function("whole_frame_culane_real_red_streaks", |b| {
        b.iter(|| p.process(black_box(&lit)).expect("frame").measurement)
    });
    p.set_isa(Isa::BASELINE);
    g.bench_function("whole_frame_culane_real_baseline", |b| {
        b.iter(|| p.process(black_box(&real)).expect("frame").measurement)
    });
    g.bench_function("warp_culane_real_parallel", |b| {
        b.iter(|| {
            view.warp_parallel(black_box(&real), &mut bird)
                .expect("warp")
        })
    });
    g.bench_function("whole_frame_culane_real_parallel", |b| {
        b.iter(|| {
            parallel
                .process(black_box(&real))
                .expect("frame")
                .measurement
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
