//! The failure classes of issue 13, drawn through the CULane camera (`cameras/culane.ron`) and
//! run through its shipped pipeline (`cameras/culane-pipeline.ron`): an off-centre car, a lane
//! change, a widening lane, a reflection in the hood, a curve seen in three windows and a faint
//! line beside a bright kerb. In each, a line the pipeline reports is the line that is there,
//! or it is `lost`; never a confident wrong line.
//!
//! Only the public API that predates the robust lane model is used, so that the same file
//! shows what the pipeline did before it.

use lane_vision::image::Rgb;
use lane_vision::track::LineFit;
mod culane_scene;

use culane_scene::{camera, ego_lines, in_hood, pipeline, shifted};
use lane_vision::LanePipeline;

/// One painted line: centre `x(y)` metres, `width_m` wide, `grey` level, and painted where
/// `painted(y)` (dashes).
struct Paint<'a> {
    x: &'a dyn Fn(f64) -> f64,
    width_m: f64,
    grey: u8,
    painted: &'a dyn Fn(f64) -> bool,
}

fn solid(_: f64) -> bool {
    true
}

/// A frame of the CULane camera: asphalt with a fixed texture, the `lines`, and the car's hood
/// (dark green) in which `reflection(y)` (metres, at the ground point the pixel would see)
/// draws a bright streak where the hood mirrors a line.
fn frame(lines: &[Paint], reflection: Option<&dyn Fn(f64) -> f64>) -> Rgb {
    let cam = camera();
    let (w, h) = cam.size();
    let (w, h) = (w as usize, h as usize);
    let mut img = Rgb::new(w, h);
    for v in 0..h {
        for u in 0..w {
            let k = 3 * (v * w + u);
            let noise = ((u * 7919 + v * 104_729) % 23) as u8;
            let ground = cam.pixel_to_ground(u as f64, v as f64);
            let px = match ground {
                _ if in_hood(u as f64, v as f64) => {
                    let streak = reflection
                        .zip(ground)
                        .is_some_and(|(r, (x, y))| (x - r(y)).abs() < 0.1);
                    if streak {
                        [200, 220, 200]
                    } else {
                        [20 + noise / 2, 45 + noise / 2, 30 + noise / 2]
                    }
                }
                None => [180, 180, 185],
                Some((x, y)) => {
                    let paint = lines
                        .iter()
                        .filter(|l| (l.painted)(y) && (x - (l.x)(y)).abs() < 0.5 * l.width_m)
                        .map(|l| l.grey)
                        .max();
                    match paint {
                        Some(g) => [
                            g + noise / 2,
                            g + noise / 2,
                            g.saturating_sub(4) + noise / 2,
                        ],
                        None => [80 + noise, 80 + noise, 82 + noise],
                    }
                }
            };
            img.data[k..k + 3].copy_from_slice(&px);
        }
    }
    img
}

/// A white line of 0.15 m at `x(y)`.
fn white(x: &dyn Fn(f64) -> f64) -> Paint<'_> {
    Paint {
        x,
        width_m: 0.15,
        grey: 210,
        painted: &solid,
    }
}

/// The fit of line `name` if the pipeline stands behind it: seen in at least 3 windows.
/// (`vpt frames --lanes-out` and the real-image scoring draw every fit, a benchmark's
/// prediction; a fit from 2 windows is a guess these scenes do not hold the pipeline to.)
fn reported<'a>(p: &'a LanePipeline, name: &str) -> Option<&'a LineFit> {
    let k = p.config().lines.iter().position(|l| l.name == name)?;
    p.fits()[k].as_ref().filter(|f| f.windows_seen >= 3)
}

/// The worst lateral error of `fit` against `truth` over the view, metres.
fn worst_error(p: &LanePipeline, fit: &LineFit, truth: &dyn Fn(f64) -> f64) -> f64 {
    let v = p.view().config();
    (0..=20)
        .map(|k| v.near_m + (v.far_m - v.near_m) * f64::from(k) / 20.0)
        .map(|y| (fit.x_at(y) - truth(y)).abs())
        .fold(0.0, f64::max)
}

#[test]
fn an_off_centre_car_keeps_both_lines() {
    // The car drifts left of its lane's centre by 0.15 m a frame, to 1.2 m (its wheel on the
    // left line's paint); the lines stay where they are on the road.
    let mut p = pipeline();
    for k in 0..=8 {
        let d = 0.15 * f64::from(k);
        let (left, right) = (move |_: f64| -1.875 + d, move |_: f64| 1.875 + d);
        p.process(&frame(&[white(&left), white(&right)], None))
            .expect("frame");
        for (name, truth) in [("left", &left as &dyn Fn(f64) -> f64), ("right", &right)] {
            let f = reported(&p, name).unwrap_or_else(|| panic!("{d:.2} m off: {name} lost"));
            let e = worst_error(&p, f, truth);
            assert!(e < 0.15, "{d:.2} m off: {name} off by {e:.2} m: {f:?}");
        }
    }
}

/// Short marks (tar seams, 1.5 m of 0.15 m paint every 6 m) at `x_m` on the road.
fn seams(x: &dyn Fn(f64) -> f64) -> Paint<'_> {
    Paint {
        painted: &|y| y.rem_euclid(6.0) < 1.5,
        ..white(x)
    }
}

#[test]
fn an_off_centre_car_keeps_its_lines_beside_marks_where_centred_lines_would_be() {
    // The car drifts right of its lane's centre by 0.15 m a frame to 1.5 m and stays there.
    // Tar seams lie on the road 1.875 m either side of where it ends up: where a centred
    // car's lines start. The lines, seen the whole depth of the view, stay the lines; the
    // seams, seen in a quarter of it, do not take their place because they lie where the
    // lines were expected.
    let mut p = pipeline();
    let end = 1.5;
    for k in 0..=16 {
        let d = (0.15 * f64::from(k)).min(end);
        let (left, right) = (move |_: f64| -1.875 - d, move |_: f64| 1.875 - d);
        // The seams in the car's frame: on the road at the car's final place +- 1.875 m.
        let (sl, sr) = (
            move |_: f64| -1.875 + end - d,
            move |_: f64| 1.875 + end - d,
        );
        p.process(&frame(
            &[white(&left), white(&right), seams(&sl), seams(&sr)],
            None,
        ))
        .expect("frame");
        for (name, truth) in [("left", &left as &dyn Fn(f64) -> f64), ("right", &right)] {
            let f = reported(&p, name).unwrap_or_else(|| panic!("{d:.2} m off: {name} lost"));
            let e = worst_error(&p, f, truth);
            assert!(e < 0.15, "{d:.2} m off: {name} off by {e:.2} m: {f:?}");
        }
    }
}

#[test]
fn an_off_centre_car_finds_both_lines_from_the_start() {
    // Started up 0.7 m left of the lane's centre (within the 0.8 m start-up search of
    // culane-pipeline.ron, beyond the 0.6 m anchor it had before).
    let (left, right) = (|_: f64| -1.175, |_: f64| 2.575);
    let img = frame(&[white(&left), white(&right)], None);
    let mut p = pipeline();
    for k in 0..3 {
        p.process(&img).expect("frame");
        for (name, truth) in [("left", &left as &dyn Fn(f64) -> f64), ("right", &right)] {
            let f = reported(&p, name).unwrap_or_else(|| panic!("frame {k}: {name} lost"));
            let e = worst_error(&p, f, truth);
            assert!(e < 0.15, "frame {k}: {name} off by {e:.2} m: {f:?}");
        }
    }
}

#[test]
fn a_lane_change_hands_the_line_over() {
    // Lines every 3.75 m; the car moves right by 0.25 m a frame, over one whole lane: the
    // right line passes under it (never exactly under its axis) and becomes the left one.
    let mut p = pipeline();
    let mut both = 0;
    let steps = 15;
    for k in 0..=steps {
        let d = 3.75 * f64::from(k) / f64::from(steps);
        let xs = shifted(&[-5.625, -1.875, 1.875, 5.625, 9.375], d);
        let fs: Vec<Box<dyn Fn(f64) -> f64>> = xs
            .iter()
            .map(|&x| Box::new(move |_: f64| x) as Box<dyn Fn(f64) -> f64>)
            .collect();
        let paints: Vec<Paint> = fs.iter().map(|f| white(f.as_ref())).collect();
        p.process(&frame(&paints, None)).expect("frame");
        let (ego_left, ego_right) = ego_lines(&xs);
        let mut found = 0;
        for (name, want) in [("left", ego_left), ("right", ego_right)] {
            if let Some(f) = reported(&p, name) {
                // A line beside the car whose fit is another painted line (the neighbour
                // lane's) is as wrong as one on the asphalt: only the ego line is right.
                let e = worst_error(&p, f, &|_| want);
                assert!(
                    e < 0.2,
                    "offset {d:.2} m: {name} at {:.2} m, the ego line at {want:.2} m",
                    f.x_at(20.0)
                );
                found += 1;
            }
        }
        if found == 2 {
            both += 1;
        }
    }
    assert!(
        both >= 12,
        "both ego lines in only {both} of {} frames",
        steps + 1
    );
}

#[test]
fn a_widening_lane_keeps_its_right_line() {
    // At a junction the right line moves out by 0.15 m a frame, to 1.2 m beyond its place.
    let left = |_: f64| -1.875;
    let mut p = pipeline();
    for k in 0..=8 {
        let x = 1.875 + 0.15 * f64::from(k);
        let right = move |_: f64| x;
        p.process(&frame(&[white(&left), white(&right)], None))
            .expect("frame");
        let f = reported(&p, "right").unwrap_or_else(|| panic!("lost at {x:.2} m"));
        let e = worst_error(&p, f, &right);
        assert!(
            e < 0.15,
            "right line at {x:.2} m fitted {e:.2} m off: {f:?}"
        );
    }
}

#[test]
fn a_reflection_in_the_hood_does_not_bend_the_line() {
    // The hood mirrors the right line 0.15 m outside it, where the hood hides the road.
    let (left, right) = (|_: f64| -1.875, |_: f64| 1.875);
    let mirror = |_: f64| 2.025;
    let img = frame(&[white(&left), white(&right)], Some(&mirror));
    let mut p = pipeline();
    for _ in 0..3 {
        p.process(&img).expect("frame");
    }
    let f = reported(&p, "right").expect("right line");
    let e = worst_error(&p, f, &right);
    assert!(
        e < 0.05,
        "right line bent {e:.3} m towards the reflection: {f:?}"
    );
}

#[test]
fn a_curve_seen_in_three_windows_does_not_loop() {
    // A gentle right curve (3 km radius) whose worn, wavy paint (+-6 cm) is visible over only
    // the three nearest bands' ground, 11 m to 23 m.
    let curve = |y: f64| 1.875 + (y - 11.0).powi(2) / 6000.0;
    let wavy = move |y: f64| curve(y) + 0.06 * (y * std::f64::consts::TAU / 8.0).sin();
    let near = |y: f64| y < 23.0;
    let left = |_: f64| -1.875;
    let right = Paint {
        x: &wavy,
        width_m: 0.15,
        grey: 210,
        painted: &near,
    };
    let mut p = pipeline();
    for _ in 0..3 {
        p.process(&frame(&[white(&left), right_ref(&right)], None))
            .expect("frame");
        if let Some(f) = reported(&p, "right") {
            let e = worst_error(&p, f, &curve);
            assert!(
                e < 0.6,
                "a fit through three windows is {e:.2} m off the curve: {f:?}"
            );
        }
    }
}

/// The same paint again (a `Paint` is not `Clone`: it borrows closures).
fn right_ref<'a>(p: &'a Paint<'a>) -> Paint<'a> {
    Paint {
        x: p.x,
        width_m: p.width_m,
        grey: p.grey,
        painted: p.painted,
    }
}

#[test]
fn a_faint_line_beside_a_bright_kerb_is_the_line() {
    // The right line is faint (a few grey levels over the asphalt's texture); a bright kerb
    // runs 0.5 m beyond it. The ego line is the faint one.
    let (left, right, kerb) = (|_: f64| -1.875, |_: f64| 1.875, |_: f64| 2.375);
    let faint = Paint {
        x: &right,
        width_m: 0.15,
        grey: 100,
        painted: &solid,
    };
    let bright = Paint {
        x: &kerb,
        width_m: 0.15,
        grey: 230,
        painted: &solid,
    };
    let img = frame(&[white(&left), faint, bright], None);
    let mut p = pipeline();
    for k in 0..3 {
        p.process(&img).expect("frame");
        if let Some(f) = reported(&p, "right") {
            let e = worst_error(&p, f, &right);
            assert!(
                e < 0.15,
                "frame {k}: the right line fitted {e:.2} m off (on the kerb?): {f:?}"
            );
        }
    }
    assert!(reported(&p, "right").is_some(), "the faint line is found");
}

#[test]
fn a_line_beside_a_fence_stays_the_line_when_the_car_jumps_towards_the_fence() {
    // A fence's foot (bright, broken by posts: 1.6 m of every 2 m) runs 0.5 m outside the
    // left line. Between two frames the car moves 0.35 m to the left (CULane's labelled frames
    // are a second apart), so that the fence's foot lies where the left line was, 0.15 m from
    // its start position, and the line 0.35 m from it. The right line, seen clearly, says
    // where the left one is: a lane's width away (`partner_prior_m`; the scene is drawn and
    // seen through the same camera, so the two lines are parallel in its view). With
    // `partner_prior_m: None` the fence keeps the left line's place (0.48 m off, measured).
    let foot = |y: f64| y.rem_euclid(2.0) < 1.6;
    let mut p = pipeline();
    for k in 0..6 {
        let d = if k == 0 { 0.0 } else { 0.35 };
        let (left, right, fence) = (
            move |_: f64| -1.875 + d,
            move |_: f64| 1.875 + d,
            move |_: f64| -2.375 + d,
        );
        let fence_foot = Paint {
            x: &fence,
            width_m: 0.15,
            grey: 200,
            painted: &foot,
        };
        p.process(&frame(&[white(&left), white(&right), fence_foot], None))
            .expect("frame");
        // One frame to notice.
        if k < 2 {
            continue;
        }
        for (name, truth) in [("left", &left as &dyn Fn(f64) -> f64), ("right", &right)] {
            let f = reported(&p, name).unwrap_or_else(|| panic!("frame {k}: {name} lost"));
            let e = worst_error(&p, f, truth);
            assert!(
                e < 0.15,
                "frame {k}: {name} off by {e:.2} m (on the fence?): {f:?}"
            );
        }
    }
}

/// The left line, solid, with a wall's foot 0.45 m outside it (solid too) if `wall`, and
/// marks painted where `inner` says 0.5 m inside it; no right line, so that nothing places the
/// left line a lane's width from another. `d`: how far the car is left of where it started,
/// metres.
fn left_line_scene(
    d: f64,
    wall: bool,
    inner: Option<&dyn Fn(f64) -> bool>,
) -> (Rgb, impl Fn(f64) -> f64) {
    let (left, foot, mark) = (
        move |_: f64| -1.875 + d,
        move |_: f64| -2.325 + d,
        move |_: f64| -1.375 + d,
    );
    let mut lines = vec![white(&left)];
    if wall {
        lines.push(Paint {
            x: &foot,
            width_m: 0.15,
            grey: 200,
            painted: &solid,
        });
    }
    if let Some(painted) = inner {
        lines.push(Paint {
            x: &mark,
            width_m: 0.15,
            grey: 210,
            painted,
        });
    }
    (frame(&lines, None), left)
}

#[test]
fn a_line_whose_windows_slipped_onto_a_walls_foot_goes_back_to_the_paint() {
    // Between the first frame and the next the car moves 0.45 m to the left (two seconds
    // between frames, a curve), so that the wall's foot lies where the windows were, and then
    // stands still. The foot is seen along the whole view, as the paint is: the windows find it
    // every frame and keep it (`inner_line: None`: 0.55 m off in every frame, measured). The
    // ego line is the innermost solid line (`Consensus::inner_line`).
    let mut p = pipeline();
    for k in 0..6 {
        let (img, left) = left_line_scene(if k == 0 { 0.0 } else { 0.45 }, true, None);
        p.process(&img).expect("frame");
        if k < 2 {
            continue;
        }
        let f = reported(&p, "left").unwrap_or_else(|| panic!("frame {k}: the left line lost"));
        let e = worst_error(&p, f, &left);
        assert!(
            e < 0.15,
            "frame {k}: left off by {e:.2} m (on the foot?): {f:?}"
        );
    }
}

#[test]
fn a_solid_line_keeps_its_place_beside_short_marks_nearer_the_car() {
    // Inside the left line, 0.5 m nearer the car, short marks (1.5 m of every 6 m): seen in a
    // quarter of the rows the line is seen in, they are no line, and the line stays.
    let marks = |y: f64| y.rem_euclid(6.0) < 1.5;
    let mut p = pipeline();
    for k in 0..4 {
        let (img, left) = left_line_scene(0.0, false, Some(&marks));
        p.process(&img).expect("frame");
        let f = reported(&p, "left").unwrap_or_else(|| panic!("frame {k}: the left line lost"));
        let e = worst_error(&p, f, &left);
        assert!(
            e < 0.15,
            "frame {k}: left off by {e:.2} m (on the marks?): {f:?}"
        );
    }
}
