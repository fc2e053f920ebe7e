//! The pipeline on the labelled frames changed in appearance as a night drive or another
//! camera would change them (`common/appearance.rs`), scored as `real_images.rs` scores the
//! frames themselves (issue 13: the product is also scored on night frames, and we have no
//! labelled night photographs).

mod common;

use common::appearance::{
    apply, mean_level, night_traffic, Shift, Traffic, DRY_TRAFFIC, NIGHT, SHIFTS, WET_LAMPS,
    WET_TRAFFIC,
};
use common::{
    camera, culane_score_with, data, tusimple_score_with, Score, Split, CULANE_LAST_TUNING_FRAME,
};
use lane_vision::image::Rgb;

fn cell(s: &Score) -> String {
    format!("{}/{} | {:.3}", s.matched, s.labels, s.accuracy())
}

/// For a person tuning: every shift on both sets and both parts, as a Markdown table (the one
/// in docs/lane-vision.md), and last the night proxy with traffic on a dry and a wet road,
/// and on a wet road with the street lamps' white streaks too ([`night_traffic`]), three draws
/// of the cars each. Run with
/// `cargo test -p lane-vision --release --test appearance -- --ignored --nocapture`
/// (`VPT_SHIFTS=night,contrast` runs the shifts whose names begin so; `VPT_TRAFFIC_PNG=DIR`
/// saves the traffic row's first CULane frame and its TuSimple frames there as PNG).
#[test]
#[ignore = "a table for docs/lane-vision.md (90 s in release on the 2-core machine)"]
fn appearance_table() {
    let frame = Rgb::load(&data().join("culane-seq/00000.jpg")).expect("frame");
    println!("| shift | CULane mean level, rows 330-480 | CULane tuning | acc | CULane validation | acc | TuSimple tuning | acc | TuSimple validation | acc |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let only = std::env::var("VPT_SHIFTS").unwrap_or_default();
    // A comma and a space belong to a row's name ("night + dry traffic, cars 0"), so that a
    // whole name picks that row alone; a bare comma separates the beginnings.
    let mut wanted: Vec<String> = Vec::new();
    for piece in only.split(',') {
        match wanted.last_mut() {
            Some(last) if piece.starts_with(' ') => *last = format!("{last},{piece}"),
            _ => wanted.push(piece.to_string()),
        }
    }
    let picked =
        |name: &str| only.is_empty() || wanted.iter().any(|o| name.starts_with(o.as_str()));
    for (name, shift) in SHIFTS {
        if !picked(name) {
            continue;
        }
        let mut img = frame.clone();
        apply(shift, &mut img, 0);
        let c = culane_score_with(&|img, seed| apply(shift, img, seed), u32::MAX);
        let t = tusimple_score_with(&|img, seed| apply(shift, img, seed));
        print_row(name, &img, &c, &t);
    }
    let culane = camera("culane.ron");
    let tusimple = camera("tusimple.ron");
    // Each with three draws of the cars' places: a sequence's tracking turns on small changes.
    let rows = [
        ("night + dry traffic", DRY_TRAFFIC),
        ("night + wet traffic", WET_TRAFFIC),
        ("night + wet traffic and lamps' streaks", WET_LAMPS),
    ]
    .into_iter()
    .flat_map(|(row, t)| (0..3).map(move |variant| (row, Traffic { variant, ..t })));
    for (row, traffic) in rows {
        let name = format!("{row}, cars {}", traffic.variant);
        if !picked(&name) {
            continue;
        }
        let mut img = frame.clone();
        night_traffic(&mut img, &culane, traffic, 0);
        if let Some(dir) = std::env::var_os("VPT_TRAFFIC_PNG") {
            img.save_png(&std::path::Path::new(&dir).join("00000.png"))
                .expect("png");
        }
        let c = culane_score_with(
            &|img, seed| night_traffic(img, &culane, traffic, seed),
            u32::MAX,
        );
        let t = tusimple_score_with(&|img, seed| {
            night_traffic(img, &tusimple, traffic, seed);
            if let Some(dir) = std::env::var_os("VPT_TRAFFIC_PNG") {
                img.save_png(&std::path::Path::new(&dir).join(format!("t{seed}.png")))
                    .expect("png");
            }
        });
        print_row(&name, &img, &c, &t);
    }
}

/// One row of the table: the shift's name, CULane frame 00000's mean level after it (`img`),
/// and the four parts' cells.
fn print_row(name: &str, img: &Rgb, c: &Split, t: &Split) {
    println!(
        "| {name} | {:.0} | {} | {} | {} | {} |",
        mean_level(img, 330, 480),
        cell(&c.tune),
        cell(&c.validate),
        cell(&t.tune),
        cell(&t.validate)
    );
}

/// The night proxy with traffic on a wet road ([`night_traffic`], [`WET_TRAFFIC`]) on the
/// tuning parts holds what the red light's gate (`red_light` in the pipeline files) was
/// chosen for: TuSimple 7/8 lines, accuracy 0.844, CULane 69/76, 0.964. Without the gate
/// TuSimple's start-up takes the tail lights' streaks, 2/8, 0.294 (CULane 71/76, 0.951).
#[test]
fn tail_lights_on_a_wet_night_on_the_tuning_parts() {
    let (culane, tusimple) = (camera("culane.ron"), camera("tusimple.ron"));
    let t = tusimple_score_with(&|img, seed| night_traffic(img, &tusimple, WET_TRAFFIC, seed)).tune;
    let c = culane_score_with(
        &|img, seed| night_traffic(img, &culane, WET_TRAFFIC, seed),
        CULANE_LAST_TUNING_FRAME,
    )
    .tune;
    holds(
        &t,
        "TuSimple tuning part, night with wet traffic",
        (8, 7),
        0.84,
    );
    holds(
        &c,
        "CULane tuning part, night with wet traffic",
        (76, 69),
        0.96,
    );
}

/// Prints `score` as `name` and asserts its labels, lines matched (at least `labels`,
/// `matched`) and accuracy (at least `accuracy`).
fn holds(score: &Score, name: &str, (labels, matched): (usize, usize), accuracy: f64) {
    println!("{}", score.line(name));
    assert!(score.labels >= labels, "{}", score.line(name));
    assert!(
        score.matched >= matched && score.accuracy() >= accuracy,
        "{}",
        score.line(name)
    );
}

/// The night proxy ([`NIGHT`]) on the tuning parts holds the figures measured with the
/// exposure stretch and the prior beside the other ego line (CULane 66/76 lines, accuracy
/// 0.927, through the fitted camera `culane-calibrated.ron` 69/76, 0.946; TuSimple 6/8, 0.812),
/// so that a regression shows. (With the exposure stretch alone CULane 67/76, 0.938 and
/// through the fitted camera 55/76, 0.841: the prior traded frame 00090's right line for
/// the lines of fourteen frames, 00240-00630, that a fence's foot had taken; without the stretch 66/76, 0.897 and TuSimple
/// 4/8, 0.516.) The validation parts are in docs/lane-vision.md, not asserted: nothing was
/// chosen on them.
#[test]
fn the_night_proxy_holds_on_the_tuning_parts() {
    let night = |img: &mut Rgb, seed| apply(NIGHT, img, seed);
    let c = culane_score_with(&night, CULANE_LAST_TUNING_FRAME).tune;
    let fitted = common::culane_score_through(
        ("culane-calibrated.ron", "culane-pipeline.ron"),
        &night,
        CULANE_LAST_TUNING_FRAME,
    )
    .tune;
    let t = tusimple_score_with(&night).tune;
    holds(&c, "CULane tuning part, night proxy", (76, 66), 0.925);
    let name = "CULane tuning part through the fitted camera, night proxy";
    holds(&fitted, name, (76, 69), 0.945);
    holds(&t, "TuSimple tuning part, night proxy", (8, 6), 0.81);
}

/// The night proxy does what it says: the scored rows of a CULane frame keep 0.2-0.35 of
/// their brightness, and the same seed gives the same bytes.
#[test]
fn the_night_proxy_darkens_and_is_reproducible() {
    let frame = Rgb::load(&data().join("culane-seq/00000.jpg")).expect("frame");
    let (mut a, mut b) = (frame.clone(), frame.clone());
    apply(NIGHT, &mut a, 7);
    apply(NIGHT, &mut b, 7);
    assert!(a.data == b.data);
    let ratio = mean_level(&a, 330, 480) / mean_level(&frame, 330, 480);
    assert!((0.15..0.35).contains(&ratio), "{ratio:.3}");
    let mut none = frame.clone();
    apply(Shift::None, &mut none, 7);
    assert!(none.data == frame.data);
}

/// The traffic proxy does what it says: the same seed and draw give the same bytes, another
/// draw other ones, and its tail lights put strongly red pixels (red 60 levels above green
/// and blue) in the frame, of which the night proxy alone has none.
#[test]
fn the_traffic_proxy_draws_red_lights_and_is_reproducible() {
    let frame = Rgb::load(&data().join("culane-seq/00000.jpg")).expect("frame");
    let cam = camera("culane.ron");
    let (mut a, mut b, mut c) = (frame.clone(), frame.clone(), frame.clone());
    night_traffic(&mut a, &cam, WET_TRAFFIC, 0);
    night_traffic(&mut b, &cam, WET_TRAFFIC, 0);
    let other = Traffic {
        variant: 1,
        ..WET_TRAFFIC
    };
    night_traffic(&mut c, &cam, other, 0);
    assert!(a.data == b.data);
    assert!(a.data != c.data);
    let red = |img: &Rgb| {
        img.data
            .chunks_exact(3)
            .filter(|p| i32::from(p[0]) - i32::from(p[1].max(p[2])) >= 60)
            .count()
    };
    let mut night = frame.clone();
    apply(NIGHT, &mut night, 0);
    assert_eq!(red(&night), 0);
    assert!(red(&a) > 100, "{} red pixels", red(&a));
}
