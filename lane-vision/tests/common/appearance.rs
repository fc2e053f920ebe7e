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

/// How [`night_traffic`] lights a frame: the cars' tail lights and their streaks on the road,
/// and street lamps' pools of light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Traffic {
    /// Chance of a car ahead in the ego lane, and in each lane beside it.
    pub car_chance: [f64; 3],
    /// How far down the image a tail light's streak on the road runs, in multiples of the
    /// light's height above the road (1: the mirror image only, a dry road; 3-5: wet).
    pub streak: f64,
    /// The streak's brightness at its top, as a share of the light's.
    pub streak_level: f64,
    /// Brightness a street lamp's pool adds at its centre, as a share of the frame's own value
    /// (before the night darkening).
    pub pool_gain: f64,
    /// Which draw of the cars and lamps (0: the one the settings were chosen on; others give
    /// other places for the same frames).
    pub variant: u64,
    /// The brightness of each street lamp's white streak on a wet road at its top, as a share
    /// of a saturated white (0: none).
    pub lamp_streaks: f64,
}

/// Cars ahead on a wet road: a car ahead in half the frames, one beside in each lane in 0.35
/// of them, streaks three times the lights' height, lamps every 25 m on the left.
pub const WET_TRAFFIC: Traffic = Traffic {
    car_chance: [0.5, 0.35, 0.35],
    streak: 3.0,
    streak_level: 0.6,
    pool_gain: 1.0,
    variant: 0,
    lamp_streaks: 0.0,
};

/// [`WET_TRAFFIC`] with the street lamps' white streaks too (0.5 of white at their top).
pub const WET_LAMPS: Traffic = Traffic {
    lamp_streaks: 0.5,
    ..WET_TRAFFIC
};

/// Cars ahead on a dry road: as [`WET_TRAFFIC`], but each light's mirror image is short and
/// faint (its height long, 0.15 of the light).
pub const DRY_TRAFFIC: Traffic = Traffic {
    streak: 1.0,
    streak_level: 0.15,
    ..WET_TRAFFIC
};

/// A night drive in traffic: the frame lit by street lamps in pools (every 25 m, centred 5 m
/// left of the lane's centre, a normal of 4 m along the road and 8 m across), then [`NIGHT`],
/// then tail lights added: each car ahead (a lane's width apart, 8-40 m away,
/// `traffic.car_chance` per lane) shows two red lights 1.5 m apart, 0.9 m above the road,
/// 0.18 m across, saturated at their centre with a glare twice as wide, and
/// below each light its streak on the road, down the image to `traffic.streak` times the
/// light's height, fading to nothing. The geometry is `camera`'s (the lane centred on its
/// ground origin, a vertical metre as many pixels as a lateral one at the same distance:
/// a pinhole without roll), so the lights are where that camera would see them.
pub fn night_traffic(img: &mut Rgb, camera: &lane_vision::Camera, traffic: Traffic, seed: u64) {
    let salt = traffic.variant.wrapping_mul(0x1234_5678_9abc_def1);
    let mut rng = SplitMix(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0x0074_7261_6666 ^ salt);
    let mut uniform = || (rng.next() >> 11) as f64 / (1u64 << 53) as f64;
    let (w, h) = (img.width, img.height);
    // Street lamps' pools, on the frame's own values (they light the road as daylight did).
    let phase = uniform() * 25.0;
    for y in 0..h {
        for x in 0..w {
            let Some((gx, gy)) = camera.pixel_to_ground(x as f64, y as f64) else {
                continue;
            };
            if !(0.0..200.0).contains(&gy) {
                continue;
            }
            let along = (gy - phase).rem_euclid(25.0);
            let d2 = (along.min(25.0 - along)).powi(2) + (gx + 5.0).powi(2) * 0.25;
            let gain = 1.0 + traffic.pool_gain * (-d2 / (2.0 * 16.0)).exp();
            for c in 0..3 {
                let v = &mut img.data[(y * w + x) * 3 + c];
                *v = to_u8(f64::from(*v) * gain);
            }
        }
    }
    apply(NIGHT, img, seed);
    let mut cars = Vec::new();
    for (lane, chance) in [0.0, -3.75, 3.75].into_iter().zip(traffic.car_chance) {
        if uniform() < chance {
            let x0 = lane + (uniform() - 0.5) * 0.6;
            let y0 = 8.0 + uniform() * 32.0;
            cars.push((x0, y0));
        }
    }
    // Light added to a pixel, clipped at 255.
    let mut add = |x: isize, y: isize, rgb: [f64; 3], level: f64| {
        if x < 0 || y < 0 || x as usize >= w || y as usize >= h {
            return;
        }
        let i = (y as usize * w + x as usize) * 3;
        for (c, k) in rgb.iter().enumerate() {
            img.data[i + c] = to_u8(f64::from(img.data[i + c]) + k * level);
        }
    };
    const RED: [f64; 3] = [255.0, 45.0, 30.0];
    const HOT: [f64; 3] = [255.0, 210.0, 190.0];
    for (x0, y0) in cars {
        for side in [-0.75, 0.75] {
            let (gx, gy) = (x0 + side, y0);
            let (Some((u, v)), Some((u1, _))) = (
                camera.ground_to_pixel(gx, gy),
                camera.ground_to_pixel(gx + 1.0, gy),
            ) else {
                continue;
            };
            let per_m = (u1 - u).abs();
            let r = (0.09 * per_m).max(1.0);
            let (lu, lv) = (u, v - 0.9 * per_m);
            // The light and its glare.
            let reach = (3.0 * r).ceil() as isize;
            for dy in -reach..=reach {
                for dx in -reach..=reach {
                    let d = ((dx * dx + dy * dy) as f64).sqrt() / r;
                    let (px, py) = (lu.round() as isize + dx, lv.round() as isize + dy);
                    if d < 0.6 {
                        add(px, py, HOT, 1.0);
                    }
                    add(px, py, RED, (-0.5 * (d / 1.0).powi(2)).exp());
                }
            }
            // The streak on the road, from the contact row down.
            let len = traffic.streak * 0.9 * per_m;
            for k in 0..len.ceil() as isize {
                let t = k as f64 / len.max(1.0);
                let level = traffic.streak_level * (1.0 - t);
                let half = (r * 1.5).ceil() as isize;
                for dx in -half..=half {
                    let f = (-0.5 * (dx as f64 / r).powi(2)).exp();
                    add(
                        u.round() as isize + dx,
                        v.round() as isize + k,
                        RED,
                        level * f,
                    );
                }
            }
        }
    }
    if traffic.lamp_streaks <= 0.0 {
        return;
    }
    // The lamps' white streaks: from each lamp's foot (5 m left, 15-60 m ahead) down the image
    // to its bottom, 0.3 m wide at the foot, fading to nothing.
    const WHITE: [f64; 3] = [255.0, 240.0, 215.0];
    let mut y0 = phase;
    while y0 < 60.0 {
        if y0 >= 15.0 {
            if let (Some((u, v)), Some((u1, _))) = (
                camera.ground_to_pixel(-5.0, y0),
                camera.ground_to_pixel(-4.0, y0),
            ) {
                let r = (0.15 * (u1 - u).abs()).max(1.0);
                let len = h as f64 - v;
                for k in 0..len.max(0.0).ceil() as isize {
                    let t = k as f64 / len.max(1.0);
                    let half = (r * 1.5).ceil() as isize;
                    for dx in -half..=half {
                        let f = (-0.5 * (dx as f64 / r).powi(2)).exp();
                        let level = traffic.lamp_streaks * (1.0 - t) * f;
                        add(
                            u.round() as isize + dx,
                            v.round() as isize + k,
                            WHITE,
                            level,
                        );
                    }
                }
            }
        }
        y0 += 25.0;
    }
}
