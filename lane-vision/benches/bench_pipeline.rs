//! The pipeline over a 320x240 frame of the park camera, per stage and whole.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use lane_vision::clahe::{Clahe, ClaheConfig};
use lane_vision::color::{channels, ChannelTables};
use lane_vision::image::{Gray, Rgb};
use lane_vision::ipm::BirdsEye;
use lane_vision::{Camera, LanePipeline, PipelineConfig};

fn frame(cam: &Camera) -> Rgb {
    let mut img = Rgb::new(320, 240);
    for v in 0..240 {
        for u in 0..320 {
            let k = 3 * (v * 320 + u);
            let px = match cam.pixel_to_ground(u as f64, v as f64) {
                None => [150, 180, 220],
                Some((x, y)) => {
                    let noise = ((u * 7919 + v * 104_729) % 23) as u8;
                    let c = -(20.0 - (400.0 - y * y).max(0.0).sqrt());
                    if [c, c - 1.75, c + 1.75]
                        .iter()
                        .any(|l| (x - l).abs() < 0.075)
                    {
                        [225 + noise / 2, 225 + noise / 2, 220 + noise / 2]
                    } else {
                        [70 + noise, 70 + noise, 72 + noise]
                    }
                }
            };
            img.data[k..k + 3].copy_from_slice(&px);
        }
    }
    img
}

fn bench(c: &mut Criterion) {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/cameras/park.ron"))
        .expect("camera");
    let cam = Camera::from_ron(&text, "park.ron").expect("camera");
    let img = frame(&cam);
    let cfg = PipelineConfig::default();
    let view = BirdsEye::new(&cam, cfg.birdseye).expect("view");
    let mut bird = Rgb::default();
    let mut g = c.benchmark_group("lane_pipeline");
    g.bench_function("warp", |b| {
        b.iter(|| view.warp(black_box(&img), &mut bird).expect("warp"))
    });
    let tables = ChannelTables::new(false);
    let (mut lb, mut hv, mut hl) = (Gray::default(), Gray::default(), Gray::default());
    g.bench_function("channels", |b| {
        b.iter(|| channels(black_box(&bird), &mut lb, &mut hv, &mut hl, &tables))
    });
    let mut clahe = Clahe::new(ClaheConfig::default());
    let mut out = Gray::default();
    g.bench_function("clahe_one_channel", |b| {
        b.iter(|| clahe.apply(black_box(&hv), &mut out))
    });
    let mut p = LanePipeline::new(cam, cfg).expect("pipeline");
    g.bench_function("whole_frame", |b| {
        b.iter(|| p.process(black_box(&img)).expect("frame").measurement)
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
