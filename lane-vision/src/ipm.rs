//! The bird's-eye view by reverse mapping (eqs 3-3/3-4): each pixel of the view looks up where
//! its ground point appears in the camera image, once per camera in a remap table, then every
//! frame samples the image bilinearly through the table. View pixels outside the image or above
//! the horizon are marked invalid, not painted black.

use serde::{Deserialize, Serialize};

use rayon::prelude::*;

use crate::camera::{finite, within, Camera, CameraError};
use crate::image::{Gray, Rgb};
use crate::isa::{multiversion, Isa};
use crate::span::{Problem, Seg};

/// The ground area the bird's-eye view shows, metres in the W frame, and its resolution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BirdsEyeConfig {
    /// Left edge (x < 0 is left), metres.
    pub left_m: f64,
    /// Right edge, metres.
    pub right_m: f64,
    /// Nearest distance ahead, metres.
    pub near_m: f64,
    /// Farthest distance ahead, metres.
    pub far_m: f64,
    /// Ground size of one view pixel, metres.
    pub m_per_px: f64,
    /// Samples per view pixel side (1..=8): each view pixel averages `samples x samples`
    /// bilinear samples spread over its ground square. A camera whose image is much finer than
    /// the view on the near ground (a 1640-pixel dashcam seen at 10 cm) aliases paint and guard
    /// rails into stripes with one sample; the average is the pixel's area. Default 1.
    #[serde(default = "one")]
    pub samples: u32,
}

fn one() -> u32 {
    1
}

impl Default for BirdsEyeConfig {
    /// The park camera's view: 2.5 m either side, 2 m to 12 m ahead, 5 cm pixels (100 x 200).
    fn default() -> Self {
        Self {
            left_m: -2.5,
            right_m: 2.5,
            near_m: 2.0,
            far_m: 12.0,
            m_per_px: 0.05,
            samples: 1,
        }
    }
}

/// Most pixels a bird's-eye view may have.
pub const MAX_VIEW_PIXELS: f64 = 4_000_000.0;
/// Most bilinear samples (pixels x `samples^2`) a view's remap table may hold: 4096 x 4096,
/// 128 MiB of sample table (a merged table holds at most twice that).
pub const MAX_VIEW_SAMPLES: f64 = 16_777_216.0;
/// Farthest a view's edge may lie from the camera, metres.
pub const MAX_VIEW_EXTENT_M: f64 = 2000.0;

impl BirdsEyeConfig {
    /// The view's size in pixels, as floats: a mistyped `m_per_px` makes sizes no integer
    /// holds.
    fn pixels(&self) -> (f64, f64) {
        (
            ((self.right_m - self.left_m) / self.m_per_px).round(),
            ((self.far_m - self.near_m) / self.m_per_px).round(),
        )
    }

    /// Checks the numbers: finite, left < right, 0 < near < far, every edge within
    /// [`MAX_VIEW_EXTENT_M`], samples 1..=8, and a view of at least one and at most
    /// [`MAX_VIEW_PIXELS`] pixels and [`MAX_VIEW_SAMPLES`] samples. Paths are relative to the
    /// view (`m_per_px`).
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        let c = self;
        let at = |name| vec![Seg::Field(name)];
        for (name, v) in [
            ("left_m", c.left_m),
            ("right_m", c.right_m),
            ("near_m", c.near_m),
            ("far_m", c.far_m),
            ("m_per_px", c.m_per_px),
        ] {
            finite(name, v)?;
            if name != "m_per_px" {
                within(name, v, -MAX_VIEW_EXTENT_M, MAX_VIEW_EXTENT_M)?;
            }
        }
        let order = |name| {
            Problem::new(
                at(name),
                format!(
                    "bird's-eye view needs left < right, 0 < near < far and m_per_px > 0, got \
                     left_m {}, right_m {}, near_m {}, far_m {}, m_per_px {}",
                    c.left_m, c.right_m, c.near_m, c.far_m, c.m_per_px
                ),
            )
        };
        if c.m_per_px <= 0.0 {
            return Err(order("m_per_px"));
        }
        if c.right_m <= c.left_m {
            return Err(order("right_m"));
        }
        if c.near_m <= 0.0 {
            return Err(order("near_m"));
        }
        if c.far_m <= c.near_m {
            return Err(order("far_m"));
        }
        let (w, h) = c.pixels();
        if w < 1.0 || h < 1.0 || w * h > MAX_VIEW_PIXELS {
            return Err(Problem::new(
                at("m_per_px"),
                format!("bird's-eye view of {w}x{h} pixels (1 to {MAX_VIEW_PIXELS} pixels)"),
            ));
        }
        if !(1..=8).contains(&c.samples) {
            return Err(Problem::new(
                at("samples"),
                format!(
                    "bird's-eye samples per pixel side must be 1..=8, got {}",
                    c.samples
                ),
            ));
        }
        let samples = w * h * f64::from(c.samples * c.samples);
        if samples > MAX_VIEW_SAMPLES {
            return Err(Problem::new(
                at("samples"),
                format!(
                    "bird's-eye view of {w}x{h} pixels with {0}x{0} samples each: {samples} samples, more than {MAX_VIEW_SAMPLES}",
                    c.samples
                ),
            ));
        }
        Ok(())
    }
}

/// Marks a view pixel that sees nothing of the image.
const INVALID: u32 = u32::MAX;

/// [`BirdsEye::valid`] of a pixel that sees the road.
pub const VALID: u8 = 255;

/// [`BirdsEye::valid`] of a pixel that sees the camera's mask (its hood): in the image, but no
/// evidence of a line, and no edge of the view either (the votes' ridge test does not take it
/// as background, nor the view's edge beside it).
pub const MASKED: u8 = 1;

/// The remap table of one camera and view.
#[derive(Debug, Clone, PartialEq)]
pub struct BirdsEye {
    config: BirdsEyeConfig,
    width: usize,
    height: usize,
    source_width: usize,
    source_height: usize,
    /// Samples per view pixel (`samples^2`).
    taps: usize,
    table: Table,
    valid: Gray,
    /// The instruction set the warp runs with.
    isa: Isa,
}

/// How a frame is sampled into the view.
#[derive(Debug, Clone, PartialEq)]
enum Table {
    /// The bilinear samples one by one (one sample a pixel: four source pixels each, nothing
    /// to merge).
    Taps {
        /// Per sample (`taps` per view pixel): index of the top-left source pixel, or
        /// [`INVALID`].
        index: Vec<u32>,
        /// Per sample: bilinear weights (x, y) in 1/256.
        weight: Vec<(u16, u16)>,
    },
    /// Per view pixel, every source pixel its samples read, with the sum of their bilinear
    /// weights (in 1/65536): the same integer sums as [`Table::Taps`], as the blend is linear,
    /// with a source pixel read once however many samples share it: a far CULane view pixel
    /// is a fraction of a source row high, so its 16 samples (64 products) fall on a few
    /// source pixels.
    Merged {
        /// Per view pixel, the end of its entries (the start is the previous pixel's end); an
        /// invalid pixel has none.
        ends: Vec<u32>,
        /// Source pixel's first byte (3 x its index: one product an entry fewer in the warp)
        /// and summed weight.
        entries: Vec<(u32, u32)>,
    },
}

/// Entries a merged table may always hold (32 MiB), however few samples it merges.
const MERGED_ENTRIES_ALWAYS: usize = 1 << 22;

/// The [`Table::Merged`] form of a sample table, or `None` where it would hold more than
/// [`MERGED_ENTRIES_ALWAYS`] entries and more than twice as many entries as samples (samples
/// that share few source pixels).
fn merge(index: &[u32], weight: &[(u16, u16)], taps: usize, source_width: usize) -> Option<Table> {
    // An entry is 3 products and a sample 12, so a merged table (at most four entries a
    // sample) is never slower; its size is what is bounded: at most twice the samples' memory
    // (16 bytes a sample), or 32 MiB. `udacity.ron`'s view through TuSimple's settings merges
    // 435 200 samples into 910 115 entries, as its near pixels' samples share few pixels.
    let (pixels, limit) = (
        index.len() / taps,
        (2 * index.len()).max(MERGED_ENTRIES_ALWAYS),
    );
    let mut ends = Vec::with_capacity(pixels);
    let mut entries: Vec<(u32, u32)> = Vec::new();
    let mut pixel: Vec<(u32, u32)> = Vec::with_capacity(4 * taps);
    // Checked in `BirdsEye::new`: an image side is at most 4096 pixels.
    let sw = source_width as u32;
    for (index, weight) in index.chunks_exact(taps).zip(weight.chunks_exact(taps)) {
        if index[0] != INVALID {
            pixel.clear();
            for (&i, &(wx, wy)) in index.iter().zip(weight) {
                let (wx, wy) = (u32::from(wx), u32::from(wy));
                let corners = [
                    (i, (256 - wx) * (256 - wy)),
                    (i + 1, wx * (256 - wy)),
                    (i + sw, (256 - wx) * wy),
                    (i + sw + 1, wx * wy),
                ];
                pixel.extend(corners.into_iter().filter(|&(_, w)| w > 0));
            }
            pixel.sort_unstable_by_key(|&(i, _)| i);
            let start = entries.len();
            for &(i, w) in &pixel {
                let len = entries.len();
                match entries.last_mut() {
                    Some(last) if len > start && last.0 == i => last.1 += w,
                    _ => entries.push((i, w)),
                }
            }
            if entries.len() > limit {
                return None;
            }
        }
        ends.push(entries.len() as u32);
    }
    // Byte offsets: at most 3 x 4096 x 4096 < 2^32.
    for e in &mut entries {
        e.0 *= 3;
    }
    Some(Table::Merged { ends, entries })
}

impl BirdsEye {
    /// Builds the table for `camera` and `config`.
    ///
    /// # Errors
    /// A view with no pixels, or one whose far edge lies at or beyond the camera's horizon (the
    /// view would then stretch the sky over the road).
    pub fn new(camera: &Camera, config: BirdsEyeConfig) -> Result<Self, CameraError> {
        Self::build(camera, config, true)
    }

    /// [`BirdsEye::new`], with the samples merged per source pixel where that is smaller
    /// (`merge`), or kept one by one (the reference the merged table is tested against).
    fn build(
        camera: &Camera,
        config: BirdsEyeConfig,
        merge_samples: bool,
    ) -> Result<Self, CameraError> {
        let bad = |m: String| CameraError::Invalid(m);
        let c = config;
        c.check().map_err(|p| bad(p.to_string()))?;
        // Whole numbers within the checked bounds.
        let (width, height) = c.pixels();
        let (width, height) = (width as usize, height as usize);
        let s = c.samples as usize;
        let taps = s * s;
        if let (Some(h), Some((_, v))) =
            (camera.horizon_row(), camera.ground_to_pixel(0.0, c.far_m))
        {
            if v <= h + 0.5 {
                return Err(bad(format!(
                    "the far edge of the bird's-eye view ({} m) reaches the horizon",
                    c.far_m
                )));
            }
        }
        let (sw, sh) = camera.size();
        let (sw, sh) = (sw as usize, sh as usize);
        let mut index = vec![INVALID; width * height * taps];
        let mut weight = vec![(0u16, 0u16); width * height * taps];
        let mut valid = Gray::new(width, height);
        let horizon = camera.horizon_row();
        // The source pixel, its weights and whether the camera's mask covers it.
        let tap = |x: f64, y: f64| -> Option<(u32, (u16, u16), bool)> {
            let (u, v) = camera.ground_to_pixel(x, y)?;
            if !(u >= 0.0 && v >= 0.0 && u <= (sw - 1) as f64 && v <= (sh - 1) as f64) {
                return None;
            }
            if horizon.is_some_and(|h| v <= h) {
                return None;
            }
            let (u0, v0) = (
                (u.floor() as usize).min(sw - 2),
                (v.floor() as usize).min(sh - 2),
            );
            Some((
                (v0 * sw + u0) as u32,
                (
                    ((u - u0 as f64) * 256.0).round() as u16,
                    ((v - v0 as f64) * 256.0).round() as u16,
                ),
                camera.masked(u, v),
            ))
        };
        for row in 0..height {
            for col in 0..width {
                let k = row * width + col;
                // Sample (i, j) at the centre of its sub-square; one sample is the pixel centre.
                // Row 0 is the far edge: forward is up in the view.
                let mut masked = false;
                let all = (0..taps).all(|t| {
                    let (i, j) = ((t % s) as f64, (t / s) as f64);
                    let x = c.left_m + (col as f64 + (i + 0.5) / s as f64) * c.m_per_px;
                    let y = c.far_m - (row as f64 + (j + 0.5) / s as f64) * c.m_per_px;
                    tap(x, y).is_some_and(|(i, w, m)| {
                        index[k * taps + t] = i;
                        weight[k * taps + t] = w;
                        masked |= m;
                        true
                    })
                });
                if all {
                    valid.data[k] = if masked { MASKED } else { VALID };
                } else {
                    index[k * taps..(k + 1) * taps].fill(INVALID);
                }
            }
        }
        // A view of which the camera shows nothing would only ever be lost, frame after frame,
        // without a word: settings made for another camera (the CULane pipeline's 11-60 m
        // through the shuttle's camera, which sees 6 m ahead at most).
        if !valid.data.contains(&VALID) {
            return Err(bad(format!(
                "the bird's-eye view ({} to {} m ahead, {} to {} m across) shows none of the \
                 camera's {sw}x{sh} image outside its mask: settings for another camera?",
                c.near_m, c.far_m, c.left_m, c.right_m
            )));
        }
        let table = match (merge_samples && taps > 1)
            .then(|| merge(&index, &weight, taps, sw))
            .flatten()
        {
            Some(merged) => merged,
            None => Table::Taps { index, weight },
        };
        Ok(Self {
            config,
            width,
            height,
            source_width: sw,
            source_height: sh,
            taps,
            table,
            valid,
            isa: Isa::best(),
        })
    }

    /// Runs the warp with `isa` (by default the best this CPU has; the same bytes with any).
    pub fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
    }

    /// The instruction set the warp runs with.
    #[must_use]
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// The view's configuration.
    #[must_use]
    pub fn config(&self) -> &BirdsEyeConfig {
        &self.config
    }

    /// View size `(width, height)` in pixels.
    #[must_use]
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// [`VALID`] where the view sees the road, [`MASKED`] where it sees the camera's mask, 0
    /// where it sees nothing of the image.
    #[must_use]
    pub fn valid(&self) -> &Gray {
        &self.valid
    }

    /// Which pixels of a camera frame the warp reads: one flag a source pixel (row by row),
    /// set where some view pixel takes a share of it. A frame source that only has to feed
    /// this view (the simulator's camera) may leave the others undrawn: the view is the same.
    #[must_use]
    pub fn source_pixels(&self) -> Vec<bool> {
        let mut read = vec![false; self.source_width * self.source_height];
        match &self.table {
            Table::Merged { entries, .. } => {
                for &(byte, weight) in entries {
                    if weight > 0 {
                        read[byte as usize / 3] = true;
                    }
                }
            }
            Table::Taps { index, weight } => {
                let sw = self.source_width;
                for (&i, &(wx, wy)) in index.iter().zip(weight) {
                    if i == INVALID {
                        continue;
                    }
                    let (wx, wy) = (u32::from(wx), u32::from(wy));
                    let i = i as usize;
                    let corners = [
                        (i, (256 - wx) * (256 - wy)),
                        (i + 1, wx * (256 - wy)),
                        (i + sw, (256 - wx) * wy),
                        (i + sw + 1, wx * wy),
                    ];
                    for (k, w) in corners {
                        if w > 0 {
                            read[k] = true;
                        }
                    }
                }
            }
        }
        read
    }

    /// Ground `(x, y)` of view pixel centre `(col, row)`.
    #[must_use]
    pub fn ground_of(&self, col: f64, row: f64) -> (f64, f64) {
        (
            self.config.left_m + (col + 0.5) * self.config.m_per_px,
            self.config.far_m - (row + 0.5) * self.config.m_per_px,
        )
    }

    /// Warps a camera frame into `dst` (resized to the view); invalid pixels are set to 0 and
    /// marked in [`BirdsEye::valid`].
    ///
    /// # Errors
    /// A frame of another size than the camera's.
    pub fn warp(&self, src: &Rgb, dst: &mut Rgb) -> Result<(), CameraError> {
        self.warp_on(src, dst, false)
    }

    /// [`BirdsEye::warp`] in blocks of view pixels on rayon's pool (`RAYON_NUM_THREADS=1`
    /// for one thread): each pixel is computed alone by the same code, so the bytes are
    /// [`BirdsEye::warp`]'s whatever the threads. Called from outside a rayon pool, each call
    /// hands the pool a job, and rayon's job queue allocates a block every 63 jobs.
    ///
    /// # Errors
    /// A frame of another size than the camera's.
    pub fn warp_parallel(&self, src: &Rgb, dst: &mut Rgb) -> Result<(), CameraError> {
        self.warp_on(src, dst, true)
    }

    /// The warp, in parallel blocks or not.
    fn warp_on(&self, src: &Rgb, dst: &mut Rgb, parallel: bool) -> Result<(), CameraError> {
        if src.width != self.source_width || src.height != self.source_height {
            return Err(CameraError::Invalid(format!(
                "frame of {}x{} pixels, the camera gives {}x{}",
                src.width, src.height, self.source_width, self.source_height
            )));
        }
        // The fields are public: a buffer shorter than its size says would be read past.
        if src.data.len() != 3 * src.width * src.height {
            return Err(CameraError::Invalid(format!(
                "frame of {}x{} pixels holds {} bytes, not {}",
                src.width,
                src.height,
                src.data.len(),
                3 * src.width * src.height
            )));
        }
        dst.resize(self.width, self.height);
        let block = |(k, out): (usize, &mut [u8])| {
            warp_block(self.isa, self, &src.data, k * WARP_BLOCK_PX, out)
        };
        if parallel {
            dst.data
                .par_chunks_mut(3 * WARP_BLOCK_PX)
                .enumerate()
                .for_each(block);
        } else {
            dst.data
                .chunks_mut(3 * WARP_BLOCK_PX)
                .enumerate()
                .for_each(block);
        }
        Ok(())
    }

    /// The warp of the view pixels from `first` on, into `out` (three bytes a pixel), from a
    /// frame `data` of the camera's size (run through [`warp_block`]).
    #[inline(always)]
    fn warp_block_body(&self, data: &[u8], first: usize, out: &mut [u8]) {
        let taps = self.taps;
        let pixels = out.len() / 3;
        let (index, weight) = match &self.table {
            Table::Merged { ends, entries } => {
                let start = first.checked_sub(1).map_or(0, |k| ends[k] as usize);
                let ends = &ends[first..first + pixels];
                // The samples' sum in 1/65536 each, rounded once (at most 64 x 255 x 2^16 <
                // 2^32); a shift where the divisor is a power of two (1, 2, 4 or 8 samples a
                // side), as a division a channel is most of a far pixel's time.
                let d = (taps as u32) << 16;
                if d.is_power_of_two() {
                    let shift = d.trailing_zeros();
                    merged(data, start, ends, entries, out, |v| (v + d / 2) >> shift);
                } else {
                    merged(data, start, ends, entries, out, |v| (v + d / 2) / d);
                }
                return;
            }
            Table::Taps { index, weight } => (
                &index[first * taps..(first + pixels) * taps],
                &weight[first * taps..(first + pixels) * taps],
            ),
        };
        let stride = self.source_width * 3;
        if taps == 1 {
            for (out, (&i, &w)) in out.chunks_exact_mut(3).zip(index.iter().zip(weight)) {
                if i == INVALID {
                    out.fill(0);
                    continue;
                }
                for (o, v) in out.iter_mut().zip(bilinear(data, stride, i, w)) {
                    *o = ((v + (1 << 15)) >> 16) as u8;
                }
            }
            return;
        }
        // The pixel's samples summed, rounded once (at most 64 x 255 x 2^16 < 2^32).
        let d = (taps as u32) << 16;
        for (k, out) in out.chunks_exact_mut(3).enumerate() {
            let taps = k * taps..(k + 1) * taps;
            if index[taps.start] == INVALID {
                out.fill(0);
                continue;
            }
            let mut sum = [0u32; 3];
            for t in taps {
                for (acc, v) in sum
                    .iter_mut()
                    .zip(bilinear(data, stride, index[t], weight[t]))
                {
                    *acc += v;
                }
            }
            for (o, acc) in out.iter_mut().zip(sum) {
                *o = ((acc + d / 2) / d) as u8;
            }
        }
    }
}

multiversion! {
    /// [`BirdsEye::warp_block_body`] with `isa`'s instructions.
    fn warp_block(isa, this: &BirdsEye, data: &[u8], first: usize, out: &mut [u8])
        => BirdsEye::warp_block_body;
}

/// View pixels a block of the warp takes, a parallel task in [`BirdsEye::warp_parallel`]: a few tens of microseconds of work, so that
/// the pool's overhead (about a microsecond a task) stays small and the 320x240 frame's view
/// (20 000 pixels) still splits into ten.
const WARP_BLOCK_PX: usize = 2048;

/// One bilinear sample at source pixel `i` (its top-left) with weights `(wx, wy)` in 1/256,
/// all three channels, in 1/65536: the same integers as the four corners' weighted sum (the
/// tests' `warp_reference`), in two steps of three products a channel (the park's one-sample
/// warp 137-143 -> 123-127 us at its minimum). Always inlined: as a closure it was a call a
/// sample, a third of the one-sample warp's instructions.
#[inline(always)]
fn bilinear(data: &[u8], stride: usize, i: u32, (wx, wy): (u16, u16)) -> [u32; 3] {
    let base = 3 * i as usize;
    let (wx, wy) = (i32::from(wx), i32::from(wy));
    let (top, bottom) = (
        &data[base..base + 6],
        &data[base + stride..base + stride + 6],
    );
    // Across each row, then down, each step as `a x 256 + (b - a) x w`: three products a
    // channel and none for the weights, where the four corner weights took four and the
    // channel four more. The same integers (the product distributes; every partial sum lies
    // within +-2^24).
    let channel = |ch: usize| {
        let across = |row: &[u8]| {
            let (a, b) = (i32::from(row[ch]), i32::from(row[ch + 3]));
            a * 256 + (b - a) * wx
        };
        let (t, b) = (across(top), across(bottom));
        (t * 256 + (b - t) * wy) as u32
    };
    [channel(0), channel(1), channel(2)]
}

/// The warp through a [`Table::Merged`]: per view pixel of a block (`ends` its entries'
/// ends, the first starting at `start`), its source pixels' weighted sum per channel, rounded
/// by `round` (an invalid pixel has no entries: 0).
#[inline(always)]
fn merged(
    data: &[u8],
    mut start: usize,
    ends: &[u32],
    entries: &[(u32, u32)],
    out: &mut [u8],
    round: impl Fn(u32) -> u32,
) {
    for (out, &end) in out.chunks_exact_mut(3).zip(ends) {
        let end = end as usize;
        let (mut r, mut g, mut b) = (0u32, 0u32, 0u32);
        for &(i, w) in &entries[start..end] {
            let i = i as usize;
            let p = &data[i..i + 3];
            r += u32::from(p[0]) * w;
            g += u32::from(p[1]) * w;
            b += u32::from(p[2]) * w;
        }
        start = end;
        out[0] = round(r) as u8;
        out[1] = round(g) as u8;
        out[2] = round(b) as u8;
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A camera description shipped in `cameras/` (the other modules' tests use it too).
    pub(crate) fn camera(file: &str) -> Camera {
        let path = format!("{}/cameras/{file}", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).expect("camera file");
        Camera::from_ron(&text, &path).expect("camera")
    }

    /// A view of `(left_m, right_m, near_m, far_m, m_per_px)` at `samples` a side.
    fn view_config(
        (left_m, right_m, near_m, far_m, m_per_px): (f64, f64, f64, f64, f64),
        samples: u32,
    ) -> BirdsEyeConfig {
        BirdsEyeConfig {
            left_m,
            right_m,
            near_m,
            far_m,
            m_per_px,
            samples,
        }
    }

    /// A frame of every value in every channel, no two neighbours alike.
    fn noise(width: usize, height: usize) -> Rgb {
        let mut img = Rgb::new(width, height);
        let mut state = 0x2545_f491_u32;
        for v in &mut img.data {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            *v = (state >> 24) as u8;
        }
        img
    }

    /// The warp of a [`Table::Taps`] as it was written first (a closure a sample), kept as the
    /// reference of the inlined one.
    fn warp_reference(view: &BirdsEye, src: &Rgb, dst: &mut Rgb) {
        let Table::Taps { index, weight } = &view.table else {
            panic!("a sample table");
        };
        dst.resize(view.width, view.height);
        let taps = view.taps;
        let stride = src.width * 3;
        // One bilinear sample, all three channels, in 1/65536: the two-step blend expanded,
        // the same integers with four products a pixel.
        let sample = |i: u32, (wx, wy): (u16, u16)| -> [u32; 3] {
            let base = 3 * i as usize;
            let (wx, wy) = (u32::from(wx), u32::from(wy));
            let w = [
                (256 - wx) * (256 - wy),
                wx * (256 - wy),
                (256 - wx) * wy,
                wx * wy,
            ];
            let (top, bottom) = (&src.data[base..base + 6], &src.data[base + stride..][..6]);
            let channel = |ch: usize| {
                u32::from(top[ch]) * w[0]
                    + u32::from(top[ch + 3]) * w[1]
                    + u32::from(bottom[ch]) * w[2]
                    + u32::from(bottom[ch + 3]) * w[3]
            };
            [channel(0), channel(1), channel(2)]
        };
        if taps == 1 {
            for (out, (&i, &w)) in dst.data.chunks_exact_mut(3).zip(index.iter().zip(weight)) {
                if i == INVALID {
                    out.fill(0);
                    continue;
                }
                for (o, v) in out.iter_mut().zip(sample(i, w)) {
                    *o = ((v + (1 << 15)) >> 16) as u8;
                }
            }
            return;
        }
        // The pixel's samples summed, rounded once (at most 64 x 255 x 2^16 < 2^32).
        let d = (taps as u32) << 16;
        for (k, out) in dst.data.chunks_exact_mut(3).enumerate() {
            let taps = k * taps..(k + 1) * taps;
            if index[taps.start] == INVALID {
                out.fill(0);
                continue;
            }
            let mut sum = [0u32; 3];
            for t in taps {
                for (acc, v) in sum.iter_mut().zip(sample(index[t], weight[t])) {
                    *acc += v;
                }
            }
            for (o, acc) in out.iter_mut().zip(sum) {
                *o = ((acc + d / 2) / d) as u8;
            }
        }
    }

    /// The warp as first written and the fast one give the same bytes: one sample and 2-3
    /// samples a pixel (the sample tables), on noise and on real frames of the CULane,
    /// TuSimple and Udacity cameras, views partly outside the image included.
    #[test]
    fn the_sample_warp_gives_the_reference_bytes() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/lanes/");
        let cases = [
            (
                "culane.ron",
                "culane-seq/00000.jpg",
                (-4.0, 4.0, 11.0, 60.0, 0.1),
            ),
            (
                "culane.ron",
                "culane-seq/01230.jpg",
                (-9.0, 9.0, 8.0, 30.0, 0.13),
            ),
            (
                "tusimple.ron",
                "tusimple/clips/0313-1/8260/20.jpg",
                (-6.0, 6.0, 8.0, 40.0, 0.1),
            ),
            ("park.ron", "", (-2.5, 2.5, 2.0, 12.0, 0.05)),
            ("park.ron", "", (-7.0, 3.3, 1.0, 9.0, 0.07)),
        ];
        for (file, frame, (left_m, right_m, near_m, far_m, m_per_px)) in cases {
            let cam = camera(file);
            let (w, h) = cam.size();
            let img = if frame.is_empty() {
                noise(w as usize, h as usize)
            } else {
                Rgb::load(std::path::Path::new(&format!("{dir}{frame}"))).expect("frame")
            };
            for (samples, isa) in [1, 3]
                .into_iter()
                .flat_map(|s| Isa::all().map(move |i| (s, i)))
            {
                let cfg = view_config((left_m, right_m, near_m, far_m, m_per_px), samples);
                let mut view = BirdsEye::build(&cam, cfg, false).expect("view");
                view.set_isa(isa);
                let (mut a, mut b) = (Rgb::default(), Rgb::default());
                view.warp(&img, &mut a).expect("warp");
                warp_reference(&view, &img, &mut b);
                let mut c = Rgb::default();
                view.warp_parallel(&img, &mut c).expect("warp");
                assert!(a == c, "{file} {frame}: parallel, {isa:?}");
                assert_eq!((a.width, a.height), (b.width, b.height));
                let differ = a.data.iter().zip(&b.data).filter(|(x, y)| x != y).count();
                assert_eq!(differ, 0, "{file} {frame} at {samples} samples, {isa:?}");
                assert!(a.data.iter().any(|&v| v > 0), "{file} {frame}");
            }
        }
    }

    /// The pixels [`BirdsEye::source_pixels`] leaves out do not change the view: a frame of
    /// noise and the same frame with every other pixel white warp alike, for the sample table
    /// (one sample a pixel) and the merged one (4x4, the CULane camera), and fewer than all
    /// of the shuttle camera's pixels are read.
    #[test]
    fn the_pixels_the_warp_does_not_read_do_not_change_the_view() {
        let shuttle = (-3.5, 3.5, 0.65, 5.5, 0.05);
        let cases = [
            ("shuttle.ron", shuttle, 1),
            ("shuttle.ron", shuttle, 3),
            ("culane.ron", (-4.0, 4.0, 11.0, 60.0, 0.1), 4),
        ];
        for (file, (left_m, right_m, near_m, far_m, m_per_px), samples) in cases {
            let cam = camera(file);
            let (w, h) = cam.size();
            let cfg = view_config((left_m, right_m, near_m, far_m, m_per_px), samples);
            let view = BirdsEye::new(&cam, cfg).expect("view");
            let read = view.source_pixels();
            assert_eq!(read.len(), (w * h) as usize);
            let n = read.iter().filter(|&&r| r).count();
            assert!(
                n > 0 && n < read.len(),
                "{file}: {n} of {} read",
                read.len()
            );
            let img = noise(w as usize, h as usize);
            let mut other = img.clone();
            for (px, &r) in other.data.chunks_exact_mut(3).zip(&read) {
                if !r {
                    px.fill(255);
                }
            }
            let (mut a, mut b) = (Rgb::default(), Rgb::default());
            view.warp(&img, &mut a).expect("warp");
            view.warp(&other, &mut b).expect("warp");
            assert!(a == b, "{file} at {samples} samples");
        }
    }

    /// The merged table gives the very bytes of the samples one by one: the CULane camera
    /// (its hood mask, 1640x590) and the park camera at 2 to 4 samples a side (the table
    /// each chooses).
    #[test]
    fn merged_samples_warp_exactly_as_one_by_one() {
        let cases = [
            ("culane.ron", -4.0, 4.0, 11.0, 60.0, 0.1),
            ("park.ron", -2.5, 2.5, 2.0, 12.0, 0.05),
        ];
        for (file, left_m, right_m, near_m, far_m, m_per_px) in cases {
            let cam = camera(file);
            let (w, h) = cam.size();
            let img = noise(w as usize, h as usize);
            for (samples, isa) in (2..=4).flat_map(|s| Isa::all().map(move |i| (s, i))) {
                let cfg = view_config((left_m, right_m, near_m, far_m, m_per_px), samples);
                let mut fast = BirdsEye::new(&cam, cfg).expect("view");
                fast.set_isa(isa);
                // The reference: one sample at a time, on the baseline.
                let mut slow = BirdsEye::build(&cam, cfg, false).expect("view");
                slow.set_isa(Isa::BASELINE);
                if (file, samples) == ("culane.ron", 4) {
                    // The shipped CULane view.
                    assert!(matches!(fast.table, Table::Merged { .. }));
                }
                assert!(matches!(slow.table, Table::Taps { .. }));
                assert_eq!(fast.valid, slow.valid);
                let (mut a, mut b) = (Rgb::default(), Rgb::default());
                fast.warp(&img, &mut a).expect("warp");
                slow.warp(&img, &mut b).expect("warp");
                let mut c = Rgb::default();
                fast.warp_parallel(&img, &mut c).expect("warp");
                assert!(a == c, "{file} at {samples} samples: parallel, {isa:?}");
                assert_eq!((a.width, a.height), (b.width, b.height));
                let differ = a.data.iter().zip(&b.data).filter(|(x, y)| x != y).count();
                assert_eq!(differ, 0, "{file} at {samples} samples, {isa:?}");
                // Invalid pixels stay black.
                assert!(a.data.iter().any(|&v| v > 0));
            }
        }
    }
}
