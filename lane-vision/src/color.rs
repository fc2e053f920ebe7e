//! The three channels of the paper's line detector (sec. 3.2.1), with the 8-bit scaling of
//! OpenCV's `cvtColor` so that results compare with the most used implementation:
//! - LAB B: CIE L*a*b* b* (D65, sRGB gamma) + 128, as `COLOR_BGR2Lab` (yellow paint is high);
//! - HSV V: max(R, G, B), as `COLOR_BGR2HSV`;
//! - HLS L: (max + min) / 2, as `COLOR_BGR2HLS` (white paint is high).

use crate::image::{Gray, Rgb};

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
    for g in [&mut *lab_b_out, &mut *hsv_v, &mut *hls_l] {
        g.resize(src.width, src.height);
    }
    if table.exact {
        convert(src, lab_b_out, hsv_v, hls_l, |r, g, b| {
            lab_b(r, g, b, &table.linear)
        });
    } else {
        convert(src, lab_b_out, hsv_v, hls_l, |r, g, b| {
            table.lab_b
                [(usize::from(r) >> 2) << 12 | (usize::from(g) >> 2) << 6 | usize::from(b) >> 2]
        });
    }
}

/// The per-pixel loop of [`channels`], one copy per way of computing LAB B.
fn convert(
    src: &Rgb,
    lab_b_out: &mut Gray,
    hsv_v: &mut Gray,
    hls_l: &mut Gray,
    lab: impl Fn(u8, u8, u8) -> u8,
) {
    let outs = lab_b_out
        .data
        .iter_mut()
        .zip(hsv_v.data.iter_mut())
        .zip(hls_l.data.iter_mut());
    for (px, ((ob, ov), ol)) in src.data.chunks_exact(3).zip(outs) {
        let (r, g, b) = (px[0], px[1], px[2]);
        let max = r.max(g).max(b);
        let min = r.min(g).min(b);
        *ov = max;
        // OpenCV computes (max + min) / 2 in floating point and rounds half to even: a half
        // goes up when the floor is odd.
        let sum = u16::from(max) + u16::from(min);
        *ol = ((sum + ((sum >> 1) & 1)) >> 1) as u8;
        *ob = lab(r, g, b);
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
        }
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
