//! Where the ego lane's lines end at a zebra crossing. Lane lines stop at a crossing, yet
//! their fits, drawn on past the last window that saw them (as lane-detection benchmarks
//! label a line almost to the horizon), would run on across it. A crossing is a stretch of
//! the bird's-eye view in which the lane between its two lines is painted along in several
//! evenly spaced places side by side, where both lines end: neither is seen in the view's
//! farthest window. The pipeline then draws no line past the crossing's near edge
//! (`LanePipeline::crossing_m`).
//!
//! Hand-written: no crate reads a crossing from a vote image. What each part rules out:
//! - A car ahead in the lane also shows as a few marks side by side (its edges, smeared along
//!   the road by the warp), and so does texture. The lines beside the car, though, are still
//!   seen to the view's far edge, and that keeps it from counting as a crossing.
//! - A lane's arrow or text paints one or two places, not evenly spaced bars.

use serde::{Deserialize, Serialize};

use crate::camera::within;
use crate::image::Gray;
use crate::ipm::BirdsEye;
use crate::span::{Problem, Seg};

/// How a crossing is told in the vote image (`PipelineConfig::crossing`; off by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossingConfig {
    /// Places side by side across the lane, each painted along the road, that make a stretch
    /// of it a crossing's bars (2..=32).
    pub min_stripes: usize,
    /// How far inside each line the lane is read, metres (0..=2): the lines' own votes stay
    /// out.
    pub margin_m: f64,
    /// How deep a stretch of the lane is judged at once, metres ahead (0.1..=20): a place is
    /// painted along where it votes in at least half the stretch's rows.
    pub depth_m: f64,
}

impl Default for CrossingConfig {
    /// Three bars over 2 m, read 0.3 m inside the lines.
    fn default() -> Self {
        Self {
            min_stripes: 3,
            margin_m: 0.3,
            depth_m: 2.0,
        }
    }
}

impl CrossingConfig {
    /// Checks the numbers: 2..=32 stripes, a margin of 0..=2 m, a depth of 0.1..=20 m.
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        if !(2..=MAX_STRIPES).contains(&self.min_stripes) {
            return Err(Problem::new(
                vec![Seg::Field("min_stripes")],
                format!("must be 2..={MAX_STRIPES}, got {}", self.min_stripes),
            ));
        }
        within("margin_m", self.margin_m, 0.0, 2.0)?;
        within("depth_m", self.depth_m, 0.1, 20.0)
    }
}

/// Most bars [`striped`] reads across a lane (a lane of 3.75 m holds about four).
const MAX_STRIPES: usize = 32;

/// The least spacing of a crossing's bars, metres centre to centre. Bars of 0.4-0.5 m with
/// gaps of 0.5-0.6 m (Chinese and European practice) are about 1 m apart; US practice allows
/// 0.3-0.6 m bars with gaps from 0.3 m. Half the usual period, a design margin for those and
/// for a homography's error in scale (CULane's view read 0.75-0.85 m).
const MIN_PERIOD_M: f64 = 0.5;

/// The most spacing of a crossing's bars, metres centre to centre: 1.5 times the usual period,
/// the same margin the other way (a homography reading wide, wider gaps).
const MAX_PERIOD_M: f64 = 1.5;

/// How much wider than the narrowest a crossing's widest spacing may be: evenly painted bars,
/// not a car's edges and lights.
const MAX_SPACING_RATIO: f64 = 1.5;

/// The near edge, metres ahead, of the nearest stretch of crossing bars in `votes` (the vote
/// image of `view`, pixels at `min_vote` or more voting) between the lines `left(y)` and `right(y)` (metres, left < right), or `None`. Whether the lines end
/// there is the caller's to judge.
///
/// The lane is read `margin_m` inside each line. Each row is read from the left line's side,
/// so that a place keeps its distance from the line whatever the lines' slant. Over every
/// `depth_m` of rows, slid a row at a time away from the car, a place voting in at least half
/// the rows is painted along. `min_stripes` or more runs of painted places, evenly spaced
/// (centres 0.5-1.5 m apart, the widest spacing at most 1.5 times the narrowest), are a
/// crossing's bars. Assumed to run on from their near edge to the far end of the nearest
/// stretch that holds them, the bars begin as many rows short of its far end as they vote in
/// (the median over the bars of each bar's most, so that one long mark does not pull the edge
/// nearer). `counts` is scratch, kept by the caller so that no frame allocates once it holds
/// the view's width.
#[must_use]
pub fn find_crossing(
    votes: &Gray,
    view: &BirdsEye,
    min_vote: u8,
    cfg: &CrossingConfig,
    (left, right): (&dyn Fn(f64) -> f64, &dyn Fn(f64) -> f64),
    counts: &mut Vec<u32>,
) -> Option<f64> {
    let vc = view.config();
    let (w, h) = (votes.width, votes.height);
    let m = vc.m_per_px;
    if w == 0 || h == 0 || m.is_nan() || m <= 0.0 || votes.data.len() < w * h {
        return None;
    }
    let y_of = |r: usize| vc.far_m - (r as f64 + 0.5) * m;
    // A row's lane: its first column and its width in columns (none where the lines leave no
    // lane inside the margins, or are not finite).
    let lane = |r: usize| -> (usize, usize) {
        let y = y_of(r);
        let lo = (left(y) + cfg.margin_m - vc.left_m) / m;
        let hi = (right(y) - cfg.margin_m - vc.left_m) / m;
        // Not finite, or no lane inside the margins.
        if !lo.is_finite() || !hi.is_finite() || lo >= hi {
            return (0, 0);
        }
        let lo = lo.ceil().clamp(0.0, w as f64) as usize;
        let hi = hi.floor().clamp(0.0, w as f64) as usize;
        (lo, hi.saturating_sub(lo))
    };
    let depth = ((cfg.depth_m / m).round() as usize).clamp(1, h);
    counts.clear();
    counts.resize(w, 0);
    // Row `r`'s votes added to (or taken from) the count of each place across its lane.
    let tally = |counts: &mut [u32], r: usize, add: bool| {
        let (lo, n) = lane(r);
        let row = &votes.data[r * w + lo..r * w + lo + n];
        for (c, &v) in counts.iter_mut().zip(row) {
            if v >= min_vote {
                *c = if add {
                    c.saturating_add(1)
                } else {
                    c.saturating_sub(1)
                };
            }
        }
    };
    // The `i`-th row from the view's near edge (its bottom row).
    let row_at = |i: usize| h - 1 - i;
    for i in 0..depth {
        tally(counts, row_at(i), true);
    }
    for start in 0..=h - depth {
        if start > 0 {
            tally(counts, row_at(start - 1), false);
            tally(counts, row_at(start + depth - 1), true);
        }
        if let Some(voted) = striped(counts, depth, m, cfg.min_stripes) {
            let begin = (start + depth).saturating_sub(voted).min(h - 1);
            return Some(y_of(row_at(begin)) - 0.5 * m);
        }
    }
    None
}

/// Whether `counts` (per place across the lane, how many of the stretch's `depth` rows vote
/// there) holds at least `min_stripes` runs of places painted along (voting in half the rows
/// or more), with centres evenly spaced as a crossing's bars are: then the median over the
/// runs of each run's most rows. Past [`MAX_STRIPES`] runs, the first are judged.
fn striped(counts: &[u32], depth: usize, m_per_px: f64, min_stripes: usize) -> Option<usize> {
    let mut centres = [0.0f64; MAX_STRIPES];
    let mut peaks = [0usize; MAX_STRIPES];
    let mut n = 0;
    let mut from = None;
    let mut peak = 0;
    // A place not painted after the last closes a run there.
    for (i, &c) in counts.iter().chain([0].iter()).enumerate() {
        let c = c as usize;
        let painted = 2 * c >= depth;
        match (painted, from) {
            (true, None) => {
                from = Some(i);
                peak = c;
            }
            (true, Some(_)) => peak = peak.max(c),
            (false, Some(a)) => {
                if n < MAX_STRIPES {
                    centres[n] = 0.5 * (a + i - 1) as f64 * m_per_px;
                    peaks[n] = peak;
                    n += 1;
                }
                from = None;
            }
            (false, None) => {}
        }
    }
    if n < min_stripes.max(2) {
        return None;
    }
    let (lo, hi) = centres[..n]
        .windows(2)
        .map(|p| p[1] - p[0])
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), s| {
            (lo.min(s), hi.max(s))
        });
    let even = lo >= MIN_PERIOD_M && hi <= MAX_PERIOD_M && hi <= MAX_SPACING_RATIO * lo;
    if !even {
        return None;
    }
    let peaks = &mut peaks[..n];
    peaks.sort_unstable();
    Some(peaks[n / 2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ipm::tests::camera;
    use crate::ipm::BirdsEyeConfig;

    /// CULane's view (4 m either side, 11..60 m, 0.1 m pixels) through its shipped camera.
    fn culane_view() -> BirdsEye {
        let cfg = BirdsEyeConfig {
            left_m: -4.0,
            right_m: 4.0,
            near_m: 11.0,
            far_m: 60.0,
            m_per_px: 0.1,
            samples: 1,
        };
        BirdsEye::new(&camera("culane.ron"), cfg).expect("view")
    }

    /// A vote image of `view` voting (1) where `paint(x, y)` holds at a pixel's centre.
    fn votes(view: &BirdsEye, paint: impl Fn(f64, f64) -> bool) -> Gray {
        let vc = view.config();
        let (w, h) = view.size();
        let mut g = Gray::new(w, h);
        for r in 0..h {
            for c in 0..w {
                let (x, y) = (
                    vc.left_m + (c as f64 + 0.5) * vc.m_per_px,
                    vc.far_m - (r as f64 + 0.5) * vc.m_per_px,
                );
                g.data[r * w + c] = u8::from(paint(x, y));
            }
        }
        g
    }

    /// The lane's lines at -1.875 and +1.875 m, 0.15 m wide, up to `end_m`.
    fn lines(x: f64, y: f64, end_m: f64) -> bool {
        y < end_m && ((x + 1.875).abs() < 0.075 || (x - 1.875).abs() < 0.075)
    }

    /// Bars 0.2 m wide every 0.8 m across the road (a crossing's, as the ridge test votes
    /// them), from `from_m` to `to_m` ahead.
    fn bars(x: f64, y: f64, from_m: f64, to_m: f64) -> bool {
        (from_m..to_m).contains(&y) && (x + 8.0).rem_euclid(0.8) < 0.2
    }

    /// Straight lines at `l` and `r` metres.
    fn at(l: f64, r: f64) -> (impl Fn(f64) -> f64, impl Fn(f64) -> f64) {
        (move |_| l, move |_| r)
    }

    /// The crossing in `g` between `lines`.
    fn search(
        view: &BirdsEye,
        g: &Gray,
        cfg: &CrossingConfig,
        lines: (&dyn Fn(f64) -> f64, &dyn Fn(f64) -> f64),
    ) -> Option<f64> {
        find_crossing(g, view, 1, cfg, lines, &mut Vec::new())
    }

    /// The crossing between the lines at -1.875 and 1.875 m.
    fn find(view: &BirdsEye, g: &Gray, cfg: &CrossingConfig) -> Option<f64> {
        let (l, r) = at(-1.875, 1.875);
        search(view, g, cfg, (&l, &r))
    }

    #[test]
    fn a_crossings_near_edge_is_found_within_a_pixel() {
        let view = culane_view();
        let cfg = CrossingConfig::default();
        for from in [20.0, 35.3, 47.0] {
            let g = votes(&view, |x, y| {
                lines(x, y, from - 2.0) || bars(x, y, from, from + 4.0)
            });
            let found = find(&view, &g, &cfg).expect("a crossing");
            assert!((found - from).abs() <= 0.1 + 1e-9, "{found} against {from}");
        }
        // Slanted with the lines, 0.4 m over the 2 m read at once (twice the bars' width:
        // read by fixed columns, no place would vote in half the rows).
        let slant = |y: f64| 0.2 * (y - 30.0);
        let g = votes(&view, |x, y| bars(x - slant(y), y, 30.0, 34.0));
        let (l, r) = (|y: f64| slant(y) - 1.875, |y: f64| slant(y) + 1.875);
        let found = search(&view, &g, &cfg, (&l, &r));
        assert!(
            found.is_some_and(|f| (f - 30.0).abs() <= 0.1 + 1e-9),
            "{found:?}"
        );
    }

    #[test]
    fn lines_arrows_cars_and_texture_are_no_crossing() {
        let view = culane_view();
        let cfg = CrossingConfig::default();
        // The lines alone, and with an arrow's shaft and head in the lane.
        let g = votes(&view, |x, y| lines(x, y, 60.0));
        assert_eq!(find(&view, &g, &cfg), None);
        let arrow = |x: f64, y: f64| {
            ((25.0..30.0).contains(&y) && x.abs() < 0.1)
                || ((30.0..32.0).contains(&y) && x.abs() < 0.5 - 0.25 * (y - 30.0))
        };
        let g = votes(&view, |x, y| lines(x, y, 60.0) || arrow(x, y));
        assert_eq!(find(&view, &g, &cfg), None);
        // A car's edges and lights, smeared along the road: three marks, unevenly spaced
        // (0.6 and 1.1 m apart).
        let car = |x: f64, y: f64| {
            (40.0..60.0).contains(&y) && [-0.9, -0.3, 0.8].iter().any(|c| (x - c).abs() < 0.1)
        };
        let g = votes(&view, |x, y| lines(x, y, 60.0) || car(x, y));
        assert_eq!(find(&view, &g, &cfg), None);
        // Scattered votes (a rough road): no place paints half the rows of 2 m.
        let g = votes(&view, |x, y| {
            let k = ((x * 37.0).floor() * 13.0 + (y * 91.0).floor() * 7.0).rem_euclid(11.0);
            lines(x, y, 60.0) || k < 2.0
        });
        assert_eq!(find(&view, &g, &cfg), None);
        // Two bars are no crossing at three; the same bars are one at two.
        let g = votes(&view, |x, y| {
            (30.0..34.0).contains(&y) && (x.abs() - 0.4).abs() < 0.1
        });
        assert_eq!(find(&view, &g, &cfg), None);
        let two = CrossingConfig {
            min_stripes: 2,
            ..cfg
        };
        assert!(find(&view, &g, &two).is_some());
        // One long mark among the bars (a line's edge from the near edge on) does not pull
        // the near edge to its own: the median bar's is taken.
        let g = votes(&view, |x, y| {
            bars(x, y, 30.0, 34.0) || (y < 34.0 && (x + 1.5).abs() < 0.05)
        });
        let found = find(&view, &g, &cfg);
        assert!(
            found.is_some_and(|f| (f - 30.0).abs() <= 0.1 + 1e-9),
            "{found:?}"
        );
    }

    #[test]
    fn bad_lines_and_images_give_no_crossing_and_no_panic() {
        let view = culane_view();
        let cfg = CrossingConfig::default();
        let g = votes(&view, |x, y| bars(x, y, 30.0, 34.0));
        for (l, r) in [
            (1.875, -1.875),
            (f64::NAN, 1.875),
            (-1.875, f64::INFINITY),
            (-0.2, 0.2),
        ] {
            let (left, right) = at(l, r);
            assert_eq!(search(&view, &g, &cfg, (&left, &right)), None, "{l} {r}");
        }
        // The widest lane reads the whole view: the bars are still there.
        let (left, right) = at(-1e300, 1e300);
        assert!(search(&view, &g, &cfg, (&left, &right)).is_some());
        // An empty image, and one of another size than the view's voting everywhere.
        assert_eq!(find(&view, &Gray::default(), &cfg), None);
        let mut small = Gray::new(30, 20);
        small.data.fill(1);
        assert_eq!(find(&view, &small, &cfg), None);
        // A depth deeper than the view: the park's (2..12 m) read as one 10 m stretch.
        let park = BirdsEye::new(&camera("park.ron"), BirdsEyeConfig::default()).expect("view");
        let deep = CrossingConfig {
            depth_m: 20.0,
            ..cfg
        };
        let g = votes(&park, |x, y| bars(x, y, 2.0, 12.0));
        let (l, r) = at(-2.4, 2.4);
        let found = search(&park, &g, &deep, (&l, &r));
        assert!(found.is_some_and(|f| (f - 2.0).abs() < 0.1), "{found:?}");
    }

    #[test]
    fn settings_out_of_range_are_refused() {
        let ok = CrossingConfig::default();
        assert!(ok.check().is_ok());
        for bad in [
            CrossingConfig {
                min_stripes: 1,
                ..ok
            },
            CrossingConfig {
                min_stripes: 33,
                ..ok
            },
            CrossingConfig {
                margin_m: -0.1,
                ..ok
            },
            CrossingConfig {
                depth_m: f64::NAN,
                ..ok
            },
            CrossingConfig { depth_m: 0.0, ..ok },
        ] {
            assert!(bad.check().is_err(), "{bad:?}");
        }
    }
}
