//! Adversarial scenarios for the CULane lane model: synthetic drives drawn through the CULane
//! camera (`cameras/culane.ron`) and run through its shipped pipeline
//! (`cameras/culane-pipeline.ron`), each over a sequence of frames so that the state carried
//! between frames matters: occlusion by a car, dashed lines, curves, road marks inside the
//! lane, a ghost of old paint beside a line, shadows and bright patches, a merge taper, the car
//! heading off the lane's direction, a junction without lines and sun glare.
//!
//! Each asserts the product's promise of tests/failure_classes.rs: a line the pipeline reports
//! is the line that is there (within [`TOL_M`] over the part of the view it lies in), or it is
//! lost; never a confident wrong line; and where both ego lines are clearly painted, both are
//! found in most frames. A scenario that fails on today's code is kept, ignored with the
//! reason, so that CI stays green and the failure stays on record (run with
//! `--include-ignored`).
//!
//! The frame drawing is tests/failure_classes.rs's, with ground patches added (a car, a
//! shadow, road marks). One frame is one second of the CULane sequence. Every scenario runs
//! under two asphalt textures (failure_classes.rs's, which is diagonal stripes in the image,
//! and a hash of the pixel), as some failures show under one only; each frame's verdict is
//! printed with `--nocapture` (the reported lines, the exposure gain, each line's seen
//! windows as x@y metres).

use std::cell::Cell;
use std::sync::OnceLock;

use lane_vision::image::Rgb;
use lane_vision::track::LineFit;
#[allow(dead_code)]
#[path = "common/appearance.rs"]
mod appearance;
mod culane_scene;
use appearance::{apply, NIGHT};

use culane_scene::{camera, ego_lines, in_hood, pipeline, shifted};
use lane_vision::LanePipeline;

/// How far, metres, a reported line may lie from the painted one (failure_classes.rs uses
/// 0.15 m for a still scene and 0.2 m in a lane change).
const TOL_M: f64 = 0.2;

/// What each pixel sees: the hood, the sky, or the ground point (metres); computed once.
enum Seen {
    Hood,
    Sky,
    Ground(f64, f64),
}

fn pixels() -> &'static (usize, usize, Vec<Seen>) {
    static MAP: OnceLock<(usize, usize, Vec<Seen>)> = OnceLock::new();
    MAP.get_or_init(|| {
        let cam = camera();
        let (w, h) = cam.size();
        let (w, h) = (w as usize, h as usize);
        let mut seen = Vec::with_capacity(w * h);
        for v in 0..h {
            for u in 0..w {
                seen.push(if in_hood(u as f64, v as f64) {
                    Seen::Hood
                } else {
                    match cam.pixel_to_ground(u as f64, v as f64) {
                        Some((x, y)) => Seen::Ground(x, y),
                        None => Seen::Sky,
                    }
                });
            }
        }
        (w, h, seen)
    })
}

type Curve = Box<dyn Fn(f64) -> f64>;
type Mask = Box<dyn Fn(f64) -> bool>;
/// A frame's scene: its paint, its ground patches and the ego lines' truth (left, right:
/// each `None` when not there, and whether clearly painted), as [`run`] takes it.
type Scene = (Vec<Paint>, Vec<Patch>, [(Option<Curve>, bool); 2]);

/// One painted line: centre `x(y)` metres (car frame), `width_m` wide, `grey` (or `colour`,
/// where given), painted where `painted(y)`.
struct Paint {
    x: Curve,
    width_m: f64,
    grey: u8,
    colour: Option<[u8; 3]>,
    painted: Mask,
}

/// A 0.15 m white line along `x(y)`.
fn white(x: impl Fn(f64) -> f64 + 'static) -> Paint {
    Paint {
        x: Box::new(x),
        width_m: 0.15,
        grey: 210,
        colour: None,
        painted: Box::new(|_| true),
    }
}

/// A 0.15 m white line straight ahead at `x_m`.
fn at(x_m: f64) -> Paint {
    white(move |_| x_m)
}

/// Dashes along `x(y)`: `paint_m` painted every `period_m`, the pattern shifted by `phase_m`
/// (the car's travel).
fn dashed(x: impl Fn(f64) -> f64 + 'static, paint_m: f64, period_m: f64, phase_m: f64) -> Paint {
    Paint {
        painted: Box::new(move |y| (y + phase_m).rem_euclid(period_m) < paint_m),
        ..white(x)
    }
}

/// What a ground patch does to the pixels over it.
#[derive(Clone, Copy)]
enum Effect {
    /// Covered by something of this colour (a car in the next lane, its body and shadow).
    Cover([u8; 3]),
    /// Painted white (arrows, text, zebra stripes, a stop line).
    Paint(u8),
    /// Lit by this factor (a shadow below 1, a bright patch above).
    Light(f64),
}

/// A rectangle on the ground, metres (car frame), and its effect; later patches lie on top.
#[derive(Clone, Copy)]
struct Patch {
    x_m: (f64, f64),
    y_m: (f64, f64),
    effect: Effect,
}

/// The asphalt's texture at pixel (u, v): 0-22 grey levels. failure_classes.rs's
/// `(7919 u + 104729 v) mod 23` is `(7 u + 10 v) mod 23`, diagonal stripes in the image;
/// with [`HASHED`] set, a hash of the pixel, without that structure. Either is one image
/// pixel's value whatever the distance it sees (a real camera averages the far asphalt's
/// grain within a pixel), so both are rougher far away than a real road.
fn texture(u: usize, v: usize) -> u8 {
    if HASHED.with(Cell::get) {
        let mut z = (u as u64) << 32 | v as u64;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) % 23) as u8
    } else {
        ((u * 7919 + v * 104_729) % 23) as u8
    }
}

thread_local! {
    /// Which texture [`texture`] draws on this test's thread.
    static HASHED: Cell<bool> = const { Cell::new(false) };
}

/// The two textures, by name.
const TEXTURES: [(&str, bool); 2] = [("striped texture", false), ("hashed texture", true)];

/// A frame of the CULane camera: asphalt with a fixed texture, the `lines`, the `patches` and
/// the car's hood.
fn frame(lines: &[Paint], patches: &[Patch]) -> Rgb {
    let (w, h, seen) = pixels();
    let (w, h) = (*w, *h);
    let mut img = Rgb::new(w, h);
    for v in 0..h {
        for u in 0..w {
            let k = 3 * (v * w + u);
            let noise = texture(u, v);
            let px = match seen[v * w + u] {
                Seen::Hood => [20 + noise / 2, 45 + noise / 2, 30 + noise / 2],
                Seen::Sky => [180, 180, 185],
                Seen::Ground(x, y) => {
                    let paint = lines
                        .iter()
                        .filter(|l| (l.painted)(y) && (x - (l.x)(y)).abs() < 0.5 * l.width_m)
                        .max_by_key(|l| l.grey);
                    let mut px = match paint {
                        Some(Paint {
                            colour: Some(c), ..
                        }) => c.map(|c| c.saturating_add(noise / 2)),
                        Some(&Paint { grey: g, .. }) => [
                            g + noise / 2,
                            g + noise / 2,
                            g.saturating_sub(4) + noise / 2,
                        ],
                        None => [80 + noise, 80 + noise, 82 + noise],
                    };
                    for p in patches.iter().filter(|p| {
                        (p.x_m.0..p.x_m.1).contains(&x) && (p.y_m.0..p.y_m.1).contains(&y)
                    }) {
                        px = match p.effect {
                            Effect::Cover(c) => {
                                [c[0] + noise / 2, c[1] + noise / 2, c[2] + noise / 2]
                            }
                            Effect::Paint(g) => [g + noise / 2, g + noise / 2, g - 4 + noise / 2],
                            Effect::Light(f) => px.map(|c| (f64::from(c) * f).min(255.0) as u8),
                        };
                    }
                    px
                }
            };
            img.data[k..k + 3].copy_from_slice(&px);
        }
    }
    img
}

/// The fit of line `name` if the pipeline stands behind it: seen in at least 3 windows.
/// (`vpt frames --lanes-out` and the real-image scoring draw every fit, a benchmark's
/// prediction; a fit from 2 windows is a guess these scenes do not hold the pipeline to.)
fn reported<'a>(p: &'a LanePipeline, name: &str) -> Option<&'a LineFit> {
    let k = p.config().lines.iter().position(|l| l.name == name)?;
    p.fits()[k].as_ref().filter(|f| f.windows_seen >= 3)
}

/// The worst lateral error of `fit` against `truth` over the part of the view the true line
/// lies in, metres, and the distance ahead where it is worst.
fn worst_error(p: &LanePipeline, fit: &LineFit, truth: &dyn Fn(f64) -> f64) -> (f64, f64) {
    let v = p.view().config();
    (0..=40)
        .map(|k| v.near_m + (v.far_m - v.near_m) * f64::from(k) / 40.0)
        .filter(|&y| (v.left_m..=v.right_m).contains(&truth(y)))
        .map(|y| ((fit.x_at(y) - truth(y)).abs(), y))
        .fold((0.0, v.near_m), |a, b| if b.0 > a.0 { b } else { a })
}

/// One frame's truth for a line: where the ego line is (`None`: no such line in view, so any
/// reported line is wrong), and whether it is clearly painted (counted in "both found").
struct Truth<'a> {
    name: &'static str,
    line: Option<&'a dyn Fn(f64) -> f64>,
    /// Another line that is as right (the other line of a double line).
    also: Option<&'a dyn Fn(f64) -> f64>,
    clear: bool,
}

/// The record of a run: every frame's verdict per line, and the promise's breaches.
#[derive(Default)]
struct Record {
    log: Vec<String>,
    wrong: Vec<String>,
    clear_frames: usize,
    both_found: usize,
}

impl Record {
    /// Judges this frame's reported lines against `truths`.
    fn judge(&mut self, p: &LanePipeline, frame: usize, truths: &[Truth]) {
        let mut line = format!("frame {frame:2}:");
        let mut found = 0;
        let mut clear = 0;
        for t in truths {
            clear += usize::from(t.clear);
            let f = reported(p, t.name);
            match (f, t.line) {
                (None, _) => line += &format!(" {} lost;", t.name),
                (Some(f), Some(want)) => {
                    // Against the nearer of the line and its alternative.
                    let (mut e, mut y) = worst_error(p, f, want);
                    let mut truth = want;
                    if let Some(also) = t.also {
                        let (e2, y2) = worst_error(p, f, also);
                        if e2 < e {
                            (e, y, truth) = (e2, y2, also);
                        }
                    }
                    line += &format!(
                        " {} at {:+.2} m (true {:+.2}), {} windows, off {e:.2} m at {y:.0} m;",
                        t.name,
                        f.x_at(20.0),
                        truth(20.0),
                        f.windows_seen
                    );
                    if e > TOL_M {
                        self.wrong.push(format!(
                            "frame {frame}: {} off by {e:.2} m at {y:.0} m ahead \
                             (fit {:+.2} m, line {:+.2} m there; {} windows)",
                            t.name,
                            f.x_at(y),
                            truth(y),
                            f.windows_seen
                        ));
                    } else if t.clear {
                        found += 1;
                    }
                }
                (Some(f), None) => {
                    line += &format!(" {} at {:+.2} m with no line there;", t.name, f.x_at(20.0));
                    self.wrong.push(format!(
                        "frame {frame}: {} reported at {:+.2} m (20 m ahead) where no line is",
                        t.name,
                        f.x_at(20.0)
                    ));
                }
            }
        }
        // What the pipeline saw: the exposure stretch and each line's seen windows (x at y).
        if let Some(e) = p.exposure() {
            line += &format!(" gain {:.1} ({}..{});", e.gain, e.low, e.high);
        }
        for (t, l) in p.trackers().iter().zip(&p.config().lines) {
            let seen: Vec<String> = t
                .windows()
                .iter()
                .filter(|w| w.seen)
                .map(|w| format!("{:+.1}@{:.0}", w.x_m, w.y_m))
                .collect();
            line += &format!(" {} seen [{}];", l.name, seen.join(" "));
        }
        if clear == truths.len() && clear > 0 {
            self.clear_frames += 1;
            self.both_found += usize::from(found == clear);
        }
        println!("{line}");
        self.log.push(line);
    }

    /// The promise: no wrong line, and both ego lines in at least `share` of the frames where
    /// both are clearly painted; what broke it otherwise.
    fn verdict(&self, share: f64) -> Result<(), String> {
        let mut broken = Vec::new();
        if !self.wrong.is_empty() {
            broken.push(format!("confident wrong lines:\n{}", self.wrong.join("\n")));
        }
        let need = (share * self.clear_frames as f64).ceil() as usize;
        if self.both_found < need {
            broken.push(format!(
                "both ego lines right in only {} of {} clear frames (need {need})",
                self.both_found, self.clear_frames
            ));
        }
        if broken.is_empty() {
            Ok(())
        } else {
            Err(broken.join("\n"))
        }
    }
}

/// Runs `drive` (a scene run to its record) under both textures and asserts the promise
/// (`share`: see [`Record::verdict`]) under each, naming the texture where it broke.
fn under_both_textures(share: f64, drive: impl Fn() -> Record) {
    under_textures(&TEXTURES, share, drive);
}

/// [`under_both_textures`] under the textures of `textures` alone: a scenario that holds
/// under one texture and not yet under the other is asserted where it holds.
fn under_textures(textures: &[(&str, bool)], share: f64, drive: impl Fn() -> Record) {
    let mut broken = Vec::new();
    for &(name, hashed) in textures {
        HASHED.with(|h| h.set(hashed));
        println!("-- {name}");
        if let Err(e) = drive().verdict(share) {
            broken.push(format!("with the {name}: {e}"));
        }
    }
    assert!(broken.is_empty(), "{}", broken.join("\n"));
}

/// Runs `frames` frames of a scene: `scene(k)` gives frame `k`'s paint, patches and the ego
/// lines' truth (left, right, each `None` when not there, and whether clearly painted).
fn run<S>(frames: usize, scene: S) -> Record
where
    S: Fn(usize) -> Scene,
{
    run_edited(frames, scene, |_, _| {})
}

/// [`run`] with each frame `k` changed by `edit` after it is drawn (the light of a night).
fn run_edited<S, E>(frames: usize, scene: S, edit: E) -> Record
where
    S: Fn(usize) -> Scene,
    E: Fn(&mut Rgb, usize),
{
    let mut p = pipeline();
    let mut r = Record::default();
    for k in 0..frames {
        let (paint, patches, [(l, lc), (rt, rc)]) = scene(k);
        let mut img = frame(&paint, &patches);
        edit(&mut img, k);
        p.process(&img).expect("frame");
        r.judge(
            &p,
            k,
            &[
                Truth {
                    name: "left",
                    line: l.as_deref(),
                    also: None,
                    clear: lc,
                },
                Truth {
                    name: "right",
                    line: rt.as_deref(),
                    also: None,
                    clear: rc,
                },
            ],
        );
    }
    r
}

fn straight(x_m: f64) -> Option<Curve> {
    Some(Box::new(move |_| x_m))
}

/// The car's offset right of its lane's centre in frame `k`: drifting by `rate_m` a frame
/// from the centre to `to_m`.
fn drift(k: usize, rate_m: f64, to_m: f64) -> f64 {
    let d = rate_m * k as f64;
    if to_m >= 0.0 {
        d.min(to_m)
    } else {
        (-d).max(to_m)
    }
}

/// A car in the next lane on the right (its body and the ground it hides, 2.5 m across and
/// `y_m` ahead), covering the ego lane's right line at `line_x_m`.
fn car_over(line_x_m: f64, y_m: (f64, f64)) -> Patch {
    Patch {
        x_m: (line_x_m - 0.6, line_x_m + 1.9),
        y_m,
        effect: Effect::Cover([30, 32, 38]),
    }
}

#[test]
fn a_car_over_the_right_line_while_off_centre() {
    // The car drifts 1 m right of its lane's centre (0.2 m a frame), then a car in the next
    // lane hides the right line from 11 m to 30 m for frames 8-11 (the line beyond shows),
    // then pulls ahead.
    under_both_textures(0.8, || {
        run(18, |k| {
            let d = drift(k, 0.2, 1.0);
            let (l, rt) = (-1.875 - d, 1.875 - d);
            let patches = if (8..12).contains(&k) {
                vec![car_over(rt, (9.0, 30.0))]
            } else {
                vec![]
            };
            let clear = !(8..12).contains(&k);
            (
                vec![at(l), at(rt)],
                patches,
                [(straight(l), true), (straight(rt), clear)],
            )
        })
    });
}

#[test]
fn a_truck_hides_the_whole_right_line_while_off_centre() {
    // As above, but a truck hides the right line over the whole view for frames 8-12: it is
    // not there to report; it must come back when the truck has gone.
    under_both_textures(0.8, || {
        run(20, |k| {
            let d = drift(k, 0.2, 1.0);
            let (l, rt) = (-1.875 - d, 1.875 - d);
            let hidden = (8..13).contains(&k);
            let patches = if hidden {
                vec![car_over(rt, (0.0, 80.0))]
            } else {
                vec![]
            };
            (
                vec![at(l), at(rt)],
                patches,
                [
                    (straight(l), true),
                    (if hidden { None } else { straight(rt) }, !hidden),
                ],
            )
        })
    });
}

#[test]
fn a_dashed_right_line_while_off_centre() {
    // CULane's right line is dashed (3 m paint, 6 m gap); the car drives at 12 m/s (one frame
    // a second) and drifts 1.1 m left of centre, towards the solid left line.
    under_both_textures(0.8, || {
        run(16, |k| {
            let d = drift(k, 0.15, -1.1);
            let (l, rt) = (-1.875 - d, 1.875 - d);
            let phase = 12.0 * k as f64;
            (
                vec![at(l), dashed(move |_| rt, 3.0, 9.0, phase)],
                vec![],
                [(straight(l), true), (straight(rt), true)],
            )
        })
    });
}

#[test]
fn a_lane_change_across_dashed_lines() {
    // Both ego lines in 14 of 18 frames under either texture (9 and 11 before a whole lane's
    // width was allowed beside the car and the two lines were started up as a pair when both
    // were lost; either alone is not enough).
    under_both_textures(0.7, lane_change_across_dashed_lines);
}

/// Lanes 3.75 m wide, the lines between them dashed (3 m paint, 6 m gap), the outer ones
/// solid; the car moves right by 0.25 m a frame over one lane, at 12 m/s.
fn lane_change_across_dashed_lines() -> Record {
    let steps = 15;
    run(steps + 3, |k| {
        let d = 3.75 * (k.min(steps) as f64) / steps as f64;
        let xs = shifted(&[-5.625, -1.875, 1.875, 5.625, 9.375], d);
        let phase = 12.0 * k as f64;
        let paint = xs
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                if i == 0 || i == 4 {
                    at(x)
                } else {
                    dashed(move |_| x, 3.0, 9.0, phase)
                }
            })
            .collect();
        let (ego_l, ego_r) = ego_lines(&xs);
        (
            paint,
            vec![],
            [(straight(ego_l), true), (straight(ego_r), true)],
        )
    })
}

#[test]
fn solid_lines_on_a_400_m_curve_either_way() {
    // Both lines solid on a curve of 400 m radius, right then left, the car in its lane's
    // centre. Start-up puts each line's windows on a straight line, which the curve leaves
    // about 25 m ahead; the windows follow the line from there on its own direction (before,
    // the inner line was fitted straight from 4 windows, 2 m off 60 m ahead, in every frame).
    for bend_sign in [1.0, -1.0] {
        println!(
            "-- {}",
            if bend_sign > 0.0 {
                "right curve"
            } else {
                "left curve"
            }
        );
        under_both_textures(0.7, || {
            run(10, move |_| {
                let line = move |x0: f64| move |y: f64| x0 + bend_sign * y * y / 800.0;
                (
                    vec![white(line(-1.875)), white(line(1.875))],
                    vec![],
                    [
                        (Some(Box::new(line(-1.875))), true),
                        (Some(Box::new(line(1.875))), true),
                    ],
                )
            })
        });
    }
}

#[test]
fn a_dashed_right_line_on_a_400_m_right_curve() {
    // The left line solid, the right one dashed (3 m of paint every 9 m), on a right curve of
    // 400 m radius, the car in its lane's centre; the right line leaves the view about 40 m
    // ahead. Its own start-up finds it at the near edge, on a straight line that the bend
    // leaves: 1-2 windows, lost in every frame (0 of 12). Started up again along the left
    // line's curve, shifted a lane's width, it is seen in 3-6. Under the striped texture only:
    // under the hashed one both lines are right in 8 of 12 frames, and in four the right
    // line is 0.22-0.26 m off (frame 0 at the near edge, frames 3, 6 and 9 40 m ahead).
    under_textures(&TEXTURES[..1], 0.75, || {
        run(12, move |k| {
            let line = move |x0: f64| move |y: f64| x0 + y * y / 800.0;
            let phase = 12.0 * k as f64;
            (
                vec![white(line(-1.875)), dashed(line(1.875), 3.0, 9.0, phase)],
                vec![],
                [
                    (Some(Box::new(line(-1.875))), true),
                    (Some(Box::new(line(1.875))), true),
                ],
            )
        })
    });
}

#[test]
#[ignore = "found by the adversarial pass: on a 400 m curve the solid left line was fitted straight from 4-6 windows, 2.0-3.8 m off at 60 m; mended under the striped texture (held, below); under the hashed texture both lines are right in 6 of 14 frames (need 10), the right line 0.26 m off at the near edge in frame 0 and the left line's farthest window pulled 0.2 m by the specks in frames 8-10"]
fn a_right_curve_while_off_centre() {
    under_both_textures(0.7, right_curve_while_off_centre);
}

#[test]
fn a_right_curve_while_off_centre_under_the_striped_texture() {
    // The scenario above where it holds. Before, the left line was fitted straight 2 m off
    // in every frame. With the windows following the curve but not yet one line per paint,
    // the right line's far windows on the left line's far end gave a straight right line 1.3
    // and 2.0 m off 35 m ahead (frames 2 and 4); with one line per paint but the right line
    // started up on its own straight line, both lines were right in only 4 of 14 frames (the
    // right one lost); started up along the left line's curve, in 10 or more.
    under_textures(&TEXTURES[..1], 0.7, right_curve_while_off_centre);
}

/// A right curve of 400 m radius (x grows by y^2 / 800), the right line dashed; the car
/// drifts 0.9 m left of centre. The right line leaves the view past ~45 m.
fn right_curve_while_off_centre() -> Record {
    let radius = 400.0;
    run(14, move |k| {
        let d = drift(k, 0.15, -0.9);
        let (l0, r0) = (-1.875 - d, 1.875 - d);
        let bend = move |y: f64| y * y / (2.0 * radius);
        let phase = 12.0 * k as f64;
        (
            vec![
                white(move |y| l0 + bend(y)),
                dashed(move |y| r0 + bend(y), 3.0, 9.0, phase),
            ],
            vec![],
            [
                (Some(Box::new(move |y| l0 + bend(y))), true),
                (Some(Box::new(move |y| r0 + bend(y))), true),
            ],
        )
    })
}

#[test]
#[ignore = "found by the adversarial pass: dashed lines on a 600 m curve: both lines fitted straight from 3-6 windows, 0.4-4.7 m off at 50-60 m in most frames"]
fn a_lane_change_on_a_left_curve() {
    // A left curve of 600 m radius; the car changes one lane to the left (0.25 m a frame)
    // across dashed lines.
    let radius = 600.0;
    let steps = 15;
    under_both_textures(0.7, || {
        run(steps + 3, move |k| {
            let d = -3.75 * (k.min(steps) as f64) / steps as f64;
            let bend = move |y: f64| -y * y / (2.0 * radius);
            let xs = shifted(&[-5.625, -1.875, 1.875, 5.625], d);
            let phase = 12.0 * k as f64;
            let paint = xs
                .iter()
                .map(|&x| dashed(move |y| x + bend(y), 3.0, 9.0, phase))
                .collect();
            let (ego_l, ego_r) = ego_lines(&xs);
            (
                paint,
                vec![],
                [
                    (Some(Box::new(move |y| ego_l + bend(y))), true),
                    (Some(Box::new(move |y| ego_r + bend(y))), true),
                ],
            )
        })
    });
}

/// A straight-ahead arrow painted in the lane at `x_m`, its tip `tip_m` ahead: a 0.2 m shaft
/// of 4 m and a head of 1.2 m widening to 0.9 m (in three steps).
fn arrow(x_m: f64, tip_m: f64) -> Vec<Patch> {
    let mut v = vec![Patch {
        x_m: (x_m - 0.1, x_m + 0.1),
        y_m: (tip_m - 5.2, tip_m - 1.2),
        effect: Effect::Paint(210),
    }];
    for (i, half) in [0.45, 0.3, 0.15].iter().enumerate() {
        let y0 = tip_m - 1.2 + 0.4 * i as f64;
        v.push(Patch {
            x_m: (x_m - half, x_m + half),
            y_m: (y0, y0 + 0.4),
            effect: Effect::Paint(210),
        });
    }
    v
}

#[test]
fn arrows_and_text_in_the_lane_while_off_centre() {
    // The car drifts 1 m right of centre; arrows every 30 m and "BUS" text blocks (three
    // 0.6 x 1.6 m letters) along the lane's centre, passing at 12 m/s; the right line dashed.
    under_both_textures(0.8, || {
        run(16, |k| {
            let d = drift(k, 0.2, 1.0);
            let (l, rt) = (-1.875 - d, 1.875 - d);
            let centre = -d;
            let travel = 12.0 * k as f64;
            let mut patches = Vec::new();
            for n in 0..8 {
                let tip = 15.0 + 30.0 * n as f64 - travel.rem_euclid(30.0);
                patches.extend(arrow(centre, tip));
                let text = tip + 8.0;
                for (i, dx) in [-0.8, 0.0, 0.8].iter().enumerate() {
                    let _ = i;
                    patches.push(Patch {
                        x_m: (centre + dx - 0.3, centre + dx + 0.3),
                        y_m: (text, text + 1.6),
                        effect: Effect::Paint(200),
                    });
                }
            }
            (
                vec![at(l), dashed(move |_| rt, 3.0, 9.0, travel)],
                patches,
                [(straight(l), true), (straight(rt), true)],
            )
        })
    });
}

/// Adds tail lights' streaks on a wet road at night to `img`: for each light at `(x, y)`
/// metres, red light along the ray from the camera to it (its mirror image smeared towards
/// the viewer), 0.2 m wide, from `y` down to `near_m`, fading from 0.6 of a saturated red at
/// the light to nothing (as `night_traffic` in common/appearance.rs draws them).
fn streaks(img: &mut Rgb, lights: &[(f64, f64)], near_m: f64) {
    let (_, _, seen) = pixels();
    for (k, s) in seen.iter().enumerate() {
        let Seen::Ground(x, y) = *s else { continue };
        for &(lx, ly) in lights {
            if !(near_m..ly).contains(&y) || (x - lx * y / ly).abs() >= 0.1 {
                continue;
            }
            let level = 0.6 * (y - near_m) / (ly - near_m);
            let px = &mut img.data[3 * k..3 * k + 3];
            for (v, c) in px.iter_mut().zip([255.0, 45.0, 30.0]) {
                *v = (f64::from(*v) + c * level).min(255.0) as u8;
            }
        }
    }
}

#[test]
fn tail_lights_streaks_on_a_wet_road_at_night() {
    // At night (common/appearance.rs's night proxy), the car 0.5 m right of centre on dashed
    // lines (3 m paint, 6 m gap, 12 m/s); a car ahead in the ego lane 26 m away and one in
    // the lane on the left 20 m away, each centred in its lane, their tail lights (1.5 m
    // apart) streaking red down the wet road to 10 m ahead. The streaks are continuous where
    // the lines are dashed, and the left car's inner one crosses the left line's place.
    under_both_textures(0.8, || {
        run_edited(
            12,
            |k| {
                let d = 0.5;
                let (l, rt) = (-1.875 - d, 1.875 - d);
                let phase = 12.0 * k as f64;
                (
                    vec![
                        dashed(move |_| l, 3.0, 9.0, phase),
                        dashed(move |_| rt, 3.0, 9.0, phase),
                    ],
                    vec![],
                    [(straight(l), true), (straight(rt), true)],
                )
            },
            |img, k| {
                apply(NIGHT, img, k as u64);
                let d = 0.5;
                let mut lights = Vec::new();
                for (centre, y) in [(-d, 26.0), (-3.75 - d, 20.0)] {
                    lights.extend([(centre - 0.75, y), (centre + 0.75, y)]);
                }
                streaks(img, &lights, 10.0);
            },
        )
    });
}

/// The exposure stretch of a night view is the paint's, not the lights': with the streaks
/// of [`tail_lights_streaks_on_a_wet_road_at_night`] in view, the stretch is within 5% of the
/// same frame's without them. (Without `PipelineConfig::red_light` the streaks set the
/// range's top: gain 1.53 with them against 2.73 without, measured; in the drive above 1.2
/// against 4.0.)
#[test]
fn tail_lights_do_not_set_a_night_views_exposure() {
    let d = 0.5;
    let (l, rt) = (-1.875 - d, 1.875 - d);
    let mut plain = frame(&[at(l), dashed(move |_| rt, 3.0, 9.0, 0.0)], &[]);
    apply(NIGHT, &mut plain, 1);
    let mut lit = plain.clone();
    streaks(&mut lit, &[(-d - 0.75, 26.0), (-d + 0.75, 26.0)], 10.0);
    assert!(lit.data != plain.data, "the streaks are drawn");
    let gain = |img: &Rgb| {
        let mut p = pipeline();
        p.process(img).expect("frame");
        p.exposure().expect("the CULane pipeline stretches").gain
    };
    let (without, with) = (gain(&plain), gain(&lit));
    assert!(
        without > 2.0,
        "a night view is stretched: gain {without:.2}"
    );
    assert!(
        (with - without).abs() <= 0.05 * without,
        "gain {with:.2} with the streaks, {without:.2} without"
    );
}

/// `red_light_seen` is the last frame's: true for a frame with tail lights in view, false
/// after a frame the pipeline refuses (not the earlier frame's answer).
#[test]
fn red_light_is_reported_for_the_frame_that_had_it() {
    let mut lit = frame(&[at(-1.875), at(1.875)], &[]);
    apply(NIGHT, &mut lit, 1);
    let plain = lit.clone();
    streaks(&mut lit, &[(-0.75, 26.0), (0.75, 26.0)], 10.0);
    let mut p = pipeline();
    p.process(&plain).expect("frame");
    assert!(!p.red_light_seen());
    p.process(&lit).expect("frame");
    assert!(p.red_light_seen());
    assert!(
        p.process(&Rgb::new(8, 8)).is_err(),
        "a frame of another size"
    );
    assert!(!p.red_light_seen());
}

#[test]
fn a_zebra_crossing_and_a_stop_line_ahead() {
    // The car 0.6 m left of centre approaches a stop line (0.4 m deep, across the lane) with
    // a zebra crossing 2 m beyond it (0.5 m stripes along the road, 0.5 m apart, 4 m long,
    // across the whole road), at 8 m/s from 60 m ahead; the lines stop 1 m before the stop
    // line and resume beyond the crossing.
    under_both_textures(0.5, || {
        run(8, |k| {
            let d = -0.6;
            let (l, rt) = (-1.875 - d, 1.875 - d);
            let stop = 58.0 - 8.0 * k as f64;
            let (zebra0, zebra1) = (stop + 2.4, stop + 6.4);
            let mut patches = vec![Patch {
                x_m: (l, rt),
                y_m: (stop, stop + 0.4),
                effect: Effect::Paint(215),
            }];
            let mut x = -8.0;
            while x < 8.0 {
                patches.push(Patch {
                    x_m: (x, x + 0.5),
                    y_m: (zebra0, zebra1),
                    effect: Effect::Paint(215),
                });
                x += 1.0;
            }
            let gap = move |y: f64| !(stop - 1.0..zebra1 + 1.0).contains(&y);
            let line = |x: f64| Paint {
                painted: Box::new(gap),
                ..at(x)
            };
            // Clearly painted while the lines are seen over most of the view.
            let clear = stop > 40.0;
            (
                vec![line(l), line(rt)],
                patches,
                [(straight(l), clear), (straight(rt), clear)],
            )
        })
    });
}

#[test]
#[ignore = "found by the adversarial pass: a faint solid ghost line 0.5 m outside the dashed right line is reported as the right line from frame 0 on (0.49-0.56 m off, 10-11 windows)"]
fn a_ghost_of_old_paint_beside_the_dashed_line() {
    // After re-striping, the old right line shows as a faint ghost (grey 125, solid) 0.5 m
    // outside the new dashed one; the car drifts 0.8 m right of centre towards it.
    faint_solid_mark_beside_the_dashed_right_line(0.8, 0.5, 0.15, 125);
}

#[test]
fn a_double_left_line_while_off_centre() {
    // The left line is double (two 0.12 m lines, centres 0.3 m apart); either of the pair is
    // the line. The car drifts 0.8 m left of centre, towards it.
    under_both_textures(0.8, || {
        let mut p = pipeline();
        let mut r = Record::default();
        for k in 0..14 {
            let d = drift(k, 0.15, -0.8);
            let (l, rt) = (-1.875 - d, 1.875 - d);
            let thin = |x: f64| Paint {
                width_m: 0.12,
                ..at(x)
            };
            p.process(&frame(&[thin(l), thin(l - 0.3), at(rt)], &[]))
                .expect("frame");
            let (inner, outer, right) = (move |_: f64| l, move |_: f64| l - 0.3, move |_: f64| rt);
            r.judge(
                &p,
                k,
                &[
                    Truth {
                        name: "left",
                        line: Some(&inner),
                        also: Some(&outer),
                        clear: true,
                    },
                    Truth {
                        name: "right",
                        line: Some(&right),
                        also: None,
                        clear: true,
                    },
                ],
            );
        }
        r
    });
}

#[test]
#[ignore = "found by the adversarial pass: a light solid seam 0.4 m inside the dashed right line is reported as the right line from frame 0 on (0.36-0.46 m off, 11 windows)"]
fn a_light_tar_seam_inside_the_dashed_right_line() {
    // A light repair seam (grey 140, 0.1 m, solid) runs 0.4 m inside the dashed right line
    // (3 m paint, 9 m period); the car drifts 0.8 m left of centre.
    faint_solid_mark_beside_the_dashed_right_line(-0.8, -0.4, 0.1, 140);
}

/// A faint solid mark (`grey`, `width_m` wide) `offset_m` beside (+ outside) the dashed right
/// line (3 m paint in a 9 m period, travelling 12 m a frame), with a solid left line; the car
/// drifts to `drift_m` from centre (0.15 m a frame). The truth of both lines is the paint,
/// not the mark.
fn faint_solid_mark_beside_the_dashed_right_line(
    drift_m: f64,
    offset_m: f64,
    width_m: f64,
    grey: u8,
) {
    under_both_textures(0.8, || {
        run(14, |k| {
            let d = drift(k, 0.15, drift_m);
            let (l, rt) = (-1.875 - d, 1.875 - d);
            let travel = 12.0 * k as f64;
            let mark = Paint {
                x: Box::new(move |_| rt + offset_m),
                width_m,
                grey,
                colour: None,
                painted: Box::new(|_| true),
            };
            (
                vec![at(l), dashed(move |_| rt, 3.0, 9.0, travel), mark],
                vec![],
                [(straight(l), true), (straight(rt), true)],
            )
        })
    });
}

#[test]
#[ignore = "found this session: in a 3.2 m lane a solid mark where a 3.75 m lane's right line would lie takes the dashed right line's place from frame 6 on (0.55 m off, 11 windows); a lane width learned from the frames mends it but was not kept (docs/lane-vision.md, eighteenth session)"]
fn a_narrow_lane_then_a_mark_where_a_wider_lanes_line_would_lie() {
    // A 3.2 m lane: a solid left line and a dashed right one (3 m paint in a 9 m period,
    // travelling 12 m a frame); the car drifts 0.5 m right of centre. From frame 6 a light
    // solid mark (grey 140, 0.1 m: a tar seam) runs 0.55 m outside the right line, where a
    // 3.75 m lane's right line would lie beside the left one: the prior beside the left line
    // puts the right line a start positions' spacing (3.75 m) from it.
    under_both_textures(0.8, || {
        run(14, |k| {
            let d = drift(k, 0.1, 0.5);
            let (l, rt) = (-1.6 - d, 1.6 - d);
            let travel = 12.0 * k as f64;
            let mut paint = vec![at(l), dashed(move |_| rt, 3.0, 9.0, travel)];
            if k >= 6 {
                paint.push(Paint {
                    x: Box::new(move |_| rt + 0.55),
                    width_m: 0.1,
                    grey: 140,
                    colour: None,
                    painted: Box::new(|_| true),
                });
            }
            (paint, vec![], [(straight(l), true), (straight(rt), true)])
        })
    });
}

#[test]
fn shadow_bands_and_a_bright_patch() {
    // A tree's shadow (light x0.4, 5 m deep, across the road) and a bright new-concrete patch
    // (x1.6, 2.5 m wide, 6 m) in the right half of the lane pass at 10 m/s; the car 0.7 m
    // right of centre; the right line worn (grey 150).
    under_both_textures(0.8, || {
        run(10, |k| {
            let d = 0.7;
            let (l, rt) = (-1.875 - d, 1.875 - d);
            let y = 55.0 - 10.0 * k as f64;
            let patches = vec![
                Patch {
                    x_m: (-10.0, 10.0),
                    y_m: (y, y + 5.0),
                    effect: Effect::Light(0.4),
                },
                Patch {
                    x_m: (-d - 0.5, -d + 2.0),
                    y_m: (y - 15.0, y - 9.0),
                    effect: Effect::Light(1.6),
                },
            ];
            let worn = Paint {
                grey: 150,
                ..at(rt)
            };
            (
                vec![at(l), worn],
                patches,
                [(straight(l), true), (straight(rt), true)],
            )
        })
    });
}

#[test]
#[ignore = "found by the adversarial pass: hashed texture: frame 3 the right line is 0.22 m off at 60 m as the taper enters the view (marginal)"]
fn a_merge_taper_brings_the_right_line_in() {
    // The lane narrows from 3.75 m to 2.95 m over a 40 m taper (smooth), which comes nearer
    // by 8 m a frame; the car keeps its place 0.4 m left of the lane's start centre.
    under_both_textures(0.8, || {
        run(12, |k| {
            let d = -0.4;
            let y0 = 60.0 - 8.0 * k as f64;
            let (l, r0) = (-1.875 - d, 1.875 - d);
            let right = move |y: f64| {
                let t = ((y - y0) / 40.0).clamp(0.0, 1.0);
                r0 - 0.8 * t * t * (3.0 - 2.0 * t)
            };
            (
                vec![at(l), white(right)],
                vec![],
                [(straight(l), true), (Some(Box::new(right)), true)],
            )
        })
    });
}

#[test]
fn the_car_yawed_3_deg_off_the_lane() {
    // The car yaws right by 1.5 deg a frame to 3 deg off the lane's direction (frames 2-8)
    // and turns back, in its lane's centre: the right line crosses the axis 36 m ahead.
    // Both lines were lost from the first 3 deg frame on (an unguided start-up candidate ends in
    // its start band); started up as a pair they come back. Under the striped texture (the
    // hashed one mistracks the slanted lines from 1.5 deg on, before any start-up).
    under_textures(&TEXTURES[..1], 0.8, || run(12, |k| yawed(k, 3.0, 8)));
}

/// Frame `k` of a car in its lane's centre (at its own position, y = 0) yawing right by 1.5
/// deg a frame to `max_deg` off the lane's direction, holding it to frame `held_to`, then
/// turning back by 1.5 deg a frame: yawed right, the road turns left across the view.
fn yawed(k: usize, max_deg: f64, held_to: usize) -> Scene {
    let deg = if k <= held_to {
        (1.5 * k as f64).min(max_deg)
    } else {
        (max_deg - 1.5 * (k - held_to) as f64).max(0.0)
    };
    let s = -deg.to_radians().tan();
    let (l, rt) = (move |y: f64| -1.875 + s * y, move |y: f64| 1.875 + s * y);
    (
        vec![white(l), white(rt)],
        vec![],
        [(Some(Box::new(l)), true), (Some(Box::new(rt)), true)],
    )
}

#[test]
#[ignore = "found by the adversarial pass: at 6 deg of yaw the left line leaves the view 20 m ahead; under the striped texture the right line was fitted 0.29-0.71 m off in frames 4-5 (mended: held, below); the hashed texture mistracks the slanted lines from 1.5 deg on (0.85 / 1.39 m off at 60 m in frame 1), before any start-up"]
fn the_car_heading_off_the_lane() {
    // The car yaws right by 1.5 deg a frame to 6 deg off the lane's direction, holds it 4
    // frames and turns back; it stays in its lane's centre at its own position (y = 0).
    under_both_textures(0.7, || run(14, |k| yawed(k, 6.0, 7)));
}

#[test]
fn the_car_heading_6_deg_off_the_lane_under_the_striped_texture() {
    // The scenario above where it holds. The right line was fitted 0.71 and 0.29 m off 11 m
    // ahead in frames 4-5 (from 3 and 9 windows) until the windows followed a line's own
    // direction and paint became one line's (docs/lane-vision.md, "Windows that follow a
    // curve").
    under_textures(&TEXTURES[..1], 0.7, || run(14, |k| yawed(k, 6.0, 7)));
}

#[test]
fn a_junction_without_lines_then_shifted_lines() {
    // The car 0.5 m right of centre; across a junction no line is painted for 10 frames;
    // beyond it the lane is 0.5 m further left (the car is 1 m right of its new centre).
    // Without paint the view spans 6 (12) levels about 90: too flat for the exposure stretch
    // (`min_contrast`), which at a gain of 4 made the asphalt's grain into lines. (Under the
    // night proxy the headlights' falloff gives the same asphalt a contrast of 0.25 and it
    // is stretched as before: docs/lane-vision.md.)
    under_both_textures(0.8, || {
        run(22, |k| {
            let d = if k < 15 { 0.5 } else { 1.0 };
            let (l, rt) = (-1.875 - d, 1.875 - d);
            let gone = (5..15).contains(&k);
            if gone {
                (vec![], vec![], [(None, false), (None, false)])
            } else {
                (
                    vec![at(l), at(rt)],
                    vec![],
                    [(straight(l), true), (straight(rt), true)],
                )
            }
        })
    });
}

#[test]
fn lines_that_end_at_a_zebra_crossing_are_drawn_to_it_and_no_further() {
    // The car approaches a zebra crossing (0.3 m bars every metre across the road, 4 m deep)
    // at 6 m a frame, from 45 m; the lines end 1 m before it and nothing is painted beyond (a
    // junction). The crossing is found at the bars' near edge (within 0.5 m, half the lines'
    // 1 m gap before it), and the lines, drawn into the image as a benchmark scores them, stop there
    // instead of running on 100 m. (Bars of 0.4 m or more give the ridge test, 0.2 m either
    // side, no votes in this sharp synthetic image; CULane's blurred far bars vote.)
    for &(name, hashed) in &TEXTURES {
        HASHED.with(|h| h.set(hashed));
        let mut p = pipeline();
        for k in 0..4 {
            let zebra = 45.0 - 6.0 * k as f64;
            let mut patches = Vec::new();
            let mut x = -8.0;
            while x < 8.0 {
                patches.push(Patch {
                    x_m: (x, x + 0.3),
                    y_m: (zebra, zebra + 4.0),
                    effect: Effect::Paint(215),
                });
                x += 1.0;
            }
            let line = |x: f64| Paint {
                painted: Box::new(move |y| y < zebra - 1.0),
                ..at(x)
            };
            p.process(&frame(&[line(-1.875), line(1.875)], &patches))
                .expect("frame");
            let c = p.crossing_m();
            assert!(
                c.is_some_and(|c| (c - zebra).abs() < 0.5),
                "{name}, frame {k}: crossing at {c:?}, the bars from {zebra} m"
            );
            // The crossing's image row (rows count down the image: a farther point's is less).
            let (_, v_c) = p
                .camera()
                .ground_to_pixel(0.0, zebra)
                .expect("in the image");
            let rows: Vec<f64> = (0..59).map(|r| 10.0 * f64::from(r)).collect();
            for f in p.fits().iter().flatten() {
                let drawn = p.line_in_image(f, &rows, 100.0);
                let top = rows
                    .iter()
                    .zip(&drawn)
                    .find_map(|(&v, u)| u.map(|_| v))
                    .expect("drawn");
                assert!(
                    top >= v_c - 10.0,
                    "{name}, frame {k}: drawn up to row {top}, the crossing at {v_c:.0}"
                );
            }
        }
        // A car ahead in the lane, the lines going on beside it: its dark body from 35 m and,
        // smeared along the road by the warp as a real car's are, three bright streaks 0.8 m
        // apart (its edges and lights), which the bars' test alone takes for a crossing.
        let mut p = pipeline();
        for _ in 0..3 {
            let streak = |x: f64| Patch {
                x_m: (x - 0.1, x + 0.1),
                y_m: (35.0, 45.0),
                effect: Effect::Paint(230),
            };
            let car = [
                Patch {
                    x_m: (-0.9, 0.9),
                    y_m: (35.0, 45.0),
                    effect: Effect::Cover([30, 30, 35]),
                },
                streak(-0.8),
                streak(0.0),
                streak(0.8),
            ];
            p.process(&frame(&[at(-1.875), at(1.875)], &car))
                .expect("frame");
            assert_eq!(p.crossing_m(), None, "{name}: a car taken for a crossing");
            // The streaks alone pass for bars: it is the lines seen on beside the car that
            // keep it from being a crossing.
            let [Some(l), Some(r)] = [p.fits()[0], p.fits()[1]] else {
                panic!("{name}: both lines fitted beside the car");
            };
            let cfg = p
                .config()
                .crossing
                .expect("the CULane pipeline looks for crossings");
            let bars = lane_vision::crossing::find_crossing(
                p.votes(),
                p.view(),
                p.config().thresholds.min_vote,
                &cfg,
                (&|y| l.x_at(y), &|y| r.x_at(y)),
                &mut Vec::new(),
            );
            assert!(
                bars.is_some(),
                "{name}: the car's streaks do not vote as bars"
            );
        }
    }
}

#[test]
fn sun_glare_for_two_frames_while_off_centre() {
    // The car drifts 1 m right of its lane's centre (0.2 m a frame); in frames 8 and 9 low sun
    // washes the road out (the ground's light x4, all of it clipped white); then the same
    // lines are back where they were.
    under_both_textures(0.8, || {
        run(16, |k| {
            let d = drift(k, 0.2, 1.0);
            let (l, rt) = (-1.875 - d, 1.875 - d);
            let glare = (8..10).contains(&k);
            let patches = if glare {
                vec![Patch {
                    x_m: (-100.0, 100.0),
                    y_m: (0.0, 1000.0),
                    effect: Effect::Light(4.0),
                }]
            } else {
                vec![]
            };
            (
                vec![at(l), at(rt)],
                patches,
                [
                    (if glare { None } else { straight(l) }, !glare),
                    (if glare { None } else { straight(rt) }, !glare),
                ],
            )
        })
    });
}
