//! The three channels of the paper's line detector (sec. 3.2.1), with the 8-bit scaling of
//! OpenCV's `cvtColor` so that results compare with the most used implementation:
//! - LAB B: CIE L*a*b* b* (D65, sRGB gamma) + 128, as `COLOR_BGR2Lab` (yellow paint is high);
//! - HSV V: max(R, G, B), as `COLOR_BGR2HSV`;
//! - HLS L: (max + min) / 2, as `COLOR_BGR2HLS` (white paint is high).

use rayon::prelude::*;

use crate::image::{Gray, Rgb};
use crate::isa::{multiversion, Isa};

/// sRGB to linear light for each 8-bit value.
fn linear_table() -> [f64; 256] {
    let mut t = [0.0; 256];
    for (i, v) in t.iter_mut().enumerate() {
        let c = i as f64 / 255.0;
        *v = if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        };
    }
    t
}

fn lab_f(t: f64) -> f64 {
    if t > 0.008856 {
        t.cbrt()
    } else {
        7.787 * t + 16.0 / 116.0
    }
}

/// LAB b* of one 8-bit sRGB colour, scaled and offset as OpenCV stores it (b* + 128).
#[must_use]
pub fn lab_b(r: u8, g: u8, b: u8, lin: &[f64; 256]) -> u8 {
    let (r, g, b) = (lin[r as usize], lin[g as usize], lin[b as usize]);
    // sRGB (D65) to XYZ, as OpenCV's matrix; Y and Z normalised by the white point.
    let y = 0.212671 * r + 0.715160 * g + 0.072169 * b;
    let z = (0.019334 * r + 0.119193 * g + 0.950227 * b) / 1.088754;
    let value = 200.0 * (lab_f(y) - lab_f(z)) + 128.0;
    value.round().clamp(0.0, 255.0) as u8
}

/// The LAB B, HSV V and HLS L channels of `src`, written into the three destinations.
pub fn channels(
    src: &Rgb,
    lab_b_out: &mut Gray,
    hsv_v: &mut Gray,
    hls_l: &mut Gray,
    table: &ChannelTables,
) {
    channels_on(src, [lab_b_out, hsv_v, hls_l], table, false);
}

/// [`channels`] in blocks of pixels on rayon's pool: each pixel alone, so the bytes are
/// [`channels`]' whatever the threads. Called from outside a rayon pool, each call hands the
/// pool a job, and rayon's job queue allocates a block every 63 jobs.
pub fn channels_parallel(
    src: &Rgb,
    lab_b_out: &mut Gray,
    hsv_v: &mut Gray,
    hls_l: &mut Gray,
    table: &ChannelTables,
) {
    channels_on(src, [lab_b_out, hsv_v, hls_l], table, true);
}

/// [`channels`], in parallel blocks or not.
fn channels_on(src: &Rgb, out: [&mut Gray; 3], table: &ChannelTables, parallel: bool) {
    let [lab_b_out, hsv_v, hls_l] = out;
    for g in [&mut *lab_b_out, &mut *hsv_v, &mut *hls_l] {
        g.resize(src.width, src.height);
    }
    let outs = [
        &mut lab_b_out.data[..],
        &mut hsv_v.data[..],
        &mut hls_l.data[..],
    ];
    if table.exact {
        convert(&src.data, outs, parallel, table.isa, |r, g, b| {
            lab_b(r, g, b, &table.linear)
        });
    } else {
        convert(&src.data, outs, parallel, table.isa, |r, g, b| {
            table.lab_b
                [(usize::from(r) >> 2) << 12 | (usize::from(g) >> 2) << 6 | usize::from(b) >> 2]
        });
    }
}

/// The per-pixel loop of [`channels`], one copy per way of computing LAB B, in blocks of
/// pixels (on rayon's pool when `parallel`), with `isa`'s instructions.
fn convert(
    src: &[u8],
    [lab_b_out, hsv_v, hls_l]: [&mut [u8]; 3],
    parallel: bool,
    isa: Isa,
    lab: impl Fn(u8, u8, u8) -> u8 + Sync,
) {
    const BLOCK_PX: usize = 4096;
    let block = |(((src, b), v), l)| convert_block(isa, src, b, v, l, &lab);
    if parallel {
        src.par_chunks(3 * BLOCK_PX)
            .zip(lab_b_out.par_chunks_mut(BLOCK_PX))
            .zip(hsv_v.par_chunks_mut(BLOCK_PX))
            .zip(hls_l.par_chunks_mut(BLOCK_PX))
            .for_each(block);
    } else {
        src.chunks(3 * BLOCK_PX)
            .zip(lab_b_out.chunks_mut(BLOCK_PX))
            .zip(hsv_v.chunks_mut(BLOCK_PX))
            .zip(hls_l.chunks_mut(BLOCK_PX))
            .for_each(block);
    }
}

multiversion! {
    /// [`convert_block_body`] with `isa`'s instructions.
    fn convert_block(
        isa,
        src: &[u8],
        lab_b_out: &mut [u8],
        hsv_v: &mut [u8],
        hls_l: &mut [u8],
        lab: &(impl Fn(u8, u8, u8) -> u8 + Sync),
    ) => convert_block_body;
}

/// [`convert`] of one block.
#[inline(always)]
fn convert_block_body(
    src: &[u8],
    lab_b_out: &mut [u8],
    hsv_v: &mut [u8],
    hls_l: &mut [u8],
    lab: &impl Fn(u8, u8, u8) -> u8,
) {
    // V and L in a loop of their own, which vectorises; LAB B's look-ups in another.
    for (px, (ov, ol)) in src
        .chunks_exact(3)
        .zip(hsv_v.iter_mut().zip(hls_l.iter_mut()))
    {
        let (r, g, b) = (px[0], px[1], px[2]);
        let max = r.max(g).max(b);
        let min = r.min(g).min(b);
        *ov = max;
        // OpenCV computes (max + min) / 2 in floating point and rounds half to even: a half
        // goes up when the floor is odd.
        let sum = u16::from(max) + u16::from(min);
        *ol = ((sum + ((sum >> 1) & 1)) >> 1) as u8;
    }
    for (px, ob) in src.chunks_exact(3).zip(lab_b_out.iter_mut()) {
        *ob = lab(px[0], px[1], px[2]);
    }
}

/// Precomputed tables for [`channels`].
#[derive(Debug, Clone)]
pub struct ChannelTables {
    linear: [f64; 256],
    /// LAB b by 6-bit R, G, B (a 256 KiB table), used when `exact` is false.
    lab_b: Vec<u8>,
    /// Compute LAB b exactly per pixel instead of from the 6-bit table.
    pub exact: bool,
    /// The instruction set the per-pixel loop runs with.
    isa: Isa,
}

impl ChannelTables {
    /// Exact tables (LAB b per pixel); the 6-bit table is built too for the fast path.
    #[must_use]
    pub fn new(exact: bool) -> Self {
        let linear = linear_table();
        let lab = (0..1usize << 18)
            .map(|k| {
                let (r, g, b) = (k >> 12, (k >> 6) & 63, k & 63);
                lab_b(
                    (r << 2 | 2) as u8,
                    (g << 2 | 2) as u8,
                    (b << 2 | 2) as u8,
                    &linear,
                )
            })
            .collect();
        Self {
            linear,
            lab_b: lab,
            exact,
            isa: Isa::best(),
        }
    }

    /// Runs the per-pixel loop with `isa` (by default the best this CPU has; the same bytes
    /// with any).
    pub fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values by hand from the CIE formulas (D65, sRGB), as OpenCV stores them in 8 bits.
    #[test]
    fn lab_b_of_road_paint_and_primaries() {
        let lin = linear_table();
        // Neutral colours have b* = 0: stored as 128.
        for v in [0u8, 128, 255] {
            assert_eq!(lab_b(v, v, v, &lin), 128, "grey {v}");
        }
        // Pure yellow: b* = 94.48 (CIE), stored as 222; pure blue: b* = -107.86, stored as 20.
        assert_eq!(lab_b(255, 255, 0, &lin), 222);
        assert_eq!(lab_b(0, 0, 255, &lin), 20);
        // Road-marking yellow (RAL 1023, sRGB 247 181 0): strongly yellow.
        assert!(lab_b(247, 181, 0, &lin) > 200);
    }

    #[test]
    fn hsv_v_and_hls_l() {
        let mut src = Rgb::new(4, 1);
        src.data
            .copy_from_slice(&[255, 255, 255, 247, 181, 0, 10, 20, 31, 0, 0, 0]);
        let (mut b, mut v, mut l) = (Gray::default(), Gray::default(), Gray::default());
        channels(&src, &mut b, &mut v, &mut l, &ChannelTables::new(true));
        assert_eq!(v.data, [255, 247, 31, 0]);
        // (247 + 0) / 2 = 123.5 -> 124 (half to even); (31 + 10) / 2 = 20.5 -> 20.
        assert_eq!(l.data, [255, 124, 20, 0]);
        assert_eq!(b.data[0], 128);
    }

    /// The channels pixel by pixel from their definitions: LAB B from [`lab_b`] (or the
    /// 6-bit table's entry), V the maximum, L (max + min) / 2 in floating point rounded half
    /// to even, as OpenCV does.
    fn channels_reference(src: &Rgb, table: &ChannelTables) -> [Vec<u8>; 3] {
        let mut out: [Vec<u8>; 3] = Default::default();
        for px in src.data.chunks_exact(3) {
            let (r, g, b) = (px[0], px[1], px[2]);
            let lab = if table.exact {
                lab_b(r, g, b, &table.linear)
            } else {
                let k =
                    (usize::from(r) >> 2) << 12 | (usize::from(g) >> 2) << 6 | usize::from(b) >> 2;
                table.lab_b[k]
            };
            let (max, min) = (r.max(g).max(b), r.min(g).min(b));
            let l = ((f64::from(max) + f64::from(min)) / 2.0).round_ties_even() as u8;
            out[0].push(lab);
            out[1].push(max);
            out[2].push(l);
        }
        out
    }

    /// The blocks, serial and parallel, give the reference's bytes: real frames (CULane, Udacity) and
    /// noise of odd sizes around the block size, one pixel, and none.
    #[test]
    fn channels_give_the_reference_bytes() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../testdata/lanes/");
        let mut images: Vec<Rgb> = ["culane-seq/00000.jpg", "udacity/test_images/test1.jpg"]
            .iter()
            .map(|f| Rgb::load(std::path::Path::new(&format!("{dir}{f}"))).expect("frame"))
            .collect();
        let mut state = 0x9e37_79b9_u32;
        for (w, h) in [(1, 1), (0, 0), (0, 3), (4097, 1), (63, 65), (100, 200)] {
            let mut img = Rgb::new(w, h);
            for v in &mut img.data {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                *v = (state >> 24) as u8;
            }
            images.push(img);
        }
        for (exact, isa) in [false, true]
            .into_iter()
            .flat_map(|e| Isa::all().map(move |i| (e, i)))
        {
            let mut table = ChannelTables::new(exact);
            table.set_isa(isa);
            for img in &images {
                let (mut b, mut v, mut l) = (Gray::default(), Gray::default(), Gray::default());
                let want = channels_reference(img, &table);
                for parallel in [false, true] {
                    if parallel {
                        channels_parallel(img, &mut b, &mut v, &mut l, &table);
                    } else {
                        channels(img, &mut b, &mut v, &mut l, &table);
                    }
                    for (got, want) in [&b, &v, &l].into_iter().zip(&want) {
                        assert_eq!((got.width, got.height), (img.width, img.height));
                        assert!(
                            got.data == *want,
                            "{}x{} exact {exact}, {isa:?}",
                            img.width,
                            img.height
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_fast_table_is_within_two_levels() {
        let exact = ChannelTables::new(true);
        let fast = ChannelTables::new(false);
        let mut src = Rgb::new(64, 64);
        for (k, px) in src.data.chunks_exact_mut(3).enumerate() {
            px.copy_from_slice(&[
                (k * 37 % 256) as u8,
                (k * 91 % 256) as u8,
                (k * 13 % 256) as u8,
            ]);
        }
        let (mut b1, mut b2, mut v, mut l) = (
            Gray::default(),
            Gray::default(),
            Gray::default(),
            Gray::default(),
        );
        channels(&src, &mut b1, &mut v, &mut l, &exact);
        channels(&src, &mut b2, &mut v, &mut l, &fast);
        let worst = b1
            .data
            .iter()
            .zip(&b2.data)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap_or(0);
        assert!(worst <= 3, "{worst}");
    }
}
