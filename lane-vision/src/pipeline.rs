//! The whole per-frame pipeline with its reused buffers: bird's-eye view, channels, CLAHE,
//! votes, sliding windows per line, fits, and the measurement of the line the configuration
//! names. After the first frame it allocates nothing (tested with a counting allocator).

use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::camera::within;
use crate::camera::{Camera, CameraError};
use crate::clahe::{Clahe, ClaheConfig};
use crate::color::{channels, channels_parallel, ChannelTables};
use crate::crossing::{find_crossing, CrossingConfig};
use crate::image::{Gray, Rgb};
use crate::ipm::{BirdsEye, BirdsEyeConfig, MAX_VIEW_EXTENT_M, VALID};
use crate::isa::{multiversion, Isa};
use crate::online::{OnlineCalibrator, OnlineConfig, OnlineEstimate};
use crate::span::{Problem, Seg};
use crate::track::{
    along_polyline, coverage, coverage_shifted, fit, place_prior_of, vote, vote_parallel,
    Consensus, Guide, InnerLine, LineFit, LineTracker, NearStretch, Ridge, Thresholds,
    WindowConfig, COVERAGE_ROW_STEP, MAX_DEGREE, MAX_INSIDE_M, PARTNER_PRIOR_M, START_PRIOR_M,
};
use crate::LaneMeasurement;

/// A painted line the pipeline tracks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineConfig {
    /// Name (`centre`).
    pub name: String,
    /// Where start-up looks for it, metres (W frame x).
    pub start_x_m: f64,
    /// Lateral offset of the path to follow from this line, metres (0: drive on it).
    #[serde(default)]
    pub offset_m: f64,
}

/// Everything the pipeline needs besides the camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PipelineConfig {
    /// The bird's-eye view.
    pub birdseye: BirdsEyeConfig,
    /// CLAHE on each channel.
    pub clahe: ClaheConfig,
    /// Channel thresholds and the vote.
    pub thresholds: Thresholds,
    /// Sliding windows.
    pub windows: WindowConfig,
    /// Degree of the fit, 1..=3.
    pub degree: usize,
    /// Distance ahead of the camera of the far point where EOD and EOA are read, metres.
    pub far_point_m: f64,
    /// The lines to track.
    pub lines: Vec<LineConfig>,
    /// The line whose EOD and EOA the controller gets.
    pub track: String,
    /// Compute LAB b exactly per pixel (slower) instead of from a 6-bit table.
    pub exact_lab: bool,
    /// When the tracked line is seen in too few windows, take the values from the best-seen
    /// other line, shifted by its `offset_m` (`LaneMeasurement::line` says which) beside the
    /// nearest stretch of its windows that is one arc or one straight
    /// ([`crate::track::NearStretch`]; else beside its polynomial), and re-seed
    /// the lines not seen from it. Off by default: it needs lines whose offsets are right.
    pub fallback: bool,
    /// ... from a line whose nearest seen window is at most this far from the far point,
    /// metres.
    pub fallback_reach_m: f64,
    /// Online calibration of the camera's pitch (and yaw) from the lines found
    /// ([`crate::online`]): `Some(())` for its defaults. Off (`None`) by default. A `Mounted`
    /// camera's angles are corrected, a `Homography`'s image points moved.
    pub online: Option<OnlineConfig>,
    /// Stretch a dim or flat view's values to the range a well-exposed one spans before
    /// CLAHE ([`Exposure`]). Off (`None`) by default.
    pub exposure: Option<Exposure>,
    /// Where the ego lines end at a zebra crossing, no line is drawn past its near edge
    /// ([`crate::crossing`], [`LanePipeline::crossing_m`]). Off (`None`) by default.
    pub crossing: Option<CrossingConfig>,
    /// Red light gives no evidence ([`RedLight`]): no vote where the view is red (tail and
    /// brake lights, their streaks on a wet road at night). Off (`None`) by default.
    pub red_light: Option<RedLight>,
}

/// Where the view is red, no channel votes. Lane paint is white or yellow, so a red pixel is
/// never paint; but a tail light is bright in HSV V, high in LAB B (red lies on B's yellow
/// side) and its streak on a wet road at night runs down the image as straight and as narrow
/// as a line, so all three channels vote for it. A pixel is red when its red value stands at
/// least `min_excess` levels above the larger of green and blue, green and blue lie within
/// half of that pixel's own excess (red minus the larger of them) of each other, and both are
/// at most `max_ratio` times its red: a red light added to grey asphalt raises red alone. Yellow
/// paint, and grey or white under a warm cast or sodium street light, raise green well above
/// blue, and are not red. Read on the view's colours before the exposure stretch. A light's
/// glow fades into the road around its red core, and stretched it is still a ridge: the pixels
/// within `margin_m` across the view of a red one give no vote either, and all of them are
/// painted over with the road beside them ([`RedLight::fill`]). The margin is across the
/// view's rows only (not along the road) and in whole view pixels, rounded: 0.2 m is 2 pixels
/// at 0.1 m a pixel; under half a pixel it is none. Paint within the margin of red (a line
/// beside a red-surfaced bus lane or kerb) is painted over too.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RedLight {
    /// Red at least this many grey levels above green and above blue (1..=255).
    pub min_excess: u8,
    /// Green and blue at most this share of red (0..=1).
    pub max_ratio: f64,
    /// Pixels this close across the view to a red one give no vote, metres (0..=1; left out,
    /// 0: no margin).
    #[serde(default)]
    pub margin_m: f64,
}

multiversion! {
    /// [`red_pixels_body`] with `isa`'s instructions.
    fn red_pixels(isa, view: &Rgb, valid: &Gray, rule: (u8, u32), red: &mut Gray) -> bool
        => red_pixels_body;
}

/// Marks in `red` (of `view`'s size) 1 where `view`'s pixel is [`VALID`] in `valid` and red by
/// `rule` (the least excess of red over green and blue, in levels, and the most green or
/// blue against red, in 1/256ths), 0 elsewhere; whether any is. Branch-free, so that the loop
/// vectorises.
#[inline(always)]
fn red_pixels_body(view: &Rgb, valid: &Gray, (min, ratio): (u8, u32), red: &mut Gray) -> bool {
    let mut any = 0u8;
    let pixels = red.data.iter_mut().zip(view.data.chunks_exact(3));
    for ((m, px), &ok) in pixels.zip(&valid.data) {
        let (r, g, b) = (px[0], px[1], px[2]);
        let high = g.max(b);
        let excess = r.saturating_sub(high);
        let near = 2 * u16::from(g.abs_diff(b)) <= u16::from(excess);
        let pale = 256 * u32::from(high) <= ratio * u32::from(r);
        let mark =
            u8::from(ok == VALID) & u8::from(excess >= min) & u8::from(near) & u8::from(pale);
        *m = mark;
        any |= mark;
    }
    any != 0
}

impl RedLight {
    /// Checks the numbers: an excess of 1..=255 levels, a ratio of 0..=1 and a margin of
    /// 0..=1 m.
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        within("min_excess", f64::from(self.min_excess), 1.0, 255.0)?;
        within("max_ratio", self.max_ratio, 0.0, 1.0)?;
        within("margin_m", self.margin_m, 0.0, 1.0)?;
        Ok(())
    }

    /// Marks in `red` (resized to `view`'s size) the pixels of `view`, a view of `m_per_px`
    /// metres a pixel, that give no vote: 1 where red, 2 within [`RedLight::margin_m`] of a
    /// red pixel in its row, 0 elsewhere and wherever `valid` (of `view`'s size) is not
    /// [`VALID`] (the hood's reflections are no light on the road). Returns whether any pixel
    /// is red; with a `valid` of another size, marks nothing.
    pub fn mark(&self, view: &Rgb, valid: &Gray, m_per_px: f64, red: &mut Gray) -> bool {
        self.mark_on(Isa::best(), view, valid, m_per_px, red)
    }

    /// [`RedLight::mark`] with `isa`'s instructions for the pass over the pixels.
    fn mark_on(&self, isa: Isa, view: &Rgb, valid: &Gray, m_per_px: f64, red: &mut Gray) -> bool {
        red.resize(view.width, view.height);
        if (valid.width, valid.height) != (view.width, view.height)
            || view.data.len() != 3 * red.data.len()
        {
            // Not the view's mask: nothing is known to be red.
            red.data.fill(0);
            return false;
        }
        // Green and blue against red in 1/256ths, in integers.
        let ratio = (self.max_ratio * 256.0).round() as u32;
        let any = red_pixels(isa, view, valid, (self.min_excess, ratio), red);
        let reach = (self.margin_m / m_per_px).round() as usize;
        if !any || reach == 0 || view.width == 0 {
            return any;
        }
        // Each row twice, counting the pixels since the last red one (1) each way.
        let rows = red.data.chunks_exact_mut(view.width);
        for (row, ok) in rows.zip(valid.data.chunks_exact(view.width)) {
            let mut since = usize::MAX;
            for (m, &ok) in row.iter_mut().zip(ok) {
                since = if *m == 1 { 0 } else { since.saturating_add(1) };
                if *m == 0 && since <= reach && ok == VALID {
                    *m = 2;
                }
            }
            since = usize::MAX;
            for (m, &ok) in row.iter_mut().zip(ok).rev() {
                since = if *m == 1 { 0 } else { since.saturating_add(1) };
                if *m == 0 && since <= reach && ok == VALID {
                    *m = 2;
                }
            }
        }
        any
    }

    /// Paints over the pixels of `view` marked in `red` (by [`RedLight::mark`], both of
    /// `view`'s size) with the road beside them: each run of marked pixels in a row gets the
    /// colours from the pixel before it to the pixel after it, blended linearly (one of them
    /// alone where the other is the row's end or not [`VALID`] in `valid`; a run with neither
    /// is left; with `red` or `valid` of another size than `view`, nothing is). A light is no
    /// road, and left in the view its brightness would set the range the exposure stretches
    /// the paint to, and CLAHE's tables about it: a car's lights in a night view left the
    /// paint beside them dim.
    pub fn fill(view: &mut Rgb, valid: &Gray, red: &Gray) {
        let w = view.width;
        let n = view.data.len() / 3;
        let sizes = [
            (red.width, red.height, red.data.len()),
            (valid.width, valid.height, valid.data.len()),
        ];
        if w == 0 || sizes.iter().any(|&s| s != (w, view.height, n)) {
            return;
        }
        let rows = view
            .data
            .chunks_exact_mut(3 * w)
            .zip(red.data.chunks_exact(w));
        for ((row, marks), ok) in rows.zip(valid.data.chunks_exact(w)) {
            let mut x = 0;
            while x < w {
                if marks[x] == 0 {
                    x += 1;
                    continue;
                }
                let start = x;
                while x < w && marks[x] != 0 {
                    x += 1;
                }
                // The run is start..x; its two neighbours, where the row has them.
                let before = start.checked_sub(1).filter(|&a| ok[a] == VALID);
                let after = (x < w && ok[x] == VALID).then_some(x);
                let (a, b) = match (before, after) {
                    (Some(a), Some(b)) => (a, b),
                    (Some(a), None) => (a, a),
                    (None, Some(b)) => (b, b),
                    (None, None) => continue,
                };
                let (ca, cb) = (
                    [row[3 * a], row[3 * a + 1], row[3 * a + 2]],
                    [row[3 * b], row[3 * b + 1], row[3 * b + 2]],
                );
                let span = (x - start + 1) as u32;
                for (i, k) in (start..x).enumerate() {
                    let t = i as u32 + 1;
                    for c in 0..3 {
                        let v = (u32::from(ca[c]) * (span - t) + u32::from(cb[c]) * t + span / 2)
                            / span;
                        row[3 * k + c] = v as u8;
                    }
                }
            }
        }
    }
}

/// The view's brightness range made up to a well-exposed frame's before the channels: at night,
/// under-exposed or in haze the paint stands fewer grey levels above the road, and CLAHE, whose
/// clip limit bounds how much it stretches a tile, gives it back only in part, so the ridge
/// test's contrast in grey levels misses it. The range is read from the view's valid pixels'
/// HSV V (the brightest channel) between two percentiles; a narrower one than `min_range` is
/// stretched to it (at most `max_gain` times) about its low end, in the red, green and blue
/// values alike (so that the paint's colour keeps its place in LAB B). A view already that
/// wide is left as it is, byte for byte.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Exposure {
    /// The range's low end: this share of the valid pixels is darker (0..1).
    pub low_percentile: f64,
    /// The range's high end: this share of the valid pixels is darker (0..1, above the low).
    pub high_percentile: f64,
    /// Grey levels a well-exposed view spans between the two percentiles (1..=255).
    pub min_range: f64,
    /// Most the range is stretched, times (1..=64): a black frame's noise is not made road.
    pub max_gain: f64,
    /// The least contrast of the range, `(high - low) / high` (0..1), for a stretch: a view
    /// flatter than that is left as it is. With paint on 1% of the view, the range spans at
    /// least from the asphalt to the paint, so it is flatter only where no paint is in view
    /// (a junction, new asphalt) and the stretch would make the asphalt's grain vote. Dimness
    /// keeps the contrast (a night view's paint is as many times brighter as by day); haze
    /// lowers it. 0 (the default): every narrow view is stretched.
    #[serde(default)]
    pub min_contrast: f64,
    /// A pixel the camera clipped (a value of 255 in red, green or blue, before the stretch)
    /// gets a neutral LAB B (128): its colour is not known. Clipping one channel and not the
    /// others turns a bright grey fence or barrier yellow, a ridge in LAB B beside the yellow
    /// line (over-exposure). Off by default.
    #[serde(default)]
    pub neutral_clipped: bool,
}

multiversion! {
    /// [`value_histogram_body`] with `isa`'s instructions.
    fn value_histogram(isa, bird: &Rgb, valid: &Gray, clipped: Option<&mut Gray>) -> [u32; 256]
        => value_histogram_body;
}

/// The histogram of HSV V over the pixels of `bird` where `valid` is [`VALID`]; with
/// `clipped` (of `bird`'s size), in the same pass, 1 there where a pixel has a red, green or
/// blue value of 255 and 0 elsewhere. Two histograms, for even and odd pixels, summed after:
/// equal neighbours (a smooth view has many) then do not wait on each other's increment.
#[inline(always)]
fn value_histogram_body(bird: &Rgb, valid: &Gray, clipped: Option<&mut Gray>) -> [u32; 256] {
    let (mut even, mut odd) = ([0u32; 256], [0u32; 256]);
    let value = |px: &[u8]| px[0].max(px[1]).max(px[2]);
    // The pixels all the images have (the view's: the same size).
    let n = (bird.data.len() / 3)
        .min(valid.data.len())
        .min(clipped.as_ref().map_or(usize::MAX, |c| c.data.len()));
    let (bird, valid) = (&bird.data[..3 * n], &valid.data[..n]);
    let mut marks = clipped.map(|c| &mut c.data[..n]);
    for (i, (px, ok)) in bird.chunks_exact(6).zip(valid.chunks_exact(2)).enumerate() {
        let (a, b) = (value(&px[..3]), value(&px[3..]));
        if let Some(m) = marks.as_deref_mut() {
            m[2 * i] = u8::from(a == u8::MAX);
            m[2 * i + 1] = u8::from(b == u8::MAX);
        }
        even[usize::from(a)] += u32::from(ok[0] == VALID);
        odd[usize::from(b)] += u32::from(ok[1] == VALID);
    }
    // The last pixel of an odd count.
    if n % 2 == 1 {
        let v = value(&bird[3 * (n - 1)..]);
        if let Some(m) = marks {
            m[n - 1] = u8::from(v == u8::MAX);
        }
        even[usize::from(v)] += u32::from(valid[n - 1] == VALID);
    }
    for (e, o) in even.iter_mut().zip(odd) {
        *e += o;
    }
    even
}

impl Exposure {
    /// Checks the numbers: percentiles 0 <= low < high <= 1, a range of 1..=255 levels and a
    /// gain of 1..=64.
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        within("low_percentile", self.low_percentile, 0.0, 1.0)?;
        within("high_percentile", self.high_percentile, 0.0, 1.0)?;
        if self.high_percentile <= self.low_percentile {
            return Err(Problem::new(
                vec![Seg::Field("high_percentile")],
                format!(
                    "must lie above low_percentile ({}), got {}",
                    self.low_percentile, self.high_percentile
                ),
            ));
        }
        within("min_range", self.min_range, 1.0, 255.0)?;
        within("max_gain", self.max_gain, 1.0, 64.0)?;
        within("min_contrast", self.min_contrast, 0.0, 1.0)?;
        Ok(())
    }

    /// The view's range and the gain for it: (low, high) HSV V at the two percentiles of the
    /// pixels of `bird` where `valid` is [`VALID`], and the stretch (1 when the range is wide
    /// enough, flatter than [`Exposure::min_contrast`], or no pixel is valid).
    #[must_use]
    pub fn measure(&self, bird: &Rgb, valid: &Gray) -> ExposureStats {
        self.measure_on(Isa::best(), bird, valid, None)
    }

    /// [`Exposure::measure`] with `isa`'s instructions, and, where `clipped` is given, what
    /// [`Exposure::measure_and_mark_clipped`] marks in it.
    fn measure_on(
        &self,
        isa: Isa,
        bird: &Rgb,
        valid: &Gray,
        mut clipped: Option<&mut Gray>,
    ) -> ExposureStats {
        if let Some(c) = clipped.as_deref_mut() {
            c.resize(bird.width, bird.height);
        }
        self.stats(&value_histogram(isa, bird, valid, clipped))
    }

    /// [`Exposure::measure`], and in the same pass over the view, `clipped` (resized to
    /// `bird`) marks the pixels with a red, green or blue value of 255 (1; the others 0).
    #[must_use]
    pub fn measure_and_mark_clipped(
        &self,
        bird: &Rgb,
        valid: &Gray,
        clipped: &mut Gray,
    ) -> ExposureStats {
        self.measure_on(Isa::best(), bird, valid, Some(clipped))
    }

    /// The percentiles and the gain from the valid pixels' histogram of HSV V.
    fn stats(&self, hist: &[u32; 256]) -> ExposureStats {
        let total: u64 = hist.iter().map(|&c| u64::from(c)).sum();
        if total == 0 {
            return ExposureStats {
                low: 0,
                high: 255,
                gain: 1.0,
            };
        }
        // The value below which `share` of the pixels lie.
        let at = |share: f64| {
            let want = (share * total as f64).ceil().max(1.0) as u64;
            let mut sum = 0u64;
            for (v, &c) in hist.iter().enumerate() {
                sum += u64::from(c);
                if sum >= want {
                    return v as u8;
                }
            }
            255
        };
        let (low, high) = (at(self.low_percentile), at(self.high_percentile));
        let range = f64::from(high - low.min(high));
        let gain = if range < self.min_contrast * f64::from(high) {
            1.0
        } else {
            (self.min_range / range.max(1.0)).clamp(1.0, self.max_gain)
        };
        ExposureStats { low, high, gain }
    }

    /// Stretches `bird`'s red, green and blue values by `stats.gain` about `stats.low` (kept
    /// where it lies unless the range would then end above 255); nothing when the gain is 1.
    pub fn apply(stats: &ExposureStats, bird: &mut Rgb) {
        if stats.gain <= 1.0 {
            return;
        }
        let from = f64::from(stats.low);
        let span = f64::from(stats.high.saturating_sub(stats.low)) * stats.gain;
        let to = from.min((255.0 - span).max(0.0));
        let mut table = [0u8; 256];
        for (v, t) in table.iter_mut().enumerate() {
            *t = (to + (v as f64 - from) * stats.gain)
                .round()
                .clamp(0.0, 255.0) as u8;
        }
        for v in &mut bird.data {
            *v = table[usize::from(*v)];
        }
    }
}

/// What [`Exposure`] found in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExposureStats {
    /// HSV V at the low percentile.
    pub low: u8,
    /// HSV V at the high percentile.
    pub high: u8,
    /// The stretch applied (1: none).
    pub gain: f64,
}

impl Default for PipelineConfig {
    /// The park scene: the centre marker and the two edge lines at 1.75 m.
    fn default() -> Self {
        Self {
            birdseye: BirdsEyeConfig::default(),
            clahe: ClaheConfig::default(),
            thresholds: Thresholds::default(),
            windows: WindowConfig::default(),
            degree: 2,
            far_point_m: 4.0,
            lines: vec![
                LineConfig {
                    name: "centre".into(),
                    start_x_m: 0.0,
                    offset_m: 0.0,
                },
                LineConfig {
                    name: "left".into(),
                    start_x_m: -1.75,
                    offset_m: 1.75,
                },
                LineConfig {
                    name: "right".into(),
                    start_x_m: 1.75,
                    offset_m: -1.75,
                },
            ],
            track: "centre".into(),
            exact_lab: false,
            fallback: false,
            fallback_reach_m: 2.5,
            online: None,
            exposure: None,
            crossing: None,
            red_light: None,
        }
    }
}

/// The other side's inner line of line `k` (of start positions `starts`, metres): the line
/// nearest the vehicle among those starting on the other side, `None` for a line starting
/// straight ahead or with no line across.
fn partner_of(starts: &[f64], k: usize) -> Option<usize> {
    let side = |x: f64| x.partial_cmp(&0.0).map_or(0, |o| o as i32);
    let s = side(starts[k]);
    if s == 0 {
        return None;
    }
    (0..starts.len())
        .filter(|&j| side(starts[j]) == -s)
        .min_by(|&a, &b| starts[a].abs().total_cmp(&starts[b].abs()))
}

/// How near, metres, two ego lines' windows of one band may lie before they are taken to have
/// seen the same paint ([`LanePipeline::one_line_per_paint`]): 1 m, under half of any lane
/// (the shipped pipelines allow 2.5 m at the narrowest) and over a window's width (0.6 m in
/// the shipped pipelines), so that both windows on one wide mark count as one.
const SHARED_PAINT_M: f64 = 1.0;

/// The start positions of `lines`, metres, in their order (the first [`MAX_LINES`]).
fn start_positions(lines: &[LineConfig]) -> [f64; MAX_LINES] {
    let mut starts = [0.0; MAX_LINES];
    for (s, l) in starts.iter_mut().zip(lines) {
        *s = l.start_x_m;
    }
    starts
}

/// How much further from a lane's width, metres, a candidate line may make the lane than the
/// tracked line does and still take its place under [`Consensus`]. Above the 0.35 m by which
/// CULane's view reads its 3.75 m lane at the near edge (4.1 m: the homography's horizon is
/// off) and the few decimetres lanes differ by. On CULane's tuning part (frames
/// 00000-01320) over the ten appearances of tests/appearance.rs, 0.6 and 1.0 m give the same
/// 691 of 760 lines as no such test; 0.3 m gives 696 but one night line fewer (66/76).
const LANE_SLACK_M: f64 = 0.6;

/// How nearly parallel, in metres across per metre ahead at the view's near edge, the tracked
/// line and the other side's ego line must be for [`Consensus::partner_prior_m`] to place
/// the line a lane's width from that one (and, where a weakly seen line is seen, for it to
/// take the other's shape: `LanePipeline::share_shape`): 0.5 m over CULane's 49 m deep view.
/// CULane's shipped one-frame homography makes the ego lines converge by about 0.03 (4.1 m
/// apart at 11 m, 3.55 m at 30 m), so that through it the prior stays about the start
/// position; chosen on the tuning parts (0.005 and 0.02 measured too: docs/lane-vision.md).
const PARTNER_PARALLEL: f64 = 0.01;

/// How many times better seen ([`crate::track`]'s coverage) a candidate line must be than the
/// tracked one to take its place under [`Consensus`].
const SWITCH_RATIO: f64 = 1.5;

/// Most lines a pipeline may track.
pub const MAX_LINES: usize = 16;

impl PipelineConfig {
    /// Reads pipeline settings from RON (fields left out take their defaults) and checks
    /// them; `file` names it in messages. What `ron::Options::default().from_str` reads, and
    /// the checks of [`PipelineConfig::check`].
    ///
    /// # Errors
    /// ron's message with its position, or the value out of range with its file, line,
    /// column and field ([`CameraError::Value`]).
    pub fn from_ron(text: &str, file: &str) -> Result<Self, CameraError> {
        let config: Self = ron::Options::default()
            .from_str(text)
            .map_err(|e| CameraError::syntax(text, file, &e))?;
        config
            .check()
            .map_err(|p| CameraError::located(text, file, &p))?;
        Ok(config)
    }

    /// Checks every number that does not depend on the camera (the view's horizon is checked
    /// by [`LanePipeline::new`]): the view's, CLAHE's, the thresholds' and the windows' own
    /// checks, a degree of 1..=3, distances within the view's bounds, 1 to [`MAX_LINES`] lines
    /// with distinct names and finite positions within 100 m, and a tracked line that is one
    /// of them.
    ///
    /// # Errors
    /// The first value out of range, with its path (`birdseye.m_per_px`).
    pub fn check(&self) -> Result<(), Problem> {
        let at = |name| vec![Seg::Field(name)];
        self.birdseye
            .check()
            .map_err(|p| p.under(&at("birdseye")))?;
        self.clahe.check().map_err(|p| p.under(&at("clahe")))?;
        self.thresholds
            .check()
            .map_err(|p| p.under(&at("thresholds")))?;
        self.windows.check().map_err(|p| p.under(&at("windows")))?;
        if !(1..=MAX_DEGREE).contains(&self.degree) {
            return Err(Problem::new(
                at("degree"),
                format!("fit degree must be 1..={MAX_DEGREE}, got {}", self.degree),
            ));
        }
        within("far_point_m", self.far_point_m, 0.0, MAX_VIEW_EXTENT_M)?;
        within(
            "fallback_reach_m",
            self.fallback_reach_m,
            0.0,
            MAX_VIEW_EXTENT_M,
        )?;
        if !(1..=MAX_LINES).contains(&self.lines.len()) {
            return Err(Problem::new(
                at("lines"),
                format!("needs 1 to {MAX_LINES} lines, got {}", self.lines.len()),
            ));
        }
        for (k, line) in self.lines.iter().enumerate() {
            let here = [Seg::Field("lines"), Seg::Index(k)];
            within("start_x_m", line.start_x_m, -100.0, 100.0).map_err(|p| p.under(&here))?;
            within("offset_m", line.offset_m, -100.0, 100.0).map_err(|p| p.under(&here))?;
            if self.lines[..k].iter().any(|l| l.name == line.name) {
                return Err(Problem::new(
                    vec![Seg::Field("lines"), Seg::Index(k), Seg::Field("name")],
                    format!("a second line named '{}'", line.name),
                ));
            }
        }
        if let Some(o) = &self.online {
            o.check().map_err(|p| p.under(&at("online")))?;
        }
        if let Some(e) = &self.exposure {
            e.check().map_err(|p| p.under(&at("exposure")))?;
        }
        if let Some(c) = &self.crossing {
            c.check().map_err(|p| p.under(&at("crossing")))?;
        }
        if let Some(r) = &self.red_light {
            r.check().map_err(|p| p.under(&at("red_light")))?;
        }
        if !self.lines.iter().any(|l| l.name == self.track) {
            return Err(Problem::new(
                at("track"),
                format!("track '{}' names none of the lines", self.track),
            ));
        }
        Ok(())
    }
}

/// Time spent in each stage of one frame, seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    /// Bird's-eye warp.
    pub warp_s: f64,
    /// Channel conversion.
    pub channels_s: f64,
    /// CLAHE on the three channels.
    pub clahe_s: f64,
    /// Thresholds and votes.
    pub vote_s: f64,
    /// Windows, filters and fits (with the second search's votes, in a frame that needs them:
    /// [`Ridge::retry_contrast`]).
    pub track_s: f64,
}

impl StageTimes {
    /// Names of the stages of [`StageTimes::seconds`], in its order.
    pub const NAMES: [&'static str; 6] = [
        "warp",
        "channels",
        "clahe x3",
        "votes",
        "track+fit",
        "total",
    ];

    /// Each stage's time and the whole frame's, seconds, in the order of [`StageTimes::NAMES`].
    #[must_use]
    pub fn seconds(&self) -> [f64; 6] {
        [
            self.warp_s,
            self.channels_s,
            self.clahe_s,
            self.vote_s,
            self.track_s,
            self.total_s(),
        ]
    }

    /// The whole frame.
    #[must_use]
    pub fn total_s(&self) -> f64 {
        self.warp_s + self.channels_s + self.clahe_s + self.vote_s + self.track_s
    }
}

/// What one frame gave (every line's fit is in [`LanePipeline::fits`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameResult {
    /// The tracked line's measurement (never NaN).
    pub measurement: LaneMeasurement,
    /// Stage timing.
    pub times: StageTimes,
}

/// The votes at [`Ridge::retry_contrast`] into `out`, made at most once a frame: `made` says
/// whether this frame's are already there (the first start-ups and the partner's second search
/// read the same image); on rayon's pool when `parallel`.
fn retry_votes_once(
    eq: &[Gray; 3],
    view: &BirdsEye,
    t: &Thresholds,
    silent: Option<&Gray>,
    (ridge, contrast): (Ridge, u8),
    (out, made): (&mut Gray, &mut bool),
    parallel: bool,
) {
    if *made {
        return;
    }
    let t = Thresholds {
        ridge: Some(Ridge {
            min_contrast: contrast,
            ..ridge
        }),
        ..*t
    };
    vote_view(eq, view, &t, silent, out, parallel);
    *made = true;
}

/// The votes of the view's three equalised channels with thresholds `t` (on rayon's pool when
/// `parallel`: the same bytes).
/// Where `silent` (of the view's size) is not 0, the vote is 0 ([`RedLight`]).
fn vote_view(
    eq: &[Gray; 3],
    view: &BirdsEye,
    t: &Thresholds,
    silent: Option<&Gray>,
    out: &mut Gray,
    parallel: bool,
) {
    let [b, v, l] = eq;
    let vote = if parallel { vote_parallel } else { vote };
    vote(b, v, l, view.valid(), t, view.config().m_per_px, out);
    if let Some(s) = silent {
        for (o, &q) in out.data.iter_mut().zip(&s.data) {
            *o = if q == 0 { *o } else { 0 };
        }
    }
}

/// The pipeline and its buffers.
#[derive(Debug, Clone)]
pub struct LanePipeline {
    camera: Camera,
    config: PipelineConfig,
    view: BirdsEye,
    tables: ChannelTables,
    /// One per channel: the three run in parallel.
    clahe: [Clahe; 3],
    bird: Rgb,
    raw: [Gray; 3],
    eq: [Gray; 3],
    votes: Gray,
    /// Votes at [`Ridge::retry_contrast`], made when a line starting up needs them.
    retry_votes: Gray,
    /// Whether `retry_votes` holds this frame's.
    retry_votes_made: bool,
    trackers: Vec<LineTracker>,
    fits: Vec<Option<LineFit>>,
    /// Under [`Consensus`], per line, where it was last seen in enough windows (metres at the
    /// view's near edge): a line lost for want of evidence (glare) while the other side's ego
    /// line is lost too starts up there, not at its start position; `None` once it was dropped
    /// as implausible.
    recall: [Option<f64>; MAX_LINES],
    tracked: usize,
    last: LaneMeasurement,
    /// The online calibration, when the settings ask for it.
    online: Option<OnlineCalibrator>,
    /// The corrected camera and its view the online calibration gave at the end of the last
    /// frame, warped with from the next one on.
    correction: Option<(Camera, BirdsEye)>,
    /// Run the warp, the channels and CLAHE on rayon's pool ([`LanePipeline::set_parallel`]).
    parallel: bool,
    /// Views built since the pipeline was ([`LanePipeline::view_generation`]).
    views_built: u64,
    /// The last frame's exposure stretch, when the settings ask for one.
    exposure: Option<ExposureStats>,
    /// The near edge of the crossing where the ego lines ended in the last frame, metres.
    crossing_m: Option<f64>,
    /// The crossing's counts across the lane (scratch of the view's width).
    crossing_counts: Vec<u32>,
    /// The view's pixels the camera clipped ([`Exposure::neutral_clipped`]).
    clipped: Gray,
    /// The view's red pixels ([`RedLight`]).
    red: Gray,
    /// Whether the last frame's view had any.
    red_seen: bool,
}

impl LanePipeline {
    /// Builds the pipeline for `camera`.
    ///
    /// # Errors
    /// Settings [`PipelineConfig::check`] refuses, or a view the camera cannot give (horizon
    /// inside it).
    pub fn new(camera: Camera, config: PipelineConfig) -> Result<Self, CameraError> {
        config
            .check()
            .map_err(|p| CameraError::Invalid(p.to_string()))?;
        let view = BirdsEye::new(&camera, config.birdseye)?;
        let tracked = config
            .lines
            .iter()
            .position(|l| l.name == config.track)
            .ok_or_else(|| {
                CameraError::Invalid(format!("track '{}' names none of the lines", config.track))
            })?;
        let bands = config.windows.bands.max(1);
        let online = config
            .online
            .map(|o| OnlineCalibrator::new(o, &camera))
            .transpose()?;
        // Sized now, so that the first frame does not allocate.
        let clipped = match config.exposure {
            Some(e) if e.neutral_clipped => Gray::new(view.size().0, view.size().1),
            _ => Gray::default(),
        };
        let red = match config.red_light {
            Some(_) => Gray::new(view.size().0, view.size().1),
            None => Gray::default(),
        };
        let crossing_counts = Vec::with_capacity(if config.crossing.is_some() {
            view.size().0
        } else {
            0
        });
        Ok(Self {
            online,
            views_built: 0,
            correction: None,
            tables: ChannelTables::new(config.exact_lab),
            clahe: std::array::from_fn(|_| Clahe::new(config.clahe)),
            bird: Rgb::default(),
            raw: Default::default(),
            eq: Default::default(),
            votes: Gray::default(),
            // Sized now, so that the first frame that needs it does not allocate.
            retry_votes: match config.thresholds.ridge.and_then(|r| r.retry_contrast) {
                Some(_) => Gray::new(view.size().0, view.size().1),
                None => Gray::default(),
            },
            retry_votes_made: false,
            trackers: config
                .lines
                .iter()
                .map(|l| LineTracker::new(&l.name, l.start_x_m, bands))
                .collect(),
            fits: vec![None; config.lines.len()],
            recall: [None; MAX_LINES],
            tracked,
            last: LaneMeasurement {
                eod_m: 0.0,
                eoa_deg: 0.0,
                curvature_per_m: 0.0,
                windows_seen: 0,
                windows_total: bands as u32,
                residual_m: 0.0,
                lost: true,
                line: 0,
                confidence: 0.0,
            },
            camera,
            config,
            view,
            parallel: false,
            exposure: None,
            crossing_m: None,
            crossing_counts,
            clipped,
            red,
            red_seen: false,
        })
    }

    /// Runs the warp's and the channels' blocks and CLAHE's three channels on rayon's pool
    /// (`RAYON_NUM_THREADS` threads, one per core by default) when `on`; off by default. The
    /// bytes and measurements are the same either way and whatever the threads
    /// (`tests/threads.rs`): each pixel, and each channel's CLAHE, is computed alone by the
    /// same code. Called from outside a rayon pool, a frame hands the pool three jobs, and
    /// rayon's job queue allocates a block every 63 jobs (one allocation in about 21 frames;
    /// off, a frame after the first allocates nothing, `tests/no_alloc.rs`).
    pub fn set_parallel(&mut self, on: bool) {
        self.parallel = on;
    }

    /// Runs the warp, the exposure's histogram, the channels and CLAHE with `isa`'s
    /// instructions (by default the best this CPU has, [`Isa::best`]); the bytes and
    /// measurements are the same with any (`tests/threads.rs`). For benchmarks and tests of
    /// the baseline copy.
    pub fn set_isa(&mut self, isa: Isa) {
        self.view.set_isa(isa);
        if let Some((_, view)) = &mut self.correction {
            view.set_isa(isa);
        }
        self.tables.set_isa(isa);
        for c in &mut self.clahe {
            c.set_isa(isa);
        }
    }

    /// What the exposure stretch ([`Exposure`]) found in the last frame; `None` when the
    /// settings ask for none or no frame was run.
    #[must_use]
    pub fn exposure(&self) -> Option<ExposureStats> {
        self.exposure
    }

    /// Whether the last frame's view had red light in it ([`RedLight`]), painted over and
    /// voting nothing; false when the settings ask for no such gate.
    #[must_use]
    pub fn red_light_seen(&self) -> bool {
        self.red_seen
    }

    /// The bird's-eye view after the last frame (after the red light's fill and the exposure
    /// stretch).
    #[must_use]
    pub fn birdseye(&self) -> &Rgb {
        &self.bird
    }

    /// The three channels after CLAHE (LAB B, HSV V, HLS L).
    #[must_use]
    pub fn equalized(&self) -> &[Gray; 3] {
        &self.eq
    }

    /// The vote image (0..=3 per pixel).
    #[must_use]
    pub fn votes(&self) -> &Gray {
        &self.votes
    }

    /// The line trackers and their windows.
    #[must_use]
    pub fn trackers(&self) -> &[LineTracker] {
        &self.trackers
    }

    /// Every line's fit of the last frame, in configuration order (`None` where too few
    /// windows saw it).
    #[must_use]
    pub fn fits(&self) -> &[Option<LineFit>] {
        &self.fits
    }

    /// The bird's-eye view (its remap table) the last frame was read through.
    #[must_use]
    pub fn view(&self) -> &BirdsEye {
        &self.view
    }

    /// How many views the online calibration's corrected cameras gave since the pipeline was
    /// built: a frame source that draws only what [`LanePipeline::next_view`] reads asks again
    /// when this changes.
    #[must_use]
    pub fn view_generation(&self) -> u64 {
        self.views_built
    }

    /// The view the next frame is read through: [`LanePipeline::view`], or the one a
    /// corrected camera gave at the end of the last frame (warped with from the next frame on;
    /// the last frame's lines and pictures are in [`LanePipeline::view`]).
    #[must_use]
    pub fn next_view(&self) -> &BirdsEye {
        self.correction.as_ref().map_or(&self.view, |(_, v)| v)
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &PipelineConfig {
        &self.config
    }

    /// The camera the last frame was read through (a correction of it the online calibration
    /// gave at that frame's end is warped with from the next frame on:
    /// [`LanePipeline::next_view`]).
    #[must_use]
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// A fitted line in the camera image: its column (pixels) at each of `rows`, `None` where
    /// it is not drawn. The line is drawn from the image's bottom edge to `beyond_m` past the
    /// farthest ground its seen windows cover: the ground between the image's bottom and the
    /// view's near edge is always there (even where the nearest windows miss a dashed line, or
    /// a hood hides it: lane labels run on under a hood, so the camera's mask does not stop
    /// the line; stopping it there cost CULane 36 of its 76 tuning lines), and a lane line
    /// goes on past the view's far edge. Outside the view it is drawn along its tangent at the
    /// view's edge (no window saw its curvature there), unless the last frame found a crossing
    /// where the ego lines end ([`LanePipeline::crossing_m`]): no line is drawn past its near
    /// edge. This is what lane-detection benchmarks score (TuSimple's `lanes`).
    #[must_use]
    pub fn line_in_image(&self, fit: &LineFit, rows: &[f64], beyond_m: f64) -> Vec<Option<f64>> {
        let view = self.view.config();
        let (width, height) = self.camera.size();
        let (width, height) = (f64::from(width), f64::from(height));
        // The nearest ground the image shows: its bottom edge (a benchmark's labels run to it:
        // CULane's last row is 590 of 590), at its nearest along the edge: a camera turned
        // (yawed, rolled) sees the ground at one distance on a slanted image line.
        let nearest = [0.0, 0.5 * width, width]
            .iter()
            .filter_map(|&u| self.camera.pixel_to_ground(u, height))
            .map(|(_, y)| y)
            .filter(|y| y.is_finite())
            .fold(view.near_m, f64::min)
            .max(0.0);
        let far = (fit.seen_far_m + beyond_m.max(0.0)).clamp(view.near_m, MAX_VIEW_EXTENT_M);
        let far = self.crossing_m.map_or(far, |c| far.min(c).max(view.near_m));
        let (x_near, s_near) = (fit.x_at(view.near_m), fit.slope_at(view.near_m));
        let far_edge = view.far_m.min(far);
        let (x_far, s_far) = (fit.x_at(far_edge), fit.slope_at(far_edge));
        let x_at = |y: f64| {
            if y < view.near_m {
                x_near + s_near * (y - view.near_m)
            } else if y > far_edge {
                x_far + s_far * (y - far_edge)
            } else {
                fit.x_at(y)
            }
        };
        // The ground line sampled every few centimetres up to the view's far edge and with
        // growing steps beyond it (a metre far away is a fraction of a row), as image points.
        let steps = 400;
        let inside = far_edge - nearest;
        let ys = (0..=steps)
            .map(|k| nearest + inside * f64::from(k) / f64::from(steps))
            .chain(
                std::iter::successors(Some(far_edge.max(0.01) * 1.01), |y| Some(y * 1.01))
                    .take_while(|&y| y <= far),
            );
        let pts: Vec<(f64, f64)> = ys
            .filter_map(|y| self.camera.ground_to_pixel(x_at(y), y))
            .collect();
        rows.iter()
            .map(|&v| along_polyline(&pts, v).filter(|u| *u >= 0.0 && *u < width && v <= height))
            .collect()
    }

    /// Forgets every line (the next frame starts up from histograms, not near where a line
    /// was last seen), and the crossing. A corrected camera the online calibration gave at the
    /// end of the last frame is still warped with from the next frame on (the calibration
    /// counts it as applied), but no line is carried into its view.
    pub fn reset(&mut self) {
        self.trackers.iter_mut().for_each(LineTracker::reset);
        self.fits.iter_mut().for_each(|f| *f = None);
        self.recall = [None; MAX_LINES];
        self.crossing_m = None;
    }

    /// Runs one frame.
    ///
    /// # Errors
    /// A frame of another size than the camera's.
    pub fn process(&mut self, frame: &Rgb) -> Result<FrameResult, CameraError> {
        // A frame refused below leaves no crossing or red light of an earlier one.
        self.crossing_m = None;
        self.red_seen = false;
        self.apply_correction();
        let mut times = StageTimes::default();
        let t = Instant::now();
        if self.parallel {
            self.view.warp_parallel(frame, &mut self.bird)?;
        } else {
            self.view.warp(frame, &mut self.bird)?;
        }
        times.warp_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        // Red is read on the camera's colours, before the stretch moves them.
        if let Some(r) = &self.config.red_light {
            let (valid, m_per_px) = (self.view.valid(), self.view.config().m_per_px);
            let isa = self.view.isa();
            self.red_seen = r.mark_on(isa, &self.bird, valid, m_per_px, &mut self.red);
            if self.red_seen {
                RedLight::fill(&mut self.bird, valid, &self.red);
            }
        }
        if let Some(e) = &self.config.exposure {
            // The exposure's histogram on the instruction set the view was given.
            let clipped = e.neutral_clipped.then_some(&mut self.clipped);
            let stats = e.measure_on(self.view.isa(), &self.bird, self.view.valid(), clipped);
            Exposure::apply(&stats, &mut self.bird);
            self.exposure = Some(stats);
        }
        let [b, v, l] = &mut self.raw;
        if self.parallel {
            channels_parallel(&self.bird, b, v, l, &self.tables);
        } else {
            channels(&self.bird, b, v, l, &self.tables);
        }
        if self.config.exposure.is_some_and(|e| e.neutral_clipped) {
            for (b, &c) in self.raw[0].data.iter_mut().zip(&self.clipped.data) {
                if c != 0 {
                    *b = 128;
                }
            }
        }
        times.channels_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        // Each channel with its own tables, so that the three may run in parallel.
        let equalise =
            |((clahe, src), dst): ((&mut Clahe, &Gray), &mut Gray)| clahe.apply(src, dst);
        if self.parallel {
            // The channels' tables in parallel, then every channel's bands of rows.
            self.clahe
                .par_iter_mut()
                .zip(&self.raw)
                .zip(&mut self.eq)
                .for_each(|((clahe, src), dst)| clahe.apply_parallel(src, dst));
        } else {
            self.clahe
                .iter_mut()
                .zip(&self.raw)
                .zip(&mut self.eq)
                .for_each(equalise);
        }
        times.clahe_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let silent = self.red_seen.then_some(&self.red);
        vote_view(
            &self.eq,
            &self.view,
            &self.config.thresholds,
            silent,
            &mut self.votes,
            self.parallel,
        );
        times.vote_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let min_vote = self.config.thresholds.min_vote;
        // A copy, so that the steps below may borrow the pipeline mutably.
        let windows = &{ self.config.windows };
        let retry = self
            .config
            .thresholds
            .ridge
            .and_then(|r| r.retry_contrast.map(|c| (r, c)));
        self.retry_votes_made = false;
        // Which lines were found in the retry's votes (their candidates are judged there too).
        let mut retried = [false; MAX_LINES];
        // Which lines started up this frame, and their count of unseen frames before it.
        let mut started = [None; MAX_LINES];
        let consensus = windows.consensus.is_some();
        // A line lost with the other side's ego line seen starts up from that one
        // (`start_up_from_partner`); with both lost, each where it was last seen.
        let n = self.fits.len().min(MAX_LINES);
        let starts = start_positions(&self.config.lines);
        let partner_seen = |k: usize| {
            partner_of(&starts[..n], k)
                .and_then(|j| self.fits[j])
                .is_some_and(|f| f.windows_seen >= windows.min_windows)
        };
        let mut recalls = [None; MAX_LINES];
        for (k, r) in recalls.iter_mut().enumerate().take(n) {
            *r = self.recall[k].filter(|_| consensus && !partner_seen(k));
        }
        for (k, tracker) in self.trackers.iter_mut().enumerate() {
            let (fresh, unseen) = (tracker.is_fresh(), tracker.unseen_frames());
            let recall = recalls.get(k).copied().flatten();
            if fresh {
                started[k] = Some(unseen);
                if let Some(x) = recall {
                    tracker.start_up_near(x, START_PRIOR_M, None, unseen);
                }
            }
            tracker.track(&self.votes, &self.view, windows, min_vote);
            let Some((ridge, contrast)) = retry else {
                continue;
            };
            let seen = tracker.windows().iter().filter(|w| w.seen).count();
            if !fresh || seen >= windows.min_windows {
                continue;
            }
            retry_votes_once(
                &self.eq,
                &self.view,
                &self.config.thresholds,
                silent,
                (ridge, contrast),
                (&mut self.retry_votes, &mut self.retry_votes_made),
                self.parallel,
            );
            match recall {
                Some(x) => tracker.start_up_near(x, START_PRIOR_M, None, unseen),
                None => tracker.restart(unseen),
            }
            tracker.track(&self.retry_votes, &self.view, windows, min_vote);
            retried[k] = true;
        }
        if windows.consensus.is_some() {
            // Not fitted yet: each line's first fit below sees its own windows alone.
            self.one_line_per_paint();
        }
        // Each line's fit first, so that each line's challenger below is judged beside the
        // other side's fit of this frame.
        if let Some(c) = &windows.consensus {
            let noise = windows.measurement_noise_m;
            for (k, (slot, tracker)) in self.fits.iter_mut().zip(&mut self.trackers).enumerate() {
                *slot = tracker.consensus_fit(k, self.config.degree, c, noise);
            }
        }
        // Copies on the stack: a frame allocates nothing once the first has run.
        let mut firsts = [None; MAX_LINES];
        firsts[..n].copy_from_slice(&self.fits[..n]);
        let starts = &starts[..n];
        for (k, (slot, tracker)) in self.fits.iter_mut().zip(&mut self.trackers).enumerate() {
            if let Some(c) = &windows.consensus {
                let noise = windows.measurement_noise_m;
                // The tracked line against the best candidate where it is expected: a
                // candidate seen along clearly more of the view than the tracked line (a chain
                // caught on a shadow's stripes, a line lost in a 1 m jump between frames) takes
                // its place; the tracked one keeps it otherwise (persistence).
                let start_x = tracker.start_x_m();
                if start_x != 0.0 {
                    let votes = if retried[k] {
                        &self.retry_votes
                    } else {
                        &self.votes
                    };
                    let near = self.view.config().near_m;
                    // Where the line is expected, and how surely: a lane's width from the
                    // other side's ego line seen clearly, with `partner_prior_m` set; else at
                    // its start position.
                    let beside = c.partner_prior_m.and_then(|sigma| {
                        let (j, g) =
                            partner_of(starts, k).and_then(|j| firsts[j].map(|g| (j, g)))?;
                        // Only where the view shows the two lines parallel: through a
                        // homography that makes them converge, the width it reads at the near
                        // edge is not a lane's. A line with no fit this frame has no slope to
                        // compare: it is looked for beside the other line, as start-up from
                        // the other line looks for a lost one.
                        let parallel = slot.is_none_or(|f| {
                            (f.slope_at(near) - g.slope_at(near)).abs() <= PARTNER_PARALLEL
                        });
                        (g.windows_seen >= windows.min_windows && parallel)
                            .then(|| (g.x_at(near) + (starts[k] - starts[j]), sigma))
                    });
                    let candidate = match beside {
                        Some(place) => {
                            tracker.candidate_near(place, votes, &self.view, windows, min_vote)
                        }
                        None => tracker.candidate(votes, &self.view, windows, min_vote),
                    };
                    let (expected, sigma) = beside.unwrap_or((start_x, START_PRIOR_M));
                    let seen =
                        |x_at: &dyn Fn(f64) -> f64| coverage(votes, &self.view, min_vote, x_at);
                    // Scored as start-up scores its candidates: seen rows weighted by the prior
                    // on the line's place.
                    let prior = |x: f64| place_prior_of(x - expected, sigma);
                    let challenger =
                        seen(&|y| candidate.x_at(y)) as f64 * prior(candidate.x_at(near));
                    let holder =
                        slot.map_or(0.0, |f| seen(&|y| f.x_at(y)) as f64 * prior(f.x_at(near)));
                    let elsewhere = slot.is_none_or(|f| {
                        (f.x_at(near) - candidate.x_at(near)).abs() > 0.5 * windows.width_m
                    });
                    // Beside a clearly seen ego line on the other side, a candidate that makes
                    // the lane further from a lane's width (the start positions' spacing) than
                    // the tracked line does, by more than [`LANE_SLACK_M`], is no better
                    // placed: the prior alone would hand a line the car drove 1.5 m from its
                    // start position (weight 0.04) to a mark seen in a tenth of the rows there
                    // (failure_classes.rs, the tar seams beside an off-centre car).
                    let worse_lane = slot.is_some_and(|f| {
                        partner_of(starts, k)
                            .and_then(|j| firsts[j].map(|g| (j, g)))
                            .filter(|(_, g)| g.windows_seen >= windows.min_windows)
                            .is_some_and(|(j, g)| {
                                let lane = (starts[k] - starts[j]).abs();
                                let off = |x: f64| ((x - g.x_at(near)).abs() - lane).abs();
                                off(candidate.x_at(near)) > off(f.x_at(near)) + LANE_SLACK_M
                            })
                    });
                    if elsewhere && !worse_lane && challenger > SWITCH_RATIO * holder {
                        // On the candidate itself: a fresh start-up would search around the
                        // start position again.
                        let before = *slot;
                        if beside.is_some() {
                            tracker.save();
                        }
                        tracker.start_on(candidate);
                        tracker.track(votes, &self.view, windows, min_vote);
                        *slot = tracker.consensus_fit(k, self.config.degree, c, noise);
                        // Judged beside the other ego line, a challenger whose windows then
                        // see less of it than the tracked line's saw of that one is not the
                        // better seen line (its windows caught between the two lines of a
                        // double line, adversarial.rs): the tracked one stays. (Without the
                        // other line's prior, such switches mend more than they break: on
                        // CULane's tuning part 690 -> 671 of 760 lines with this test there.)
                        let windows_seen = |f: Option<LineFit>| f.map_or(0, |f| f.windows_seen);
                        if beside.is_some()
                            && before.is_some()
                            && windows_seen(*slot) < windows_seen(before)
                        {
                            tracker.restore();
                            *slot = before;
                        }
                    }
                }
                continue;
            }
            *slot = fit(tracker, k, self.config.degree);
            if let Some(max_m) = windows.outlier_m {
                // At most all but the two windows a line needs.
                for _ in 0..windows.bands.saturating_sub(2) {
                    let dropped = slot.is_some_and(|f| {
                        tracker.drop_outlier(&f, max_m, windows.measurement_noise_m)
                    });
                    if !dropped {
                        break;
                    }
                    *slot = fit(tracker, k, self.config.degree);
                }
            }
        }
        if let Some(c) = self.config.windows.consensus {
            self.start_up_from_partner(&c, &started, &retried);
            self.start_up_as_pair(&c);
            // The searches since may have put a line's windows on the other's paint again.
            let noise = self.config.windows.measurement_noise_m;
            let gave = self.one_line_per_paint();
            for (k, _) in gave.iter().enumerate().filter(|(_, &g)| g) {
                self.fits[k] = self.trackers[k].consensus_refit(k, self.config.degree, &c, noise);
            }
            self.choose_lines(&c);
            if let Some(inner) = c.inner_line {
                self.innermost_lines(&c, &inner, &retried);
            }
            self.share_shape(&c);
            let near = self.view.config().near_m;
            let min_windows = self.config.windows.min_windows;
            for (r, f) in self.recall.iter_mut().zip(&self.fits) {
                if let Some(f) = f.filter(|f| f.windows_seen >= min_windows) {
                    *r = Some(f.x_at(near));
                }
            }
        }
        self.crossing_m = self.find_crossing();
        times.track_s = t.elapsed().as_secs_f64();
        let bands = self.config.windows.bands.max(1) as u32;
        let min_windows = self.config.windows.min_windows;
        let mut source = self.tracked;
        if self.config.fallback && self.fits[source].is_none_or(|f| f.windows_seen < min_windows) {
            // A tight turn takes the tracked line out of view first; a neighbour seen in more
            // windows stands in through its offset.
            // Only a line seen near the far point: an edge line seen from 3 m on says little,
            // extrapolated, about its slope 0.5 m ahead in a tight turn.
            let far = self.config.far_point_m;
            let reach = self.config.fallback_reach_m;
            let best = (0..self.fits.len())
                .filter(|&k| {
                    self.trackers[k]
                        .windows()
                        .iter()
                        .find(|w| w.seen)
                        .is_some_and(|w| (w.y_m - far).abs() <= reach)
                })
                .filter_map(|k| self.fits[k].map(|f| (k, f.windows_seen)))
                .max_by_key(|&(k, n)| (n, usize::from(k == self.tracked)));
            if let Some((k, n)) = best {
                if n >= min_windows {
                    source = k;
                }
            }
        }
        if self.config.fallback {
            // Lines not seen are put back beside the best-seen one, so that they re-acquire
            // their own paint when it comes back into view.
            if let Some(f) = self.fits[source].filter(|f| f.windows_seen >= min_windows) {
                let from = self.config.lines[source].offset_m;
                let noise = self.config.windows.measurement_noise_m;
                for (k, tracker) in self.trackers.iter_mut().enumerate() {
                    if k != source && self.fits[k].is_none_or(|g| g.windows_seen < min_windows) {
                        let shift = from - self.config.lines[k].offset_m;
                        tracker.reseed(
                            &|y| {
                                let slope = f.slope_at(y);
                                f.x_at(y) + shift * (1.0 + slope * slope).sqrt()
                            },
                            noise,
                        );
                    }
                }
            }
        }
        let line = &self.config.lines[source];
        let measurement = match self.fits[source] {
            Some(f) if f.windows_seen >= min_windows => {
                let y = self.config.far_point_m;
                let (gamma, d, l0) = match &self.camera {
                    Camera::Mounted { config, angles } => (angles.0, config.d_m, config.l_m),
                    Camera::Homography { .. } => (0.0, 0.0, 0.0),
                };
                // The image centre line on the ground: the camera's azimuth gamma through (d, l).
                let centre = d + (y - l0) * gamma.tan();
                // A line standing in for the tracked one is seen farther ahead (the tracked
                // one left the view nearer): through the nearest stretch of its windows that
                // is one arc or one straight (`NearStretch`), else through its polynomial, as
                // the tracked line. (`residual_m`, `windows_seen` and the confidence stay the
                // polynomial's: how much evidence the line had.)
                let stretch = (source != self.tracked)
                    .then(|| {
                        let seen = self.trackers[source].windows().iter().filter(|w| w.seen);
                        let points = seen.map(|w| (w.x_m, w.y_m));
                        NearStretch::fit(points, min_windows, NearStretch::MAX_RESIDUAL_M)
                    })
                    .flatten()
                    .and_then(|a| a.at(line.offset_m, y));
                let (x, slope, curvature) = stretch.unwrap_or_else(|| {
                    let slope = f.slope_at(y);
                    // Parallel curves `offset` apart are `offset / cos(tangent)` apart along
                    // a row.
                    (
                        f.x_at(y) + line.offset_m * (1.0 + slope * slope).sqrt(),
                        slope,
                        f.second_at(y) / (1.0 + slope * slope).powf(1.5),
                    )
                });
                let m = LaneMeasurement {
                    eod_m: x - centre,
                    eoa_deg: slope.atan().to_degrees() - gamma.to_degrees(),
                    curvature_per_m: curvature,
                    windows_seen: f.windows_seen as u32,
                    windows_total: bands,
                    residual_m: f.residual_m,
                    lost: false,
                    line: source as u32,
                    confidence: (f.windows_seen as f64 / f64::from(bands)).clamp(0.0, 1.0),
                };
                if [m.eod_m, m.eoa_deg, m.curvature_per_m, m.residual_m]
                    .iter()
                    .all(|v| v.is_finite())
                {
                    m
                } else {
                    self.lost(bands)
                }
            }
            other => {
                let mut m = self.lost(bands);
                m.windows_seen = other.map_or(0, |f| f.windows_seen as u32);
                m
            }
        };
        self.last = measurement;
        self.calibrate_online();
        Ok(FrameResult { measurement, times })
    }

    /// The near edge, metres ahead, of the zebra crossing at which the ego lines ended in the
    /// last frame ([`crate::crossing`]; `None` where there was none, or the settings ask for
    /// no search). No line is drawn past it ([`LanePipeline::line_in_image`]).
    #[must_use]
    pub fn crossing_m(&self) -> Option<f64> {
        self.crossing_m
    }

    /// This frame's crossing, with [`PipelineConfig::crossing`]: crossing bars between the
    /// ego lines' fits ([`find_crossing`]) where both lines end. Each line must be seen in
    /// `min_windows` windows, and not in the view's farthest: a car ahead in the lane shows as
    /// marks side by side too, but the lines beside it are seen on past it. The bars are looked
    /// for between the lines drawn on along their tangents past their seen windows (a
    /// polynomial swings out there), from the view's near edge: a line's windows run on over
    /// the bars, which lie along the road, and over the asphalt's grain beyond, so where they
    /// end says little about where the line does.
    fn find_crossing(&mut self) -> Option<f64> {
        let cfg = self.config.crossing?;
        let n = self.fits.len().min(MAX_LINES);
        let starts = start_positions(&self.config.lines);
        // The ego lines: the nearest on each side of the vehicle.
        let left = (0..n)
            .filter(|&k| starts[k] < 0.0)
            .max_by(|&a, &b| starts[a].total_cmp(&starts[b]))?;
        let right = partner_of(&starts[..n], left)?;
        let (l, r) = (self.fits[left]?, self.fits[right]?);
        let windows = &self.config.windows;
        let vc = self.view.config();
        let band_m = (vc.far_m - vc.near_m) / windows.bands.max(1) as f64;
        let last_window_m = vc.far_m - 0.5 * band_m;
        let ends =
            |f: &LineFit| f.windows_seen >= windows.min_windows && f.seen_far_m < last_window_m;
        if !ends(&l) || !ends(&r) {
            return None;
        }
        let along = |f: LineFit| {
            let end = f.seen_far_m;
            let (x, slope) = (f.x_at(end), f.slope_at(end));
            move |y: f64| {
                if y <= end {
                    f.x_at(y)
                } else {
                    x + slope * (y - end)
                }
            }
        };
        let (l_at, r_at) = (along(l), along(r));
        find_crossing(
            &self.votes,
            &self.view,
            self.config.thresholds.min_vote,
            &cfg,
            (&l_at, &r_at),
            &mut self.crossing_counts,
        )
    }

    /// The online calibration's estimate (`None` when the settings do not ask for it).
    #[must_use]
    pub fn online(&self) -> Option<OnlineEstimate> {
        self.online.as_ref().map(OnlineCalibrator::estimate)
    }

    /// Feeds this frame's lines to the online calibration and, when it has a corrected camera,
    /// keeps it and the view the file's view becomes for it ([`OnlineCalibrator::view_for`]:
    /// the file's view, clipped to the ground the image shows), to be warped with from the
    /// next frame on ([`LanePipeline::apply_correction`]): this frame's lines stay in the
    /// view and camera they were found through, as its output and pictures draw them. A camera
    /// whose view cannot be built is not taken.
    fn calibrate_online(&mut self) {
        let Some(online) = &mut self.online else {
            return;
        };
        let Some(camera) = online.observe(&self.camera, &self.fits, &self.trackers) else {
            return;
        };
        let Some(birdseye) = online.view_for(&self.config.birdseye, &camera) else {
            return;
        };
        if let Ok(mut view) = BirdsEye::new(&camera, birdseye) {
            online.applied(&camera);
            view.set_isa(self.view.isa());
            self.views_built += 1;
            self.correction = Some((camera, view));
        }
    }

    /// Warps with the corrected camera the online calibration gave at the end of the last
    /// frame, if it gave one, and carries the lines over into its view
    /// ([`LanePipeline::carry_lines_over`]).
    fn apply_correction(&mut self) {
        let Some((camera, view)) = self.correction.take() else {
            return;
        };
        let old_view = *std::mem::replace(&mut self.view, view).config();
        let old = std::mem::replace(&mut self.camera, camera);
        self.carry_lines_over(&old, &old_view);
    }

    /// After the view was rebuilt through a corrected camera (the old one `old`, its view
    /// `old_view`): each line seen clearly is carried over, its fit mapped through the image
    /// from the old ground to the new and its windows restarted on it
    /// ([`LineTracker::carry_over`]); the others start up afresh. The last frame's fits are
    /// mapped too (what the next frame's searches start from).
    ///
    /// Until the twenty-second session every line started up afresh after a rebuild, as the
    /// filters had been estimated through the old camera, and kept unmapped, a filter held the
    /// old geometry for as long as its band stayed unseen: with SET-V's camera pitched 2 deg
    /// up, the rebuild at frame 30 left filters in the five nearest bands of an edge line,
    /// which the corrected view does not see there on the straight (outside the field of
    /// view); stale, they centred those windows 1.75 m out for the next 110 frames, while the
    /// 5 m turn brought the edge line into them 0.9 m out, and the loop stopped the car after
    /// 7 s. Mapped, and without a filter for a band that did not see its line (the paper's
    /// model places it from its seen neighbours), those runs are as with the restart (SET-V,
    /// E-V at +-2 deg: tests/tests/online_calibration.rs). The restart cost CULane's frames
    /// their lines where start-up errs: a rebuild in the stationary scene behind a truck, 6 of
    /// 80 validation lines through a camera turned 20 px in yaw (docs/lane-vision.md).
    fn carry_lines_over(&mut self, old: &Camera, old_view: &BirdsEyeConfig) {
        let near = self.view.config().near_m;
        let min_windows = self.config.windows.min_windows;
        let noise = self.config.windows.measurement_noise_m;
        let on_fit = self.config.windows.consensus.is_some();
        let camera = &self.camera;
        let to_new = |x: f64, y: f64| {
            old.ground_to_pixel(x, y)
                .and_then(|(u, v)| camera.pixel_to_ground(u, v))
        };
        for (k, (slot, tracker)) in self.fits.iter_mut().zip(&mut self.trackers).enumerate() {
            let carried = slot.and_then(|f| {
                tracker.carry_over(&f, &to_new, (old_view, &self.view), on_fit, noise)
            });
            let clear = slot.is_some_and(|f| f.windows_seen >= min_windows);
            *slot = carried;
            if !clear || carried.is_none() {
                tracker.reset();
            }
            // Where the line was last seen, in the new view; none for a line started afresh.
            if let Some(r) = self.recall.get_mut(k) {
                *r = r.and(carried.filter(|_| clear).map(|g| g.x_at(near)));
            }
        }
    }

    /// The last good values, marked lost: the controller holds them while the filters predict.
    fn lost(&self, bands: u32) -> LaneMeasurement {
        LaneMeasurement {
            windows_seen: 0,
            windows_total: bands,
            lost: true,
            confidence: 0.0,
            ..self.last
        }
    }

    /// Neither ego line seen in `min_windows` windows after this frame's tracking and
    /// start-ups (a line's own start-up keeps a candidate's far end in the band its near end
    /// starts in, and start-up from the other line needs that one seen, so a car yawed 3 deg
    /// in its lane lost both): both started up again together, on the pair of parallel
    /// straight lines a lane's width apart that [`LineTracker::find_pair`] finds, heading up to
    /// `max_heading_deg` off the vehicle's. Kept only where both are then seen in
    /// `min_windows` windows; else both are as they were.
    fn start_up_as_pair(&mut self, c: &Consensus) {
        let n = self.fits.len().min(MAX_LINES);
        let starts = start_positions(&self.config.lines);
        let windows = self.config.windows;
        let min_vote = self.config.thresholds.min_vote;
        let missed = |f: Option<LineFit>| f.is_none_or(|f| f.windows_seen < windows.min_windows);
        let max_slope = c.max_heading_deg.to_radians().tan();
        for k in (0..n).filter(|&k| starts[k] < 0.0) {
            // The ego pair: each the other's partner (the inner lines of the two sides).
            let Some(j) = partner_of(&starts[..n], k) else {
                continue;
            };
            if partner_of(&starts[..n], j) != Some(k)
                || !missed(self.fits[k])
                || !missed(self.fits[j])
            {
                continue;
            }
            let Some((left, right)) = self.trackers[k].find_pair(
                (&self.votes, &self.view),
                &windows,
                min_vote,
                (starts[k], starts[j]),
                (max_slope, LANE_SLACK_M),
            ) else {
                continue;
            };
            let before = (self.fits[k], self.fits[j]);
            let noise = windows.measurement_noise_m;
            for (i, line) in [(k, left), (j, right)] {
                let tracker = &mut self.trackers[i];
                tracker.save();
                tracker.start_on(line);
                tracker.track(&self.votes, &self.view, &windows, min_vote);
                self.fits[i] = tracker.consensus_fit(i, self.config.degree, c, noise);
            }
            if missed(self.fits[k]) || missed(self.fits[j]) {
                for i in [k, j] {
                    self.trackers[i].restore();
                }
                (self.fits[k], self.fits[j]) = before;
            }
        }
    }

    /// A line that started up this frame and was seen in fewer windows than the ego line on
    /// the other side of the vehicle starts up again where that line puts it: as far from it as
    /// their start positions lie apart (the lane's width), heading as it heads, rather than
    /// around its own fixed start position, straight ahead. The lane's width is known far
    /// better than where the car drives in its lane (off-centre, angled), so the clearly seen
    /// line is the better prior. Found in too few windows, it is searched for in the second
    /// search's votes, as a first start-up is. Beside a line fitted curved, its candidates
    /// take that line's curve (a [`Guide`] that bends), and a line its own start-up found
    /// where expected but in fewer than `min_windows` windows (a dashed line on a bend) is
    /// tried this way too, keeping whichever saw more windows.
    fn start_up_from_partner(
        &mut self,
        c: &Consensus,
        started: &[Option<usize>; MAX_LINES],
        retried: &[bool; MAX_LINES],
    ) {
        let near = self.view.config().near_m;
        let windows = self.config.windows;
        let min_vote = self.config.thresholds.min_vote;
        let n = self.fits.len().min(MAX_LINES);
        let starts = start_positions(&self.config.lines);
        for k in 0..n {
            let Some(unseen) = started[k] else { continue };
            let sk = starts[k];
            let Some(j) = partner_of(&starts[..n], k) else {
                continue;
            };
            let Some(fj) = self.fits[j] else { continue };
            let seen_k = self.fits[k].map_or(0, |f| f.windows_seen);
            if fj.windows_seen < windows.min_windows || fj.windows_seen <= seen_k {
                continue;
            }
            let expected = fj.x_at(near) + (sk - starts[j]);
            let placed = self.fits[k]
                .is_some_and(|f| (f.x_at(near) - expected).abs() <= 0.5 * windows.width_m);
            // Where its own start-up found it, seen in too few windows (a dashed line on a bend,
            // whose windows lie on start-up's straight line), the other line's shape is tried
            // too and kept if it sees more.
            let far = self.view.config().far_m;
            let mid = 0.5 * (near + far);
            let bent = fj.degree >= 2 && fj.second_at(mid).abs() > 0.0;
            if placed && !(bent && seen_k < windows.min_windows) {
                continue;
            }
            let before = self.fits[k];
            if placed {
                self.trackers[k].save();
            }
            // In the votes its first start-up was judged in (the second search's, for a faint
            // line).
            let votes = if retried[k] {
                &self.retry_votes
            } else {
                &self.votes
            };
            let tracker = &mut self.trackers[k];
            // Parallel to the other line's chord over the view, ending where it ends, shifted;
            // along its curve when it is fitted curved (the windows of a dashed line on a
            // bend then lie on the bend, not on the chord it leaves).
            let slope = (fj.x_at(far) - fj.x_at(near)) / (far - near).max(1e-9);
            let bend = if fj.degree >= 2 {
                0.5 * fj.second_at(mid)
            } else {
                0.0
            };
            let guide = Some(if bend != 0.0 && bend.is_finite() {
                // The parabola through the line's ends and its middle's curvature.
                Guide {
                    slope: slope - bend * (far - near),
                    bend,
                }
            } else {
                Guide { slope, bend: 0.0 }
            });
            tracker.start_up_guided(expected, PARTNER_PRIOR_M, guide, unseen);
            tracker.track(votes, &self.view, &windows, min_vote);
            // As at the first start-up: a line not found there at the ridge contrast is
            // searched for again in the second search's votes (a faint line: dots).
            let seen = tracker.windows().iter().filter(|w| w.seen).count();
            let second = self
                .config
                .thresholds
                .ridge
                .and_then(|r| r.retry_contrast.map(|c| (r, c)))
                .filter(|_| !retried[k] && seen < windows.min_windows);
            if let Some(retry) = second {
                retry_votes_once(
                    &self.eq,
                    &self.view,
                    &self.config.thresholds,
                    self.red_seen.then_some(&self.red),
                    retry,
                    (&mut self.retry_votes, &mut self.retry_votes_made),
                    self.parallel,
                );
                let tracker = &mut self.trackers[k];
                tracker.start_up_guided(expected, PARTNER_PRIOR_M, guide, unseen);
                tracker.track(&self.retry_votes, &self.view, &windows, min_vote);
            }
            let tracker = &mut self.trackers[k];
            let noise = windows.measurement_noise_m;
            self.fits[k] = tracker.consensus_fit(k, self.config.degree, c, noise);
            if placed && self.fits[k].map_or(0, |f| f.windows_seen) <= seen_k {
                self.trackers[k].restore();
                self.fits[k] = before;
            }
        }
    }

    /// Paint is one line's: where the two ego lines' windows of a band (a line and the other
    /// side's inner line, each the other's partner) both saw paint less than
    /// [`SHARED_PAINT_M`] apart, they saw the same paint, and the line seen in fewer windows
    /// gives its window up ([`LineTracker::disown`]; neither on a tie). On a curve the far
    /// end of one line runs where the other line's windows look when that one has left the
    /// view (a 400 m right curve: the left line 60 m ahead lies where the right one would,
    /// straight on), and a straight fit through those windows and the other line's near ones
    /// is a confident wrong line. Returns which lines gave windows up.
    fn one_line_per_paint(&mut self) -> [bool; MAX_LINES] {
        let mut gave = [false; MAX_LINES];
        let n = self.trackers.len().min(MAX_LINES);
        let starts = start_positions(&self.config.lines);
        for k in 0..n {
            // Each ego pair once, from its left line.
            let Some(j) = partner_of(&starts[..n], k)
                .filter(|&j| starts[k] < starts[j] && partner_of(&starts[..n], j) == Some(k))
            else {
                continue;
            };
            let count = |t: &LineTracker| t.windows().iter().filter(|w| w.seen).count();
            let (nk, nj) = (count(&self.trackers[k]), count(&self.trackers[j]));
            let (weaker, stronger) = match nk.cmp(&nj) {
                std::cmp::Ordering::Less => (k, j),
                std::cmp::Ordering::Greater => (j, k),
                std::cmp::Ordering::Equal => continue,
            };
            let bands = self.trackers[weaker].windows().len();
            for band in 0..bands {
                let (a, b) = (
                    self.trackers[weaker].windows()[band],
                    self.trackers[stronger].windows().get(band).copied(),
                );
                if a.seen && b.is_some_and(|b| b.seen && (a.x_m - b.x_m).abs() < SHARED_PAINT_M) {
                    self.trackers[weaker].disown(band);
                    gave[weaker] = true;
                }
            }
        }
        gave
    }

    /// [`InnerLine`]: each solid tracked line moves onto the innermost parallel copy of itself
    /// that is seen about as well, nearer the vehicle, and its windows measure it there this
    /// frame; if they then see it in fewer than `min_windows` windows, or their fit leaves the
    /// copy by more than `inlier_m` where they saw it, the line stays where it was. The copy
    /// stays on the line's side of the vehicle within the lateral range, and a lane's
    /// narrowest width from the other side's ego line, at the view's near edge.
    fn innermost_lines(&mut self, c: &Consensus, inner: &InnerLine, retried: &[bool; MAX_LINES]) {
        // Shifts in steps of half the coverage's reach (0.1 m either side of the line), up to
        // the farthest `InnerLine::check` takes and one step past, from 2 steps outwards.
        const STEP_M: f64 = 0.05;
        const PROFILE_STEPS: usize = (MAX_INSIDE_M / STEP_M) as usize + 4;
        let near = self.view.config().near_m;
        let windows = &self.config.windows;
        let (min_vote, min_windows) = (self.config.thresholds.min_vote, windows.min_windows);
        let noise = windows.measurement_noise_m;
        let sampled = self.votes.height.div_ceil(COVERAGE_ROW_STEP) as f64;
        let n = self.fits.len().min(MAX_LINES);
        let starts = start_positions(&self.config.lines);
        for k in 0..n {
            let Some(f) = self.fits[k].filter(|f| f.windows_seen >= min_windows) else {
                continue;
            };
            // Towards the vehicle: +x for a line on the left; a line starting on the vehicle's
            // axis (a centre line) has no inside.
            if starts[k] == 0.0 {
                continue;
            }
            let inward = -starts[k].signum();
            // The retry's votes for a fresh line seen too little in the frame's (borrowed
            // field by field, beside the tracker below).
            let votes = if retried[k] {
                &self.retry_votes
            } else {
                &self.votes
            };
            // The coverage of the copies `i` steps inwards, from 2 steps outwards (the line's
            // own reach) to one past the farthest (`profile[i + 2]`), each counted once.
            let (first, last) = (
                (inner.inside_m.0 / STEP_M).round() as i32,
                (inner.inside_m.1 / STEP_M).round() as i32,
            );
            let steps = (last + 4) as usize;
            let mut offsets = [0.0f64; PROFILE_STEPS];
            for (k, o) in offsets[..steps].iter_mut().enumerate() {
                *o = inward * (f64::from(k as i32 - 2) * STEP_M);
            }
            let mut profile = [0usize; PROFILE_STEPS];
            let count = |from: usize, to: usize, out: &mut [usize]| {
                let x_at = |y: f64| f.x_at(y);
                coverage_shifted(votes, &self.view, min_vote, x_at, &offsets[from..to], out);
            };
            count(0, 5, &mut profile[..5]);
            let own = profile[..5].iter().copied().max().unwrap_or(0) as f64;
            if own < inner.solid * sampled {
                continue;
            }
            count(5, steps, &mut profile[5..steps]);
            let at = |i: i32| profile[(i + 2) as usize];
            let partner = partner_of(&starts[..n], k).and_then(|j| self.fits[j]);
            let plausible = |d: f64| {
                let x = f.x_at(near) + inward * d;
                let on_side = x * starts[k].signum() >= c.lateral_m.0;
                let lane_ok = match (c.lane_width_m, partner) {
                    (Some((narrowest, _)), Some(g)) => (g.x_at(near) - x).abs() >= narrowest,
                    _ => true,
                };
                on_side && lane_ok
            };
            // The innermost copy seen well enough and best among its neighbours, and the run of
            // copies seen well enough from it outwards: a line of its own only where the run
            // ends before the tracked line (the other line of a double line, a few decimetres
            // away, runs on into it); the line's place is the run's middle.
            let well = |i: i32| at(i) as f64 >= inner.share * own;
            let Some(i) = (first..=last)
                .rev()
                .find(|&i| well(i) && at(i) >= at(i - 1) && at(i) >= at(i + 1))
            else {
                continue;
            };
            let mut j = i;
            while j > 0 && well(j - 1) {
                j -= 1;
            }
            // Within the tracked line's own reach (0.1 m): no gap.
            let d = 0.5 * f64::from(i + j) * STEP_M;
            if j <= 2 || d < inner.inside_m.0 || !plausible(d) {
                continue;
            }
            let tracker = &mut self.trackers[k];
            tracker.save();
            tracker.reseed(&|y| f.x_at(y) + inward * d, noise);
            tracker.track(votes, &self.view, windows, min_vote);
            let moved = tracker.consensus_refit(k, self.config.degree, c, noise);
            // Found there: seen clearly, and along the copy (within a window's inlier
            // distance of it wherever it was seen), not across to something else (the other
            // line of a double line, some windows on each).
            let along = |g: &LineFit| {
                tracker
                    .windows()
                    .iter()
                    .filter(|w| w.seen)
                    .all(|w| (g.x_at(w.y_m) - f.x_at(w.y_m) - inward * d).abs() <= c.inlier_m)
            };
            match moved.filter(|g| g.windows_seen >= min_windows && along(g)) {
                Some(g) => self.fits[k] = Some(g),
                None => tracker.restore(),
            }
        }
    }

    /// The two ego lines are parallel: a line fitted straight (too few windows for a curve)
    /// beside a curved ego line seen in more windows takes that line's shape, shifted onto its
    /// own windows, when the two run parallel where it is seen (their slopes within
    /// [`PARTNER_PARALLEL`] there) and all its windows lie within `inlier_m` of the shape. A
    /// faint line on a bend (a few windows of dots) is then drawn along the bend, not along its
    /// tangent.
    fn share_shape(&mut self, c: &Consensus) {
        let near = self.view.config().near_m;
        let n = self.fits.len();
        let side = |x: f64| x.partial_cmp(&0.0).map_or(0, |o| o as i32);
        // The inner fitted line of each side.
        let inner = |s: i32| {
            (0..n)
                .filter(|&k| side(self.config.lines[k].start_x_m) == s)
                .filter(|&k| self.fits[k].is_some())
                .min_by(|&a, &b| {
                    let x = |k: usize| self.fits[k].map_or(f64::INFINITY, |f| f.x_at(near).abs());
                    x(a).total_cmp(&x(b))
                })
        };
        let (Some(l), Some(r)) = (inner(-1), inner(1)) else {
            return;
        };
        let (Some(fl), Some(fr)) = (self.fits[l], self.fits[r]) else {
            return;
        };
        let (weak, fs) = if fl.windows_seen < fr.windows_seen {
            (l, fr)
        } else if fr.windows_seen < fl.windows_seen {
            (r, fl)
        } else {
            return;
        };
        let fw = self.fits[weak].unwrap_or(fs);
        if fs.degree < 2 || fw.degree >= fs.degree || fs.second_at(near).abs() < 1e-12 {
            return;
        }
        let ws = self.trackers[weak].windows();
        let (mut sw, mut sd) = (0.0, 0.0);
        for w in ws.iter().filter(|w| w.seen) {
            sw += w.pixels as f64;
            sd += w.pixels as f64 * (w.x_m - fs.x_at(w.y_m));
        }
        if sw <= 0.0 {
            return;
        }
        let offset = sd / sw;
        // Parallel in this view where the weak line is seen: through a homography that makes
        // the ego lines converge (CULane's shipped one, by about 0.03), the other line's
        // curvature carried 30 m to the near edge from windows seen only far ahead bent the
        // weak line 120 px off its paint there (frame 00270, the tuning part).
        let seen_at = ws
            .iter()
            .filter(|w| w.seen)
            .map(|w| w.pixels as f64 * w.y_m)
            .sum::<f64>()
            / sw;
        if (fs.slope_at(seen_at) - fw.slope_at(seen_at)).abs() > PARTNER_PARALLEL {
            return;
        }
        let fits_all = ws
            .iter()
            .filter(|w| w.seen)
            .all(|w| (w.x_m - fs.x_at(w.y_m) - offset).abs() <= c.inlier_m);
        if !fits_all {
            return;
        }
        let mut coefficients = fs.coefficients;
        coefficients[0] += offset;
        let shaped = LineFit {
            line: weak,
            coefficients,
            windows_seen: fw.windows_seen,
            seen_far_m: fw.seen_far_m,
            ..fs
        };
        let ss: f64 = ws
            .iter()
            .filter(|w| w.seen)
            .map(|w| w.pixels as f64 * (w.x_m - shaped.x_at(w.y_m)).powi(2))
            .sum();
        self.fits[weak] = Some(LineFit {
            residual_m: (ss / sw).sqrt(),
            ..shaped
        });
    }

    /// The ego lines of [`Consensus`]: each line's fit must lie on its start position's side of
    /// the vehicle within the lateral range at the view's near edge and head within the angle
    /// limit, or it is dropped (`lost`) and its line searched for afresh. A line that crossed
    /// under the vehicle into the other side's range (a lane change) becomes that side's inner
    /// line, unless that one already has a nearer plausible fit; the line it was looks for the
    /// next one a lane's width (its start positions' spacing) beyond it. With a lane width
    /// range, of two ego lines too close or too far apart the one seen in fewer windows is
    /// dropped.
    fn choose_lines(&mut self, c: &Consensus) {
        let near = self.view.config().near_m;
        let (lo, hi) = c.lateral_m;
        let side = |x: f64| {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        };
        let n = self.fits.len().min(MAX_LINES);
        let starts = start_positions(&self.config.lines);
        // Per line: Ok(()) plausible, Err(Some(x)) crossed to the other side at x, Err(None) not
        // plausible.
        let mut verdicts = [Ok(()); MAX_LINES];
        for (k, verdict) in verdicts.iter_mut().enumerate().take(n) {
            let Some(f) = self.fits[k] else { continue };
            let s = side(self.config.lines[k].start_x_m);
            let x = f.x_at(near);
            let heading_deg = f.slope_at(near).atan().to_degrees().abs();
            *verdict = if !x.is_finite() || heading_deg > c.max_heading_deg {
                Err(None)
            } else if s == 0.0 {
                if x.abs() <= hi {
                    Ok(())
                } else {
                    Err(None)
                }
            } else if (lo..=hi).contains(&(s * x)) {
                Ok(())
            } else if (lo..=hi).contains(&(-s * x)) {
                Err(Some(x))
            } else {
                Err(None)
            };
        }
        if let Some((narrowest, widest)) = c.lane_width_m {
            // The inner line of each side, among those plausible.
            let inner = |s: f64| {
                (0..n)
                    .filter(|&k| side(self.config.lines[k].start_x_m) == s)
                    .filter(|&k| verdicts[k].is_ok() && self.fits[k].is_some())
                    .min_by(|&a, &b| {
                        let x =
                            |k: usize| self.fits[k].map_or(f64::INFINITY, |f| f.x_at(near).abs());
                        x(a).total_cmp(&x(b))
                    })
            };
            if let (Some(l), Some(r)) = (inner(-1.0), inner(1.0)) {
                if let (Some(fl), Some(fr)) = (self.fits[l], self.fits[r]) {
                    let width = fr.x_at(near) - fl.x_at(near);
                    if !(narrowest..=widest).contains(&width) {
                        let weaker = if fl.windows_seen < fr.windows_seen {
                            l
                        } else {
                            r
                        };
                        verdicts[weaker] = Err(None);
                    }
                }
            }
        }
        for k in 0..n {
            let Err(crossed) = verdicts[k] else { continue };
            let f = self.fits[k].take();
            self.trackers[k].reset();
            // Not where it was: a line dropped as implausible starts up afresh.
            self.recall[k] = None;
            let (Some(f), Some(x)) = (f, crossed) else {
                continue;
            };
            // The inner line of the other side takes it over (the side `x` is on: a crossed
            // line's `x` is never 0, as the lateral range starts at 0 or beyond).
            let Some(j) = partner_of(&starts[..n], k) else {
                continue;
            };
            // A crossing line seen in fewer than `min_windows` windows (a restart on a
            // truck's edge) does not displace a plausible fit there either.
            let min_windows = self.config.windows.min_windows;
            let keeps_own = verdicts[j].is_ok()
                && self.fits[j]
                    .is_some_and(|g| g.x_at(near).abs() <= x.abs() || f.windows_seen < min_windows);
            if keeps_own {
                continue;
            }
            let noise = self.config.windows.measurement_noise_m;
            self.trackers[j].reseed(&|y| f.x_at(y), noise);
            self.fits[j] = Some(LineFit { line: j, ..f });
            verdicts[j] = Ok(());
            // The line that handed over looks next frame where its next line should be: as far
            // beyond the one it handed over as the two lines' start positions lie apart (the
            // lane's width).
            let apart = starts[k] - starts[j];
            self.trackers[k].reseed(&|y| f.x_at(y) + apart, noise);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CULane camera and its shipped pipeline, on a frame of its two ego lines drawn.
    fn culane_on_its_lines() -> (LanePipeline, Rgb) {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/cameras/");
        let read = |f: &str| std::fs::read_to_string(format!("{dir}{f}")).expect("shipped file");
        let cam = Camera::from_ron(&read("culane.ron"), "culane.ron").expect("camera");
        let cfg = PipelineConfig::from_ron(&read("culane-pipeline.ron"), "culane-pipeline.ron")
            .expect("settings");
        let img = crate::synthetic::draw_lines(&cam, &|_| vec![-1.875, 1.875]);
        (LanePipeline::new(cam, cfg).expect("pipeline"), img)
    }

    /// A correction the online calibration gave at a frame's end is applied when the next
    /// frame comes: the lines seen are carried into its view (through the same camera, where
    /// they were, and no tracker starts afresh), unless `reset` forgot them in between, and
    /// `set_isa` reaches the pending view.
    #[test]
    fn a_pending_correction_carries_the_lines_unless_they_were_forgotten() {
        for forget in [false, true] {
            let (mut p, img) = culane_on_its_lines();
            for _ in 0..3 {
                p.process(&img).expect("frame");
            }
            let before: Vec<f64> = p.fits().iter().flatten().map(|f| f.x_at(20.0)).collect();
            assert_eq!(before.len(), 2, "both lines found");
            let cam = p.camera().clone();
            let view = BirdsEye::new(&cam, *p.view().config()).expect("view");
            p.correction = Some((cam, view));
            p.set_isa(Isa::BASELINE);
            assert_eq!(p.next_view().isa(), Isa::BASELINE);
            if forget {
                p.reset();
            }
            p.apply_correction();
            assert_eq!(p.view().isa(), Isa::BASELINE);
            let fresh: Vec<bool> = p.trackers().iter().map(LineTracker::is_fresh).collect();
            assert_eq!(fresh, vec![forget; 2], "forgotten: {forget}");
            if !forget {
                let after: Vec<f64> = p.fits().iter().flatten().map(|f| f.x_at(20.0)).collect();
                for (a, b) in after.iter().zip(&before) {
                    assert!((a - b).abs() < 1e-6, "{after:?} against {before:?}");
                }
            }
        }
    }

    const STRETCH: Exposure = Exposure {
        low_percentile: 0.01,
        high_percentile: 0.99,
        min_range: 90.0,
        max_gain: 4.0,
        min_contrast: 0.0,
        neutral_clipped: false,
    };

    /// A view of `n` grey pixels from `from` in steps of `step`, all valid.
    fn ramp(n: usize, from: u8, step: u8) -> (Rgb, Gray) {
        let mut bird = Rgb::new(n, 1);
        for (k, px) in bird.data.chunks_exact_mut(3).enumerate() {
            px.fill(from + step * k as u8);
        }
        let mut valid = Gray::new(n, 1);
        valid.data.fill(VALID);
        (bird, valid)
    }

    #[test]
    fn a_narrow_view_is_stretched_to_the_range_and_a_wide_one_left_alone() {
        // 31 levels 10..=40: a range of 30 -> gain 3.
        let (mut bird, valid) = ramp(31, 10, 1);
        let stats = STRETCH.measure(&bird, &valid);
        assert_eq!((stats.low, stats.high), (10, 40));
        assert!((stats.gain - 3.0).abs() < 1e-12, "{stats:?}");
        Exposure::apply(&stats, &mut bird);
        let (lo, hi) = (bird.data[0], bird.data[bird.data.len() - 1]);
        assert_eq!((lo, hi), (10, 100));
        // A range of 100 levels: untouched.
        let (mut wide, valid) = ramp(101, 50, 1);
        let before = wide.data.clone();
        let stats = STRETCH.measure(&wide, &valid);
        assert_eq!(stats.gain, 1.0);
        Exposure::apply(&stats, &mut wide);
        assert_eq!(wide.data, before);
    }

    #[test]
    fn the_gain_is_bounded_and_invalid_pixels_do_not_count() {
        // A flat view: range 0 -> the most gain, not infinity.
        let (bird, mut valid) = ramp(10, 20, 0);
        assert_eq!(STRETCH.measure(&bird, &valid).gain, 4.0);
        // No valid pixel: no stretch.
        valid.data.fill(0);
        assert_eq!(STRETCH.measure(&bird, &valid).gain, 1.0);
        // A bright view (230..=240) stretched 4 times is moved down to end at 255, not past it.
        let (mut bird, valid) = ramp(11, 230, 1);
        let stats = STRETCH.measure(&bird, &valid);
        Exposure::apply(&stats, &mut bird);
        assert_eq!((bird.data[0], bird.data[bird.data.len() - 1]), (215, 255));
    }

    #[test]
    fn a_flat_view_is_left_alone_and_a_dim_one_with_paint_stretched() {
        let guarded = Exposure {
            min_contrast: 0.2,
            ..STRETCH
        };
        // Asphalt alone, 90..=96: contrast 6 / 96 = 0.06, under 0.2 -> no stretch (the
        // guard off: the most gain).
        let (mut flat, valid) = ramp(7, 90, 1);
        let before = flat.data.clone();
        let stats = guarded.measure(&flat, &valid);
        assert_eq!((stats.low, stats.high, stats.gain), (90, 96, 1.0));
        Exposure::apply(&stats, &mut flat);
        assert_eq!(flat.data, before);
        assert_eq!(STRETCH.measure(&flat, &valid).gain, 4.0);
        // A dim view, 10..=40 (paint four times the asphalt): contrast 0.75 -> stretched.
        let (dim, valid) = ramp(31, 10, 1);
        assert!((guarded.measure(&dim, &valid).gain - 3.0).abs() < 1e-12);
        // Just above and below the bound: 80..=100 has 0.2, stretched; 81..=100, 0.19, not.
        let (edge, valid) = ramp(21, 80, 1);
        assert!(guarded.measure(&edge, &valid).gain > 1.0);
        let (under, valid) = ramp(20, 81, 1);
        assert_eq!(guarded.measure(&under, &valid).gain, 1.0);
    }

    #[test]
    fn clipped_pixels_are_marked() {
        let mut bird = Rgb::new(4, 1);
        bird.data
            .copy_from_slice(&[255, 255, 200, 254, 254, 254, 0, 0, 255, 255, 255, 255]);
        let mut valid = Gray::new(4, 1);
        valid.data.copy_from_slice(&[VALID, VALID, VALID, 0]);
        let mut clipped = Gray::default();
        let marked = STRETCH.measure_and_mark_clipped(&bird, &valid, &mut clipped);
        assert_eq!(clipped.data, [1, 0, 1, 1]);
        // The same statistics as without the marks (the invalid pixel not counted).
        assert_eq!(marked, STRETCH.measure(&bird, &valid));
        assert_eq!((marked.low, marked.high), (254, 255));
    }

    /// The value histogram and the clipped marks, on every instruction set this CPU runs,
    /// against the straightforward count: noise of odd and even sizes (one pixel, none), with
    /// valid, invalid and masked pixels, some with a channel at 255.
    #[test]
    fn the_value_histogram_is_the_straightforward_count() {
        let mut state = 0x2545_f491_u32;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        for (w, h) in [(1, 1), (0, 0), (3, 1), (80, 49), (97, 61)] {
            let mut bird = Rgb::new(w, h);
            for v in &mut bird.data {
                let r = next();
                *v = if r % 17 == 0 { 255 } else { (r >> 24) as u8 };
            }
            let mut valid = Gray::new(w, h);
            for v in &mut valid.data {
                *v = [VALID, VALID, 0, crate::ipm::MASKED][(next() % 4) as usize];
            }
            let mut want = [0u32; 256];
            let mut want_marks = Vec::new();
            for (px, &ok) in bird.data.chunks_exact(3).zip(&valid.data) {
                let v = px[0].max(px[1]).max(px[2]);
                want[usize::from(v)] += u32::from(ok == VALID);
                want_marks.push(u8::from(v == 255));
            }
            for isa in Isa::all() {
                let mut clipped = Gray::new(w, h);
                let marked = value_histogram(isa, &bird, &valid, Some(&mut clipped));
                assert_eq!(marked, want, "{w}x{h}, {isa:?}");
                assert_eq!(clipped.data, want_marks, "{w}x{h}, {isa:?}");
                assert_eq!(value_histogram(isa, &bird, &valid, None), want);
            }
        }
    }

    #[test]
    fn exposure_settings_out_of_range_are_refused() {
        for bad in [
            Exposure {
                high_percentile: 0.01,
                ..STRETCH
            },
            Exposure {
                min_range: 0.0,
                ..STRETCH
            },
            Exposure {
                max_gain: f64::NAN,
                ..STRETCH
            },
            Exposure {
                low_percentile: -0.1,
                ..STRETCH
            },
            Exposure {
                min_contrast: 1.5,
                ..STRETCH
            },
            Exposure {
                min_contrast: f64::NAN,
                ..STRETCH
            },
        ] {
            assert!(bad.check().is_err(), "{bad:?}");
        }
        assert!(STRETCH.check().is_ok());
    }

    const RED: RedLight = RedLight {
        min_excess: 30,
        max_ratio: 0.6,
        margin_m: 0.2,
    };

    /// A one-row view of these colours, all valid.
    fn row(colours: &[[u8; 3]]) -> (Rgb, Gray) {
        let mut view = Rgb::new(colours.len(), 1);
        for (px, c) in view.data.chunks_exact_mut(3).zip(colours) {
            px.copy_from_slice(c);
        }
        let mut valid = Gray::new(colours.len(), 1);
        valid.data.fill(VALID);
        (view, valid)
    }

    #[test]
    fn a_tail_light_is_red_and_paint_or_a_warm_cast_is_not() {
        let colours = [
            [255, 45, 30],   // a tail light
            [62, 32, 30],    // its streak's dim end on night asphalt (25 + a red of 37)
            [150, 30, 30],   // a red car
            [200, 170, 60],  // yellow paint by day
            [210, 210, 205], // white paint
            [255, 170, 90],  // white paint under sodium light
            [115, 100, 70],  // grey asphalt under a warm cast (1.15, 1, 0.7)
            [150, 110, 100], // brown dirt: red, but green and blue near it (0.73)
            [40, 15, 14],    // dark noise: an excess under 30 levels
        ];
        let (view, valid) = row(&colours);
        let mut red = Gray::default();
        let none = RedLight {
            margin_m: 0.0,
            ..RED
        };
        assert!(none.mark(&view, &valid, 0.1, &mut red));
        assert_eq!(red.data, [1, 1, 1, 0, 0, 0, 0, 0, 0]);
        let (grey, valid) = row(&[[80, 80, 82]; 4]);
        assert!(!none.mark(&grey, &valid, 0.1, &mut red), "{:?}", red.data);
        assert_eq!(red.data, [0; 4]);
    }

    #[test]
    fn the_margin_reaches_across_the_row_and_not_into_invalid_pixels() {
        let grey = [80, 80, 82];
        let mut colours = [grey; 9];
        colours[4] = [255, 45, 30];
        let (view, mut valid) = row(&colours);
        let mut red = Gray::default();
        // 0.2 m at 0.1 m a pixel: two pixels either side.
        assert!(RED.mark(&view, &valid, 0.1, &mut red));
        assert_eq!(red.data, [0, 0, 2, 2, 1, 2, 2, 0, 0]);
        valid.data[5] = 0;
        valid.data[4] = 0;
        assert!(
            !RED.mark(&view, &valid, 0.1, &mut red),
            "no red pixel is valid"
        );
        valid.data[4] = VALID;
        assert!(RED.mark(&view, &valid, 0.1, &mut red));
        assert_eq!(red.data, [0, 0, 2, 2, 1, 0, 2, 0, 0]);
        // A mask of another view's size: nothing is known to be red, and nothing is painted.
        let other = Gray::new(3, 3);
        assert!(!RED.mark(&view, &other, 0.1, &mut red));
        assert_eq!(red.data, [0; 9]);
        let mut painted = view.clone();
        red.data[4] = 1;
        RedLight::fill(&mut painted, &other, &red);
        assert_eq!(painted.data, view.data);
    }

    #[test]
    fn red_runs_are_painted_with_the_road_beside_them() {
        let (a, b) = ([40, 40, 40], [80, 80, 80]);
        let light = [255, 45, 30];
        let (mut view, valid) = row(&[a, light, light, light, b, light, light]);
        let red = Gray {
            width: 7,
            height: 1,
            data: vec![0, 1, 1, 1, 0, 1, 2],
        };
        RedLight::fill(&mut view, &valid, &red);
        // 40 to 80 over the run of three: 50, 60, 70; the run at the row's end takes 80.
        let greys: Vec<u8> = view.data.chunks_exact(3).map(|p| p[0]).collect();
        assert_eq!(greys, [40, 50, 60, 70, 80, 80, 80]);
        assert!(view
            .data
            .chunks_exact(3)
            .all(|p| p[0] == p[1] && p[1] == p[2]));
        // A neighbour outside the view's valid pixels is not road: the other one alone.
        let (mut view, mut valid) = row(&[a, light, b]);
        valid.data[0] = 0;
        let red = Gray {
            width: 3,
            height: 1,
            data: vec![0, 1, 0],
        };
        RedLight::fill(&mut view, &valid, &red);
        assert_eq!(&view.data[3..6], &b);
        // A row red from end to end is left.
        let (mut view, valid) = row(&[light, light]);
        let red = Gray {
            width: 2,
            height: 1,
            data: vec![1, 1],
        };
        RedLight::fill(&mut view, &valid, &red);
        assert_eq!(&view.data[..3], &light);
    }

    #[test]
    fn red_light_settings_out_of_range_are_refused() {
        for bad in [
            RedLight {
                min_excess: 0,
                ..RED
            },
            RedLight {
                max_ratio: 1.5,
                ..RED
            },
            RedLight {
                max_ratio: f64::NAN,
                ..RED
            },
            RedLight {
                margin_m: -0.1,
                ..RED
            },
            RedLight {
                margin_m: f64::INFINITY,
                ..RED
            },
        ] {
            assert!(bad.check().is_err(), "{bad:?}");
        }
        assert!(RED.check().is_ok());
    }
}
