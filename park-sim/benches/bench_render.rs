//! Renderer speed: one 320x240 frame of the shuttle camera (shuttle.ron, all ground) on a straight and in the 5 m turn, by day and
//! at night with shadows; in the turn, the fast renderer on a pool of one thread (`_1thread`: a
//! core's cost, which a shared machine disturbs less than the two-thread figures) and the
//! reference renderer (one thread, per pixel); `_read`: only the pixels the shuttle pipeline's
//! bird's-eye view reads (`shuttle-pipeline.ron`), as the closed loop draws its frames;
//! `_read_noise_ahead`: that, with the frame's sensor noise drawn beforehand, as the loop
//! draws it between frames (`Renderer::draw_noise_ahead`).

use criterion::{criterion_group, criterion_main, Criterion};
use lane_vision::image::Rgb;
use lane_vision::Camera;
use park_sim::render::{Appearance, Night, Shadows};
use park_sim::{Renderer, Track};

fn bench(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let camera = Camera::from_ron(
        &std::fs::read_to_string(root.join("../lane-vision/cameras/shuttle.ron")).unwrap(),
        "shuttle.ron",
    )
    .unwrap();
    let track = Track::load(&root.join("tracks/turn5.ron")).unwrap();
    let day = Appearance::default();
    let night = Appearance {
        night: Some(Night::default()),
        shadows: Some(Shadows {
            per_100m: 8.0,
            darkness: 0.5,
        }),
        ..Appearance::default()
    };
    let single = Appearance {
        samples: 1,
        ..Appearance::default()
    };
    let pipeline: lane_vision::PipelineConfig = ron::Options::default()
        .from_str(
            &std::fs::read_to_string(root.join("../lane-vision/cameras/shuttle-pipeline.ron"))
                .unwrap(),
        )
        .unwrap();
    let flags = lane_vision::ipm::BirdsEye::new(&camera, pipeline.birdseye)
        .unwrap()
        .source_pixels();
    let (w, h) = camera.size();
    let read = park_sim::DrawnPixels::new(&flags, w as usize, h as usize);
    let mut out = Rgb::default();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for (name, a) in [("day", day), ("night_shadows", night), ("day_1x1", single)] {
        let r = Renderer::new(&camera, 2.0, &track, &a).unwrap();
        let straight = track.pose_at(5.0);
        let turn = track.pose_at(22.0);
        c.bench_function(&format!("render_{name}_straight"), |b| {
            b.iter(|| r.render(straight, 1, &mut out));
        });
        c.bench_function(&format!("render_{name}_turn"), |b| {
            b.iter(|| r.render(turn, 1, &mut out));
        });
        c.bench_function(&format!("render_{name}_straight_read"), |b| {
            b.iter(|| r.render_read(straight, 1, &mut out, &read));
        });
        c.bench_function(&format!("render_{name}_turn_read"), |b| {
            b.iter(|| r.render_read(turn, 1, &mut out, &read));
        });
        // As the closed loop draws a frame: its noise drawn ahead meanwhile
        // (`draw_noise_ahead`, done in the pause, which is not timed), the shading alone.
        c.bench_function(&format!("render_{name}_turn_read_noise_ahead"), |b| {
            let mut frame = 0u64;
            b.iter_custom(|iters| {
                let mut shading = std::time::Duration::ZERO;
                for _ in 0..iters {
                    frame += park_sim::render::AHEAD_FRAMES as u64;
                    r.draw_noise_ahead(frame, &read);
                    std::thread::sleep(std::time::Duration::from_millis(2));
                    let t = std::time::Instant::now();
                    r.render_read(turn, frame, &mut out, &read);
                    shading += t.elapsed();
                }
                shading
            });
        });
        c.bench_function(&format!("render_{name}_turn_read_1thread"), |b| {
            b.iter(|| one.install(|| r.render_read(turn, 1, &mut out, &read)));
        });
        c.bench_function(&format!("render_{name}_turn_1thread"), |b| {
            b.iter(|| one.install(|| r.render(turn, 1, &mut out)));
        });
        // The per-pixel reference on one thread, in the same run: the machine is often
        // shared, so only figures of one run compare.
        c.bench_function(&format!("render_{name}_turn_reference"), |b| {
            b.iter(|| r.render_reference(turn, 1, &mut out));
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
