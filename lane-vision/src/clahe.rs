//! Contrast Limited Adaptive Histogram Equalization (Zuiderveld 1994; paper ref. \[17\]) with
//! OpenCV's exact procedure (`cv::createCLAHE`): per-tile histograms (the image padded by
//! reflection to a whole number of tiles, as OpenCV pads it), clipping at `max(1, clip x tile area / 256)`, the
//! clipped count spread evenly with the remainder on every `256 / residual`-th bin, cumulative
//! look-up tables scaled by `255 / tile area`, and bilinear interpolation between the four
//! nearest tiles' tables. The blend is done in integers with weights in 1/2048 rather than in
//! OpenCV's floats (CLAHE x3 on the bench frame: 340 us, 400 with the float blend): every pixel is within one grey level of OpenCV's and
//! 97.6-99.5% are equal (`tests/opencv.rs`). Hand-written: imageproc has global equalisation
//! only.

use crate::camera::within;
use crate::image::Gray;
use crate::isa::{multiversion, Isa};
use crate::span::{Problem, Seg};

/// CLAHE parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaheConfig {
    /// Clip limit relative to a flat histogram (OpenCV's default 40; the pipeline's 2.0).
    pub clip_limit: f64,
    /// Tiles across.
    pub tiles_x: usize,
    /// Tiles down.
    pub tiles_y: usize,
}

impl Default for ClaheConfig {
    /// The pipeline's default: clip 2.0 on 8 x 8 tiles.
    fn default() -> Self {
        Self {
            clip_limit: 2.0,
            tiles_x: 8,
            tiles_y: 8,
        }
    }
}

/// Most tiles CLAHE may use across or down: each tile has a 256-entry table.
pub const MAX_TILES: usize = 64;

impl ClaheConfig {
    /// Checks the numbers: a finite clip limit in [0, 256] (0: no clipping) and 1 to
    /// [`MAX_TILES`] tiles each way. Paths are relative to the settings (`tiles_x`).
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        within("clip_limit", self.clip_limit, 0.0, 256.0)?;
        for (name, v) in [("tiles_x", self.tiles_x), ("tiles_y", self.tiles_y)] {
            if !(1..=MAX_TILES).contains(&v) {
                return Err(Problem::new(
                    vec![Seg::Field(name)],
                    format!("must be 1..={MAX_TILES} tiles, got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// CLAHE with reusable tables.
#[derive(Debug, Clone)]
pub struct Clahe {
    config: ClaheConfig,
    /// Per tile (row by row), its table: a level's new level, in 32 bits so that a band's
    /// pairs of tables interleave in one shuffle a pair of entries (from bytes, the widening
    /// took the compiler scalar steps: 220 against 100 ns a pair of tables).
    luts: Vec<[u32; 256]>,
    /// What depends on the image size only, made once per size.
    layout: Layout,
    /// Per tile column, the tables of the band of rows being blended: the upper tile's entry
    /// in the low 32 bits, the lower tile's in the high 32.
    pairs: Vec<[u64; 256]>,
    /// The instruction set the tables and the blend run with.
    isa: Isa,
}

/// The parts of CLAHE that depend on the image size only (and the tiles), computed once per
/// size: the reflected source row and column of every padded row and column, and the
/// interpolation's tiles and weights.
#[derive(Debug, Clone, Default)]
struct Layout {
    /// The image size `(width, height)` the rest is for.
    sized_for: (usize, usize),
    /// Per row of the padded image: the source row it reads (BORDER_REFLECT_101).
    source_rows: Vec<usize>,
    /// Per column of the padding right of the image: the source column it reads.
    pad_columns: Vec<usize>,
    /// Runs of columns blending the same two tiles: (first column, end, tile 1, tile 2).
    segments: Vec<(usize, usize, usize, usize)>,
    /// Per column: the weight of its tile 2 in 1/2048.
    column_weights: Vec<i32>,
    /// Per row: (tile 1, tile 2, weight of tile 2 in 1/2048) of the interpolation.
    rows: Vec<(usize, usize, i32)>,
    /// The bands of rows between the same two tile rows: (first row, end).
    bands: Vec<(usize, usize)>,
}

thread_local! {
    /// Per pool thread: a band's interleaved tables ([`Clahe::apply_parallel`]).
    static PAIRS: std::cell::RefCell<Vec<[u64; 256]>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// OpenCV's BORDER_REFLECT_101 index into `0..n`.
fn reflect101(i: isize, n: usize) -> usize {
    let n = n as isize;
    if n == 1 {
        return 0;
    }
    let period = 2 * (n - 1);
    let mut j = i.rem_euclid(period);
    if j >= n {
        j = period - j;
    }
    j as usize
}

/// OpenCV's tile coordinates in f32; the weights then in 1/2048, so that the blend is
/// integer: it differs from OpenCV's float blend by less than 0.12 of a level before
/// rounding, hence by at most one level after it (tests/opencv.rs counts how often).
/// `(tile 1, tile 2, weight of tile 2)` of pixel coordinate `f` (in tiles, minus a half).
fn tile_of(f: f32, n: usize) -> (usize, usize, u32) {
    let f1 = f.floor();
    let a = f - f1;
    let t1 = f1 as isize;
    (
        (t1.max(0) as usize).min(n - 1),
        ((t1 + 1).max(0) as usize).min(n - 1),
        (a * ONE as f32).round() as u32,
    )
}

/// The padded size `(width, height)` of an image of `w x h` in `tx x ty` tiles. OpenCV pads
/// only when a side is not a whole number of tiles, and then pads both sides by
/// `tiles - size % tiles`: a side already divisible grows by a whole tile.
fn padded(w: usize, h: usize, tx: usize, ty: usize) -> (usize, usize) {
    if w % tx == 0 && h % ty == 0 {
        (w, h)
    } else {
        (w + tx - w % tx, h + ty - h % ty)
    }
}

impl Layout {
    /// The layout of an image of `w x h` (both > 0) in `tx x ty` tiles.
    fn new(w: usize, h: usize, tx: usize, ty: usize) -> Self {
        let (ew, eh) = padded(w, h, tx, ty);
        let (tw, th) = (ew / tx, eh / ty);
        let (inv_tw, inv_th) = (1.0f32 / tw as f32, 1.0f32 / th as f32);
        let mut segments: Vec<(usize, usize, usize, usize)> = Vec::new();
        let mut column_weights = Vec::with_capacity(w);
        for x in 0..w {
            let (t1, t2, a) = tile_of(x as f32 * inv_tw - 0.5, tx);
            column_weights.push(a as i32);
            match segments.last_mut() {
                Some(s) if (s.2, s.3) == (t1, t2) => s.1 = x + 1,
                _ => segments.push((x, x + 1, t1, t2)),
            }
        }
        let rows: Vec<(usize, usize, i32)> = (0..h)
            .map(|y| {
                let (t1, t2, a) = tile_of(y as f32 * inv_th - 0.5, ty);
                (t1, t2, a as i32)
            })
            .collect();
        let mut bands: Vec<(usize, usize)> = Vec::new();
        for (y, r) in rows.iter().enumerate() {
            match bands.last_mut() {
                Some(b) if (rows[b.0].0, rows[b.0].1) == (r.0, r.1) => b.1 = y + 1,
                _ => bands.push((y, y + 1)),
            }
        }
        Self {
            sized_for: (w, h),
            source_rows: (0..eh).map(|y| reflect101(y as isize, h)).collect(),
            pad_columns: (w..ew).map(|x| reflect101(x as isize, w)).collect(),
            segments,
            column_weights,
            rows,
            bands,
        }
    }
}

impl Clahe {
    /// CLAHE with `config` (tiles at least 1 each).
    #[must_use]
    pub fn new(config: ClaheConfig) -> Self {
        let config = ClaheConfig {
            tiles_x: config.tiles_x.max(1),
            tiles_y: config.tiles_y.max(1),
            ..config
        };
        Self {
            config,
            luts: vec![[0; 256]; config.tiles_x * config.tiles_y],
            layout: Layout::default(),
            pairs: Vec::new(),
            isa: Isa::best(),
        }
    }

    /// Runs the tables and the blend with `isa` (by default the best this CPU has; the same
    /// bytes with any).
    pub fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
    }

    /// Equalises `src` into `dst` (resized to match).
    ///
    /// The same bytes as the straightforward procedure (`apply_reference` in the tests, the
    /// code before this one), with less work a pixel: the reflected rows and columns of the
    /// padding and the runs of columns between the same two tiles are computed once per image
    /// size; the blend runs per row over those runs, and the upper and lower tiles' tables
    /// are interleaved once per band of rows into one `u64` a level, so that a pixel blends
    /// both tile rows across in one pair of 64-bit products (the same integers as four 32-bit
    /// ones: neither half carries into the other), and the two down in a third. The blend's
    /// inner loop went from about 31 to 20 instructions a pixel, then to 15 with the third
    /// product (it had taken two 32-bit ones and the halves' split).
    pub fn apply(&mut self, src: &Gray, dst: &mut Gray) {
        if !self.prepare(src, dst, false) {
            return;
        }
        let mut pairs = std::mem::take(&mut self.pairs);
        let w = src.width;
        let mut rest = &mut dst.data[..];
        for &(start, end) in &self.layout.bands {
            let (band, tail) = rest.split_at_mut((end - start) * w);
            blend_band(self.isa, self, src, start, band, &mut pairs);
            rest = tail;
        }
        self.pairs = pairs;
    }

    /// [`Clahe::apply`] with the tables' rows of tiles and then the blend's bands of rows on
    /// rayon's pool: the same bytes whatever the threads, as each band is blended
    /// alone. Three channels each split into bands balance on two threads, where three whole
    /// channels leave one thread idle for a third of the time.
    pub fn apply_parallel(&mut self, src: &Gray, dst: &mut Gray) {
        use rayon::prelude::*;
        if !self.prepare(src, dst, true) {
            return;
        }
        let w = src.width;
        let mut bands = Vec::with_capacity(self.layout.bands.len());
        let mut rest = &mut dst.data[..];
        for &(start, end) in &self.layout.bands {
            let (band, tail) = rest.split_at_mut((end - start) * w);
            bands.push((start, band));
            rest = tail;
        }
        let this = &*self;
        bands.into_par_iter().for_each(|(start, band)| {
            PAIRS.with(|cell| {
                let mut own = Vec::new();
                let mut held = cell.try_borrow_mut().ok();
                let pairs = held.as_deref_mut().unwrap_or(&mut own);
                blend_band(this.isa, this, src, start, band, pairs);
            });
        });
    }

    /// Sizes `dst`, makes the layout for `src`'s size and the tiles' tables; `false` for an
    /// empty image (nothing to blend).
    fn prepare(&mut self, src: &Gray, dst: &mut Gray, parallel: bool) -> bool {
        let (w, h) = (src.width, src.height);
        dst.resize(w, h);
        if w == 0 || h == 0 {
            return false;
        }
        let (tx, ty) = (self.config.tiles_x, self.config.tiles_y);
        if self.layout.sized_for != (w, h) {
            self.layout = Layout::new(w, h, tx, ty);
        }
        self.tables(src, parallel);
        true
    }

    /// Blends the band of rows from `first` (rows between the same two tile rows) of `src`
    /// into `out` (those rows), with `pairs` as scratch for the band's interleaved tables
    /// (run through [`blend_band`]).
    #[inline(always)]
    fn blend_band_body(
        &self,
        src: &Gray,
        first: usize,
        out: &mut [u8],
        pairs: &mut Vec<[u64; 256]>,
    ) {
        let (w, tx) = (src.width, self.config.tiles_x);
        let layout = &self.layout;
        let Some(&(ty1, ty2, _)) = layout.rows.get(first) else {
            return;
        };
        // Each tile's two tables side by side, once a band.
        pairs.resize(tx, [0; 256]);
        let (upper, lower) = (&self.luts[ty1 * tx..][..tx], &self.luts[ty2 * tx..][..tx]);
        for ((pair, u), l) in pairs.iter_mut().zip(upper).zip(lower) {
            for ((p, &u), &l) in pair.iter_mut().zip(u).zip(l) {
                *p = u64::from(u) | u64::from(l) << 32;
            }
        }
        for (r, out) in out.chunks_exact_mut(w).enumerate() {
            let y = first + r;
            let ya = layout.rows[y].2;
            let row = &src.data[y * w..(y + 1) * w];
            // The blend down in one 64-bit product as well: `both` times `ya + (ONE - ya) <<
            // 32` holds top x ya in its low 32 bits (< 2^30: no carry) and top x (ONE - ya)
            // + bottom x ya in its high 32 (< 2^30; bottom x (ONE - ya) x 2^64 wraps away), to
            // which the rounding half is added there.
            let down = ya as u64 | u64::from(ONE - ya as u32) << 32;
            for &(start, end, tx1, tx2) in &layout.segments {
                let (left, right) = (&pairs[tx1.min(tx - 1)], &pairs[tx2.min(tx - 1)]);
                let pixels = row[start..end]
                    .iter()
                    .zip(&mut out[start..end])
                    .zip(&layout.column_weights[start..end]);
                for ((&v, o), &xa) in pixels {
                    let v = usize::from(v);
                    // Both tile rows blended across at once: the upper's in the low 32 bits,
                    // the lower's in the high (each at most 255 x 2048 < 2^19: no carry).
                    let xa = xa as u64;
                    let both = left[v] * (u64::from(ONE) - xa) + right[v] * xa;
                    let blended = both.wrapping_mul(down) + (u64::from(HALF) << 32);
                    *o = (blended >> (32 + 2 * SHIFT)) as u8;
                }
            }
        }
    }

    /// The tiles' tables of `src` (whose layout is made): per tile a histogram of its pixels
    /// (the padding reflected), clipped, the excess spread, cumulated and scaled.
    fn tables(&mut self, src: &Gray, parallel: bool) {
        use rayon::prelude::*;
        let (w, h) = (src.width, src.height);
        let (tx, ty) = (self.config.tiles_x, self.config.tiles_y);
        let (ew, eh) = padded(w, h, tx, ty);
        let (tw, th) = (ew / tx, eh / ty);
        let area = tw * th;
        let tiles = Tiles {
            size: (tw, th),
            clip: if self.config.clip_limit > 0.0 {
                ((self.config.clip_limit * area as f64 / 256.0) as usize).max(1)
            } else {
                0
            },
            lut_scale: 255.0f32 / area as f32,
        };
        let (layout, isa) = (&self.layout, self.isa);
        let row = |(j, luts): (usize, &mut [[u32; 256]])| {
            tile_row_tables(isa, tiles, layout, src, j, luts);
        };
        if parallel {
            self.luts.par_chunks_mut(tx).enumerate().for_each(row);
        } else {
            self.luts.chunks_mut(tx).enumerate().for_each(row);
        }
    }
}

/// What every tile's table shares: the tile's size in pixels `(width, height)`, the clip
/// limit in counts a level (0: none) and the table's scale (255 / the tile's area).
#[derive(Debug, Clone, Copy)]
struct Tiles {
    size: (usize, usize),
    clip: usize,
    lut_scale: f32,
}

multiversion! {
    /// [`Clahe::blend_band_body`] with `isa`'s instructions.
    fn blend_band(
        isa,
        this: &Clahe,
        src: &Gray,
        first: usize,
        out: &mut [u8],
        pairs: &mut Vec<[u64; 256]>,
    ) => Clahe::blend_band_body;
}

multiversion! {
    /// [`tile_row_tables_body`] with `isa`'s instructions.
    fn tile_row_tables(
        isa,
        tiles: Tiles,
        layout: &Layout,
        src: &Gray,
        j: usize,
        luts: &mut [[u32; 256]],
    ) => tile_row_tables_body;
}

/// The tables of tile row `j` of `src` into `luts` (one a tile across), as [`Clahe::tables`]
/// makes them.
#[inline(always)]
fn tile_row_tables_body(
    tiles: Tiles,
    layout: &Layout,
    src: &Gray,
    j: usize,
    luts: &mut [[u32; 256]],
) {
    let w = src.width;
    let ((tw, th), clip, lut_scale) = (tiles.size, tiles.clip, tiles.lut_scale);
    for (i, lut) in luts.iter_mut().enumerate() {
        // Tiles hold a few hundred pixels: one histogram, and every pass over its 256
        // bins free of branches, so that they vectorise.
        // Two histograms, for even and odd pixels, summed after: equal neighbours (a
        // smooth view has many) then do not wait on each other's increment.
        let (mut hist, mut odd) = ([0u32; 256], [0u32; 256]);
        let (x0, x1) = (i * tw, (i + 1) * tw);
        let inside = x1.min(w);
        let pad: &[usize] = if x1 > w {
            &layout.pad_columns[x0.max(w) - w..x1 - w]
        } else {
            &[]
        };
        for &sy in &layout.source_rows[j * th..(j + 1) * th] {
            let row = &src.data[sy * w..(sy + 1) * w];
            let pixels = &row[x0.min(inside)..inside];
            let mut pairs = pixels.chunks_exact(2);
            for p in &mut pairs {
                hist[usize::from(p[0])] += 1;
                odd[usize::from(p[1])] += 1;
            }
            for &v in pairs.remainder() {
                hist[usize::from(v)] += 1;
            }
            // Columns of the padding, reflected.
            for &x in pad {
                hist[usize::from(row[x])] += 1;
            }
        }
        for (a, b) in hist.iter_mut().zip(odd) {
            *a += b;
        }
        clip_and_accumulate(&mut hist, clip);
        // A count is at most the tile's area (< 2^31): as `i32` it converts to the
        // same float in one instruction (from `u32`, SSE2 needs six).
        for (&c, out) in hist.iter().zip(lut.iter_mut()) {
            *out = u32::from(rounded_level(c as i32 as f32 * lut_scale));
        }
    }
}

/// A tile's histogram clipped at `clip` counts a level (0: no clipping), the counts clipped
/// off spread over the levels as OpenCV spreads them (a whole share to every level, the rest
/// one a level at a regular step), then turned into its running sum. The fast tables and the
/// reference of the tests share it: neither the speed pass nor the reference changes it.
#[inline(always)]
fn clip_and_accumulate(hist: &mut [u32; 256], clip: usize) {
    if clip > 0 {
        let clip = clip as u32;
        let clipped: u32 = hist.iter().map(|&v| v.saturating_sub(clip)).sum();
        let batch = clipped / 256;
        let mut residual = (clipped - batch * 256) as usize;
        for v in hist.iter_mut() {
            *v = (*v).min(clip) + batch;
        }
        if let Some(step) = 256usize.checked_div(residual) {
            let step = step.max(1);
            let mut k = 0;
            while k < 256 && residual > 0 {
                hist[k] += 1;
                k += step;
                residual -= 1;
            }
        }
    }
    // The running sum, serial; the caller scales it in a separate pass, which vectorises.
    let mut sum = 0u32;
    for v in hist.iter_mut() {
        sum += *v;
        *v = sum;
    }
}

/// Bits of the interpolation weights.
const SHIFT: u32 = 11;
/// Weight 1 in fixed point.
const ONE: u32 = 1 << SHIFT;
/// One half of the blend's unit, for rounding.
const HALF: u32 = 1 << (2 * SHIFT - 1);

/// `x` (a table entry before rounding) as a grey level: rounded half to even (OpenCV's
/// `cvRound` in the default rounding mode) and clamped to 0..=255. Adding 2^23 leaves the
/// rounded integer in the mantissa, read from the bits: integer steps that vectorise, where
/// `f32::round_ties_even` is a library call on CPUs without SSE4.1 and a float-to-u8 cast a
/// scalar conversion per entry.
///
/// Clamped in floats (one `minps`; an unsigned integer `min` needs SSE4.1, emulated it took
/// five instructions), the level is the low byte of the bits.
#[inline]
// `clamp` would pass a NaN through; `max` then `min` make it 0, as the integer clamp did.
#[allow(clippy::manual_clamp)]
fn rounded_level(x: f32) -> u8 {
    const TWO_23: f32 = 8_388_608.0;
    (x.max(0.0).min(255.0) + TWO_23).to_bits() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The straightforward CLAHE (the code before [`Clahe::apply`]'s per-size layout and
    /// per-run blend), kept for the tests that compare the two byte for byte.
    fn apply_reference(config: ClaheConfig, src: &Gray, dst: &mut Gray) {
        let mut luts = vec![[0u8; 256]; config.tiles_x * config.tiles_y];
        let (w, h) = (src.width, src.height);
        dst.resize(w, h);
        if w == 0 || h == 0 {
            return;
        }
        let (tx, ty) = (config.tiles_x, config.tiles_y);
        // OpenCV pads only when a side is not a whole number of tiles, and then pads both sides
        // by `tiles - size % tiles`: a side already divisible grows by a whole tile.
        let (ew, eh) = if w % tx == 0 && h % ty == 0 {
            (w, h)
        } else {
            (w + tx - w % tx, h + ty - h % ty)
        };
        let (tw, th) = (ew / tx, eh / ty);
        let area = tw * th;
        let clip = if config.clip_limit > 0.0 {
            ((config.clip_limit * area as f64 / 256.0) as usize).max(1)
        } else {
            0
        };
        let lut_scale = 255.0f32 / area as f32;
        for j in 0..ty {
            for i in 0..tx {
                // Tiles hold a few hundred pixels: one histogram, and every pass over its 256
                // bins free of branches, so that they vectorise.
                // Two histograms, for even and odd pixels, summed after: equal neighbours (a
                // smooth view has many) then do not wait on each other's increment.
                let (mut hist, mut odd) = ([0u32; 256], [0u32; 256]);
                let (x0, x1) = (i * tw, (i + 1) * tw);
                let inside = x1.min(w);
                for y in j * th..(j + 1) * th {
                    let sy = reflect101(y as isize, h);
                    let row = &src.data[sy * w..(sy + 1) * w];
                    let pixels = &row[x0.min(inside)..inside];
                    let mut pairs = pixels.chunks_exact(2);
                    for p in &mut pairs {
                        hist[usize::from(p[0])] += 1;
                        odd[usize::from(p[1])] += 1;
                    }
                    for &v in pairs.remainder() {
                        hist[usize::from(v)] += 1;
                    }
                    // Columns of the padding, reflected.
                    for x in x0.max(inside)..x1 {
                        hist[usize::from(row[reflect101(x as isize, w)])] += 1;
                    }
                }
                for (a, b) in hist.iter_mut().zip(odd) {
                    *a += b;
                }
                clip_and_accumulate(&mut hist, clip);
                let lut = &mut luts[j * tx + i];
                for (&c, out) in hist.iter().zip(lut.iter_mut()) {
                    *out = rounded_level_reference(c as f32 * lut_scale);
                }
            }
        }
        let (inv_tw, inv_th) = (1.0f32 / tw as f32, 1.0f32 / th as f32);
        // OpenCV's tile coordinates in f32; the weights then in 1/2048, so that the blend is
        // integer: it differs from OpenCV's float blend by less than 0.12 of a level before
        // rounding, hence by at most one level after it (tests/opencv.rs counts how often).
        let tile = |f: f32, n: usize| -> (usize, usize, u32) {
            let f1 = f.floor();
            let a = f - f1;
            let t1 = f1 as isize;
            (
                (t1.max(0) as usize).min(n - 1),
                ((t1 + 1).max(0) as usize).min(n - 1),
                (a * ONE as f32).round() as u32,
            )
        };
        let columns: Vec<_> = (0..w).map(|x| tile(x as f32 * inv_tw - 0.5, tx)).collect();
        let rows: Vec<_> = (0..h).map(|y| tile(y as f32 * inv_th - 0.5, ty)).collect();
        for (y, &(ty1, ty2, ya)) in rows.iter().enumerate() {
            let (upper, lower) = (&luts[ty1 * tx..][..tx], &luts[ty2 * tx..][..tx]);
            let row = &src.data[y * w..(y + 1) * w];
            let out = &mut dst.data[y * w..(y + 1) * w];
            for ((&v, o), &(tx1, tx2, xa)) in row.iter().zip(out.iter_mut()).zip(&columns) {
                let v = usize::from(v);
                let l = |lut: &[u8; 256]| u32::from(lut[v]);
                // `min` tells the compiler the index is in the row: no bounds check a pixel.
                let (tx1, tx2) = (tx1.min(tx - 1), tx2.min(tx - 1));
                let top = l(&upper[tx1]) * (ONE - xa) + l(&upper[tx2]) * xa;
                let bottom = l(&lower[tx1]) * (ONE - xa) + l(&lower[tx2]) * xa;
                // At most 255 * 2^22 < 2^30.
                *o = ((top * (ONE - ya) + bottom * ya + HALF) >> (2 * SHIFT)) as u8;
            }
        }
    }

    /// A grey image of `w x h` from a xorshift stream: every level, no two neighbours alike.
    fn noise(w: usize, h: usize, seed: u32) -> Gray {
        let mut state = seed | 1;
        let data = (0..w * h)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                (state >> 24) as u8
            })
            .collect();
        Gray {
            width: w,
            height: h,
            data,
        }
    }

    /// One [`Clahe`] (its tables and layout reused, as in the pipeline) against the reference
    /// on every image in turn, byte for byte: serial and on a pool of 3 threads
    /// ([`Clahe::apply_parallel`]), each with every instruction set this CPU runs.
    fn assert_as_reference(config: ClaheConfig, images: &[Gray]) {
        for isa in Isa::all() {
            let (mut fast, mut parallel) = (Clahe::new(config), Clahe::new(config));
            fast.set_isa(isa);
            parallel.set_isa(isa);
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(3)
                .build()
                .expect("pool");
            for img in images {
                let (mut a, mut b, mut c) = (Gray::default(), Gray::default(), Gray::default());
                fast.apply(img, &mut a);
                pool.install(|| parallel.apply_parallel(img, &mut c));
                assert!(
                    a == c,
                    "parallel, {}x{} with {config:?}, {isa:?}",
                    img.width,
                    img.height
                );
                apply_reference(fast.config, img, &mut b);
                assert_eq!((a.width, a.height), (img.width, img.height));
                let differ = a.data.iter().zip(&b.data).filter(|(x, y)| x != y).count();
                assert_eq!(
                    (differ, a.data.len()),
                    (0, b.data.len()),
                    "{}x{} with {config:?}, {isa:?}",
                    img.width,
                    img.height
                );
            }
        }
    }

    /// Odd sizes (smaller than the tiles, one row or column, not a whole number of tiles,
    /// empty), flat and noisy images, every clip regime and tile count from 1 to the most:
    /// the fast path gives the reference's bytes, also when one size follows another.
    #[test]
    fn the_fast_path_gives_the_reference_bytes_on_synthetic_images() {
        let sizes = [
            (100, 200),
            (97, 61),
            (320, 240),
            (1, 1),
            (1, 9),
            (9, 1),
            (5, 3),
            (64, 64),
            (0, 0),
            (0, 7),
            (7, 0),
            (130, 70),
            (100, 200),
        ];
        let mut images: Vec<Gray> = sizes
            .iter()
            .enumerate()
            .map(|(k, &(w, h))| noise(w, h, 7919 * k as u32 + 1))
            .collect();
        // Flat, and a narrow band of levels (clipping spreads much excess).
        images.push(Gray::new(64, 48));
        images.push(Gray {
            width: 80,
            height: 60,
            data: (0..4800).map(|k| 100 + (k % 3) as u8).collect(),
        });
        for (clip_limit, tiles_x, tiles_y) in [
            (2.0, 8, 8),
            (0.0, 8, 8),
            (40.0, 8, 8),
            (256.0, 3, 5),
            (4.0, 4, 6),
            (2.0, 1, 1),
            (2.0, MAX_TILES, MAX_TILES),
            (1.5, 7, 2),
        ] {
            let config = ClaheConfig {
                clip_limit,
                tiles_x,
                tiles_y,
            };
            assert_as_reference(config, &images);
        }
    }

    /// Real photographs of the repository's test data (CULane, TuSimple, Udacity frames), each
    /// colour channel in turn as a grey image at full size: the fast path gives the
    /// reference's bytes.
    #[test]
    fn the_fast_path_gives_the_reference_bytes_on_real_frames() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/lanes/");
        let mut images = Vec::new();
        for file in [
            "culane-seq/00000.jpg",
            "culane-seq/01230.jpg",
            "udacity/test_images/straight_lines1.jpg",
            "tusimple/clips/0313-1/8260/20.jpg",
        ] {
            let rgb = crate::image::Rgb::load(std::path::Path::new(&format!("{dir}{file}")))
                .expect("test frame");
            for ch in 0..3 {
                images.push(Gray {
                    width: rgb.width,
                    height: rgb.height,
                    data: rgb.data.iter().skip(ch).step_by(3).copied().collect(),
                });
            }
        }
        assert_as_reference(ClaheConfig::default(), &images);
        assert_as_reference(
            ClaheConfig {
                clip_limit: 40.0,
                tiles_x: 5,
                tiles_y: 3,
            },
            &images,
        );
    }

    /// [`rounded_level`] as first written (an integer clamp), the reference's rounding.
    fn rounded_level_reference(x: f32) -> u8 {
        const TWO_23: f32 = 8_388_608.0;
        ((x.max(0.0) + TWO_23).to_bits() & 0x007F_FFFF).min(255) as u8
    }

    /// The float clamp gives the integer clamp's level for every float from -2 to 300 in
    /// steps of 2^-12 and each one's neighbours (halves, and a table entry's largest value,
    /// 255, included).
    #[test]
    fn the_float_clamp_rounds_as_the_integer_clamp() {
        for k in -8192..=1_228_800 {
            let x = k as f32 / 4096.0;
            for x in [x, x.next_up(), x.next_down(), f32::NAN] {
                assert_eq!(rounded_level(x), rounded_level_reference(x), "{x}");
            }
        }
    }

    #[test]
    fn levels_are_rounded_half_to_even_like_opencv_and_clamped() {
        for (x, r) in [
            (0.5, 0),
            (1.5, 2),
            (2.5, 2),
            (254.5, 254),
            (255.5, 255),
            (3.49, 3),
            (3.51, 4),
            (300.0, 255),
            (-0.2, 0),
        ] {
            assert_eq!(rounded_level(x), r, "{x}");
        }
        for k in 0..=2600 {
            let x = k as f32 * 0.1;
            let want = x.round_ties_even().clamp(0.0, 255.0) as u8;
            assert_eq!(rounded_level(x), want, "{x}");
        }
    }

    #[test]
    fn reflect_101_indices() {
        assert_eq!(reflect101(5, 5), 3);
        assert_eq!(reflect101(6, 5), 2);
        assert_eq!(reflect101(-1, 5), 1);
        assert_eq!(reflect101(3, 1), 0);
    }

    #[test]
    fn a_flat_image_stays_flat() {
        let mut c = Clahe::new(ClaheConfig::default());
        let src = Gray {
            width: 64,
            height: 64,
            data: vec![100; 64 * 64],
        };
        let mut dst = Gray::default();
        c.apply(&src, &mut dst);
        let first = dst.data[0];
        assert!(dst.data.iter().all(|&v| v == first));
    }

    #[test]
    fn contrast_is_stretched_within_the_clip_limit() {
        // A dim, low-contrast image: CLAHE widens its range.
        let src = Gray {
            width: 80,
            height: 80,
            data: (0..6400).map(|k| 100 + ((k * 7919) % 11) as u8).collect(),
        };
        let mut dst = Gray::default();
        Clahe::new(ClaheConfig {
            clip_limit: 40.0,
            tiles_x: 4,
            tiles_y: 4,
        })
        .apply(&src, &mut dst);
        let (lo, hi) = dst
            .data
            .iter()
            .fold((255u8, 0u8), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(hi - lo > 100, "{lo}..{hi}");
    }
}
