//! Appearance shifts of a labelled frame: what a night drive or another camera changes in the
//! picture while the road, and so the labels, stay the same (issue 13). Each is deterministic:
//! the noise is drawn from a generator seeded by the frame's number and the shift.

use lane_vision::image::Rgb;

/// One change of a frame's appearance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shift {
    /// The frame as it is.
    None,
    /// A night proxy: values (0..1) raised to `gamma`, scaled by `scale` at the bottom row
    /// and by `scale * (1 - falloff)` at the top (headlights light the near road most, the
    /// brightness falling with the square of the height in the image), then sensor noise of
    /// `read_noise` grey levels plus shot noise whose variance is `shot_gain` times the level,
    /// each channel drawn alone; optionally a 3x3 binomial blur first (a softer lens, a
    /// longer exposure).
    Night {
        /// Exponent on values in 0..1 (above 1 darkens the mid-tones most).
        gamma: f64,
        /// Brightness scale at the image's bottom row.
        scale: f64,
        /// Share of the brightness lost from the bottom row to the top.
        falloff: f64,
        /// Standard deviation of the signal-independent noise, grey levels.
        read_noise: f64,
        /// Shot noise: variance per grey level of signal.
        shot_gain: f64,
        /// Blur with [1 2 1]/4 each way before darkening.
        blur: bool,
    },
    /// Every value times `gain`, clipped at 255: an over- (gain > 1) or under-exposure.
    Exposure {
        /// Factor on every value.
        gain: f64,
    },
    /// Contrast about mid grey (128) times `factor` (haze, a dirty windscreen, a flat
    /// camera curve).
    Contrast {
        /// Factor on each value's distance from 128.
        factor: f64,
    },
    /// A white balance change: red, green and blue times their factors, clipped at 255
    /// (sodium or tungsten street light warms it, shade or another camera cools it).
    Cast {
        /// Factors on red, green and blue.
        rgb: [f64; 3],
    },
}

/// The night proxy of issue 13: the picture at 0.35 of its values at the bottom row, 0.175 at
/// the top (0.2-0.3 over the rows scored), a gamma of 1.3, noise of 2 grey levels plus shot
/// noise (4 levels at a level of 50).
pub const NIGHT: Shift = Shift::Night {
    gamma: 1.3,
    scale: 0.35,
    falloff: 0.5,
    read_noise: 2.0,
    shot_gain: 0.25,
    blur: false,
};

/// [`NIGHT`] through a softer lens.
pub const NIGHT_BLUR: Shift = Shift::Night {
    gamma: 1.3,
    scale: 0.35,
    falloff: 0.5,
    read_noise: 2.0,
    shot_gain: 0.25,
    blur: true,
};

/// A darker night: 0.2 at the bottom row, more noise (3 levels, 4.6 at a level of 30).
pub const NIGHT_DARK: Shift = Shift::Night {
    gamma: 1.3,
    scale: 0.2,
    falloff: 0.5,
    read_noise: 3.0,
    shot_gain: 0.4,
    blur: true,
};

/// The shifts of the table in docs/lane-vision.md, with their names.
pub const SHIFTS: [(&str, Shift); 10] = [
    ("none", Shift::None),
    ("night", NIGHT),
    ("night + blur", NIGHT_BLUR),
    ("dark night + blur", NIGHT_DARK),
    ("under-exposed x0.5", Shift::Exposure { gain: 0.5 }),
    ("over-exposed x1.4", Shift::Exposure { gain: 1.4 }),
    ("over-exposed x1.8", Shift::Exposure { gain: 1.8 }),
    ("contrast x0.5", Shift::Contrast { factor: 0.5 }),
    (
        "warm cast (1.15, 1, 0.7)",
        Shift::Cast {
            rgb: [1.15, 1.0, 0.7],
        },
    ),
    (
        "cool cast (0.8, 1, 1.2)",
        Shift::Cast {
            rgb: [0.8, 1.0, 1.2],
        },
    ),
];

/// SplitMix64: a small generator whose stream depends only on its seed.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce5_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Near-normal with unit variance: the sum of four 16-bit uniforms of one draw, centred
    /// and scaled.
    fn normal(&mut self) -> f64 {
        let z = self.next();
        let sum: u64 = (0..4).map(|k| (z >> (16 * k)) & 0xffff).sum();
        (sum as f64 / 65536.0 - 2.0) * 3.0_f64.sqrt()
    }
}

fn to_u8(v: f64) -> u8 {
    v.round().clamp(0.0, 255.0) as u8
}

/// 3x3 binomial blur, edges repeated.
fn blur(img: &mut Rgb) {
    let (w, h) = (img.width, img.height);
    let src = img.data.clone();
    let at = |x: usize, y: usize, c: usize| u32::from(src[(y * w + x) * 3 + c]);
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                let mut sum = 0;
                for (dy, wy) in [(-1isize, 1u32), (0, 2), (1, 1)] {
                    for (dx, wx) in [(-1isize, 1u32), (0, 2), (1, 1)] {
                        let yy = (y as isize + dy).clamp(0, h as isize - 1) as usize;
                        let xx = (x as isize + dx).clamp(0, w as isize - 1) as usize;
                        sum += wy * wx * at(xx, yy, c);
                    }
                }
                img.data[(y * w + x) * 3 + c] = ((sum + 8) / 16) as u8;
            }
        }
    }
}

/// Applies `shift` to `img`; `seed` (the frame's number) and the shift fix the noise.
pub fn apply(shift: Shift, img: &mut Rgb, seed: u64) {
    match shift {
        Shift::None => {}
        Shift::Night {
            gamma,
            scale,
            falloff,
            read_noise,
            shot_gain,
            blur: soft,
        } => {
            if soft {
                blur(img);
            }
            let mut rng = SplitMix(seed.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ 0x006e_6967_6874);
            let (w, h) = (img.width, img.height);
            let curve: Vec<f64> = (0..256)
                .map(|v| 255.0 * (f64::from(v) / 255.0).powf(gamma))
                .collect();
            for y in 0..h {
                let t = y as f64 / (h.max(2) - 1) as f64;
                let light = scale * (1.0 - falloff * (1.0 - t * t));
                // Each value's level in this row and its noise's standard deviation.
                let level: Vec<(f64, f64)> = curve
                    .iter()
                    .map(|c| {
                        let l = c * light;
                        (l, (read_noise * read_noise + shot_gain * l).sqrt())
                    })
                    .collect();
                for v in &mut img.data[y * w * 3..(y + 1) * w * 3] {
                    let (l, sigma) = level[usize::from(*v)];
                    *v = to_u8(l + sigma * rng.normal());
                }
            }
        }
        Shift::Exposure { gain } => {
            for v in &mut img.data {
                *v = to_u8(f64::from(*v) * gain);
            }
        }
        Shift::Contrast { factor } => {
            for v in &mut img.data {
                *v = to_u8(128.0 + (f64::from(*v) - 128.0) * factor);
            }
        }
        Shift::Cast { rgb } => {
            for px in img.data.chunks_exact_mut(3) {
                for (v, k) in px.iter_mut().zip(rgb) {
                    *v = to_u8(f64::from(*v) * k);
                }
            }
        }
    }
}

/// Mean value of the rows from `from` to `to` (exclusive) over all channels: what a shift
/// leaves of the picture's brightness there.
pub fn mean_level(img: &Rgb, from: usize, to: usize) -> f64 {
    let rows = &img.data[from * img.width * 3..to.min(img.height) * img.width * 3];
    rows.iter().map(|&v| f64::from(v)).sum::<f64>() / rows.len().max(1) as f64
}
