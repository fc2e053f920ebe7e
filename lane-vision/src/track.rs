//! Line pixels (paper sec. 3.2.1 step 3-4), sliding windows tracked by Kalman filters and the
//! polynomial fit (sec. 3.2.2), and from its far point the EOD and EOA.

use nalgebra::{Matrix4, Vector4};
use serde::{Deserialize, Serialize};

use crate::camera::within;
use crate::image::Gray;
use crate::ipm::{BirdsEye, BirdsEyeConfig, VALID};
use crate::span::{Problem, Seg};

/// Thresholds of the three channels and the vote needed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thresholds {
    /// LAB B after CLAHE at or above this votes (yellow paint).
    pub lab_b: u8,
    /// HSV V after CLAHE at or above this votes (bright paint).
    pub hsv_v: u8,
    /// HLS L after CLAHE at or above this votes (white paint).
    pub hls_l: u8,
    /// Pixels with at least this many votes are line pixels (1..=3).
    pub min_vote: u8,
    /// A channel also votes where it is a ridge as wide as paint: brighter by `min_contrast`
    /// than both pixels `offset_m` to its left and right (the dark-light-dark pattern of a line
    /// on asphalt). It finds paint that a shadow or a dim tile keeps under the absolute
    /// thresholds; off when absent.
    #[serde(default)]
    pub ridge: Option<Ridge>,
}

/// The ridge test of [`Thresholds::ridge`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ridge {
    /// Distance to the two background pixels, metres (about a line width or more).
    pub offset_m: f64,
    /// Grey levels the pixel must exceed both by.
    pub min_contrast: u8,
    /// Only the ridge test votes (the absolute thresholds are ignored): a uniformly bright
    /// area, like asphalt in the headlights' hot spot, then gives no votes.
    #[serde(default)]
    pub only: bool,
    /// A line not found at `min_contrast` when it starts up (the first frame, or after it was
    /// forgotten) is searched for again in the same frame with this lower contrast: faint paint
    /// and Botts' dots, where a frame's clear lines would pick up texture at so low a level.
    /// `None` (the default): no second search.
    #[serde(default)]
    pub retry_contrast: Option<u8>,
}

impl Default for Thresholds {
    /// White and yellow paint on asphalt after CLAHE (clip 2): two of three channels agree.
    fn default() -> Self {
        Self {
            lab_b: 160,
            hsv_v: 200,
            hls_l: 190,
            min_vote: 2,
            ridge: None,
        }
    }
}

impl Thresholds {
    /// Checks the numbers: a vote of 1..=3 and a ridge test whose offset is finite and in
    /// (0, 5] m. Paths are relative to the thresholds (`ridge.offset_m`).
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        if !(1..=3).contains(&self.min_vote) {
            return Err(Problem::new(
                vec![Seg::Field("min_vote")],
                format!("must be 1..=3 votes, got {}", self.min_vote),
            ));
        }
        if let Some(r) = self.ridge {
            if !(r.offset_m > 0.0 && r.offset_m <= 5.0) {
                return Err(Problem::new(
                    vec![Seg::Field("ridge"), Seg::Field("offset_m")],
                    format!("must lie in (0, 5] m, got {}", r.offset_m),
                ));
            }
        }
        Ok(())
    }
}

/// The vote image: per pixel, how many channels are at or above their threshold (0..=3), 0
/// where the view is not [`VALID`] (outside the image or in the camera's mask).
pub fn vote(
    lab_b: &Gray,
    hsv_v: &Gray,
    hls_l: &Gray,
    valid: &Gray,
    t: &Thresholds,
    m_per_px: f64,
    out: &mut Gray,
) {
    vote_with([lab_b, hsv_v, hls_l], valid, t, m_per_px, out, false);
}

/// [`vote`] with the ridge test's rows in blocks on rayon's pool: each pixel's vote alone, so
/// the bytes are [`vote`]'s whatever the threads (the paper's votes alone stay on the calling
/// thread: a few microseconds, less than handing them over).
pub fn vote_parallel(
    lab_b: &Gray,
    hsv_v: &Gray,
    hls_l: &Gray,
    valid: &Gray,
    t: &Thresholds,
    m_per_px: f64,
    out: &mut Gray,
) {
    vote_with([lab_b, hsv_v, hls_l], valid, t, m_per_px, out, true);
}

/// Rows a parallel task of [`vote_parallel`] votes.
const VOTE_ROWS: usize = 8;

fn vote_with(
    [lab_b, hsv_v, hls_l]: [&Gray; 3],
    valid: &Gray,
    t: &Thresholds,
    m_per_px: f64,
    out: &mut Gray,
    parallel: bool,
) {
    use rayon::prelude::*;
    out.resize(lab_b.width, lab_b.height);
    let w = lab_b.width;
    if t.ridge.is_none() {
        // The paper's votes alone: a loop the compiler vectorises.
        let ins = lab_b
            .data
            .iter()
            .zip(&hsv_v.data)
            .zip(&hls_l.data)
            .zip(&valid.data);
        for (o, (((&b, &v), &l), &ok)) in out.data.iter_mut().zip(ins) {
            let votes = u8::from(b >= t.lab_b) + u8::from(v >= t.hsv_v) + u8::from(l >= t.hls_l);
            *o = if ok == VALID { votes } else { 0 };
        }
        return;
    }
    let Some(r) = t.ridge else { return };
    let only = r.only;
    let o = (r.offset_m / m_per_px).round().max(1.0) as usize;
    let n = out.data.len();
    let h = n.checked_div(w).unwrap_or(0);
    if w == 0 || h == 0 {
        return;
    }
    // Pixel `x` of the row starting at `base`.
    let general = |base: usize, x: usize| {
        ridge_vote_beside([lab_b, hsv_v, hls_l], valid, (t, r, o), base + x, x)
    };
    let inside = w > 2 * o && h > 2 * o;
    // Inside, where the four background pixels are in the image: the same rule over one slice
    // of a block's inner rows, from the first's column `o` to the last's column `w - o` (no
    // per-pixel index arithmetic or bounds checks, and one long loop a channel, not a short one
    // a row); the columns within `o` of a side, which the slice passes between two rows, and
    // pixels beside invalid ones are marked and done by `general`.
    const REDO: u8 = u8::MAX;
    // The votes of the rows from `first` into `out` (those rows).
    let vote_rows = |first: usize, out: &mut [u8]| {
        let rows = out.len() / w;
        let (r0, r1) = if inside {
            (first.max(o), (first + rows).min(h - o))
        } else {
            (0, 0)
        };
        if r0 < r1 {
            let (c, end) = (r0 * w + o, (r1 - 1) * w + w - o);
            let len = end - c;
            let (up, down) = (c - o * w, c + o * w);
            let vote_ch = |ch: &Gray, thr: u8, dst: &mut [u8]| {
                let d = &ch.data;
                let cols = d[c..c + len]
                    .iter()
                    .zip(&d[c - o..c - o + len])
                    .zip(&d[c + o..c + o + len])
                    .zip(&d[up..up + len])
                    .zip(&d[down..down + len]);
                for (o, ((((&m, &l), &r2), &u), &dn)) in dst.iter_mut().zip(cols) {
                    let across = ridge_over(m, l, r2, r.min_contrast);
                    let along = ridge_over(m, u, dn, r.min_contrast);
                    let by_threshold = m >= thr;
                    let ridge = (only || !by_threshold) && (across || along);
                    *o += u8::from(ridge) + u8::from(!only && by_threshold);
                }
            };
            let dst = &mut out[c - first * w..end - first * w];
            dst.fill(0);
            vote_ch(lab_b, t.lab_b, dst);
            vote_ch(hsv_v, t.hsv_v, dst);
            vote_ch(hls_l, t.hls_l, dst);
            let valid_all = |k: usize| valid.data[k..k + len].iter();
            let valids = valid_all(c)
                .zip(valid_all(c - o))
                .zip(valid_all(c + o))
                .zip(valid_all(up))
                .zip(valid_all(down));
            for (v, ((((&a, &b), &cc), &d), &e)) in dst.iter_mut().zip(valids) {
                if [a, b, cc, d, e].iter().any(|&x| x != VALID) {
                    *v = REDO;
                }
            }
        }
        for (i, row) in out.chunks_exact_mut(w).enumerate() {
            let y = first + i;
            let base = y * w;
            if !(r0..r1).contains(&y) {
                for (x, v) in row.iter_mut().enumerate() {
                    *v = general(base, x);
                }
                continue;
            }
            for x in (0..o).chain(w - o..w) {
                row[x] = general(base, x);
            }
            for (x, v) in row.iter_mut().enumerate().skip(o).take(w - 2 * o) {
                if *v == REDO {
                    *v = general(base, x);
                }
            }
        }
    };
    let block = |(b, rows): (usize, &mut [u8])| vote_rows(b * VOTE_ROWS, rows);
    if parallel {
        out.data
            .par_chunks_mut(w * VOTE_ROWS)
            .enumerate()
            .for_each(block);
    } else {
        // One block: the longest slices.
        vote_rows(0, &mut out.data);
    }
}

/// Whether level `m` is a ridge `by` levels above its two background levels `a` and `b` (one
/// of them alone at the view's edge: pass it twice). A level of 255 may stand for any brighter
/// one (the top of the range), so the sum saturates: 255 passes over a background up to
/// `255 - by` and above. Between two backgrounds at 255 too nothing is known of the
/// difference, and it is no ridge: a clipped white area (sun glare, every level 255) voted
/// everywhere before.
#[inline]
fn ridge_over(m: u8, a: u8, b: u8, by: u8) -> bool {
    a.min(b) < u8::MAX && m >= a.max(b).saturating_add(by)
}

/// The ridge vote of pixel `k` (column `x`), as [`vote`] computes it at the view's border and
/// beside pixels not [`VALID`] (a tenth of the CULane view's, along its hood mask): the sides'
/// state once a pixel, not a channel, and no division for the column. The rule's statement,
/// `ridge_vote_at`, is the tests' reference; the CULane frame's votes took 188 us when every
/// such pixel went through it, 158 us with this.
#[inline]
fn ridge_vote_beside(
    [lab_b, hsv_v, hls_l]: [&Gray; 3],
    valid: &Gray,
    (t, r, o): (&Thresholds, Ridge, usize),
    k: usize,
    x: usize,
) -> u8 {
    let (w, n) = (lab_b.width, lab_b.data.len());
    if valid.data[k] != VALID {
        return 0;
    }
    let v = if r.only {
        0
    } else {
        u8::from(lab_b.data[k] >= t.lab_b)
            + u8::from(hsv_v.data[k] >= t.hsv_v)
            + u8::from(hls_l.data[k] >= t.hls_l)
    };
    if v == 3 {
        return v;
    }
    let dy = o * w;
    // A side in the image (VALID or in the camera's mask), or none.
    let side = |inside: bool, i: usize| (inside && valid.data[i] != 0).then_some(i);
    // The two background pixels a pair of sides gives: none where neither is in the image or
    // one is in the mask; the one twice at the view's edge.
    let pair = |a: Option<usize>, b: Option<usize>| match (a, b) {
        _ if [a, b].iter().flatten().any(|&i| valid.data[i] != VALID) => None,
        (Some(i), Some(j)) => Some((i, j)),
        (Some(i), None) | (None, Some(i)) => Some((i, i)),
        (None, None) => None,
    };
    let across = pair(side(x >= o, k.wrapping_sub(o)), side(x + o < w, k + o));
    let along = pair(side(k >= dy, k.wrapping_sub(dy)), side(k + dy < n, k + dy));
    if across.is_none() && along.is_none() {
        return v;
    }
    let ridge = |c: &Gray, thr: u8| {
        let m = c.data[k];
        let over = |p: Option<(usize, usize)>| {
            p.is_some_and(|(i, j)| ridge_over(m, c.data[i], c.data[j], r.min_contrast))
        };
        (r.only || m < thr) && (over(across) || over(along))
    };
    v + u8::from(ridge(lab_b, t.lab_b))
        + u8::from(ridge(hsv_v, t.hsv_v))
        + u8::from(ridge(hls_l, t.hls_l))
}

/// The vote of pixel `k` with the ridge test `r` at `o` pixels, by the rule itself: what
/// [`vote`] computes at the view's border and beside invalid pixels (as
/// `ridge_vote_beside`), and elsewhere as slices.
#[cfg(test)]
fn ridge_vote_at(
    [lab_b, hsv_v, hls_l]: [&Gray; 3],
    valid: &Gray,
    t: &Thresholds,
    r: Ridge,
    o: usize,
    k: usize,
) -> u8 {
    let (only, w, n) = (r.only, lab_b.width, lab_b.data.len());
    if valid.data[k] != VALID {
        return 0;
    }
    let mut v = if only {
        0
    } else {
        u8::from(lab_b.data[k] >= t.lab_b)
            + u8::from(hsv_v.data[k] >= t.hsv_v)
            + u8::from(hls_l.data[k] >= t.hls_l)
    };
    let x = k % w;
    // Across x, and across y for lines that run obliquely (a tight turn seen from
    // above): a ridge either way. A background pixel outside the view does not count,
    // so that a line running along the view's edge still votes from its inner side; one in
    // the camera's mask is no background and no edge: that side fails (a mask's edge is not
    // a line's).
    let dy = o * w;
    let at = |i: Option<usize>| i.filter(|&i| valid.data[i] != 0);
    let sides = [
        at((x >= o).then(|| k - o)),
        at((x + o < w).then_some(k + o)),
        at((k >= dy).then(|| k - dy)),
        at((k + dy < n).then_some(k + dy)),
    ];
    if v < 3 && sides.iter().any(Option::is_some) {
        // A channel that already voted by its threshold does not vote twice.
        let ridge = |c: &Gray, thr: u8| {
            let m = c.data[k];
            let above = |pair: [Option<usize>; 2]| {
                let mut levels = pair.iter().flatten().map(|&i| c.data[i]);
                let Some(a) = levels.next() else {
                    return false;
                };
                let b = levels.next().unwrap_or(a);
                pair.iter().flatten().all(|&i| valid.data[i] == VALID)
                    && ridge_over(m, a, b, r.min_contrast)
            };
            (only || m < thr) && (above([sides[0], sides[1]]) || above([sides[2], sides[3]]))
        };
        v += u8::from(ridge(lab_b, t.lab_b))
            + u8::from(ridge(hsv_v, t.hsv_v))
            + u8::from(ridge(hls_l, t.hls_l));
    }
    v
}

/// Sliding-window search and its Kalman filters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowConfig {
    /// Horizontal bands of the view (the paper's 12).
    pub bands: usize,
    /// Window width W, metres.
    pub width_m: f64,
    /// A window sees the line when at least this many line pixels fall in it.
    pub min_pixels: usize,
    /// ... and their lateral spread (standard deviation) is at most this, metres: noise and
    /// flat bright areas spread over the whole window, paint does not.
    pub max_spread_m: f64,
    /// Standard deviation of the line's frame-to-frame motion (process noise), metres.
    pub process_noise_m: f64,
    /// Standard deviation of a window's measurement, metres.
    pub measurement_noise_m: f64,
    /// Fewer windows seeing the line than this make the measurement `lost`.
    pub min_windows: usize,
    /// How far from its start position start-up searches for a line, metres (with
    /// [`WindowConfig::consensus`], the band its candidate lines' near ends lie in).
    pub search_m: f64,
    /// A line seen in fewer than `min_windows` windows this many frames in a row is forgotten
    /// and searched for afresh from its start position (0: never; its windows keep predicting
    /// where it was, and only [`LineTracker::reseed`] or a reset moves them).
    #[serde(default)]
    pub reacquire_frames: usize,
    /// A line whose nearest window strays farther than this from its start position is
    /// forgotten and searched for afresh: for a camera whose lines keep their place in the
    /// view (a car keeping its lane), so that a window chain caught on a wall or a guard rail
    /// comes back. `None` (the default): no limit, as a tight turn moves the park's lines
    /// across the whole view. [`WindowConfig::consensus`] replaces it by the plausibility of
    /// the line's place beside the vehicle (it still applies if both are set).
    #[serde(default)]
    pub anchor_m: Option<f64>,
    /// The window's measurement is the vote-weighted mean of its pixels in the strip this wide
    /// (metres, widened like the window for an oblique line) around its strongest columns, not
    /// of the whole window: a guard rail's foot or a second line inside the window then does
    /// not pull the mean between the two. `None` (the default): the whole window (the paper's).
    #[serde(default)]
    pub peak_m: Option<f64>,
    /// A window farther than this from the line's fit (metres, across) is an outlier (a car's
    /// edge, a mark beside the line): the worst one at a time is dropped from the fit, which is
    /// done again without it, and its filter is moved onto the fit for the next frame. `None`
    /// (the default): every seen window counts. Not used with [`WindowConfig::consensus`],
    /// whose consensus leaves the outliers out itself.
    #[serde(default)]
    pub outlier_m: Option<f64>,
    /// The robust lane model ([`Consensus`]): a consensus fit of the windows, curvature only
    /// with enough support, unseen windows decaying onto the fit, and lines chosen by their
    /// place beside the vehicle instead of a band around their start positions. `None` (the
    /// default): the paper's least-squares fit of every seen window (with `outlier_m` and
    /// `anchor_m` if set).
    #[serde(default)]
    pub consensus: Option<Consensus>,
}

/// The robust lane model of [`WindowConfig::consensus`].
///
/// Each frame the windows that saw the line are fitted by consensus: every pair of them
/// proposes a straight line, the one that most windows (weighted by their pixels) lie within
/// `inlier_m` of wins, and it is refitted on those windows by least squares; the others are
/// outliers (a hood reflection, a car's edge) and do not count as seen. A curve (degree 2 or
/// more) replaces the straight line only when at least `curve_min_windows` windows spanning at
/// least `curve_min_span_m` lie within `inlier_m` of it and it explains more of them than the
/// straight line (or the same ones markedly better), and only after `curve_frames` frames in a
/// row say so (as many say it off again), so that a curve does not flicker on and off or loop
/// through three windows. Windows that did not see the line move `decay` of the way onto the
/// fit each frame and lose as much of their rate, instead of drifting on it.
///
/// A line with a start position left (right) of the vehicle is searched for on that side only,
/// `lateral_m.0` to `lateral_m.1` from the vehicle's axis and within `search_m` of its start
/// position, among candidate straight lines scored by how much of the view they are seen along
/// (`start_up`); each frame the best candidate takes the tracked line's place if it is seen
/// along 1.5 times more of the view (persistence otherwise). Once found, the line is followed
/// wherever it goes as long as its fit stays on its side within the lateral range at the
/// view's near edge and heads within `max_heading_deg` of the vehicle; otherwise it is `lost`
/// (and searched for afresh). A line that crosses under the vehicle to the other side (a lane
/// change) is handed over to the line on that side, and `lane_width_m` drops the weaker of two
/// ego lines an implausible lane apart ([`crate::LanePipeline`]). Where neither ego line is
/// seen after a frame's tracking, the two are searched for as a pair of parallel straight
/// lines a lane's width apart, heading up to `max_heading_deg`, each within `search_m` of its
/// start position where it passes the vehicle (y = 0) and starting on its side; the pair's far
/// ends are in no band, and the lateral range is checked on its fit as on any.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Consensus {
    /// A window this close to a candidate line (metres, across) supports it.
    pub inlier_m: f64,
    /// Windows a curve needs in its support.
    pub curve_min_windows: usize,
    /// Distance ahead the curve's support must span, metres.
    pub curve_min_span_m: f64,
    /// Frames in a row that switch the curve on or off (1: no hysteresis).
    pub curve_frames: usize,
    /// Share (0..=1) of the way onto the fit an unseen window moves each frame.
    pub decay: f64,
    /// Nearest and farthest lateral distance from the vehicle's axis of a line's fit at the
    /// view's near edge, metres (both >= 0).
    pub lateral_m: (f64, f64),
    /// Largest angle of a line's fit to the vehicle's heading at the view's near edge, degrees.
    pub max_heading_deg: f64,
    /// Narrowest and widest plausible lane between the ego lines (the inner lines left and
    /// right of the vehicle) at the view's near edge, metres: outside it, the one seen in fewer
    /// windows is `lost`. Lenient on purpose until the cameras are calibrated (a homography
    /// from one frame makes parallel lines converge, so widths are only right near the
    /// calibration's rows) and parallelism is not checked. `None` (the default): no check.
    #[serde(default)]
    pub lane_width_m: Option<(f64, f64)>,
    /// Where the other side's ego line is seen in `min_windows` windows and runs parallel to
    /// this one in the view, a line is expected a lane's width (the start positions' spacing)
    /// from it, with this standard deviation on its place, metres: the best candidate is
    /// searched for there, it and the tracked line are judged by that prior instead of the
    /// one around the start position, and a candidate that wins but is then seen in fewer
    /// windows than the tracked line was leaves it in place. A fence's foot 0.5 m outside the
    /// line then no longer keeps the line's place when the car drives off-centre towards it.
    /// Through a homography from one frame, which makes the ego lines converge, it seldom
    /// applies (`PARTNER_PARALLEL` in pipeline.rs; docs/lane-vision.md, "The prior beside the
    /// other ego line"), but to a line with no fit this frame (lost) it applies whatever the
    /// view, as start-up from the other line places a lost line there too. `None` (the
    /// default): the start position's prior.
    #[serde(default)]
    pub partner_prior_m: Option<f64>,
    /// The ego lane's line on each side is the innermost solid line there: a solid tracked
    /// line beside which a parallel line nearer the vehicle is seen about as well moves onto
    /// it ([`InnerLine`]). `None` (the default): lines stay where their windows put them.
    #[serde(default)]
    pub inner_line: Option<InnerLine>,
}

/// How the innermost solid line takes a tracked line's place ([`Consensus::inner_line`]).
///
/// A fence's or kerb's foot beside a solid line is a ridge seen along the whole view, as the
/// paint is: windows that slip onto it (a second or two between frames, a curve, a car that
/// moved towards it) find it again every frame, and their consensus holds it, while the car
/// stands still for half a minute too. Paint lies inside such a foot, nearer the vehicle. Each
/// frame, a tracked line seen in at least `solid` of the view's sampled rows (one in
/// [`COVERAGE_ROW_STEP`]) is compared with its own shape shifted towards the vehicle by up to
/// `inside_m.1` metres, in steps of half the coverage's reach (0.05 m). The innermost copy
/// seen in at least `share` of the rows the tracked line is seen in, and at least as well as
/// its neighbours, is a line of its own where the run of such copies from it outwards ends
/// before the tracked line (a gap between them); the run's middle, at least `inside_m.0`
/// inside and on the line's side of the vehicle, gets the line's windows, and they measure it
/// there again (`LanePipeline::innermost_lines`). Dashed and dotted lines (TuSimple's Botts'
/// dots, seen in a few rows) are not solid and never move; a car ahead, seen from its foot up,
/// is not seen along the view.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InnerLine {
    /// Least share (0..=1) of the view's sampled rows in which a tracked line is seen for it to
    /// count as solid.
    pub solid: f64,
    /// Least share (0..=1) of the tracked line's seen rows that the line nearer the vehicle
    /// must be seen in.
    pub share: f64,
    /// Nearest and farthest the line nearer the vehicle may lie inside the tracked one,
    /// metres across.
    pub inside_m: (f64, f64),
}

/// The farthest inside a tracked line [`InnerLine::inside_m`] may reach, metres: a lane's width
/// and more.
pub const MAX_INSIDE_M: f64 = 10.0;

impl InnerLine {
    /// Checks the numbers: shares in (0, 1], `inside_m` with 0 < nearest <= farthest <=
    /// [`MAX_INSIDE_M`]. Paths are relative to the settings.
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        for (name, v) in [("solid", self.solid), ("share", self.share)] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(Problem::new(
                    vec![Seg::Field(name)],
                    format!("must lie in (0, 1], got {v}"),
                ));
            }
        }
        let (lo, hi) = self.inside_m;
        if !(lo > 0.0 && lo <= hi && hi <= MAX_INSIDE_M) {
            return Err(Problem::new(
                vec![Seg::Field("inside_m")],
                format!("must be (nearest, farthest) with 0 < nearest <= farthest <= {MAX_INSIDE_M} m, got ({lo}, {hi})"),
            ));
        }
        Ok(())
    }
}

impl Consensus {
    /// Checks the numbers: distances finite in (0, 100] m (the nearest lateral distance may be
    /// 0 and must not exceed the farthest; a lane width range narrowest first; the partner's
    /// prior), at least 3 windows and 1 frame for a curve, a decay in [0, 1] and a heading in
    /// (0, 90) deg. Paths are relative to the consensus.
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        let at = |name| vec![Seg::Field(name)];
        for (name, v) in [
            ("inlier_m", self.inlier_m),
            ("curve_min_span_m", self.curve_min_span_m),
        ] {
            if !(v > 0.0 && v <= 100.0) {
                return Err(Problem::new(
                    at(name),
                    format!("must lie in (0, 100] m, got {v}"),
                ));
            }
        }
        if self.curve_min_windows < 3 {
            return Err(Problem::new(
                at("curve_min_windows"),
                format!(
                    "a curve needs at least 3 windows, got {}",
                    self.curve_min_windows
                ),
            ));
        }
        if self.curve_frames < 1 {
            return Err(Problem::new(
                at("curve_frames"),
                "must be at least 1 frame, got 0",
            ));
        }
        within("decay", self.decay, 0.0, 1.0)?;
        let (near, far) = self.lateral_m;
        if !(near >= 0.0 && near <= far && far <= 100.0) {
            return Err(Problem::new(
                at("lateral_m"),
                format!("must be (near, far) with 0 <= near <= far <= 100 m, got ({near}, {far})"),
            ));
        }
        if let Some((lo, hi)) = self.lane_width_m {
            if !(lo > 0.0 && lo <= hi && hi <= 100.0) {
                return Err(Problem::new(
                    at("lane_width_m"),
                    format!("must be (narrowest, widest) with 0 < narrowest <= widest <= 100 m, got ({lo}, {hi})"),
                ));
            }
        }
        if let Some(v) = self.partner_prior_m {
            if !(v > 0.0 && v <= 100.0) {
                return Err(Problem::new(
                    at("partner_prior_m"),
                    format!("must lie in (0, 100] m, got {v}"),
                ));
            }
        }
        if !(self.max_heading_deg > 0.0 && self.max_heading_deg < 90.0) {
            return Err(Problem::new(
                at("max_heading_deg"),
                format!("must lie in (0, 90) deg, got {}", self.max_heading_deg),
            ));
        }
        if let Some(inner) = &self.inner_line {
            inner.check().map_err(|p| p.under(&at("inner_line")))?;
        }
        Ok(())
    }
}

impl Default for WindowConfig {
    /// 12 windows of 0.6 m; at least 10 pixels spread at most 0.12 m; lost below 4 windows.
    fn default() -> Self {
        Self {
            bands: 12,
            width_m: 0.6,
            min_pixels: 10,
            max_spread_m: 0.12,
            process_noise_m: 0.05,
            measurement_noise_m: 0.05,
            min_windows: 4,
            search_m: 0.8,
            reacquire_frames: 0,
            anchor_m: None,
            peak_m: None,
            outlier_m: None,
            consensus: None,
        }
    }
}

/// Most sliding windows (bands) a line may have.
pub const MAX_BANDS: usize = 256;

impl WindowConfig {
    /// Checks the numbers: 1 to [`MAX_BANDS`] bands, at most `bands` windows needed, widths,
    /// distances and noises finite and positive (the spread and search may be 0) and at most
    /// 100 m. Paths are relative to the windows (`width_m`).
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        let at = |name| vec![Seg::Field(name)];
        if !(1..=MAX_BANDS).contains(&self.bands) {
            return Err(Problem::new(
                at("bands"),
                format!("must be 1..={MAX_BANDS}, got {}", self.bands),
            ));
        }
        if self.min_windows > self.bands {
            return Err(Problem::new(
                at("min_windows"),
                format!(
                    "needs at most the {} bands, got {}",
                    self.bands, self.min_windows
                ),
            ));
        }
        let positive = [
            ("width_m", Some(self.width_m)),
            ("process_noise_m", Some(self.process_noise_m)),
            ("measurement_noise_m", Some(self.measurement_noise_m)),
            ("anchor_m", self.anchor_m),
            ("peak_m", self.peak_m),
            ("outlier_m", self.outlier_m),
        ];
        for (name, v) in positive {
            if let Some(v) = v {
                if !(v > 0.0 && v <= 100.0) {
                    return Err(Problem::new(
                        at(name),
                        format!("must lie in (0, 100] m, got {v}"),
                    ));
                }
            }
        }
        for (name, v) in [
            ("max_spread_m", self.max_spread_m),
            ("search_m", self.search_m),
        ] {
            within(name, v, 0.0, 100.0)?;
        }
        if let Some(c) = &self.consensus {
            c.check().map_err(|p| p.under(&at("consensus")))?;
            if c.curve_min_windows > self.bands {
                return Err(Problem::new(
                    vec![Seg::Field("consensus"), Seg::Field("curve_min_windows")],
                    format!(
                        "needs at most the {} bands, got {}",
                        self.bands, c.curve_min_windows
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A Kalman filter on one window's lateral position: state (x, rate per frame).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Kalman {
    x: f64,
    rate: f64,
    p: [[f64; 2]; 2],
}

impl Kalman {
    fn new(x: f64, r: f64) -> Self {
        Self {
            x,
            rate: 0.0,
            p: [[r * r, 0.0], [0.0, r * r]],
        }
    }

    /// Constant-rate prediction over one frame.
    fn predict(&mut self, q: f64) {
        self.x += self.rate;
        let p = self.p;
        // F = [[1, 1], [0, 1]]; P' = F P F^T + Q, Q = q^2 diag(1/4, 1) (a white-noise rate).
        self.p = [
            [
                p[0][0] + p[0][1] + p[1][0] + p[1][1] + 0.25 * q * q,
                p[0][1] + p[1][1],
            ],
            [p[1][0] + p[1][1], p[1][1] + q * q],
        ];
    }

    fn update(&mut self, z: f64, r: f64) {
        let s = self.p[0][0] + r * r;
        let (k0, k1) = (self.p[0][0] / s, self.p[1][0] / s);
        let innovation = z - self.x;
        self.x += k0 * innovation;
        self.rate += k1 * innovation;
        let p = self.p;
        self.p = [
            [(1.0 - k0) * p[0][0], (1.0 - k0) * p[0][1]],
            [p[1][0] - k1 * p[0][0], p[1][1] - k1 * p[0][1]],
        ];
    }
}

/// One window's state and what it saw this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Centre, metres (W frame x).
    pub x_m: f64,
    /// Band centre, metres ahead (W frame y).
    pub y_m: f64,
    /// Line pixels seen in it this frame.
    pub pixels: usize,
    /// Whether it saw the line (and updated its filter) this frame.
    pub seen: bool,
    /// Where this frame's line pixels in it lie, their vote-weighted mean `(x, y)` metres,
    /// when it saw the line: the paint itself, where `x_m` is the filter's estimate at the
    /// band's centre (a dashed line's paint may fill only part of the band, and the filter
    /// lags a line that moves between frames).
    pub measured: Option<(f64, f64)>,
}

/// The windows of one tracked line across frames.
#[derive(Debug, Clone)]
pub struct LineTracker {
    /// Name (`centre`, `left`, `right`).
    pub name: String,
    start_x_m: f64,
    filters: Vec<Option<Kalman>>,
    windows: Vec<Window>,
    /// Frames in a row in which too few windows saw the line.
    unseen_frames: usize,
    /// Vote sums per column of one window (reused).
    columns: Vec<f64>,
    /// Whether the fit is curved ([`Consensus`]'s hysteresis).
    curve_on: bool,
    /// Frames in a row whose evidence disagreed with `curve_on`.
    curve_streak: usize,
    /// Whether a consensus fit was made since the line was last started up.
    fitted_before: bool,
    /// Start-up's candidate scores per column and its hit rows (reused).
    scratch: StartUpScratch,
    /// Where the next start-up centres its search and prior instead of the start position
    /// (set by [`LineTracker::start_up_near`], cleared by the start-up).
    start_near_m: Option<(f64, f64, Option<Guide>)>,
    /// Where the next start-up puts the windows, found already ([`LineTracker::start_on`]);
    /// taken by the next [`LineTracker::track`], in the same frame.
    start_on: Option<StartLine>,
    /// The state [`LineTracker::save`] kept (reused).
    saved: Saved,
}

/// A line's windows and filters as [`LineTracker::save`] keeps them, for
/// [`LineTracker::restore`].
#[derive(Debug, Clone, Default)]
struct Saved {
    filters: Vec<Option<Kalman>>,
    windows: Vec<Window>,
    unseen_frames: usize,
    curve_on: bool,
    curve_streak: usize,
    fitted_before: bool,
}

impl LineTracker {
    /// A tracker for a line expected near `start_x_m`.
    #[must_use]
    pub fn new(name: &str, start_x_m: f64, bands: usize) -> Self {
        Self {
            name: name.to_string(),
            start_x_m,
            filters: vec![None; bands],
            windows: Vec::with_capacity(bands),
            unseen_frames: 0,
            columns: Vec::new(),
            curve_on: false,
            curve_streak: 0,
            fitted_before: false,
            scratch: StartUpScratch::default(),
            start_near_m: None,
            start_on: None,
            saved: Saved {
                filters: Vec::with_capacity(bands),
                windows: Vec::with_capacity(bands),
                ..Saved::default()
            },
        }
    }

    /// Where start-up would put the line in `votes` this frame ([`Consensus`]'s candidate for
    /// it), without changing its windows.
    pub(crate) fn candidate(
        &mut self,
        votes: &Gray,
        view: &BirdsEye,
        cfg: &WindowConfig,
        min_vote: u8,
    ) -> StartLine {
        let centre = (self.start_x_m, START_PRIOR_M);
        self.candidate_near(centre, votes, view, cfg, min_vote)
    }

    /// [`LineTracker::candidate`] with the search and its prior centred on `x_m` (metres at the
    /// view's near edge) with standard deviation `prior_m`, instead of the start position.
    pub(crate) fn candidate_near(
        &mut self,
        (x_m, prior_m): (f64, f64),
        votes: &Gray,
        view: &BirdsEye,
        cfg: &WindowConfig,
        min_vote: u8,
    ) -> StartLine {
        let centre = (x_m, prior_m, None);
        start_up(
            votes,
            view,
            cfg,
            self.start_x_m,
            centre,
            min_vote,
            &mut self.scratch,
        )
    }

    /// [`start_pair`] in `votes` with this line's start-up buffers (sized by its start-ups,
    /// so that no frame allocates): the two ego lines' places as a pair, for lines starting at
    /// `starts` (left, right), heading up to `limits.0` metres across per metre ahead, a lane's
    /// width apart within `limits.1` metres.
    pub(crate) fn find_pair(
        &mut self,
        (votes, view): (&Gray, &BirdsEye),
        cfg: &WindowConfig,
        min_vote: u8,
        starts: (f64, f64),
        limits: (f64, f64),
    ) -> Option<(StartLine, StartLine)> {
        let hits = &mut self.scratch.hits;
        start_pair(votes, view, cfg, min_vote, starts, limits, hits)
    }

    /// Forgets the line and puts its windows on `line` (a candidate found already) in the
    /// next [`LineTracker::track`]'s start-up instead of searching for one.
    pub(crate) fn start_on(&mut self, line: StartLine) {
        self.reset();
        self.start_on = Some(line);
    }

    /// Keeps the line's windows, filters and curve state for [`LineTracker::restore`].
    pub(crate) fn save(&mut self) {
        let s = &mut self.saved;
        s.filters.clear();
        s.filters.extend_from_slice(&self.filters);
        s.windows.clear();
        s.windows.extend_from_slice(&self.windows);
        (s.unseen_frames, s.curve_on, s.curve_streak, s.fitted_before) = (
            self.unseen_frames,
            self.curve_on,
            self.curve_streak,
            self.fitted_before,
        );
    }

    /// Puts back what [`LineTracker::save`] kept.
    pub(crate) fn restore(&mut self) {
        let s = &self.saved;
        self.filters.clear();
        self.filters.extend_from_slice(&s.filters);
        self.windows.clear();
        self.windows.extend_from_slice(&s.windows);
        (
            self.unseen_frames,
            self.curve_on,
            self.curve_streak,
            self.fitted_before,
        ) = (s.unseen_frames, s.curve_on, s.curve_streak, s.fitted_before);
        self.start_on = None;
    }

    /// Forgets the line and has its next start-up look around `x_m` (metres at the view's near
    /// edge) instead of its start position, on its own side of the vehicle: the other ego line,
    /// seen clearly, says where this one should be (a lane's width away) better than a fixed
    /// start position does when the car drives off-centre.
    ///
    /// `prior_m` is the prior's standard deviation on the place; with `slope` (metres across
    /// per metre ahead, the other line's chord over the view) the candidates head within
    /// `MAX_START_SLOPE` (0.05) of it and must end within `search_m` of where that line, shifted,
    /// ends, instead of staying on their side of the vehicle's axis: a car angled in its lane
    /// sees its lines cross the axis ahead.
    pub fn start_up_near(
        &mut self,
        x_m: f64,
        prior_m: f64,
        slope: Option<f64>,
        unseen_frames: usize,
    ) {
        let guide = slope.map(|slope| Guide { slope, bend: 0.0 });
        self.start_up_guided(x_m, prior_m, guide, unseen_frames);
    }

    /// [`LineTracker::start_up_near`] with a guide that may bend: the candidates are the
    /// guiding curve shifted (the other ego line's shape beside a curved one).
    pub(crate) fn start_up_guided(
        &mut self,
        x_m: f64,
        prior_m: f64,
        guide: Option<Guide>,
        unseen_frames: usize,
    ) {
        self.restart(unseen_frames);
        self.start_near_m = Some((x_m, prior_m, guide));
    }

    /// The start position: where start-up looks for the line, metres (W frame x).
    #[must_use]
    pub fn start_x_m(&self) -> f64 {
        self.start_x_m
    }

    /// The windows of the last frame, nearest first.
    #[must_use]
    pub fn windows(&self) -> &[Window] {
        &self.windows
    }

    /// Forgets the line (start-up again on the next frame).
    pub fn reset(&mut self) {
        self.restart(0);
    }

    /// Whether the line has no filters: the next frame starts it up.
    #[must_use]
    pub fn is_fresh(&self) -> bool {
        self.filters.iter().all(Option::is_none)
    }

    /// Frames in a row in which too few windows saw the line.
    #[must_use]
    pub fn unseen_frames(&self) -> usize {
        self.unseen_frames
    }

    /// Undoes a start-up that found too little, for a second one in the same frame: the
    /// filters forgotten and the count of unseen frames put back to `unseen_frames`.
    pub fn restart(&mut self, unseen_frames: usize) {
        self.filters.iter_mut().for_each(|f| *f = None);
        self.unseen_frames = unseen_frames;
        self.curve_on = false;
        self.curve_streak = 0;
        self.fitted_before = false;
    }

    /// Gives up window `band`'s sighting of this frame: it saw another line's paint. It no
    /// longer counts as seen and its filter is dropped, so that the band starts afresh.
    pub fn disown(&mut self, band: usize) {
        if let Some(w) = self.windows.get_mut(band) {
            w.seen = false;
            w.measured = None;
        }
        if let Some(f) = self.filters.get_mut(band) {
            *f = None;
        }
    }

    /// Places every window on `x_at(y)` (metres at distance `y`) with a fresh filter: a line
    /// lost from view is re-acquired from a parallel neighbour's fit. Before the first frame
    /// (no windows yet) it does nothing.
    pub fn reseed(&mut self, x_at: &dyn Fn(f64) -> f64, measurement_noise_m: f64) {
        for (f, w) in self.filters.iter_mut().zip(&mut self.windows) {
            let x = x_at(w.y_m);
            if x.is_finite() {
                *f = Some(Kalman::new(x, measurement_noise_m));
                w.x_m = x;
            }
        }
    }

    /// Carries the line, fitted as `fit`, from the view `old` into the view `new`, whose
    /// ground `to_new` maps the old ground onto (metres to metres; `None` where a point has no
    /// place there: the camera's calibration corrected online, [`crate::online`]). `fit`'s
    /// curve over the old view's depth and 5 m beyond either edge is mapped point by point,
    /// and the filter of each window that saw the line restarted on it at its band of the new
    /// view, so that no window keeps a prediction made through the old camera. A window that
    /// did not see the line is restarted on it too where `on_fit` (the robust model's unseen
    /// windows move onto the fit anyway, [`Consensus::decay`]), and otherwise has no filter,
    /// so that it is placed from its seen neighbours as a new band is (carried, a tight
    /// turn's unseen bands on the fit's extrapolation missed the line coming into them:
    /// docs/lane-vision.md). Returns the fit of the windows so placed that saw the line, of
    /// `fit`'s degree; `None`, and the line untouched, where the mapped curve misses a band or
    /// the windows give no fit.
    pub fn carry_over(
        &mut self,
        fit: &LineFit,
        to_new: &dyn Fn(f64, f64) -> Option<(f64, f64)>,
        (old, new): (&BirdsEyeConfig, &BirdsEye),
        on_fit: bool,
        measurement_noise_m: f64,
    ) -> Option<LineFit> {
        const SAMPLES: usize = 128;
        // Past the view's edges by a band or so, so that the edge bands have points either
        // side once the ground moved.
        let (lo, hi) = (old.near_m - 5.0, old.far_m + 5.0);
        let mut pts = [(0.0f64, 0.0f64); SAMPLES];
        let mut n = 0;
        for i in 0..SAMPLES {
            let y = lo + (hi - lo) * i as f64 / (SAMPLES - 1) as f64;
            if let Some((x2, y2)) =
                to_new(fit.x_at(y), y).filter(|p| p.0.is_finite() && p.1.is_finite())
            {
                pts[n] = (x2, y2);
                n += 1;
            }
        }
        let pts = &pts[..n];
        // The windows at the new view's bands (its edges may have moved:
        // `OnlineCalibrator::view_for`), and their fit, before anything of the line changes.
        let (h, bands) = (new.size().1, self.windows.len());
        let mut placed = self.windows.clone();
        let mut used = [false; MAX_BANDS];
        for (band, (p, u)) in placed.iter_mut().zip(&mut used).enumerate() {
            p.y_m = band_centre_m(new, band_rows(h, bands, band));
            p.x_m = along_polyline(pts, p.y_m)?;
            *u = p.seen;
        }
        let carried = fit_windows(&placed, &used, fit.line, fit.degree)?;
        for ((f, w), p) in self.filters.iter_mut().zip(&mut self.windows).zip(&placed) {
            *f = (p.seen || on_fit).then(|| Kalman::new(p.x_m, measurement_noise_m));
            *w = *p;
        }
        Some(carried)
    }

    /// Drops the window farthest from `fit` if it is farther than `max_m`: it no longer counts
    /// as seen this frame and its filter restarts on the fit. Returns whether one was dropped.
    pub fn drop_outlier(&mut self, fit: &LineFit, max_m: f64, measurement_noise_m: f64) -> bool {
        let worst = self
            .windows
            .iter()
            .enumerate()
            .filter(|(_, w)| w.seen)
            .map(|(k, w)| (k, (w.x_m - fit.x_at(w.y_m)).abs()))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match worst {
            Some((k, d)) if d > max_m => {
                let w = &mut self.windows[k];
                w.seen = false;
                w.measured = None;
                w.x_m = fit.x_at(w.y_m);
                if let Some(f) = self.filters.get_mut(k) {
                    *f = Some(Kalman::new(w.x_m, measurement_noise_m));
                }
                true
            }
            _ => false,
        }
    }

    /// Runs the windows over `votes` (the view's vote image).
    pub fn track(&mut self, votes: &Gray, view: &BirdsEye, cfg: &WindowConfig, min_vote: u8) {
        let bands = cfg.bands.max(1);
        if self.filters.len() != bands {
            self.filters = vec![None; bands];
        }
        let (w, h) = (votes.width, votes.height);
        let band_h = h as f64 / bands as f64;
        let m = view.config().m_per_px;
        self.windows.clear();
        if cfg.peak_m.is_some() {
            // The widest window (slope capped at 1.5), so that no later frame allocates.
            let widest = ((cfg.width_m + band_h * m * 1.5) / m).ceil() as usize + 2;
            self.columns.clear();
            self.columns.reserve(widest.min(w + 1));
        }
        let mut rate_along: f64 = 0.0;
        // The last seen windows (band, x), the newest first: `seen_before` of them hold.
        let mut recent = [(0usize, 0.0f64); FOLLOW_WINDOWS];
        let mut seen_before = 0usize;
        let cols = &mut self.columns;
        // Where start-up puts a window chain without a filter (found once a frame).
        let mut startup: Option<StartLine> = self.start_on.take();
        for band in 0..bands {
            let (row_lo, row_hi) = band_rows(h, bands, band);
            let y_m = band_centre_m(view, (row_lo, row_hi));
            let filter = &mut self.filters[band];
            let fresh = filter.is_none();
            let centre = match filter {
                Some(f) => {
                    f.predict(cfg.process_noise_m);
                    f.x
                }
                None => match (seen_before > 0).then_some(recent[0]) {
                    // The robust model follows the start-up's line, slant and all.
                    Some((b, x)) if cfg.consensus.is_none() => x + rate_along * (band - b) as f64,
                    _ => startup
                        .get_or_insert_with(|| {
                            let centre =
                                self.start_near_m
                                    .unwrap_or((self.start_x_m, START_PRIOR_M, None));
                            start_up(
                                votes,
                                view,
                                cfg,
                                self.start_x_m,
                                centre,
                                min_vote,
                                &mut self.scratch,
                            )
                        })
                        .x_at(y_m),
                },
            };
            let band_m = band_h * m;
            let slope = (rate_along / band_m).abs().min(1.5);
            let rows = (row_lo, row_hi);
            let mut got = measure(
                votes, view, cfg, min_vote, rows, band_m, slope, centre, cols,
            );
            if !got.seen && fresh && cfg.consensus.is_some() {
                // The line's own direction, fitted to its last seen windows: a curve leaves
                // the line start-up put a fresh window on (straight, or another line's bend),
                // a band at a time, and the windows follow it (the paper's sliding search)
                // where nothing was seen there.
                let along = follow(&recent[..seen_before.min(FOLLOW_WINDOWS)], band, band_m)
                    .filter(|&(_, slope)| {
                        startup.is_some_and(|s| (slope - s.slope_at(y_m)).abs() > FOLLOW_BEND)
                    })
                    .map(|(x, _)| x)
                    .filter(|&x| (x - centre).abs() > 0.5 * cfg.width_m);
                if let Some(along) = along {
                    let again =
                        measure(votes, view, cfg, min_vote, rows, band_m, slope, along, cols);
                    if again.seen {
                        got = again;
                    }
                }
            }
            let Measured { n, mean, row, seen } = got;
            let x = if seen {
                let f = filter.get_or_insert_with(|| Kalman::new(mean, cfg.measurement_noise_m));
                f.update(mean, cfg.measurement_noise_m);
                if seen_before > 0 {
                    let (b, px) = recent[0];
                    rate_along = (f.x - px) / (band - b) as f64;
                }
                recent.rotate_right(1);
                recent[0] = (band, f.x);
                seen_before += 1;
                f.x
            } else {
                centre
            };
            let at_y_m = view.config().far_m - (row + 0.5) * m;
            self.windows.push(Window {
                x_m: x,
                y_m,
                pixels: n,
                seen,
                measured: seen.then_some((mean, at_y_m)),
            });
        }
        let seen = self.windows.iter().filter(|w| w.seen).count();
        self.unseen_frames = if seen < cfg.min_windows {
            self.unseen_frames + 1
        } else {
            0
        };
        let strayed = cfg.anchor_m.is_some_and(|a| {
            self.windows
                .iter()
                .find(|w| w.seen)
                .is_some_and(|w| (w.x_m - self.start_x_m).abs() > a)
        });
        self.start_near_m = None;
        if strayed {
            // What the windows saw is not this line: nothing of it this frame.
            self.windows.iter_mut().for_each(|w| {
                w.seen = false;
                w.measured = None;
            });
            self.reset();
        } else if cfg.reacquire_frames > 0 && self.unseen_frames >= cfg.reacquire_frames {
            // The windows stay for this frame's pictures; the next frame starts up.
            self.reset();
        } else if seen == 0 {
            // Nothing of the line in this frame: predictions alone drift; start afresh next time
            // if it stays away (the caller reports `lost`).
            for (f, w) in self.filters.iter_mut().zip(&self.windows) {
                if let Some(k) = f {
                    k.x = w.x_m;
                }
            }
        }
    }
}

/// Where the polyline through `pts` (`(x, y)` pairs in order along it) passes `y`: `x` on its
/// first segment spanning `y`, linearly between the segment's ends; `None` where none spans it.
pub(crate) fn along_polyline(pts: &[(f64, f64)], y: f64) -> Option<f64> {
    pts.windows(2).find_map(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        let (a, b) = (y0.min(y1), y0.max(y1));
        (y >= a && y <= b && b > a).then(|| x0 + (x1 - x0) * (y - y0) / (y1 - y0))
    })
}

/// The view rows `(first, end)` of band `band` of `bands` in a view `h` rows high: band 0 is
/// the nearest, at the bottom of the view.
fn band_rows(h: usize, bands: usize, band: usize) -> (usize, usize) {
    let band_h = h as f64 / bands as f64;
    let r1 = h as f64 - band as f64 * band_h;
    ((r1 - band_h).max(0.0) as usize, (r1 as usize).min(h))
}

/// The distance ahead of the middle of view rows `(first, end)`, metres: a band's centre.
fn band_centre_m(view: &BirdsEye, (first, end): (usize, usize)) -> f64 {
    view.ground_of(0.0, 0.5 * (first + end) as f64 - 0.5).1
}

/// How many bands past the last seen window a line is followed along its own direction
/// ([`LineTracker::track`]): three, so that a dashed line's gap is crossed (6 m of a 9 m
/// period: up to two of CULane's 4.1 m bands, three of TuSimple's 2.8 m).
const FOLLOW_BANDS: usize = 3;

/// How many of the last seen windows give a line's own direction: three (at least two bands'
/// depth apart: 8.2 m of CULane's view, 5.7 m of TuSimple's), so that one window's noise
/// (0.05 m) tilts it by 0.01 m/m or less.
const FOLLOW_WINDOWS: usize = 3;

/// How far the line's own direction must turn from start-up's line, in the band's depth,
/// before a window that saw nothing there follows it instead (metres across per metre along):
/// 0.02, the turn of a 400 m curve over 8 m, twice the direction's noise.
const FOLLOW_BEND: f64 = 0.02;

/// Where the line whose last seen windows are `recent` (band, x in metres, the newest first;
/// all of [`FOLLOW_WINDOWS`] needed) lies in `band`, `band_m` deep, on their least-squares
/// straight line, and that line's slope (metres across per metre along); `None` when there are
/// too few or the newest is more than [`FOLLOW_BANDS`] behind.
fn follow(recent: &[(usize, f64)], band: usize, band_m: f64) -> Option<(f64, f64)> {
    if recent.len() < FOLLOW_WINDOWS || band.checked_sub(recent[0].0)? > FOLLOW_BANDS {
        return None;
    }
    let n = recent.len() as f64;
    let (mb, mx) = recent
        .iter()
        .fold((0.0, 0.0), |(b, x), &(k, v)| (b + k as f64 / n, x + v / n));
    let (mut sbb, mut sbx) = (0.0, 0.0);
    for &(k, v) in recent {
        let d = k as f64 - mb;
        sbb += d * d;
        sbx += d * (v - mx);
    }
    if sbb <= 0.0 || band_m <= 0.0 {
        return None;
    }
    let per_band = sbx / sbb;
    Some((mx + per_band * (band as f64 - mb), per_band / band_m))
}

/// What one window saw of a line.
#[derive(Debug, Clone, Copy)]
struct Measured {
    /// Line pixels in it.
    n: usize,
    /// Their vote-weighted mean, metres (W frame x); meaningless when none.
    mean: f64,
    /// Their vote-weighted mean view row; meaningless when none.
    row: f64,
    /// Whether they are enough and narrow enough to be the line.
    seen: bool,
}

/// The window of the band `rows` (view rows, `band_m` deep) centred at `centre_m`, widened
/// for a line crossing it at `slope` (metres across per metre along), measured in `votes`;
/// `cols` holds the column sums (reused).
#[allow(clippy::too_many_arguments)]
fn measure(
    votes: &Gray,
    view: &BirdsEye,
    cfg: &WindowConfig,
    min_vote: u8,
    (row_lo, row_hi): (usize, usize),
    band_m: f64,
    slope: f64,
    centre: f64,
    cols: &mut Vec<f64>,
) -> Measured {
    let w = votes.width;
    let m = view.config().m_per_px;
    let col_of = |x: f64| (x - view.config().left_m) / m - 0.5;
    // An oblique line crosses the band over its height times its slope: the window
    // widens by that much, so that it holds the whole crossing, not a biased part.
    let half = 0.5 * (cfg.width_m + band_m * slope);
    let (mut c0, mut c1) = (
        col_of(centre - half).ceil().max(0.0) as usize,
        (col_of(centre + half).floor().max(-1.0) + 1.0).min(w as f64) as usize,
    );
    if let Some(peak_m) = cfg.peak_m {
        cols.clear();
        cols.extend((c0..c1.max(c0)).map(|c| {
            (row_lo..row_hi)
                .map(|r| votes.data[r * w + c])
                .filter(|&v| v >= min_vote)
                .map(f64::from)
                .sum::<f64>()
        }));
        let strip = (((peak_m + band_m * slope) / m).round() as usize).max(1);
        if cols.len() > strip {
            // The strongest strip of `strip` columns (the first of equals).
            let mut sum: f64 = cols[..strip].iter().sum();
            let mut best = (sum, 0);
            for k in strip..cols.len() {
                sum += cols[k] - cols[k - strip];
                if sum > best.0 {
                    best = (sum, k + 1 - strip);
                }
            }
            c0 += best.1;
            c1 = c0 + strip;
        }
    }
    let (mut n, mut sw, mut sx, mut sxx, mut sr) = (0usize, 0.0, 0.0, 0.0, 0.0);
    for r in row_lo..row_hi {
        for c in c0..c1.max(c0) {
            let v = votes.data[r * w + c];
            if v >= min_vote {
                let x = view.config().left_m + (c as f64 + 0.5) * m;
                let wt = f64::from(v);
                n += 1;
                sw += wt;
                sx += wt * x;
                sxx += wt * x * x;
                sr += wt * r as f64;
            }
        }
    }
    let mean = if sw > 0.0 { sx / sw } else { centre };
    let row = if sw > 0.0 {
        sr / sw
    } else {
        0.5 * (row_lo + row_hi) as f64
    };
    let spread = if sw > 0.0 {
        (sxx / sw - mean * mean).max(0.0).sqrt()
    } else {
        f64::INFINITY
    };
    // A line crossing the band obliquely spreads over the band's height times its
    // slope (a uniform spread of that width has a standard deviation of width/sqrt 12),
    // so the limit grows with the slope seen in the nearer bands: in a tight turn the
    // line runs at 40-60 deg across the view.
    let oblique = band_m * slope / 12f64.sqrt();
    let seen = n >= cfg.min_pixels && spread <= cfg.max_spread_m + oblique;
    Measured { n, mean, row, seen }
}

/// Rows of the view sampled by [`coverage`]: every fourth.
pub const COVERAGE_ROW_STEP: usize = 4;

/// How well a line `x_at(y)` (metres) is seen in `votes`: of every fourth row of the view, the
/// rows with a line pixel within 0.1 m of it. A line crossing others or a textured fence
/// slantwise scores a row per crossing; paint along it, most rows (a dashed line, half).
pub(crate) fn coverage(
    votes: &Gray,
    view: &BirdsEye,
    min_vote: u8,
    x_at: impl Fn(f64) -> f64,
) -> usize {
    let (w, h) = (votes.width, votes.height);
    let vc = view.config();
    let m = vc.m_per_px;
    let strip = ((0.1 / m).round() as isize).max(1);
    let mut n = 0;
    for r in (0..h).step_by(COVERAGE_ROW_STEP) {
        let y = vc.far_m - (r as f64 + 0.5) * m;
        let Some(c) = rounded_column((x_at(y) - vc.left_m) / m - 0.5) else {
            continue;
        };
        let hit = (c.saturating_sub(strip).max(0)..=c.saturating_add(strip).min(w as isize - 1))
            .any(|cc| votes.data[r * w + cc as usize] >= min_vote);
        n += usize::from(hit);
    }
    n
}

/// [`coverage`] of the line `x_at` moved across by each of `offsets_m` (metres), into `out`
/// (one count an offset): the same counts, each sampled row's line evaluated once for all of
/// them (the innermost solid line's profile, [`InnerLine`], asks for some 25 a frame).
pub(crate) fn coverage_shifted(
    votes: &Gray,
    view: &BirdsEye,
    min_vote: u8,
    x_at: impl Fn(f64) -> f64,
    offsets_m: &[f64],
    out: &mut [usize],
) {
    let (w, h) = (votes.width, votes.height);
    let vc = view.config();
    let m = vc.m_per_px;
    let strip = ((0.1 / m).round() as isize).max(1);
    out.iter_mut().for_each(|n| *n = 0);
    for r in (0..h).step_by(COVERAGE_ROW_STEP) {
        let y = vc.far_m - (r as f64 + 0.5) * m;
        let x = x_at(y);
        let row = &votes.data[r * w..(r + 1) * w];
        for (n, &d) in out.iter_mut().zip(offsets_m) {
            let Some(c) = rounded_column((x + d - vc.left_m) / m - 0.5) else {
                continue;
            };
            let hit = (c.saturating_sub(strip).max(0)
                ..=c.saturating_add(strip).min(w as isize - 1))
                .any(|cc| row[cc as usize] >= min_vote);
            *n += usize::from(hit);
        }
    }
}

/// Start-up's buffers, kept between frames so that only the first frame allocates.
#[derive(Debug, Clone, Default)]
struct StartUpScratch {
    /// The candidates' best score and slope per start column.
    best: Vec<(usize, f64)>,
    /// The vote image's rows as [`coverage`] samples them.
    hits: HitRows,
    /// Per candidate slope, per sampled row, the column offset of the line from its start
    /// column ([`column_offset`]).
    offsets: Vec<Option<i32>>,
    /// Per candidate slope, per start column, the rows that see the candidate.
    counts: Vec<u32>,
    /// Tests only: no offsets, every column computed as [`coverage`] computes it (the
    /// reference the offsets are tested against).
    #[cfg(test)]
    exact: bool,
}

/// The least margin, pixels, by which a column offset must miss a half-way point between two
/// columns to be taken as rounded ([`tie_margin_px`]): far below any real line's place.
const TIE_MARGIN_PX: f64 = 1e-6;

/// How near, pixels, a column offset may lie to a half-way point between two columns and
/// still be taken as rounded, for lines whose places in metres stay within `reach_m` of the
/// vehicle's axis in a view of `m_per_px` metres a pixel: 1024 times the bound on the
/// rounding error of the column's own computation (a few roundings of values up to `reach_m`,
/// each off by at most `reach_m` x machine epsilon, then divided by the pixel size), and at
/// least [`TIE_MARGIN_PX`]. For a 10 cm view 8 m wide about 1e-10 pixel, so the least margin
/// applies; a view of nanometre pixels still gets a safe one. Infinite for an infinite reach
/// (every column then computed as [`coverage`] computes it).
fn tie_margin_px(reach_m: f64, m_per_px: f64) -> f64 {
    TIE_MARGIN_PX.max(1024.0 * f64::EPSILON * reach_m / m_per_px)
}

/// The whole number of columns `t` (a line's offset, in columns, from a column centre) rounds
/// to, when it lies farther than `margin_px` ([`tie_margin_px`]) from a half-way point: then a
/// line through column `c`'s centre lies in column `c` plus it, as [`coverage`]'s own
/// arithmetic finds it (whose result differs from `c + t` by far less than the margin).
/// `None` near a half, for non-finite `t` and beyond `i32`: the caller then computes the
/// column itself.
fn column_offset(t: f64, margin_px: f64) -> Option<i32> {
    // NaN and infinities fail the test too.
    if !t.is_finite() || t.abs() >= f64::from(i32::MAX / 2) {
        return None;
    }
    let below = t.floor();
    let frac = t - below;
    // A NaN margin would pass every offset: it counts as infinite.
    if (frac - 0.5).abs() < margin_px || margin_px.is_nan() {
        return None;
    }
    Some(below as i32 + i32::from(frac > 0.5))
}

/// [`coverage`]'s sampled rows of one vote image with each column's strip already searched: a
/// column is marked where a line pixel lies within the strip either side of it. Start-up
/// scores some thousand candidate lines a frame against the same rows; with the marks each
/// row costs one look-up instead of a strip of them, and the count is [`coverage`]'s, to the
/// row (the same column arithmetic, or an offset that rounds to the same column:
/// [`HitRows::count_columns`]).
#[derive(Debug, Clone, Default)]
struct HitRows {
    /// Per sampled row, its distance ahead, metres (W frame y).
    y_m: Vec<f64>,
    /// Per sampled row, `stride` marks: column `c` (from a strip left of the view to a strip
    /// right of it) at `c + strip`.
    marks: Vec<bool>,
    stride: usize,
    /// Half-width of the searched strip, pixels (0.1 m).
    strip: isize,
}

impl HitRows {
    /// Marks the rows of `votes` that [`coverage`] samples.
    fn fill(&mut self, votes: &Gray, view: &BirdsEye, min_vote: u8) {
        let (w, h) = (votes.width, votes.height);
        let vc = view.config();
        let m = vc.m_per_px;
        let strip = ((0.1 / m).round() as isize).max(1);
        self.strip = strip;
        self.stride = w + 2 * strip as usize;
        self.y_m.clear();
        self.marks.clear();
        let last = w as isize - 1;
        for r in (0..h).step_by(COVERAGE_ROW_STEP) {
            self.y_m.push(vc.far_m - (r as f64 + 0.5) * m);
            let row = &votes.data[r * w..(r + 1) * w];
            self.marks.extend((-strip..=last + strip).map(|c| {
                let (lo, hi) = ((c - strip).max(0), (c + strip).min(last));
                lo <= hi
                    && row[lo as usize..=hi as usize]
                        .iter()
                        .any(|&v| v >= min_vote)
            }));
        }
    }

    /// [`coverage`] in the marked rows of the lines through the centres of the start columns
    /// `lo..lo + counts.len()` at the view's near edge, added into `counts` (one a column):
    /// lines of one slope, whose column offsets from their start column at the marked rows
    /// are `offsets` ([`column_offset`], one a marked row). Where an offset is `None`, each
    /// line's column in that row is computed from `x_at(col, y)` (metres; the line of start
    /// column `col`) as [`coverage`] computes it: with all `None`, any lines. The same counts,
    /// a row at a time: where the offset is known a row adds a slice of marks to a slice of
    /// counts (it had been a look-up a line and a row, most of start-up's time on CULane).
    fn count_columns(
        &self,
        view: &BirdsEye,
        lo: usize,
        offsets: &[Option<i32>],
        x_at: impl Fn(usize, f64) -> f64,
        counts: &mut [u32],
    ) {
        debug_assert_eq!(offsets.len(), self.y_m.len(), "one offset a marked row");
        let vc = view.config();
        let m = vc.m_per_px;
        let n = counts.len() as isize;
        let stride = self.stride as isize;
        let rows = self.marks.chunks_exact(self.stride).zip(&self.y_m);
        for ((row, &y), &offset) in rows.zip(offsets) {
            match offset {
                Some(o) => {
                    // The mark of column `lo + j` lies at `first + j`, in the row where
                    // 0 <= first + j < stride.
                    let first = lo as isize + o as isize + self.strip;
                    let (j0, j1) = ((-first).clamp(0, n), (stride - first).clamp(0, n));
                    if j0 < j1 {
                        let marks = &row[(first + j0) as usize..(first + j1) as usize];
                        let counts = &mut counts[j0 as usize..j1 as usize];
                        for (c, &mark) in counts.iter_mut().zip(marks) {
                            *c += u32::from(mark);
                        }
                    }
                }
                None => {
                    for (j, c) in counts.iter_mut().enumerate() {
                        let Some(col) = rounded_column((x_at(lo + j, y) - vc.left_m) / m - 0.5)
                        else {
                            continue;
                        };
                        let hit = col
                            .checked_add(self.strip)
                            .and_then(|k| usize::try_from(k).ok())
                            .and_then(|k| row.get(k));
                        *c += u32::from(hit.is_some_and(|&h| h));
                    }
                }
            }
        }
    }
}

/// `v.round() as isize` (half away from zero, saturating), or `None` where `v` is not finite:
/// the same integer without `f64::round`, a library call on CPUs without SSE4.1 and a sixth
/// of [`coverage`]'s time (the start-up scores thousands of candidate lines a frame). Below
/// 2^52 the truncation and the fraction it leaves are exact; above, `v` is an integer.
#[inline]
fn rounded_column(v: f64) -> Option<isize> {
    if !v.is_finite() {
        return None;
    }
    if v.abs() >= 4_503_599_627_370_496.0 {
        return Some(v as isize);
    }
    let t = v as i64;
    let frac = v - t as f64;
    Some((t + i64::from(frac >= 0.5) - i64::from(frac <= -0.5)) as isize)
}

/// Standard deviation of the start-up's prior on a line's place around its start position,
/// metres.
pub(crate) const START_PRIOR_M: f64 = 0.6;

/// Standard deviation of the prior on a line's place a lane's width from the other ego line,
/// metres ([`LineTracker::start_up_near`]): lanes differ in width by a few decimetres (US
/// freeways 3.35-3.75 m, the view's metres a little off), far less than a car's place in its
/// lane. Judged by design: TuSimple's tuning clip scores the same at 0.2-0.3 m.
pub(crate) const PARTNER_PRIOR_M: f64 = 0.3;

/// A normal prior of standard deviation `prior_m` on a line's place `off_m` from where it is
/// expected (1 there).
pub(crate) fn place_prior_of(off_m: f64, prior_m: f64) -> f64 {
    let z = off_m / prior_m;
    (-0.5 * z * z).exp()
}

/// Steepest start-up line, metres across per metre ahead: about 3 deg off the vehicle's heading.
const MAX_START_SLOPE: f64 = 0.05;

/// Where start-up puts a line's windows: `x = x_m + slope * (y - y_m) + bend * (y - y_m)^2`,
/// metres (W frame); straight (`bend` 0) unless a bent [`Guide`] shaped it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StartLine {
    x_m: f64,
    y_m: f64,
    slope: f64,
    bend: f64,
}

impl StartLine {
    pub(crate) fn x_at(&self, y: f64) -> f64 {
        let d = y - self.y_m;
        self.x_m + (self.slope + self.bend * d) * d
    }

    /// Metres across per metre ahead at `y`.
    pub(crate) fn slope_at(&self, y: f64) -> f64 {
        self.slope + 2.0 * self.bend * (y - self.y_m)
    }
}

/// The shape start-up's candidates take from the other ego line: `slope` (metres across per
/// metre ahead at the view's near edge) and `bend` (metres across per square metre ahead:
/// half the second derivative); the candidates head within `MAX_START_SLOPE` of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Guide {
    /// Metres across per metre ahead.
    pub(crate) slope: f64,
    /// Metres across per square metre ahead.
    pub(crate) bend: f64,
}

/// Where start-up puts a line's windows. Without [`WindowConfig::consensus`], the strongest
/// column of the view's lower half within `search_m` of `start_x_m` (the paper's histogram),
/// straight ahead. With it, every straight line (or, with a [`Guide`] that bends, every copy
/// of that curve shifted) within `search_m` of the start position and on
/// its side of the vehicle (between the consensus's lateral distances) over the view's whole
/// depth, heading up to
/// [`MAX_START_SLOPE`] off the vehicle's (or the guide's)) is a candidate, scored by the rows in which it has a
/// line pixel within 0.1 m; of the candidates that are the best of their neighbours (0.1 m either
/// side) and score at least half the side's best, the one whose score weighted by a prior on
/// its place (a normal of [`START_PRIOR_M`] around the start position) is highest: a strong line
/// where the ego lane's is expected, rather than a fence or kerb beside it. A line seen slanted (an imperfect
/// homography makes parallel lines converge) is then one candidate, not a smear.
///
/// `scratch` holds the candidates' scores, the marked rows and the slopes' column offsets
/// (kept between frames, so that only the first frame allocates); the rows are marked and the
/// offsets made once a call, for all its candidates.
fn start_up(
    votes: &Gray,
    view: &BirdsEye,
    cfg: &WindowConfig,
    start_x_m: f64,
    (centre_m, prior_m, guide): (f64, f64, Option<Guide>),
    min_vote: u8,
    scratch: &mut StartUpScratch,
) -> StartLine {
    let (w, h) = (votes.width, votes.height);
    let vc = view.config();
    let m = vc.m_per_px;
    let col_of = |x: f64| (x - vc.left_m) / m - 0.5;
    let x_of = |c: usize| vc.left_m + (c as f64 + 0.5) * m;
    let straight = |x_m: f64| StartLine {
        x_m,
        y_m: vc.near_m,
        slope: 0.0,
        bend: 0.0,
    };
    let side = if start_x_m > 0.0 {
        1.0
    } else if start_x_m < 0.0 {
        -1.0
    } else {
        0.0
    };
    match cfg.consensus {
        Some(c) if side != 0.0 && w > 0 && h > 0 => {
            let (near, far) = c.lateral_m;
            // Within `search_m` of the start position, on its side of the vehicle.
            let (a, b) = (side * near, side * far);
            let (a, b) = (
                a.min(b).max(centre_m - cfg.search_m),
                a.max(b).min(centre_m + cfg.search_m),
            );
            let lo = col_of(a).ceil().max(0.0) as usize;
            let hi = (col_of(b).floor().max(0.0) as usize).min(w - 1);
            if a > b || lo > hi {
                return straight(centre_m);
            }
            let depth = (vc.far_m - vc.near_m).max(m);
            let strip = ((0.1 / m).round() as isize).max(1);
            // Slopes a strip apart at the far edge, up to 0.05 m/m (3 deg).
            let step = (2.0 * strip as f64 * m / depth).max(1e-3);
            let n_slopes = (MAX_START_SLOPE / step).floor() as isize;
            let base_slope = guide.map_or(0.0, |g| g.slope);
            let bend = guide.map_or(0.0, |g| g.bend);
            let (range_lo, range_hi) = match guide {
                // Where the guiding line, shifted, leaves the view.
                Some(g) => {
                    let end = centre_m + (g.slope + g.bend * depth) * depth;
                    (end - cfg.search_m, end + cfg.search_m)
                }
                None => (a.min(b), a.max(b)),
            };
            scratch.hits.fill(votes, view, min_vote);
            let hits = &scratch.hits;
            // Every start column's candidates share their slopes' column offsets at each row
            // (a line through a column centre): computed once, not per column.
            let rows = hits.y_m.len();
            // How far from the axis the candidates' columns are computed: the view's sides,
            // and as far again as the steepest candidate leans (and the guide bends) over the
            // view's depth.
            let steepest = base_slope.abs() + n_slopes as f64 * step;
            let reach_m =
                vc.left_m.abs().max(vc.right_m.abs()) + (steepest + bend.abs() * depth) * depth + m;
            let margin = tie_margin_px(reach_m, m);
            #[cfg(test)]
            let margin = if scratch.exact { f64::INFINITY } else { margin };
            let offsets = &mut scratch.offsets;
            offsets.clear();
            for k in -n_slopes..=n_slopes {
                let slope = base_slope + k as f64 * step;
                offsets.extend(hits.y_m.iter().map(|&y| {
                    let d = y - vc.near_m;
                    column_offset((slope + bend * d) * d / m, margin)
                }));
            }
            let offsets = &scratch.offsets;
            // Every candidate's rows counted, a slope at a time over all start columns.
            let columns = hi - lo + 1;
            let counts = &mut scratch.counts;
            counts.clear();
            // Room for every column of the view, so that no later frame allocates.
            counts.reserve((2 * n_slopes + 1) as usize * w);
            counts.resize((2 * n_slopes + 1) as usize * columns, 0);
            for (i, counts) in counts.chunks_exact_mut(columns).enumerate() {
                let slope = base_slope + (i as isize - n_slopes) as f64 * step;
                hits.count_columns(
                    view,
                    lo,
                    &offsets[i * rows..(i + 1) * rows],
                    |col, y| x_of(col) + (slope + bend * (y - vc.near_m)) * (y - vc.near_m),
                    counts,
                );
            }
            let counts = &scratch.counts;
            // A line that leaves its range within the view is no candidate.
            let score = |col: usize, x0: f64, k: isize, slope: f64| -> usize {
                let x_far = x0 + (slope + bend * depth) * depth;
                if !(range_lo..=range_hi).contains(&x_far) {
                    return 0;
                }
                counts[(k + n_slopes) as usize * columns + col - lo] as usize
            };
            // Per start column, the best slope.
            let best_at = |col: usize| -> (usize, f64) {
                let x0 = x_of(col);
                (-n_slopes..=n_slopes)
                    .map(|k| {
                        let slope = base_slope + k as f64 * step;
                        (score(col, x0, k, slope), slope)
                    })
                    .fold((0, 0.0), |acc, v| if v.0 > acc.0 { v } else { acc })
            };
            let best = &mut scratch.best;
            best.clear();
            // One score a column at most, so that no later frame allocates.
            best.reserve(w);
            best.extend((lo..=hi).map(best_at));
            let top = best.iter().map(|b| b.0).max().unwrap_or(0);
            let floor = cfg.min_pixels.max(top.div_ceil(2)).max(1);
            let reach = strip as usize;
            let mut chosen: Option<(f64, StartLine)> = None;
            for (i, &(v, slope)) in best.iter().enumerate() {
                if v < floor {
                    continue;
                }
                let col = lo + i;
                let neighbours = (i.saturating_sub(reach)..=(i + reach).min(best.len() - 1))
                    .filter(|&j| j != i)
                    .all(|j| best[j].0 <= v);
                let d = -(v as f64) * place_prior_of(x_of(col) - centre_m, prior_m);
                if neighbours && chosen.is_none_or(|(b, _)| d < b) {
                    let line = StartLine {
                        x_m: x_of(col),
                        y_m: vc.near_m,
                        slope,
                        bend,
                    };
                    chosen = Some((d, line));
                }
            }
            if let Some((_, line)) = chosen {
                return line;
            }
            straight(centre_m)
        }
        _ => {
            let count = |c: usize| {
                (h / 2..h)
                    .filter(|&r| votes.data[r * w + c] >= min_vote)
                    .count()
            };
            let lo = col_of(start_x_m - cfg.search_m).max(0.0) as usize;
            let hi = (col_of(start_x_m + cfg.search_m).max(0.0) as usize).min(w.saturating_sub(1));
            let mut best = (0usize, start_x_m);
            for col in lo..=hi {
                let n = count(col);
                if n > best.0 {
                    best = (n, x_of(col));
                }
            }
            straight(best.1)
        }
    }
}

/// Most near-edge places a side of [`start_pair`] scores (on the stack: no allocation).
const PAIR_PLACES: usize = 64;

/// Where start-up puts the two ego lines' windows when neither was found alone (under
/// [`WindowConfig::consensus`]): the pair of straight lines with one slope, up to `max_slope`
/// metres across per metre ahead either way, which pass the vehicle (y = 0) within `search_m`
/// of the start positions `(left_m, right_m)`, lie as far apart as those (the lane's width)
/// within `slack_m`, start at the view's near edge on their sides of the vehicle, and are each
/// seen (in `hits`, the rows [`coverage`] samples, marked once) in at least a quarter of the
/// rows in which they cross the view;
/// of those, the pair whose weaker line is seen in the most rows (then the most rows of
/// both). No band holds their far ends, as one holds a line's own start-up's: a car yawed 3
/// deg in its lane sees its right line cross the axis 36 m ahead, and the two lines, parallel
/// a lane apart, are what a slanted mark (a truck's edge) is not. `None` where no pair
/// qualifies. The places are a pixel apart, or [`PAIR_PLACES`] evenly over the search where
/// that is more.
fn start_pair(
    votes: &Gray,
    view: &BirdsEye,
    cfg: &WindowConfig,
    min_vote: u8,
    (left_m, right_m): (f64, f64),
    (max_slope, slack_m): (f64, f64),
    hits: &mut HitRows,
) -> Option<(StartLine, StartLine)> {
    let vc = view.config();
    let (m, w) = (vc.m_per_px, votes.width);
    // NaN fails these tests.
    let (limits_ok, ordered) = (max_slope >= 0.0 && slack_m >= 0.0, left_m < right_m);
    if w == 0 || votes.height == 0 || !limits_ok || !ordered {
        return None;
    }
    hits.fill(votes, view, min_vote);
    if !hits.marks.contains(&true) {
        return None;
    }
    let depth = (vc.far_m - vc.near_m).max(m);
    let strip = hits.strip as f64;
    // Slopes a strip apart at the far edge, as start-up's (at most a thousand either way).
    let step = (2.0 * strip * m / depth).max(1e-3);
    let n_slopes = (max_slope / step).floor().min(1000.0) as isize;
    // Candidates start at near-edge column centres, every `stride` columns, so that a side
    // has at most PAIR_PLACES.
    let span = ((2.0 * cfg.search_m / m).floor() as usize).saturating_add(1);
    let stride = span.div_ceil(PAIR_PLACES).max(1);
    let x_of = |c: usize| vc.left_m + (c as f64 + 0.5) * m;
    let lane = right_m - left_m;
    type Score = (usize, usize, std::cmp::Reverse<usize>);
    let mut best: Option<(Score, StartLine, StartLine)> = None;
    for k in -n_slopes..=n_slopes {
        let slope = k as f64 * step;
        // The near-edge columns of the lines passing the vehicle (y = 0) within `search_m`
        // of `start` and starting on its side.
        let columns = |start: f64, side: f64| {
            let near = |x: f64| x + slope * vc.near_m;
            let lo = ((near(start - cfg.search_m) - vc.left_m) / m - 0.5)
                .ceil()
                .max(0.0);
            // One past the last column (0: none), at most the view's width.
            let end = ((near(start + cfg.search_m) - vc.left_m) / m + 0.5)
                .floor()
                .clamp(0.0, w as f64);
            (lo as usize..end as usize)
                .step_by(stride)
                .filter(move |&c| x_of(c) * side > 0.0)
                .take(PAIR_PLACES)
        };
        let mut cols = [[0usize; PAIR_PLACES]; 2];
        let mut count = [0usize; 2];
        for (side, (start, sign)) in [(left_m, -1.0), (right_m, 1.0)].into_iter().enumerate() {
            for c in columns(start, sign) {
                cols[side][count[side]] = c;
                count[side] += 1;
            }
        }
        if count[0] == 0 || count[1] == 0 {
            continue;
        }
        // Per candidate, the rows it is seen in and the rows it crosses the view in: row by
        // row, the slope's shift from the near edge once for all candidates.
        let mut seen = [[0usize; PAIR_PLACES]; 2];
        let mut inside = [[0usize; PAIR_PLACES]; 2];
        for (row, &y) in hits.marks.chunks_exact(hits.stride).zip(&hits.y_m) {
            let Some(shift) = rounded_column(slope * (y - vc.near_m) / m) else {
                continue;
            };
            for side in 0..2 {
                for (i, &c) in cols[side][..count[side]].iter().enumerate() {
                    let at = c as isize + shift;
                    if at >= 0 && at < w as isize {
                        inside[side][i] += 1;
                        seen[side][i] += usize::from(row[(at + hits.strip) as usize]);
                    }
                }
            }
        }
        // A line counts where it is seen in a quarter of the rows it crosses the view in (a
        // dashed line, 3 m painted in 9, in a third): a candidate that only crosses a slanted
        // mark is seen in a few rows.
        let counted = |side: usize, i: usize| {
            let n = seen[side][i];
            if n > 0 && 4 * n >= inside[side][i] {
                n
            } else {
                0
            }
        };
        for i in 0..count[0] {
            let a = counted(0, i);
            if a == 0 {
                continue;
            }
            for j in 0..count[1] {
                let b = counted(1, j);
                let width = x_of(cols[1][j]) - x_of(cols[0][i]);
                if b == 0 || (width - lane).abs() > slack_m {
                    continue;
                }
                // Ties to the pair nearest the vehicle's heading, as start-up's to the straight line.
                let score = (a.min(b), a + b, std::cmp::Reverse(k.unsigned_abs()));
                if best.is_none_or(|(s, _, _)| score > s) {
                    let line = |c: usize| StartLine {
                        x_m: x_of(c),
                        y_m: vc.near_m,
                        slope,
                        bend: 0.0,
                    };
                    best = Some((score, line(cols[0][i]), line(cols[1][j])));
                }
            }
        }
    }
    best.map(|(_, l, r)| (l, r))
}

/// Highest polynomial degree of a fit.
pub const MAX_DEGREE: usize = 3;

/// A circle through a line's window centres (W frame, metres), for carrying a line seen only
/// farther ahead over to the path beside it: a park road is straights and arcs, and the path
/// `offset` beside an arc is the concentric arc, exact however far the line bends, where a
/// polynomial `x(y)` fitted to an arc that turns by 40 degrees and extrapolated back to the
/// far point turned 50 degrees the wrong way in the 5 m turn (docs/lane-vision.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArcTransfer {
    /// Centre, metres (W frame).
    pub centre_m: (f64, f64),
    /// Radius, metres.
    pub radius_m: f64,
    /// +1 where the windows lie on the side of larger x than the centre (the line bends
    /// towards -x), -1 on the other side.
    pub side: f64,
}

impl ArcTransfer {
    /// Radii above this are straight enough to be fitted as straights ([`NearStretch`]): over
    /// the view's few metres such an arc leaves its chord by millimetres.
    pub const MAX_RADIUS_M: f64 = 200.0;

    /// The least-squares circle through `points` (the algebraic fit of Kasa, on centred
    /// coordinates): `None` for fewer than three points, a point outside any view or not a
    /// number, points on a line or nearly
    /// (radius above [`ArcTransfer::MAX_RADIUS_M`]), points on both sides of the centre's x
    /// (the arc would pass its top or bottom, across the view: not one x a row, as a line's
    /// windows are), or points farther from the circle than `max_residual_m` (RMS): not an
    /// arc. An RMS spreads one stray window's distance over the run: a turn's exit whose
    /// last windows have left the arc can pass as a wider arc (in `arc_tests`, 6 windows at
    /// 2 cm as 9.88 m for 6.75 m: 3.1 cm and 4.6 deg off at the far point; a per-window
    /// limit of 2 cm fell back to the polynomial too often in SET-V, and of 4 cm measured
    /// better there but was not taken with gains tuned on this one: docs/lane-vision.md).
    #[must_use]
    pub fn fit(
        points: impl Iterator<Item = (f64, f64)> + Clone,
        max_residual_m: f64,
    ) -> Option<Self> {
        let (n, mx, my) = centroid(points.clone())?;
        if n < 3 {
            return None;
        }
        // x^2 + y^2 + D x + E y + F = 0 in least squares, on coordinates about the mean.
        let mut ata = nalgebra::Matrix3::<f64>::zeros();
        let mut atb = nalgebra::Vector3::<f64>::zeros();
        for (x, y) in points.clone() {
            let (u, v) = (x - mx, y - my);
            let row = nalgebra::Vector3::new(u, v, 1.0);
            ata += row * row.transpose();
            atb -= row * (u * u + v * v);
        }
        let sol = ata.lu().solve(&atb)?;
        let (cu, cv) = (-sol[0] / 2.0, -sol[1] / 2.0);
        let r2 = cu * cu + cv * cv - sol[2];
        if !(r2.is_finite() && r2 > 0.0) {
            return None;
        }
        let radius_m = r2.sqrt();
        if radius_m > Self::MAX_RADIUS_M {
            return None;
        }
        let centre_m = (cu + mx, cv + my);
        let squares: f64 = points
            .clone()
            .map(|(x, y)| ((x - centre_m.0).hypot(y - centre_m.1) - radius_m).powi(2))
            .sum();
        let rms = (squares / n as f64).sqrt();
        if rms.is_nan() || rms > max_residual_m {
            return None;
        }
        let right = points.clone().filter(|&(x, _)| x > centre_m.0).count();
        let side = match right {
            r if r == n => 1.0,
            0 => -1.0,
            _ => return None,
        };
        Some(Self {
            centre_m,
            radius_m,
            side,
        })
    }

    /// The path `offset_m` beside the arc (along its normal, > 0 on the side of larger x, as
    /// [`LineConfig::offset_m`](crate::pipeline::LineConfig) is across a row), at `y_m`
    /// ahead: its x, its slope dx/dy and its curvature (1/m, > 0 bending towards +x). `None`
    /// where that arc has no point at `y_m` or no radius left (the offset reaches the centre).
    #[must_use]
    pub fn at(&self, offset_m: f64, y_m: f64) -> Option<(f64, f64, f64)> {
        // Moving every point by `offset_m` along the normal that points towards +x moves it
        // away from the centre on the +x side, towards it on the other.
        let r = self.radius_m + self.side * offset_m;
        let dy = y_m - self.centre_m.1;
        let dx2 = r * r - dy * dy;
        if !(r > 0.0 && r.is_finite() && dx2 > 0.0) {
            return None;
        }
        let dx = self.side * dx2.sqrt();
        Some((self.centre_m.0 + dx, -dy / dx, -self.side / r))
    }
}

/// How many `points` there are and their mean `(x, y)` (NaN for none), for the fits of
/// [`ArcTransfer`] and [`NearStretch`]; `None` where one lies outside any view
/// ([`MAX_VIEW_EXTENT_M`](crate::ipm::MAX_VIEW_EXTENT_M) either way, or not a number), which
/// no window of a view does: a window at 1e300 m made a "straight" whose residual, taken
/// across a line that steep, was nothing.
fn centroid(mut points: impl Iterator<Item = (f64, f64)>) -> Option<(usize, f64, f64)> {
    let inside = |v: f64| v.abs() <= crate::ipm::MAX_VIEW_EXTENT_M;
    let (n, sx, sy) = points.try_fold((0usize, 0.0, 0.0), |(k, a, b), (x, y)| {
        (inside(x) && inside(y)).then_some((k + 1, a + x, b + y))
    })?;
    Some((n, sx / n as f64, sy / n as f64))
}

/// The nearest stretch of a line's windows that is one arc or one straight (W frame,
/// metres), for carrying a line seen only farther ahead over to the path beside it. A turn's
/// exit holds both: its windows fit neither one circle nor one polynomial, while its nearest
/// windows lie on one of them, and the far point is nearest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NearStretch {
    /// An arc ([`ArcTransfer`]).
    Arc(ArcTransfer),
    /// A straight `x = x0_m + slope * y`.
    Straight {
        /// x at y = 0, metres.
        x0_m: f64,
        /// dx/dy.
        slope: f64,
    },
}

impl NearStretch {
    /// How closely a stretch's windows lie on its arc or straight (RMS), metres. Chosen on
    /// SET-V's 5 m turn (the simulator's training scenario): with 5 cm (a window's
    /// measurement noise) a turn's exit passed as one arc, 14 deg off at the far point,
    /// against 9 deg at 2 cm (docs/lane-vision.md).
    pub const MAX_RESIDUAL_M: f64 = 0.02;

    /// The longest run of `points` from the first (nearest first, as the windows lie) that
    /// is a straight or an arc within `max_residual_m` (RMS), at least `min_points` (and
    /// three) long; a straight where both fit. `None` where no run is.
    #[must_use]
    pub fn fit(
        points: impl Iterator<Item = (f64, f64)> + Clone,
        min_points: usize,
        max_residual_m: f64,
    ) -> Option<Self> {
        let n = points.clone().count();
        (min_points.max(3)..=n).rev().find_map(|k| {
            let run = points.clone().take(k);
            Self::straight(run.clone(), max_residual_m)
                .or_else(|| ArcTransfer::fit(run, max_residual_m).map(Self::Arc))
        })
    }

    /// The least-squares straight `x(y)` through `points` if they lie within `max_residual_m`
    /// (RMS, across the line) of it.
    fn straight(
        points: impl Iterator<Item = (f64, f64)> + Clone,
        max_residual_m: f64,
    ) -> Option<Self> {
        let (n, mx, my) = centroid(points.clone())?;
        let n = n as f64;
        let (sxy, syy) = points.clone().fold((0.0, 0.0), |(a, b), (x, y)| {
            (a + (x - mx) * (y - my), b + (y - my) * (y - my))
        });
        let slope = sxy / syy;
        if !slope.is_finite() {
            return None;
        }
        let x0_m = mx - slope * my;
        let across = (1.0 + slope * slope).sqrt();
        let squares: f64 = points
            .map(|(x, y)| ((x - x0_m - slope * y) / across).powi(2))
            .sum();
        ((squares / n).sqrt() <= max_residual_m).then_some(Self::Straight { x0_m, slope })
    }

    /// The path `offset_m` beside the stretch at `y_m` ahead, as [`ArcTransfer::at`]: its
    /// x, slope dx/dy and curvature (1/m, > 0 bending towards +x); `None` where it is not a
    /// number (a bad offset or distance).
    #[must_use]
    pub fn at(&self, offset_m: f64, y_m: f64) -> Option<(f64, f64, f64)> {
        match self {
            Self::Arc(arc) => arc.at(offset_m, y_m),
            // Parallel straights `offset` apart are `offset / cos(heading)` apart along a row.
            &Self::Straight { x0_m, slope } => {
                Some(x0_m + slope * y_m + offset_m * (1.0 + slope * slope).sqrt())
                    .filter(|x| x.is_finite())
                    .map(|x| (x, slope, 0.0))
            }
        }
    }
}

/// The fit x(y) of one line and what it says at the far point.
///
/// The polynomial is in `t = (y - y0) / scale` (the windows' mean distance and spread), which
/// keeps the normal equations well conditioned over tens of metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineFit {
    /// Index of the line in the pipeline's configuration.
    pub line: usize,
    /// Degree used (lowered when few windows saw the line).
    pub degree: usize,
    /// Coefficients of `x = c0 + c1 t + c2 t^2 + c3 t^3`, metres; unused ones are 0.
    pub coefficients: [f64; MAX_DEGREE + 1],
    /// Centre of the abscissa, metres.
    pub y0: f64,
    /// Scale of the abscissa, metres.
    pub scale: f64,
    /// Windows that saw the line.
    pub windows_seen: usize,
    /// Weighted RMS residual of the window centres, metres.
    pub residual_m: f64,
    /// Farthest ground the seen windows cover, metres ahead.
    pub seen_far_m: f64,
}

impl LineFit {
    fn t(&self, y: f64) -> f64 {
        (y - self.y0) / self.scale
    }

    /// x at `y`.
    #[must_use]
    pub fn x_at(&self, y: f64) -> f64 {
        let t = self.t(y);
        self.coefficients
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * t + c)
    }

    /// dx/dy at `y`.
    #[must_use]
    pub fn slope_at(&self, y: f64) -> f64 {
        let t = self.t(y);
        let c = &self.coefficients;
        (c[1] + 2.0 * c[2] * t + 3.0 * c[3] * t * t) / self.scale
    }

    /// d2x/dy2 at `y`.
    #[must_use]
    pub fn second_at(&self, y: f64) -> f64 {
        let t = self.t(y);
        let c = &self.coefficients;
        (2.0 * c[2] + 6.0 * c[3] * t) / (self.scale * self.scale)
    }
}

/// Fits a polynomial of `degree` (1..=3, lowered to what the seen windows support) through the
/// windows that saw the line, weighted by their pixel counts: weighted least squares by the
/// normal equations in a fixed-size nalgebra matrix, so that no frame allocates.
#[must_use]
pub fn fit(tracker: &LineTracker, line: usize, degree: usize) -> Option<LineFit> {
    let ws = tracker.windows();
    let mut used = [false; MAX_BANDS];
    for (u, w) in used.iter_mut().zip(ws) {
        *u = w.seen;
    }
    fit_windows(ws, &used, line, degree)
}

/// [`fit`] through the windows `used` marks (any of them, seen or not).
fn fit_windows(ws: &[Window], used: &[bool], line: usize, degree: usize) -> Option<LineFit> {
    let seen = || ws.iter().zip(used).filter(|(_, &u)| u).map(|(w, _)| w);
    let n = seen().count();
    if n < 2 {
        return None;
    }
    let degree = degree.clamp(1, MAX_DEGREE).min(n - 1);
    let total: f64 = seen().map(|w| w.pixels as f64).sum();
    if total <= 0.0 {
        return None;
    }
    let y0 = seen().map(|w| w.pixels as f64 * w.y_m).sum::<f64>() / total;
    let spread = (seen()
        .map(|w| w.pixels as f64 * (w.y_m - y0).powi(2))
        .sum::<f64>()
        / total)
        .sqrt();
    let scale = if spread > 1e-9 { spread } else { 1.0 };
    // Unused rows and columns stay identity, so their coefficients solve to 0.
    let mut ata = Matrix4::<f64>::identity();
    let mut atb = Vector4::<f64>::zeros();
    for j in 0..=degree {
        ata[(j, j)] = 0.0;
    }
    for w in seen() {
        let t = (w.y_m - y0) / scale;
        let wt = w.pixels as f64;
        let powers = [1.0, t, t * t, t * t * t];
        for j in 0..=degree {
            atb[j] += wt * powers[j] * w.x_m;
            for k in 0..=degree {
                ata[(j, k)] += wt * powers[j] * powers[k];
            }
        }
    }
    let c = ata.lu().solve(&atb)?;
    let coefficients = [c[0], c[1], c[2], c[3]];
    let half_band = if ws.len() >= 2 {
        0.5 * (ws[1].y_m - ws[0].y_m).abs()
    } else {
        0.0
    };
    let farthest = seen().map(|w| w.y_m).fold(f64::NEG_INFINITY, f64::max);
    if coefficients.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut result = LineFit {
        line,
        degree,
        coefficients,
        y0,
        scale,
        windows_seen: n,
        residual_m: 0.0,
        seen_far_m: farthest + half_band,
    };
    let ss: f64 = seen()
        .map(|w| w.pixels as f64 * (w.x_m - result.x_at(w.y_m)).powi(2))
        .sum();
    result.residual_m = (ss / total).sqrt();
    Some(result)
}

/// The windows within `inlier_m` of `x_at`, among those `candidates` marks: (marks, their
/// pixels, the pixel-weighted sum of their squared distances).
fn support(
    ws: &[Window],
    candidates: &[bool],
    inlier_m: f64,
    x_at: impl Fn(f64) -> f64,
) -> ([bool; MAX_BANDS], f64, f64) {
    let mut marks = [false; MAX_BANDS];
    let (mut weight, mut ss) = (0.0, 0.0);
    for ((m, w), &c) in marks.iter_mut().zip(ws).zip(candidates) {
        let d = (w.x_m - x_at(w.y_m)).abs();
        if c && d <= inlier_m {
            *m = true;
            weight += w.pixels as f64;
            ss += w.pixels as f64 * d * d;
        }
    }
    (marks, weight, ss)
}

/// Whether support `(weight, ss)` beats `best` (more pixels; of equal pixels, nearer).
fn better(weight: f64, ss: f64, best: Option<(f64, f64)>) -> bool {
    best.is_none_or(|(bw, bss)| weight > bw + 1e-9 || (weight > bw - 1e-9 && ss < bss))
}

/// The extent ahead of the windows `marks` marks, metres.
fn span_m(ws: &[Window], marks: &[bool]) -> f64 {
    let ys = || ws.iter().zip(marks).filter(|(_, &m)| m).map(|(w, _)| w.y_m);
    ys().fold(f64::NEG_INFINITY, f64::max) - ys().fold(f64::INFINITY, f64::min)
}

/// How many windows `marks` marks.
fn count(marks: &[bool]) -> usize {
    marks.iter().filter(|&&m| m).count()
}

impl LineTracker {
    /// The fit of [`Consensus`]: a straight consensus line of the seen windows, a curve of
    /// `degree` (2..=3) in its place only when enough windows over enough distance support it
    /// (with the hysteresis over frames), refitted by least squares on its support. Windows
    /// outside the support no longer count as seen this frame and restart on the fit; windows
    /// that did not see the line move `decay` of the way onto it. `None` when fewer than two
    /// windows saw the line.
    pub fn consensus_fit(
        &mut self,
        line: usize,
        degree: usize,
        c: &Consensus,
        measurement_noise_m: f64,
    ) -> Option<LineFit> {
        self.consensus_fit_as(line, degree, c, measurement_noise_m, true)
    }

    /// [`LineTracker::consensus_fit`] again in the same frame, after some windows were given
    /// up ([`LineTracker::disown`]): the curve's hysteresis is not advanced a second time (a
    /// curve switches on or off over `curve_frames` frames, not fits), and windows that did
    /// not see the line are not moved onto the fit again.
    pub fn consensus_refit(
        &mut self,
        line: usize,
        degree: usize,
        c: &Consensus,
        measurement_noise_m: f64,
    ) -> Option<LineFit> {
        self.consensus_fit_as(line, degree, c, measurement_noise_m, false)
    }

    /// [`LineTracker::consensus_fit`]; `first`: the first fit of this frame's windows.
    fn consensus_fit_as(
        &mut self,
        line: usize,
        degree: usize,
        c: &Consensus,
        measurement_noise_m: f64,
        first: bool,
    ) -> Option<LineFit> {
        let ws = &self.windows;
        let mut seen = [false; MAX_BANDS];
        for (s, w) in seen.iter_mut().zip(ws) {
            *s = w.seen;
        }
        let idx = || (0..ws.len()).filter(|&k| ws[k].seen);
        // Straight: every pair proposes a line.
        let mut best: Option<(f64, f64)> = None;
        let mut marks = [false; MAX_BANDS];
        for i in idx() {
            for j in idx().filter(|&j| j > i) {
                let (a, b) = (ws[i], ws[j]);
                if (b.y_m - a.y_m).abs() < 1e-9 {
                    continue;
                }
                let slope = (b.x_m - a.x_m) / (b.y_m - a.y_m);
                let (m, wt, ss) = support(ws, &seen, c.inlier_m, |y| a.x_m + slope * (y - a.y_m));
                if better(wt, ss, best) {
                    best = Some((wt, ss));
                    marks = m;
                }
            }
        }
        best?;
        // Refitted on its support, whose support is taken again once.
        let mut straight = fit_windows(ws, &marks, line, 1)?;
        let (m, _, _) = support(ws, &seen, c.inlier_m, |y| straight.x_at(y));
        if count(&m) >= 2 {
            marks = m;
            straight = fit_windows(ws, &marks, line, 1)?;
        }
        let straight_marks = marks;
        // A curve: every triple proposes a parabola, when there could be enough support.
        let mut curve: Option<(LineFit, [bool; MAX_BANDS])> = None;
        if degree >= 2 && count(&seen) >= c.curve_min_windows {
            let mut best: Option<(f64, f64)> = None;
            let mut cmarks = [false; MAX_BANDS];
            for i in idx() {
                for j in idx().filter(|&j| j > i) {
                    for k in idx().filter(|&k| k > j) {
                        // The parabola through the three window centres (Lagrange's form).
                        let (a, b, d) = (ws[i], ws[j], ws[k]);
                        let (ab, ad, bd) = (a.y_m - b.y_m, a.y_m - d.y_m, b.y_m - d.y_m);
                        if ab.abs() < 1e-9 || ad.abs() < 1e-9 || bd.abs() < 1e-9 {
                            continue;
                        }
                        let p = |y: f64| {
                            a.x_m * (y - b.y_m) * (y - d.y_m) / (ab * ad)
                                - b.x_m * (y - a.y_m) * (y - d.y_m) / (ab * bd)
                                + d.x_m * (y - a.y_m) * (y - b.y_m) / (ad * bd)
                        };
                        let (m, wt, ss) = support(ws, &seen, c.inlier_m, p);
                        if better(wt, ss, best) {
                            best = Some((wt, ss));
                            cmarks = m;
                        }
                    }
                }
            }
            if count(&cmarks) >= c.curve_min_windows {
                if let Some(f) = fit_windows(ws, &cmarks, line, degree) {
                    let (m, _, _) = support(ws, &seen, c.inlier_m, |y| f.x_at(y));
                    let f = if count(&m) >= c.curve_min_windows {
                        cmarks = m;
                        fit_windows(ws, &cmarks, line, degree).unwrap_or(f)
                    } else {
                        f
                    };
                    curve = Some((f, cmarks));
                }
            }
        }
        // The curve is supported when it holds enough windows over enough distance and explains
        // more of them than the straight line, or the straight line's own windows markedly
        // better (a gentle bend that stays within `inlier_m` of a straight line).
        let wants_curve = curve.as_ref().is_some_and(|(f, m)| {
            let n = count(m);
            let straight_n = count(&straight_marks);
            n >= c.curve_min_windows
                && span_m(ws, m) >= c.curve_min_span_m
                && (n > straight_n || (n == straight_n && f.residual_m < 0.5 * straight.residual_m))
        });
        if !self.fitted_before {
            // No history to hold against: the evidence decides.
            self.curve_on = wants_curve;
            self.curve_streak = 0;
        } else if !first {
            // This frame's evidence was counted once already.
        } else if wants_curve == self.curve_on {
            self.curve_streak = 0;
        } else {
            self.curve_streak += 1;
            if self.curve_streak >= c.curve_frames {
                self.curve_on = wants_curve;
                self.curve_streak = 0;
            }
        }
        let (chosen, marks) = match curve {
            Some((f, m)) if self.curve_on => (f, m),
            _ => (straight, straight_marks),
        };
        self.fitted_before = true;
        let keep = 1.0 - c.decay;
        for (k, w) in self.windows.iter_mut().enumerate() {
            let on_fit = chosen.x_at(w.y_m);
            if w.seen && !marks[k] {
                // An outlier: not this line; its filter restarts on the fit.
                w.seen = false;
                w.measured = None;
                w.x_m = on_fit;
                if let Some(f) = self.filters.get_mut(k) {
                    *f = Some(Kalman::new(on_fit, measurement_noise_m));
                }
            } else if !w.seen && first {
                if let Some(Some(f)) = self.filters.get_mut(k) {
                    f.x += c.decay * (on_fit - f.x);
                    f.rate *= keep;
                    w.x_m = f.x;
                }
            }
        }
        Some(chosen)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`follow`] extends the last seen windows' straight line: exact on a line, the slope
    /// per metre along; nothing from fewer than three windows or from more than
    /// [`FOLLOW_BANDS`] behind.
    #[test]
    fn follow_extends_the_last_windows_and_no_further() {
        // x = 1 + 0.2 per band (bands 4 m deep: 0.05 m/m), newest first.
        let recent = [(5, 2.0), (4, 1.8), (2, 1.4)];
        let (x, slope) = follow(&recent, 7, 4.0).expect("three windows");
        assert!((x - 2.4).abs() < 1e-12, "{x}");
        assert!((slope - 0.05).abs() < 1e-12, "{slope}");
        assert!(follow(&recent[..2], 7, 4.0).is_none());
        assert!(follow(&recent, 5 + FOLLOW_BANDS + 1, 4.0).is_none());
        assert!(follow(&recent, 5 + FOLLOW_BANDS, 4.0).is_some());
        // One band twice (no spread along): no direction.
        assert!(follow(&[(3, 1.0), (3, 1.1), (3, 0.9)], 4, 4.0).is_none());
    }

    /// [`rounded_column`] is `round() as isize` on halves, their neighbours one ulp away,
    /// huge and tiny values, signed zeros, and a sweep; `None` exactly where not finite.
    #[test]
    fn rounded_column_is_round_then_cast() {
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            9.3e18,
            -9.3e18,
            1e300,
            -1e300,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
        ];
        for k in -2000..2000 {
            let x = f64::from(k) * 0.25;
            values.extend([x, x.next_up(), x.next_down(), x * 1e-3 + 0.1]);
        }
        for v in values {
            assert_eq!(rounded_column(v), Some(v.round() as isize), "{v:e}");
        }
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(rounded_column(v), None);
        }
    }

    /// A 40x20 channel of grey `ground` with a 3-pixel stripe of `paint` at columns 18..21,
    /// and an all-valid mask except the first `invalid` columns.
    fn scene(ground: u8, paint: u8, invalid: usize) -> (Gray, Gray) {
        let (w, h) = (40, 20);
        let mut c = Gray::new(w, h);
        let mut valid = Gray::new(w, h);
        for r in 0..h {
            for x in 0..w {
                c.data[r * w + x] = if (18..21).contains(&x) { paint } else { ground };
                valid.data[r * w + x] = if x >= invalid { VALID } else { 0 };
            }
        }
        (c, valid)
    }

    fn votes(c: &Gray, valid: &Gray, ridge: Option<Ridge>) -> Gray {
        let t = Thresholds {
            ridge,
            ..Thresholds::default()
        };
        let mut out = Gray::default();
        vote(c, c, c, valid, &t, 0.05, &mut out);
        out
    }

    /// The ridge test of the shuttle's settings: 40 levels over the ground 0.2 m either side.
    const RIDGE: Ridge = Ridge {
        offset_m: 0.2,
        min_contrast: 40,
        only: true,
        retry_contrast: None,
    };

    #[test]
    fn the_ridge_test_finds_dim_paint_and_ignores_bright_flat_ground() {
        let ridge = RIDGE;
        // Paint in shadow: 120 on 50, under every absolute threshold.
        let (c, valid) = scene(50, 120, 0);
        assert!(votes(&c, &valid, None).data.iter().all(|&v| v == 0));
        let v = votes(&c, &valid, Some(ridge));
        assert_eq!(
            v.data[5 * 40 + 19],
            3,
            "the stripe votes in all three channels"
        );
        assert_eq!(v.data[5 * 40 + 10], 0, "the ground does not");
        // A headlight's hot spot: flat 230 passes the thresholds but is no ridge.
        let (c, valid) = scene(230, 230, 0);
        assert!(votes(&c, &valid, None).data.iter().all(|&v| v >= 2));
        assert!(votes(&c, &valid, Some(ridge)).data.iter().all(|&v| v == 0));
        // Too little contrast is no ridge.
        let (c, valid) = scene(100, 130, 0);
        assert!(votes(&c, &valid, Some(ridge)).data.iter().all(|&v| v == 0));
        // Clipped white (sun glare): every level 255 is no ridge, though 255 + 40 saturates
        // to 255; a stripe at 255 (perhaps brighter) is one over a ground below 255.
        let (c, valid) = scene(255, 255, 0);
        assert!(votes(&c, &valid, Some(ridge)).data.iter().all(|&v| v == 0));
        let (c, valid) = scene(254, 255, 0);
        assert_eq!(votes(&c, &valid, Some(ridge)).data[5 * 40 + 19], 3);
        // With one side clipped and one not, the stripe still votes.
        let (mut c, valid) = scene(254, 255, 0);
        for r in 0..20 {
            c.data[r * 40 + 23..r * 40 + 40].fill(255);
        }
        assert_eq!(votes(&c, &valid, Some(ridge)).data[5 * 40 + 19], 3);
    }

    /// On random channels with a few invalid blocks, at sizes from one pixel to wider than
    /// the ridge's reach (2 pixels each way here), in blocks of rows and not: the rule itself
    /// at every pixel, whatever the pool's threads.
    #[test]
    fn the_sliced_ridge_votes_are_the_rule_at_every_pixel() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .expect("pool");
        let mut seed: u32 = 7;
        let mut next = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 24) as u8
        };
        for (w, h) in [
            (53, 37),
            (1, 1),
            (3, 5),
            (4, 9),
            (5, 4),
            (5, 5),
            (17, 3),
            (2, 30),
        ] {
            let mut chans: Vec<Gray> = (0..3).map(|_| Gray::new(w, h)).collect();
            for c in &mut chans {
                c.data.iter_mut().for_each(|v| *v = next());
            }
            let mut valid = Gray::new(w, h);
            for (k, v) in valid.data.iter_mut().enumerate() {
                let (x, y) = (k % w, k / w);
                // Outside the image, in the camera's mask (beside which the slices hand
                // pixels to `ridge_vote_beside`), or valid.
                *v = if (10..14).contains(&x) && y > 20 || x + y < 6 && w > 20 {
                    0
                } else if x % 7 == 3 && y % 5 < 2 {
                    crate::ipm::MASKED
                } else {
                    255
                };
            }
            for only in [false, true] {
                let r = Ridge {
                    offset_m: 0.1,
                    min_contrast: 30,
                    only,
                    retry_contrast: None,
                };
                let t = Thresholds {
                    lab_b: 200,
                    hsv_v: 220,
                    hls_l: 180,
                    min_vote: 1,
                    ridge: Some(r),
                };
                let (mut out, mut parallel) = (Gray::default(), Gray::default());
                vote(&chans[0], &chans[1], &chans[2], &valid, &t, 0.05, &mut out);
                pool.install(|| {
                    vote_parallel(
                        &chans[0],
                        &chans[1],
                        &chans[2],
                        &valid,
                        &t,
                        0.05,
                        &mut parallel,
                    );
                });
                assert!(out == parallel, "{w}x{h}, only {only}: in blocks of rows");
                for k in 0..w * h {
                    let want =
                        ridge_vote_at([&chans[0], &chans[1], &chans[2]], &valid, &t, r, 2, k);
                    assert_eq!(
                        out.data[k],
                        want,
                        "{w}x{h}: pixel {k} ({}, {}), only {only}",
                        k % w,
                        k / w
                    );
                }
            }
        }
    }

    #[test]
    fn a_mask_edge_is_no_view_edge() {
        // Glare on the asphalt along the hood: a bright band 0.3 m wide beside the masked
        // columns. Were the mask the view's edge, its pixels would pass the one-sided ridge
        // test against the asphalt on their other side.
        let (w, h) = (40, 20);
        let mut c = Gray::new(w, h);
        let mut valid = Gray::new(w, h);
        for r in 0..h {
            for x in 0..w {
                c.data[r * w + x] = if (15..21).contains(&x) { 120 } else { 50 };
                valid.data[r * w + x] = if x < 15 { crate::ipm::MASKED } else { VALID };
            }
        }
        let v = votes(&c, &valid, Some(RIDGE));
        for x in 0..21 {
            assert_eq!(v.data[5 * w + x], 0, "column {x} votes");
        }
        // The same columns outside the image: the band's edge along the view's edge votes.
        for r in 0..h {
            for x in 0..15 {
                valid.data[r * w + x] = 0;
            }
        }
        let v = votes(&c, &valid, Some(RIDGE));
        assert!((15..21).any(|x| v.data[5 * w + x] > 0));
        // A line in the open still votes beside the mask.
        for r in 0..h {
            for x in 0..w {
                c.data[r * w + x] = if (25..28).contains(&x) { 120 } else { 50 };
                valid.data[r * w + x] = if x < 15 { crate::ipm::MASKED } else { VALID };
            }
        }
        let v = votes(&c, &valid, Some(RIDGE));
        assert_eq!(v.data[5 * w + 26], 3);
    }

    #[test]
    fn a_stripe_along_the_view_edge_votes_from_its_inner_side() {
        let ridge = RIDGE;
        // The columns left of the stripe's left background pixel are outside the view.
        let (c, valid) = scene(50, 120, 15);
        let v = votes(&c, &valid, Some(ridge));
        assert_eq!(v.data[5 * 40 + 19], 3);
        assert!(
            v.data[5 * 40..5 * 40 + 15].iter().all(|&x| x == 0),
            "invalid is 0"
        );
    }
}

#[cfg(test)]
mod arc_tests {
    use super::ArcTransfer;

    /// Points of the circle of `radius` about `centre` at `ys` on its +x side.
    fn arc(centre: (f64, f64), radius: f64, ys: &[f64]) -> Vec<(f64, f64)> {
        ys.iter()
            .map(|&y| {
                let dy = y - centre.1;
                (centre.0 + (radius * radius - dy * dy).sqrt(), y)
            })
            .collect()
    }

    #[test]
    fn the_path_beside_an_arc_is_the_concentric_arc() {
        // The 5 m turn's right edge line (radius 6.75 m), the car yawed 22 deg out of the turn:
        // seen from 2.1 to 4.5 m; the centre line 1.75 m inside it read 0.5 m ahead.
        let yaw = 22f64.to_radians();
        let centre = (-5.0 * yaw.cos(), -5.0 * yaw.sin());
        let ys: Vec<f64> = (0..7).map(|k| 2.1 + 0.4 * f64::from(k)).collect();
        let a = ArcTransfer::fit(arc(centre, 6.75, &ys).into_iter(), 0.02).expect("an arc");
        assert!((a.radius_m - 6.75).abs() < 1e-9, "{a:?}");
        assert_eq!(a.side, 1.0);
        let (x, slope, curvature) = a.at(-1.75, 0.5).expect("in reach");
        let dy: f64 = 0.5 - centre.1;
        let want_x = centre.0 + (25.0 - dy * dy).sqrt();
        assert!((x - want_x).abs() < 1e-9, "{x} vs {want_x}");
        assert!(
            (slope - (-dy / (want_x - centre.0))).abs() < 1e-9,
            "{slope}"
        );
        // Bending left (towards -x) at 1 / 5 m.
        assert!((curvature + 0.2).abs() < 1e-9, "{curvature}");
        // Mirrored: a right turn, the windows on the -x side of its centre.
        let mirrored: Vec<(f64, f64)> = arc(centre, 6.75, &ys)
            .iter()
            .map(|&(x, y)| (-x, y))
            .collect();
        let m = ArcTransfer::fit(mirrored.into_iter(), 0.02).expect("an arc");
        assert_eq!(m.side, -1.0);
        let (mx, ms, mc) = m.at(1.75, 0.5).expect("in reach");
        assert!((mx + x).abs() < 1e-9 && (ms + slope).abs() < 1e-9 && (mc - 0.2).abs() < 1e-9);
    }

    #[test]
    fn noisy_windows_give_the_arc_within_their_noise() {
        let centre = (-4.6, -1.9);
        let ys: Vec<f64> = (0..7).map(|k| 2.1 + 0.4 * f64::from(k)).collect();
        let noisy: Vec<(f64, f64)> = arc(centre, 6.75, &ys)
            .iter()
            .enumerate()
            .map(|(k, &(x, y))| (x + if k % 2 == 0 { 0.01 } else { -0.01 }, y))
            .collect();
        let a = ArcTransfer::fit(noisy.into_iter(), 0.02).expect("an arc");
        assert!((a.radius_m - 6.75).abs() < 0.3, "{a:?}");
        let (x, _, _) = a.at(-1.75, 0.5).expect("in reach");
        let dy: f64 = 0.5 - centre.1;
        assert!(
            (x - (centre.0 + (25.0 - dy * dy).sqrt())).abs() < 0.05,
            "{x}"
        );
    }

    #[test]
    fn straight_or_too_few_windows_are_left_to_the_polynomial() {
        let line: Vec<(f64, f64)> = (0..6)
            .map(|k| (0.3 + 0.1 * f64::from(k), f64::from(k)))
            .collect();
        assert_eq!(ArcTransfer::fit(line.into_iter(), 0.02), None);
        // A 500 m curve is straight enough.
        let gentle = arc((-500.0, 0.0), 501.75, &[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(ArcTransfer::fit(gentle.into_iter(), 0.02), None);
        let two = arc((-5.0, 0.0), 6.75, &[1.0, 2.0]);
        assert_eq!(ArcTransfer::fit(two.into_iter(), 0.02), None);
        assert_eq!(ArcTransfer::fit(std::iter::empty(), 0.02), None);
        // Windows 0.1 m either side of an arc in turn are no arc at 0.02 m.
        let zigzag: Vec<(f64, f64)> = arc((-5.0, 0.0), 6.75, &[1.0, 1.5, 2.0, 2.5, 3.0, 3.5])
            .iter()
            .enumerate()
            .map(|(k, &(x, y))| (x + if k % 2 == 0 { 0.1 } else { -0.1 }, y))
            .collect();
        assert_eq!(ArcTransfer::fit(zigzag.into_iter(), 0.02), None);
    }

    #[test]
    fn a_turns_exit_is_read_from_its_nearest_windows() {
        use super::NearStretch;
        // An arc of 6.75 m about (-5, 0) up to y = 3 m, then its tangent straight on: all
        // seven windows fit neither, the nearest four lie on the arc.
        let (c, r) = ((-5.0f64, 0.0f64), 6.75f64);
        let end: f64 = 3.0;
        let x_end = c.0 + (r * r - end * end).sqrt();
        let slope_end = -end / (x_end - c.0);
        let ys = [1.2, 1.8, 2.4, 3.0, 3.6, 4.2, 4.8];
        let points: Vec<(f64, f64)> = ys
            .iter()
            .map(|&y: &f64| {
                if y <= end {
                    (c.0 + (r * r - y * y).sqrt(), y)
                } else {
                    (x_end + slope_end * (y - end), y)
                }
            })
            .collect();
        assert_eq!(ArcTransfer::fit(points.iter().copied(), 0.01), None);
        // Within 2 mm only the arc's own four windows are one arc: exact.
        let s = NearStretch::fit(points.iter().copied(), 4, 0.002).expect("a stretch");
        assert!(
            matches!(s, NearStretch::Arc(a) if (a.radius_m - r).abs() < 1e-6),
            "{s:?}"
        );
        let want_x = c.0 + (25.0f64 - 0.25).sqrt();
        let want_slope = -0.5 / (want_x - c.0);
        let (x, slope, _) = s.at(-1.75, 0.5).expect("in reach");
        assert!(
            (x - want_x).abs() < 1e-6 && (slope - want_slope).abs() < 1e-6,
            "{x} {slope}"
        );
        // Within 1 cm the first straight window joins (the straight leaves the arc's circle
        // by the square of the distance): the far point still within 2 cm and 3 deg.
        let s = NearStretch::fit(points.iter().copied(), 4, 0.01).expect("a stretch");
        let (x, slope, _) = s.at(-1.75, 0.5).expect("in reach");
        let deg = (slope.atan() - want_slope.atan()).to_degrees();
        assert!(
            (x - want_x).abs() < 0.02 && deg.abs() < 3.0,
            "{s:?}: {x} {deg}"
        );
        // At the shipped 2 cm the RMS lets the first two straight windows join a wider arc
        // (9.88 m): measured 3.1 cm and 4.6 deg off at the far point, the RMS's price.
        let s = NearStretch::fit(points.iter().copied(), 4, NearStretch::MAX_RESIDUAL_M)
            .expect("a stretch");
        let (x, slope, _) = s.at(-1.75, 0.5).expect("in reach");
        let deg = (slope.atan() - want_slope.atan()).to_degrees();
        assert!(
            (x - want_x).abs() < 0.035 && deg.abs() < 5.0,
            "{s:?}: {x} {deg}"
        );
        // Past the turn, its windows on the straight alone: the straight, parallel.
        let straight: Vec<(f64, f64)> = [3.6, 4.2, 4.8, 5.4]
            .iter()
            .map(|&y| (x_end + slope_end * (y - end), y))
            .collect();
        let s = NearStretch::fit(straight.into_iter(), 4, 0.01).expect("a straight");
        let (x, slope, curvature) = s.at(-1.75, 0.5).expect("a straight reaches every row");
        assert!(
            (slope - slope_end).abs() < 1e-9 && curvature == 0.0,
            "{s:?}"
        );
        let row = x_end + slope_end * (0.5 - end) - 1.75 * (1.0 + slope_end * slope_end).sqrt();
        assert!((x - row).abs() < 1e-9, "{x} vs {row}");
        // Three windows are too few when four are asked for.
        assert_eq!(
            NearStretch::fit(points.iter().copied().take(3), 4, 0.01),
            None
        );
    }

    #[test]
    fn bad_windows_give_no_stretch_and_no_panic() {
        use super::NearStretch;
        let good = arc((-5.0, 0.0), 6.75, &[1.0, 1.5, 2.0, 2.5, 3.0, 3.5]);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300] {
            for k in 0..good.len() {
                for coordinate in 0..2 {
                    let mut points = good.clone();
                    if coordinate == 0 {
                        points[k].0 = bad;
                    } else {
                        points[k].1 = bad;
                    }
                    let s = NearStretch::fit(points.iter().copied(), 4, 0.02);
                    // Only the windows before the bad one may make a stretch, and then a
                    // finite one at the far point.
                    if let Some(s) = s {
                        assert!(k >= 4, "{bad} at {k}: {s:?}");
                        if let Some((x, slope, c)) = s.at(-1.75, 0.5) {
                            assert!(x.is_finite() && slope.is_finite() && c.is_finite(), "{s:?}");
                        }
                    }
                    let a = ArcTransfer::fit(points.iter().copied(), 0.02);
                    assert_eq!(a, None, "{bad} at window {k}, coordinate {coordinate}");
                }
            }
        }
        // The same window six times: no line, no arc.
        let same = [(0.5, 2.0); 6];
        assert_eq!(NearStretch::fit(same.into_iter(), 4, 0.02), None);
        assert_eq!(ArcTransfer::fit(same.into_iter(), 0.02), None);
        // A bad offset or distance: no point on the arc or the straight.
        let a = ArcTransfer::fit(good.iter().copied(), 0.02).expect("an arc");
        let line = NearStretch::Straight {
            x0_m: 0.3,
            slope: 0.1,
        };
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(a.at(bad, 0.5), None);
            assert_eq!(a.at(-1.75, bad), None);
            assert_eq!(line.at(bad, 0.5), None);
            assert_eq!(line.at(-1.75, bad), None);
        }
    }

    #[test]
    fn an_offset_past_the_centre_or_beyond_the_arc_has_no_point() {
        let a = ArcTransfer::fit(
            arc((-5.0, 0.0), 6.75, &[1.0, 2.0, 3.0, 4.0]).into_iter(),
            0.02,
        )
        .expect("an arc");
        // 7 m inwards is past the centre; 10 m ahead is beyond the inner arc of 5 m.
        assert_eq!(a.at(-7.0, 0.5), None);
        assert_eq!(a.at(-1.75, 10.0), None);
        // Points on both sides of the centre are no one line's arc in view.
        let both = [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)];
        assert_eq!(ArcTransfer::fit(both.into_iter(), 0.02), None);
    }
}

#[cfg(test)]
mod hit_rows_tests {
    use super::*;
    use crate::ipm::BirdsEyeConfig;
    use crate::Camera;

    /// The shuttle's camera, as shipped.
    fn shuttle_camera() -> Camera {
        let file = concat!(env!("CARGO_MANIFEST_DIR"), "/cameras/shuttle.ron");
        let text = std::fs::read_to_string(file).expect("camera file");
        Camera::from_ron(&text, file).expect("camera")
    }

    /// The shuttle's view (3.5 m either side, from 0.65 m) to `far_m` at `m_per_px`, one
    /// sample a pixel, and its settings.
    fn shuttle_view(cam: &Camera, m_per_px: f64, far_m: f64) -> (BirdsEyeConfig, BirdsEye) {
        let cfg = BirdsEyeConfig {
            left_m: -3.5,
            right_m: 3.5,
            near_m: 0.65,
            far_m,
            m_per_px,
            samples: 1,
        };
        (cfg, BirdsEye::new(cam, cfg).expect("view"))
    }

    /// A xorshift32 stream from `state` (not 0): the tests' random votes and lines.
    fn xorshift(mut state: u32) -> impl FnMut() -> u32 {
        move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        }
    }

    /// [`HitRows::count_columns`] of one line, through `x_at`.
    fn count_one(
        hits: &HitRows,
        view: &BirdsEye,
        offsets: &[Option<i32>],
        x_at: impl Fn(f64) -> f64,
    ) -> usize {
        let mut n = [0];
        hits.count_columns(view, 0, offsets, |_, y| x_at(y), &mut n);
        n[0] as usize
    }

    /// The marked rows count what [`coverage`] counts, to the row: lines of every slope
    /// start-up tries (and steeper), through views of 5 and 10 cm pixels (strips of 2 and 1
    /// pixels), starting inside, beside and far outside the view, on sparse and dense votes.
    #[test]
    fn marked_rows_count_as_coverage_does() {
        let cam = shuttle_camera();
        let mut next = xorshift(0x9e37_79b9);
        for m_per_px in [0.05, 0.1] {
            let (cfg, view) = shuttle_view(&cam, m_per_px, 5.5);
            let (w, h) = view.size();
            for density in [3, 40, 200] {
                let mut votes = Gray::new(w, h);
                for v in &mut votes.data {
                    *v = u8::from(next() % 1000 < density) * (1 + (next() % 3) as u8);
                }
                let mut hits = HitRows::default();
                for min_vote in [1, 2] {
                    hits.fill(&votes, &view, min_vote);
                    // No offsets known: every row's column from the line itself.
                    let exact = vec![None; hits.y_m.len()];
                    for _ in 0..400 {
                        let x0 = (f64::from(next() % 2000) - 1000.0) * 0.005;
                        let slope = (f64::from(next() % 200) - 100.0) * 0.002;
                        let line = |y: f64| x0 + slope * (y - cfg.near_m);
                        assert_eq!(
                            count_one(&hits, &view, &exact, line),
                            coverage(&votes, &view, min_vote, line),
                            "{m_per_px} m, density {density}, vote {min_vote}, x0 {x0}, slope {slope}"
                        );
                    }
                    let huge = |_: f64| 1e300;
                    assert_eq!(count_one(&hits, &view, &exact, huge), 0);
                    assert_eq!(coverage(&votes, &view, min_vote, huge), 0);
                    let nan = |_: f64| f64::NAN;
                    assert_eq!(count_one(&hits, &view, &exact, nan), 0);
                }
            }
        }
    }

    /// Start-up's lines through a column centre count the same from their slope's column
    /// offsets as [`coverage`] counts them: at every column, for random slopes and for slopes
    /// that put the line half-way between two columns at some row (where the offset is left
    /// to the exact arithmetic), at 3, 5 and 10 cm pixels.
    #[test]
    fn column_offsets_count_as_coverage_does() {
        let cam = shuttle_camera();
        let mut next = xorshift(0x2545_f491);
        let mut ties = 0;
        for m_per_px in [0.03, 0.05, 0.1] {
            let (cfg, view) = shuttle_view(&cam, m_per_px, 5.5);
            let (w, h) = view.size();
            let mut votes = Gray::new(w, h);
            for v in &mut votes.data {
                *v = u8::from(next() % 1000 < 150);
            }
            let mut hits = HitRows::default();
            hits.fill(&votes, &view, 1);
            let rows = hits.y_m.clone();
            let mut slopes: Vec<f64> = (0..60)
                .map(|_| (f64::from(next() % 2000) - 1000.0) * 1e-4)
                .collect();
            // Half-way between columns at one row: (j + 1/2) columns over that row's distance.
            for (i, &y) in rows.iter().enumerate().skip(1).step_by(3) {
                let j = f64::from(next() % 5) - 2.0;
                slopes.push((j + 0.5) * m_per_px / (y - cfg.near_m));
                slopes.push(-(j + 0.5) * m_per_px / (y - cfg.near_m) * (1.0 + 1e-15 * i as f64));
            }
            for slope in slopes {
                let offsets: Vec<Option<i32>> = rows
                    .iter()
                    .map(|&y| column_offset(slope * (y - cfg.near_m) / m_per_px, TIE_MARGIN_PX))
                    .collect();
                ties += offsets.iter().filter(|o| o.is_none()).count();
                // Every column at once, and a range that starts inside the view.
                let x_at = |col: usize, y: f64| {
                    cfg.left_m + (col as f64 + 0.5) * m_per_px + slope * (y - cfg.near_m)
                };
                let lo = w / 3;
                let (mut all, mut some) = (vec![0; w], vec![0; w - lo]);
                hits.count_columns(&view, 0, &offsets, x_at, &mut all);
                hits.count_columns(&view, lo, &offsets, x_at, &mut some);
                assert_eq!(all[lo..], some[..], "{m_per_px} m, slope {slope}");
                for (col, &n) in all.iter().enumerate() {
                    let line = |y: f64| x_at(col, y);
                    assert_eq!(
                        n as usize,
                        coverage(&votes, &view, 1, line),
                        "{m_per_px} m, column {col}, slope {slope}"
                    );
                }
            }
        }
        assert!(
            ties > 10,
            "the half-way slopes left {ties} offsets to the exact arithmetic"
        );
        let least = TIE_MARGIN_PX;
        assert_eq!(column_offset(0.5, least), None);
        assert_eq!(column_offset(-2.5, least), None);
        assert_eq!(column_offset(f64::NAN, least), None);
        assert_eq!(column_offset(1e300, least), None);
        assert_eq!(column_offset(-2.4, least), Some(-2));
        assert_eq!(column_offset(-2.6, least), Some(-3));
        assert_eq!(column_offset(0.49, least), Some(0));
        assert_eq!(column_offset(0.4999, 1e-3), None);
        assert_eq!(column_offset(0.4, f64::INFINITY), None);
        assert_eq!(column_offset(0.4, f64::NAN), None);
        // The margin: the least one for real views; wider for absurdly small pixels, by the
        // error bound (values of 8 m at 1e-9 m a pixel: some 2e-3 pixel).
        assert_eq!(tie_margin_px(8.0, 0.1), TIE_MARGIN_PX);
        assert_eq!(tie_margin_px(8.0, 0.001), TIE_MARGIN_PX);
        let tiny = tie_margin_px(8.0, 1e-9);
        assert!(tiny > 1e-3 && tiny < 1e-2, "{tiny}");
        assert!(tie_margin_px(f64::INFINITY, 0.1).is_infinite());
    }

    #[test]
    fn a_restored_tracker_is_the_tracker_saved() {
        // A line tracked over a few frames, saved, started on another line and tracked there
        // (what a challenger's trial does), then restored: the windows, filters and curve
        // state are those saved, and the next frame follows the saved line again.
        let cam = shuttle_camera();
        let (_, view) = shuttle_view(&cam, 0.05, 5.5);
        let (w, h) = view.size();
        let mut votes = Gray::new(w, h);
        for (x, grey) in [(-1.75f64, 2u8), (-0.9, 2)] {
            let c = ((x + 3.5) / 0.05 - 0.5).round() as usize;
            for r in 0..h {
                votes.data[r * w + c] = grey;
            }
        }
        let cfg = WindowConfig {
            min_pixels: 3,
            ..WindowConfig::default()
        };
        let mut t = LineTracker::new("left", -1.75, cfg.bands);
        for _ in 0..3 {
            t.track(&votes, &view, &cfg, 1);
        }
        let state = |t: &LineTracker| {
            format!(
                "{:?} {:?} {} {} {} {}",
                t.filters, t.windows, t.unseen_frames, t.curve_on, t.curve_streak, t.fitted_before
            )
        };
        let before = state(&t);
        t.save();
        t.start_on(StartLine {
            x_m: -0.9,
            y_m: view.config().near_m,
            slope: 0.0,
            bend: 0.0,
        });
        t.track(&votes, &view, &cfg, 1);
        assert_ne!(state(&t), before, "the trial moved the windows");
        assert!(t.windows.iter().all(|w| (w.x_m + 0.9).abs() < 0.1));
        t.restore();
        assert_eq!(state(&t), before);
        assert!(t.start_on.is_none());
        t.track(&votes, &view, &cfg, 1);
        assert!(t.windows.iter().all(|w| (w.x_m + 1.75).abs() < 0.1));
    }

    /// [`coverage_shifted`] counts what [`coverage`] counts for each offset, to the row: random
    /// votes, straight and curved lines, offsets either way and past the view's edges, at 5
    /// and 10 cm pixels.
    #[test]
    fn shifted_coverage_is_coverage_of_each_shift() {
        let cam = shuttle_camera();
        let mut next = xorshift(0x51f7_0c3d);
        for m_per_px in [0.05, 0.1] {
            let (_, view) = shuttle_view(&cam, m_per_px, 5.5);
            let (w, h) = view.size();
            let mut votes = Gray::new(w, h);
            for v in &mut votes.data {
                *v = (next() % 7).saturating_sub(4) as u8;
            }
            for _ in 0..20 {
                let (a, b, c) = (
                    f64::from(next() % 600) / 100.0 - 3.0,
                    f64::from(next() % 200) / 1000.0 - 0.1,
                    f64::from(next() % 100) / 1000.0 - 0.05,
                );
                let x_at = |y: f64| a + b * y + c * y * y;
                let offsets: Vec<f64> = (-8..=30).map(|i| f64::from(i) * 0.05 * 1.5).collect();
                let mut out = vec![0; offsets.len()];
                coverage_shifted(&votes, &view, 1, x_at, &offsets, &mut out);
                for (d, n) in offsets.iter().zip(&out) {
                    assert_eq!(
                        *n,
                        coverage(&votes, &view, 1, |y| x_at(y) + d),
                        "offset {d}"
                    );
                }
            }
        }
    }

    /// [`LineTracker::carry_over`]: the line moved by the ground's change is where the windows
    /// and the returned fit are (through a change that moves every point 0.3 m across and
    /// 0.2 m ahead, a line slanting 0.1 m per metre lands 0.28 m across); a window that did not
    /// see the line keeps a filter only `on_fit`; a change that maps nothing leaves the line
    /// untouched.
    #[test]
    fn a_line_carried_over_is_the_line_moved() {
        let cam = shuttle_camera();
        let (cfg_view, view) = shuttle_view(&cam, 0.05, 5.5);
        let (w, h) = view.size();
        let mut votes = Gray::new(w, h);
        // A line x = -1.0 + 0.1 y, painted in the nearer half of the view only.
        for r in 0..h {
            let y = view.config().far_m - (r as f64 + 0.5) * 0.05;
            if y > 3.0 {
                continue;
            }
            let c = ((-1.0 + 0.1 * y + 3.5) / 0.05 - 0.5).round() as usize;
            votes.data[r * w + c] = 2;
        }
        let cfg = WindowConfig {
            min_pixels: 3,
            ..WindowConfig::default()
        };
        let mut t = LineTracker::new("left", -0.8, cfg.bands);
        for _ in 0..3 {
            t.track(&votes, &view, &cfg, 1);
        }
        let f = fit(&t, 0, 1).expect("a fit");
        assert!(
            t.windows.iter().any(|w| !w.seen),
            "the far windows see nothing"
        );
        let shift = |x: f64, y: f64| Some((x + 0.3, y + 0.2));
        for on_fit in [false, true] {
            let mut c = t.clone();
            let g = c
                .carry_over(&f, &shift, (&cfg_view, &view), on_fit, 0.05)
                .expect("carried");
            for (k, w) in c.windows.iter().enumerate() {
                let want = f.x_at(w.y_m - 0.2) + 0.3;
                assert!(
                    (w.x_m - want).abs() < 1e-6,
                    "window {k}: {} for {want}",
                    w.x_m
                );
                assert_eq!(c.filters[k].is_some(), w.seen || on_fit, "window {k}");
                if w.seen {
                    assert!((g.x_at(w.y_m) - want).abs() < 1e-6);
                }
            }
            assert_eq!(g.windows_seen, f.windows_seen);
        }
        let before = format!("{:?} {:?}", t.filters, t.windows);
        assert_eq!(
            t.carry_over(&f, &|_, _| None, (&cfg_view, &view), true, 0.05),
            None
        );
        assert_eq!(format!("{:?} {:?}", t.filters, t.windows), before);
    }

    /// [`start_pair`] finds two lines of one slope a lane apart that cross the axis within the
    /// view, finds no pair for one slanted line alone, and none in an empty view or for a
    /// slope limit that is no number.
    #[test]
    fn a_yawed_pair_is_found_together_and_a_lone_slanted_line_is_no_pair() {
        let cam = shuttle_camera();
        let (_, view) = shuttle_view(&cam, 0.05, 12.0);
        let (w, h) = view.size();
        let vc = *view.config();
        let windows = WindowConfig {
            search_m: 0.6,
            ..WindowConfig::default()
        };
        // Lines `x = x0 + slope y` (through x0 at the vehicle), drawn into every row.
        let draw = |votes: &mut Gray, x0: f64, slope: f64| {
            for r in 0..h {
                let y = vc.far_m - (r as f64 + 0.5) * vc.m_per_px;
                let c = ((x0 + slope * y - vc.left_m) / vc.m_per_px - 0.5).round();
                if c >= 0.0 && (c as usize) < w {
                    votes.data[r * w + c as usize] = 2;
                }
            }
        };
        // Yawed 8 deg right: the right line crosses the axis 12.5 m ahead, out of the view.
        let slope = -(8.0f64.to_radians().tan());
        let mut votes = Gray::new(w, h);
        draw(&mut votes, -1.75, slope);
        draw(&mut votes, 1.75, slope);
        let limits = (15f64.to_radians().tan(), 0.6);
        let mut hits = HitRows::default();
        let (l, r) = start_pair(&votes, &view, &windows, 1, (-1.75, 1.75), limits, &mut hits)
            .expect("the pair");
        for (line, x0) in [(l, -1.75), (r, 1.75)] {
            for y in [vc.near_m, vc.far_m] {
                let off = (line.x_at(y) - (x0 + slope * y)).abs();
                assert!(off < 0.1, "{line:?} {off:.3} m off at {y} m");
            }
        }
        // One slanted line alone (a truck's edge) has no partner a lane away.
        let mut votes = Gray::new(w, h);
        draw(&mut votes, 1.75, slope);
        assert_eq!(
            start_pair(&votes, &view, &windows, 1, (-1.75, 1.75), limits, &mut hits),
            None
        );
        // Nothing to score in an empty view, and no pair for limits that are no numbers or
        // negative.
        let empty = Gray::new(w, h);
        assert_eq!(
            start_pair(&empty, &view, &windows, 1, (-1.75, 1.75), limits, &mut hits),
            None
        );
        assert_eq!(
            start_pair(
                &votes,
                &view,
                &windows,
                1,
                (-1.75, 1.75),
                (f64::NAN, 0.6),
                &mut hits
            ),
            None
        );
        let mut votes = Gray::new(w, h);
        draw(&mut votes, -1.75, slope);
        draw(&mut votes, 1.75, slope);
        for limits in [(0.3, f64::NAN), (0.3, -0.1), (-0.1, 0.6)] {
            let found = start_pair(&votes, &view, &windows, 1, (-1.75, 1.75), limits, &mut hits);
            assert_eq!(found, None, "{limits:?}");
        }
    }

    /// Start-up picks the very line with its offset table that it picks with every column
    /// computed as [`coverage`] computes it: votes of noise and a few painted lines, left and
    /// right start positions, no guide, guiding slopes either way and a guide that bends, views 4.85 and 29.35 m
    /// deep (3 and 15 slopes) at 5 and 10 cm pixels.
    #[test]
    fn start_up_picks_the_same_line_with_offsets_as_without() {
        let cam = shuttle_camera();
        let mut next = xorshift(0x1234_5679);
        let windows = WindowConfig {
            consensus: Some(Consensus {
                inlier_m: 0.2,
                curve_min_windows: 6,
                curve_min_span_m: 2.0,
                curve_frames: 2,
                decay: 0.5,
                lateral_m: (0.0, 3.5),
                max_heading_deg: 15.0,
                lane_width_m: None,
                partner_prior_m: None,
                inner_line: None,
            }),
            min_pixels: 3,
            ..WindowConfig::default()
        };
        let mut picks = 0;
        for (m_per_px, far_m) in [(0.05, 5.5), (0.1, 5.5), (0.05, 30.0), (0.1, 30.0)] {
            let (_, view) = shuttle_view(&cam, m_per_px, far_m);
            let (w, h) = view.size();
            for _ in 0..20 {
                let mut votes = Gray::new(w, h);
                for v in &mut votes.data {
                    *v = u8::from(next() % 1000 < 20);
                }
                // Three lines, each at a random place and heading (up to 0.06 m/m).
                for _ in 0..3 {
                    let x0 = (f64::from(next() % 600) - 300.0) * 0.01;
                    let slope = (f64::from(next() % 120) - 60.0) * 0.001;
                    for r in 0..h {
                        let y = far_m - (r as f64 + 0.5) * m_per_px;
                        let c = ((x0 + slope * (y - 0.65) + 3.5) / m_per_px - 0.5).round();
                        if c >= 0.0 && (c as usize) < w && next() % 4 != 0 {
                            votes.data[r * w + c as usize] = 2;
                        }
                    }
                }
                for start in [-1.75, 1.75] {
                    // Straight guides either way, and one that bends (a 400 m curve).
                    let guides = [(0.013, 0.0), (-0.04, 0.0), (-0.02, 0.00125)];
                    let guides = guides.map(|(slope, bend)| Some(Guide { slope, bend }));
                    for guide in [None, guides[0], guides[1], guides[2]] {
                        let centre = start + (f64::from(next() % 100) - 50.0) * 0.01;
                        let prior = (centre, START_PRIOR_M, guide);
                        let mut fast = StartUpScratch::default();
                        let mut exact = StartUpScratch {
                            exact: true,
                            ..StartUpScratch::default()
                        };
                        let a = start_up(&votes, &view, &windows, start, prior, 1, &mut fast);
                        let b = start_up(&votes, &view, &windows, start, prior, 1, &mut exact);
                        assert_eq!(
                            a, b,
                            "{m_per_px} m, {far_m} m deep, start {start}, guide {guide:?}"
                        );
                        picks += usize::from(a.slope != 0.0 || a.x_m != centre);
                    }
                }
            }
        }
        // Most calls picked a line (not the straight fallback at the centre).
        assert!(picks > 300, "{picks} of 480 calls picked a line");
    }
}
