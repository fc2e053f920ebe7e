//! The CULane frames with their paint erased: every labelled line's pixels replaced by the
//! asphalt beside it, so that a frame shows a real road with no line on it (a junction, a
//! road before its lines are painted). Any line the pipeline reports there is a false one:
//! "a line that fails is lost, never a confident wrong line" (issue 13), measured on real
//! texture, where the adversarial junction scene has only synthetic asphalt.

mod common;

use common::{pipeline, predictions, CULANE_LAST_TUNING_FRAME};
use lane_vision::image::Rgb;
use lane_vision::Camera;

/// Replaces, on each row, the pixels within 0.25 m (on the ground) either side of each
/// labelled line by those 0.6 m further towards the image's centre column: asphalt of the
/// same row, with its own texture.
fn erase(img: &mut Rgb, cam: &Camera, lines: &[Vec<(f64, f64)>]) {
    let (w, h) = (img.width, img.height);
    let centre = w as f64 / 2.0;
    for pts in lines {
        let (lo, hi) = pts
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
        for y in (lo.max(0.0) as usize)..=(hi.min(h as f64 - 1.0) as usize) {
            let Some(x) = common::label_x(pts, y as f64) else {
                continue;
            };
            let Some((gx, gy)) = cam.pixel_to_ground(x, y as f64) else {
                continue;
            };
            let toward = if x < centre { 1.0 } else { -1.0 };
            let px = |dx_m: f64| cam.ground_to_pixel(gx + dx_m, gy).map(|(u, _)| u);
            let (Some(a), Some(b), Some(s)) = (px(-0.4), px(0.4), px(1.0 * toward)) else {
                continue;
            };
            let shift = (s - x).round() as isize;
            let row = y * w;
            for u in (a.min(b).floor().max(0.0) as usize)..=(a.max(b).ceil() as usize).min(w - 1) {
                let from = u as isize + shift;
                if (0..w as isize).contains(&from) {
                    let (d, f) = (3 * (row + u), 3 * (row + from as usize));
                    let px: [u8; 3] = [img.data[f], img.data[f + 1], img.data[f + 2]];
                    img.data[d..d + 3].copy_from_slice(&px);
                }
            }
        }
    }
}

/// For a person tuning: on the CULane sequence with its paint erased (in order, the filters
/// carried from frame to frame, as `real_images.rs` scores it), the lines reported, per part.
/// `VPT_NO_PAINT_DUMP=dir` writes the erased frames as PNG.
#[test]
#[ignore = "a measurement for docs/lane-vision.md (about a minute in release)"]
fn lines_reported_on_culane_frames_without_paint() {
    let cam_path = concat!(env!("CARGO_MANIFEST_DIR"), "/cameras/culane.ron");
    let cam = Camera::from_ron(
        &std::fs::read_to_string(cam_path).expect("camera"),
        cam_path,
    )
    .expect("camera");
    let mut p = pipeline("culane.ron", "culane-pipeline.ron");
    let rows: Vec<f64> = (33..=48).map(|r| f64::from(r) * 10.0).collect();
    // Per part: frames, frames with a line reported, lines reported, frames stretched.
    let mut parts = [[0usize; 4]; 2];
    for (f, frame) in &common::culane_frames() {
        let (f, frame) = (f, *frame);
        let Some(lines) = common::culane_lines(f) else {
            continue;
        };
        let mut img = Rgb::load(f).expect("image");
        erase(&mut img, &cam, &lines);
        if let Some(out) = std::env::var_os("VPT_NO_PAINT_DUMP") {
            let name = f
                .file_name()
                .expect("name")
                .to_string_lossy()
                .replace("jpg", "png");
            image::RgbImage::from_raw(img.width as u32, img.height as u32, img.data.clone())
                .expect("frame")
                .save(std::path::Path::new(&out).join(name))
                .expect("png");
        }
        let reported = predictions(&mut p, &img, &rows)
            .iter()
            .filter(|l| l.iter().any(Option::is_some))
            .count();
        let gain = p.exposure().map_or(1.0, |e| e.gain);
        let part = &mut parts[usize::from(frame > CULANE_LAST_TUNING_FRAME)];
        part[0] += 1;
        part[1] += usize::from(reported > 0);
        part[2] += reported;
        part[3] += usize::from(gain > 1.0);
        if std::env::var_os("VPT_REAL_FRAMES").is_some() {
            // Each reported line where it lies at 15 and 40 m, and its windows.
            let fits: Vec<String> = p
                .fits()
                .iter()
                .flatten()
                .map(|f| {
                    format!(
                        "{:+.2}/{:+.2} m ({})",
                        f.x_at(15.0),
                        f.x_at(40.0),
                        f.windows_seen
                    )
                })
                .collect();
            println!(
                "{}: {reported} lines, gain {gain:.2}: {}",
                f.display(),
                fits.join(", ")
            );
        }
    }
    for (name, [n, with, lines, stretched]) in ["tuning", "validation"].iter().zip(parts) {
        println!(
            "CULane {name} part, paint erased: {n} frames, {with} with a line reported \
             ({lines} lines), {stretched} stretched"
        );
    }
}
