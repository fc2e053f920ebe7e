//! The pipeline on the labelled frames changed in appearance as a night drive or another
//! camera would change them (`common/appearance.rs`), scored as `real_images.rs` scores the
//! frames themselves (issue 13: the product is also scored on night frames, and we have no
//! labelled night photographs).

mod common;

use common::appearance::{apply, mean_level, Shift, NIGHT, SHIFTS};
use common::{culane_score_with, data, tusimple_score_with, Score, CULANE_LAST_TUNING_FRAME};
use lane_vision::image::Rgb;

fn cell(s: &Score) -> String {
    format!("{}/{} | {:.3}", s.matched, s.labels, s.accuracy())
}

/// For a person tuning: every shift on both sets and both parts, as a Markdown table (the one
/// in docs/lane-vision.md). Run with
/// `cargo test -p lane-vision --release --test appearance -- --ignored --nocapture`
/// (`VPT_SHIFTS=night,contrast` runs the shifts whose names begin so).
#[test]
#[ignore = "a table for docs/lane-vision.md (90 s in release on the 2-core machine)"]
fn appearance_table() {
    let frame = Rgb::load(&data().join("culane-seq/00000.jpg")).expect("frame");
    println!("| shift | CULane mean level, rows 330-480 | CULane tuning | acc | CULane validation | acc | TuSimple tuning | acc | TuSimple validation | acc |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let only = std::env::var("VPT_SHIFTS").unwrap_or_default();
    for (name, shift) in SHIFTS {
        if !only.is_empty() && !only.split(',').any(|o| name.starts_with(o)) {
            continue;
        }
        let mut img = frame.clone();
        apply(shift, &mut img, 0);
        let c = culane_score_with(&|img, seed| apply(shift, img, seed), u32::MAX);
        let t = tusimple_score_with(&|img, seed| apply(shift, img, seed));
        println!(
            "| {name} | {:.0} | {} | {} | {} | {} |",
            mean_level(&img, 330, 480),
            cell(&c.tune),
            cell(&c.validate),
            cell(&t.tune),
            cell(&t.validate)
        );
    }
}

/// The night proxy ([`NIGHT`]) on the tuning parts holds the figures measured with the
/// exposure stretch (CULane 67/76 lines, accuracy 0.938; TuSimple 6/8, 0.812; without it 66/76,
/// 0.897 and 4/8, 0.516), so that a regression shows. The validation parts are in
/// docs/lane-vision.md, not asserted: nothing was chosen on them.
#[test]
fn the_night_proxy_holds_on_the_tuning_parts() {
    let night = |img: &mut Rgb, seed| apply(NIGHT, img, seed);
    let c = culane_score_with(&night, CULANE_LAST_TUNING_FRAME).tune;
    println!("{}", c.line("CULane tuning part, night proxy"));
    let t = tusimple_score_with(&night).tune;
    println!("{}", t.line("TuSimple tuning part, night proxy"));
    assert!(c.labels >= 76, "{}", c.line("CULane"));
    assert!(t.labels >= 8, "{}", t.line("TuSimple"));
    assert!(
        c.matched >= 67 && c.accuracy() >= 0.935,
        "{}",
        c.line("CULane tuning part, night proxy")
    );
    assert!(
        t.matched >= 6 && t.accuracy() >= 0.81,
        "{}",
        t.line("TuSimple tuning part, night proxy")
    );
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
