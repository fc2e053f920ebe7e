//! lane-vision's channels and CLAHE against OpenCV 5.1's outputs (`fixtures/`, made by
//! `fixtures/make_fixtures.py` from the same integer formulas these tests rebuild).

use lane_vision::clahe::{Clahe, ClaheConfig};
use lane_vision::color::{channels, ChannelTables};
use lane_vision::image::{Gray, Rgb};

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(format!("tests/fixtures/{name}")).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn gray(w: usize, h: usize) -> Gray {
    let mut data = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            data.push(
                ((x * x + 3 * y * y + 7 * x * y + 11 * x) % 97 + 80 + ((x / 13 + y / 11) % 3) * 20)
                    as u8,
            );
        }
    }
    Gray {
        width: w,
        height: h,
        data,
    }
}

#[test]
fn clahe_agrees_with_opencv_to_one_grey_level() {
    let mut report = Vec::new();
    for (w, h) in [(100, 200), (97, 61)] {
        for (clip, tx, ty, tag) in [
            (40.0, 8, 8, "40_8x8"),
            (2.0, 8, 8, "2_8x8"),
            (4.0, 4, 6, "4_4x6"),
        ] {
            let want = fixture(&format!("clahe_{w}x{h}_{tag}.bin"));
            let mut out = Gray::default();
            Clahe::new(ClaheConfig {
                clip_limit: clip,
                tiles_x: tx,
                tiles_y: ty,
            })
            .apply(&gray(w, h), &mut out);
            let worst = out
                .data
                .iter()
                .zip(&want)
                .map(|(a, b)| a.abs_diff(*b))
                .max()
                .unwrap_or(255);
            let exact = out.data.iter().zip(&want).filter(|(a, b)| a == b).count();
            report.push(format!(
                "{w}x{h} clip {clip} {tx}x{ty}: max diff {worst}, {exact}/{} equal",
                w * h
            ));
            assert!(worst <= 1, "{report:?}");
            // The integer blend rounds a pixel otherwise only where OpenCV's float blend
            // lands within 0.12 of a half: 97.6-99.5% equal when it was written.
            assert!(exact as f64 >= 0.97 * (w * h) as f64, "{report:?}");
        }
    }
    println!("{}", report.join("\n"));
}

#[test]
fn channels_agree_with_opencv_cvtcolor() {
    let mut src = Rgb::new(64, 64);
    for (k, px) in src.data.chunks_exact_mut(3).enumerate() {
        px.copy_from_slice(&[
            ((k * 37) % 256) as u8,
            ((k * 91 + 7) % 256) as u8,
            ((k * 13 + 101) % 256) as u8,
        ]);
    }
    let (mut b, mut v, mut l) = (Gray::default(), Gray::default(), Gray::default());
    channels(&src, &mut b, &mut v, &mut l, &ChannelTables::new(true));
    assert_eq!(v.data, fixture("hsv_v_64x64.bin"), "HSV V");
    let worst = |a: &[u8], f: &str| {
        a.iter()
            .zip(fixture(f))
            .map(|(x, y)| x.abs_diff(y))
            .max()
            .unwrap_or(255)
    };
    assert!(worst(&l.data, "hls_l_64x64.bin") <= 1, "HLS L");
    assert!(
        worst(&b.data, "lab_b_64x64.bin") <= 1,
        "LAB B: {}",
        worst(&b.data, "lab_b_64x64.bin")
    );
}
