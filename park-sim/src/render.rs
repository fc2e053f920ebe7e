//! The camera renderer: for each pixel of the camera, the ray through it meets the ground at a
//! point given by the same camera model that lane-vision inverts (eqs 3-1/3-2), and that point
//! is shaded from the road model.
//!
//! Anti-aliasing is adaptive supersampling: a pixel whose ground footprint holds a paint edge,
//! a dash end, a shadow edge or the horizon is shaded at `samples x samples` points spread over
//! the pixel and averaged; the others (most of the asphalt) at their centre. The ground points
//! of every sample are fixed in the vehicle frame, so they are computed once per camera; a
//! frame only moves them to the world by the vehicle's pose.

use std::sync::atomic::{AtomicBool, AtomicU32, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use serde::{Deserialize, Serialize};

use lane_vision::image::Rgb;
use lane_vision::Camera;

use crate::track::{Track, TrackPoint};
use crate::within;
use lane_vision::span::{Problem, Seg};

/// A paint colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Paint {
    /// Road white.
    White,
    /// Road yellow.
    Yellow,
}

impl Paint {
    fn rgb(self) -> [f32; 3] {
        match self {
            Self::White => [228.0, 228.0, 222.0],
            Self::Yellow => [226.0, 182.0, 40.0],
        }
    }
}

/// Trees beside the road whose shadows fall across it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shadows {
    /// Trees per 100 m of road.
    pub per_100m: f64,
    /// Light taken away in a shadow, 0..1.
    pub darkness: f64,
}

/// Night: dark ambient light, the vehicle's headlights, more sensor noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Night {
    /// Ambient light as a fraction of daylight.
    pub ambient: f64,
    /// Headlight gain up to 5 m on the beam's axis, as a fraction of daylight (falling with
    /// the square of range beyond).
    pub headlight: f64,
    /// Half angle of the headlight cone, degrees.
    pub half_angle_deg: f64,
    /// Sensor noise added at night, grey levels (standard deviation).
    pub noise_sigma: f64,
}

impl Default for Night {
    /// A dark park lit by the shuttle's LEDs.
    fn default() -> Self {
        Self {
            ambient: 0.08,
            headlight: 0.9,
            half_angle_deg: 32.0,
            noise_sigma: 6.0,
        }
    }
}

/// How the scene looks: each item is a parameter of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Appearance {
    /// The edge lines' paint.
    pub edge_paint: Paint,
    /// The centre line's paint.
    pub centre_paint: Paint,
    /// A broken centre line: dash and gap lengths, metres (solid when absent).
    pub centre_dash_m: Option<(f64, f64)>,
    /// Fraction of the paint worn away, 0..1, in patches.
    pub wear: f64,
    /// Mean asphalt grey level (0..255).
    pub asphalt_grey: f64,
    /// Asphalt texture amplitude, grey levels.
    pub texture: f64,
    /// Tree shadows.
    pub shadows: Option<Shadows>,
    /// Night lighting.
    pub night: Option<Night>,
    /// Sensor noise, grey levels (standard deviation).
    pub noise_sigma: f64,
    /// Supersampling: `samples x samples` per pixel where an edge is in the footprint (1..=8).
    pub samples: u32,
    /// Seed of the texture, the trees and the sensor noise.
    pub seed: u64,
}

impl Default for Appearance {
    /// Day, white paint, fresh lines, textured asphalt, 2x2 supersampling.
    fn default() -> Self {
        Self {
            edge_paint: Paint::White,
            centre_paint: Paint::White,
            centre_dash_m: None,
            wear: 0.0,
            asphalt_grey: 88.0,
            texture: 14.0,
            shadows: None,
            night: None,
            noise_sigma: 2.0,
            samples: 2,
            seed: 1,
        }
    }
}

/// Most samples (camera pixels x `samples^2`) a renderer's tables may hold: 4096 x 4096, about
/// 128 MiB of ground points.
pub const MAX_RENDER_SAMPLES: usize = 16_777_216;

impl Appearance {
    /// Checks the numbers: wear and darkness in [0, 1], grey levels and noise in [0, 255],
    /// samples 1..=8, dashes and gaps of [0.01, 1000] m, at most 100 trees per 100 m, and a
    /// night of finite light (ambient and headlight in [0, 10]) with a cone of (0, 90) deg.
    /// Paths are relative to the appearance (`shadows.per_100m`).
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        within("wear", self.wear, 0.0, 1.0)?;
        within("asphalt_grey", self.asphalt_grey, 0.0, 255.0)?;
        within("texture", self.texture, 0.0, 255.0)?;
        within("noise_sigma", self.noise_sigma, 0.0, 255.0)?;
        if !(1..=8).contains(&self.samples) {
            return Err(Problem::new(
                vec![Seg::Field("samples")],
                format!("must be 1..=8, got {}", self.samples),
            ));
        }
        if let Some((dash, gap)) = self.centre_dash_m {
            for (k, v) in [dash, gap].into_iter().enumerate() {
                if !(0.01..=1000.0).contains(&v) {
                    return Err(Problem::new(
                        vec![Seg::Field("centre_dash_m"), Seg::Index(0), Seg::Index(k)],
                        format!("dash and gap must lie in [0.01, 1000] m, got {v}"),
                    ));
                }
            }
        }
        if let Some(sh) = self.shadows {
            let here = [Seg::Field("shadows")];
            // One tree a metre is a forest; more would only cost time.
            within("per_100m", sh.per_100m, 0.0, 100.0).map_err(|p| p.under(&here))?;
            within("darkness", sh.darkness, 0.0, 1.0).map_err(|p| p.under(&here))?;
        }
        if let Some(n) = self.night {
            let here = [Seg::Field("night")];
            within("ambient", n.ambient, 0.0, 10.0).map_err(|p| p.under(&here))?;
            within("headlight", n.headlight, 0.0, 10.0).map_err(|p| p.under(&here))?;
            within("noise_sigma", n.noise_sigma, 0.0, 255.0).map_err(|p| p.under(&here))?;
            if !(n.half_angle_deg > 0.0 && n.half_angle_deg < 90.0) {
                return Err(Problem::new(
                    vec![Seg::Field("night"), Seg::Field("half_angle_deg")],
                    format!("must lie in (0, 90) deg, got {}", n.half_angle_deg),
                ));
            }
        }
        Ok(())
    }

    /// [`Appearance::check`] as a message starting `appearance:`.
    ///
    /// # Errors
    /// A value out of its range, named.
    pub fn validate(&self) -> Result<(), String> {
        self.check().map_err(|p| format!("appearance: {p}"))
    }
}

/// A tree's shadow on the ground, in track coordinates.
#[derive(Debug, Clone, Copy)]
struct Blob {
    s: f32,
    d: f32,
    r: f32,
}

const TILE: usize = 256;
/// Texture tile cell, metres (the tile repeats every 256 cells).
const TILE_M: f32 = 0.025;
/// Shadow buckets along the track, metres.
const BUCKET_M: f64 = 4.0;
/// Width of a shadow's soft edge, metres.
const PENUMBRA_M: f32 = 0.35;

/// A camera renderer for one track and appearance, with every per-camera table precomputed.
#[derive(Debug, Clone)]
pub struct Renderer {
    width: usize,
    height: usize,
    /// Per pixel: centre sample ground point in the vehicle frame (x forward, y left), or NaN
    /// for sky; and the footprint radius, metres (infinite for a pixel across the horizon).
    centre: Vec<[f32; 3]>,
    /// Per pixel, `samples^2` ground points (NaN: sky).
    subsamples: Vec<[f32; 2]>,
    n_sub: usize,
    /// Per pixel, the light of the scene at the centre sample (1 by day).
    light: Vec<f32>,
    sky: Vec<[f32; 3]>,
    tile: Vec<f32>,
    /// The texture tile again, as a fixed-size array, for the fast path: indices masked to
    /// the tile need no bounds check.
    fine: Box<[f32; TILE * TILE]>,
    /// Per tile cell `(i, j)`, the four texels the blotches interpolate between (`(i, j)`,
    /// `(i + 1, j)`, `(i, j + 1)`, `(i + 1, j + 1)`, wrapped): one load instead of four.
    corners: Box<[[f32; 4]; TILE * TILE]>,
    blobs: Vec<Blob>,
    buckets: Vec<(u32, u32)>,
    /// The number of buckets, as a float (for the fast bucket test).
    n_buckets: f64,
    appearance: Appearance,
    track: Track,
    /// Lines: lateral centre, half width, and whether it is the centre line.
    lines: [(f32, f32, bool); 3],
    /// The road's edges (`±road_half`) and the lines' (`c ∓ hw`), for the edge test.
    edges: [f32; 8],
    road_half: f32,
    noise_sigma: f32,
    /// Whether anything drawn depends on the arc length (dashes, wear, shadows).
    needs_s: bool,
    /// The sensor noise of the frames started last by [`Renderer::draw_noise_ahead`].
    ahead: AheadSlot,
    /// The centre line is broken: its dash length and period, metres (always valid numbers,
    /// as the compiler may compute with them before testing `dashed`).
    dashed: bool,
    dash: (f64, f64),
}

/// `v.floor()` as an integer without a libm call (x86-64's baseline has no rounding
/// instruction); exact for |v| < 2^31.
fn floor(v: f32) -> i32 {
    let i = v as i32;
    i - i32::from(v < i as f32)
}

/// `s` modulo `period`, in [0, period). Written out because LLVM treats `%` on floats as free
/// to speculate: it hoisted a libm `fmod` (of an absent dash's garbage) out of its branch into
/// every pixel, a third of the frame's time.
fn phase(s: f64, period: f64) -> f64 {
    let q = s / period;
    let i = q as i64;
    let i = i - i64::from(q < i as f64);
    s - i as f64 * period
}

/// `v.floor()` for the bucket and wear cell indices, without a libm call; NaN stays NaN (so
/// every range test on it fails, as on the libm floor's NaN). Exact for |v| < 2^52.
fn floor64(v: f64) -> f64 {
    // NaN, infinities and huge values take libm's floor.
    if v.is_nan() || v.abs() >= 4.5e15 {
        return v.floor();
    }
    let i = v as i64;
    (i - i64::from(v < i as f64)) as f64
}

/// `a.hypot(b)` as glibc (2.35 and later) computes it: the exact squares summed in double
/// precision, its root rounded to single. Bit-equal to glibc's `hypotf` for finite inputs
/// (checked on 5e7 random pairs), without its call.
fn hypot(a: f32, b: f32) -> f32 {
    let (a, b) = (f64::from(a), f64::from(b));
    (a * a + b * b).sqrt() as f32
}

/// A texel index on the tile, for any cell (the tile repeats).
fn wrap(i: i32) -> usize {
    i.rem_euclid(TILE as i32) as usize
}

fn hash(mut x: u64) -> u64 {
    // splitmix64
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

fn unit(x: u64) -> f64 {
    (hash(x) >> 11) as f64 / (1u64 << 53) as f64
}

impl Renderer {
    /// Precomputes the tables for `camera` mounted `camera_ahead_m` ahead of the rear axle on
    /// the vehicle's centreline (the camera description's own `d`, `l` offsets are kept).
    ///
    /// # Errors
    /// An appearance out of range, or more than [`MAX_RENDER_SAMPLES`] samples.
    pub fn new(
        camera: &Camera,
        camera_ahead_m: f64,
        track: &Track,
        appearance: &Appearance,
    ) -> Result<Self, String> {
        appearance.validate()?;
        let (w, h) = camera.size();
        let (w, h) = (w as usize, h as usize);
        let n = appearance.samples as usize;
        if w * h * n * n > MAX_RENDER_SAMPLES {
            return Err(format!(
                "appearance: samples: {n}x{n} samples per pixel of a {w}x{h} camera: more than {MAX_RENDER_SAMPLES} samples"
            ));
        }
        // Camera W frame (x right, y forward) to vehicle frame (x forward, y left).
        let ground = |u: f64, v: f64| -> Option<[f32; 2]> {
            camera
                .pixel_to_ground(u, v)
                .map(|(x, y)| [(y + camera_ahead_m) as f32, (-x) as f32])
        };
        let mut centre = Vec::with_capacity(w * h);
        let mut subsamples = Vec::with_capacity(w * h * n * n);
        let mut light = Vec::with_capacity(w * h);
        let mut sky = Vec::with_capacity(h);
        let horizon = camera.horizon_row().unwrap_or(-1.0);
        for v in 0..h {
            let t = ((horizon - v as f64) / horizon.max(1.0)).clamp(0.0, 1.0) as f32;
            sky.push([200.0 - 70.0 * t, 214.0 - 50.0 * t, 232.0 - 20.0 * t]);
            for u in 0..w {
                let (uf, vf) = (u as f64, v as f64);
                let c = ground(uf, vf);
                let mut radius = 0.0f32;
                let mut skies = usize::from(c.is_none());
                for (du, dv) in [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)] {
                    match (ground(uf + du, vf + dv), c) {
                        (Some(p), Some(c)) => {
                            radius = radius.max((p[0] - c[0]).hypot(p[1] - c[1]));
                        }
                        (None, _) => skies += 1,
                        (Some(_), None) => {}
                    }
                }
                // Across the horizon: always supersampled; all sky: one colour.
                let footprint = match skies {
                    0 => radius,
                    5 => 0.0,
                    _ => f32::INFINITY,
                };
                centre.push(match c {
                    Some(p) => [p[0], p[1], footprint],
                    None => [f32::NAN, f32::NAN, footprint],
                });
                for j in 0..n {
                    for i in 0..n {
                        let du = (i as f64 + 0.5) / n as f64 - 0.5;
                        let dv = (j as f64 + 0.5) / n as f64 - 0.5;
                        subsamples.push(ground(uf + du, vf + dv).unwrap_or([f32::NAN; 2]));
                    }
                }
                light.push(match (appearance.night, c) {
                    (Some(night), Some(p)) => {
                        let range = p[0].hypot(p[1]).max(0.5);
                        let bearing = p[1].atan2(p[0]).abs().to_degrees();
                        let half = night.half_angle_deg as f32;
                        // A soft-edged cone, falling with the square of range past 5 m.
                        let cone =
                            (1.0 - ((bearing - 0.8 * half) / (0.4 * half)).clamp(0.0, 1.0)).powi(2);
                        // Full beam up to 5 m (as bright as daylight at most: the exposure), then
                        // falling with the square of range.
                        let fall = (25.0 / (range * range)).min(1.0);
                        night.ambient as f32 + night.headlight as f32 * cone * fall
                    }
                    (Some(night), None) => night.ambient as f32 * 0.5,
                    (None, _) => 1.0,
                });
            }
        }
        let mut tile = vec![0.0f32; TILE * TILE];
        for (k, t) in tile.iter_mut().enumerate() {
            *t = (unit(appearance.seed ^ (k as u64).wrapping_mul(0x1000_0001)) - 0.5) as f32;
        }
        // Blur once so that the grain is not single-texel white noise.
        let raw = tile.clone();
        for j in 0..TILE {
            for i in 0..TILE {
                let mut s = 0.0;
                for (di, dj) in [(0, 0), (1, 0), (0, 1), (TILE - 1, 0), (0, TILE - 1)] {
                    s += raw[((j + dj) % TILE) * TILE + (i + di) % TILE];
                }
                tile[j * TILE + i] = s * 0.6;
            }
        }
        // Built on the heap (a 1 MiB array on the stack would not fit a test thread's).
        let fine: Box<[f32; TILE * TILE]> = tile
            .clone()
            .into_boxed_slice()
            .try_into()
            .map_err(|_| "texture tile of the wrong size".to_string())?;
        let mut corners = Vec::with_capacity(TILE * TILE);
        for j in 0..TILE {
            for i in 0..TILE {
                let t = |di: usize, dj: usize| tile[((j + dj) % TILE) * TILE + (i + di) % TILE];
                corners.push([t(0, 0), t(1, 0), t(0, 1), t(1, 1)]);
            }
        }
        let corners: Box<[[f32; 4]; TILE * TILE]> = corners
            .into_boxed_slice()
            .try_into()
            .map_err(|_| "texture corners of the wrong size".to_string())?;
        let (blobs, buckets) = Self::trees(track, appearance);
        let lw = (track.config().line_width_m / 2.0) as f32;
        let edge = (track.config().road_width_m / 2.0) as f32;
        Ok(Self {
            width: w,
            height: h,
            centre,
            subsamples,
            n_sub: n * n,
            light,
            sky,
            tile,
            fine,
            corners,
            blobs,
            n_buckets: buckets.len() as f64,
            buckets,
            appearance: appearance.clone(),
            track: track.clone(),
            lines: [(-edge, lw, false), (0.0, lw, true), (edge, lw, false)],
            edges: [
                edge + 0.35,
                -(edge + 0.35),
                -edge - lw,
                -edge + lw,
                0.0 - lw,
                0.0 + lw,
                edge - lw,
                edge + lw,
            ],
            road_half: edge + 0.35,
            dashed: appearance.centre_dash_m.is_some(),
            needs_s: appearance.centre_dash_m.is_some()
                || appearance.wear > 0.0
                || appearance
                    .shadows
                    .is_some_and(|s| s.darkness > 0.0 && s.per_100m > 0.0),
            dash: appearance
                .centre_dash_m
                .map_or((1.0, 2.0), |(d, g)| (d, d + g)),
            noise_sigma: (appearance.noise_sigma + appearance.night.map_or(0.0, |n| n.noise_sigma))
                as f32,
            ahead: AheadSlot::default(),
        })
    }

    fn trees(track: &Track, a: &Appearance) -> (Vec<Blob>, Vec<(u32, u32)>) {
        let nb = (track.length_m() / BUCKET_M).ceil() as usize + 1;
        let mut per_bucket: Vec<Vec<u32>> = vec![Vec::new(); nb];
        let mut blobs = Vec::new();
        if let Some(sh) = a.shadows {
            let count = (track.length_m() * sh.per_100m / 100.0).round() as u64;
            for k in 0..count {
                let key = a.seed.wrapping_mul(31).wrapping_add(k * 4);
                let s = unit(key) * track.length_m();
                let side = if unit(key + 1) < 0.5 { -1.0 } else { 1.0 };
                // Crowns 1.5-3 m across, their shadows reaching 0-2.5 m into the road.
                let r = 1.5 + 1.5 * unit(key + 2);
                let d = side * (1.75 + r - 2.5 * unit(key + 3));
                let b = Blob {
                    s: s as f32,
                    d: d as f32,
                    r: r as f32,
                };
                let i = blobs.len() as u32;
                blobs.push(b);
                let lo = ((s - r - 1.0) / BUCKET_M).floor().max(0.0) as usize;
                let hi = (((s + r + 1.0) / BUCKET_M).floor() as usize).min(nb - 1);
                for bucket in &mut per_bucket[lo..=hi] {
                    bucket.push(i);
                }
            }
        }
        // Flatten: blob indices sorted by bucket, stored as ranges into the reordered list.
        let mut flat = Vec::new();
        let mut ranges = Vec::with_capacity(nb);
        for b in &per_bucket {
            let start = flat.len() as u32;
            flat.extend(b.iter().map(|&i| blobs[i as usize]));
            ranges.push((start, flat.len() as u32));
        }
        (flat, ranges)
    }

    /// The camera's size, pixels.
    #[must_use]
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The track drawn.
    #[must_use]
    pub fn track(&self) -> &Track {
        &self.track
    }

    /// The point's place on the track, with the arc length only when something needs it.
    #[inline]
    fn locate(&self, x: f64, y: f64) -> Option<TrackPoint> {
        if self.needs_s {
            self.track.locate_approx(x, y)
        } else {
            self.track.offset_approx(x, y)
        }
    }

    /// The asphalt texture at world point `(x, y)`, -1..1 or so. `FAST` takes the texels from the
    /// fixed-size tables, the blotches' four in one load, with its floors by rounding (the same
    /// texels, the same operations); the others are the reference path.
    #[inline]
    fn texture<const FAST: bool>(&self, x: f32, y: f32) -> f32 {
        if FAST {
            const INV_FINE: f32 = 1.0 / TILE_M;
            const INV: f32 = 1.0 / (24.0 * TILE_M);
            // Within 2^22 texels of the origin (100 km; the blotches' cells are larger, so
            // their indices are smaller), the floors without a conversion's saturation tests:
            // `v` plus 1.5 x 2^23 is rounded to an integer by the addition itself (the floats
            // between 2^23 and 2^24 are the integers), which its bits then hold; one less
            // where that rounded up. The same values as `floor` there; NaN and farther points
            // take the reference path below.
            const LIMIT: f32 = 4_194_304.0;
            // The four coordinates (fine x, y; blotch x, y) in lanes, the same operations on
            // each, so that the compiler may keep them in one vector register.
            let v = [x * INV_FINE, y * INV_FINE, x * INV, y * INV];
            if v[0].abs() < LIMIT && v[1].abs() < LIMIT {
                const M: f32 = 12_582_912.0;
                const MASK: i32 = TILE as i32 - 1;
                let big = v.map(|a| a + M);
                let mut floors = [0.0f32; 4];
                let mut index = [0i32; 4];
                for k in 0..4 {
                    let rounded = big[k] - M;
                    let up = v[k] < rounded;
                    floors[k] = rounded - f32::from(u8::from(up));
                    index[k] =
                        (big[k].to_bits() as i32 - M.to_bits() as i32 - i32::from(up)) & MASK;
                }
                let at = |i: i32, j: i32| ((j << 8) | i) as usize;
                let fine = self.fine[at(index[0], index[1])];
                let (fx, fy) = (v[2] - floors[2], v[3] - floors[3]);
                let [t00, t10, t01, t11] = self.corners[at(index[2], index[3])];
                let coarse =
                    (t00 * (1.0 - fx) + t10 * fx) * (1.0 - fy) + (t01 * (1.0 - fx) + t11 * fx) * fy;
                return fine * 0.5 + coarse * 2.0;
            }
        }
        let fine = self.tile_at(x, y);
        // Blotches a metre or so across, interpolated so that they show no cell edges.
        const INV: f32 = 1.0 / (24.0 * TILE_M);
        let (cx, cy) = (x * INV, y * INV);
        let (ix, iy) = (floor(cx), floor(cy));
        let (fx, fy) = (cx - ix as f32, cy - iy as f32);
        let (i, j) = (wrap(ix), wrap(iy));
        let t = |di: usize, dj: usize| self.tile[((j + dj) % TILE) * TILE + (i + di) % TILE];
        let coarse = (t(0, 0) * (1.0 - fx) + t(1, 0) * fx) * (1.0 - fy)
            + (t(0, 1) * (1.0 - fx) + t(1, 1) * fx) * fy;
        fine * 0.5 + coarse * 2.0
    }

    #[inline]
    fn tile_at(&self, x: f32, y: f32) -> f32 {
        // Multiplications: a float division by a constant stays a division.
        const INV: f32 = 1.0 / TILE_M;
        let i = wrap(floor(x * INV));
        let j = wrap(floor(y * INV));
        self.tile[j * TILE + i]
    }

    /// The tree crowns whose shadows may reach arc length `s`: its bucket's, or `None` off
    /// the buckets (before the start, past the end, NaN). `FAST` tests the quotient itself
    /// (for `q >= 0` the floor is the truncation, and `floor(q) < n` is `q < n`; `-0` is
    /// bucket 0 either way) instead of flooring it first; the others are the reference path.
    #[inline]
    fn bucket<const FAST: bool>(&self, s: f64) -> Option<&[Blob]> {
        let k = if FAST {
            let q = s / BUCKET_M;
            if !(q >= 0.0 && q < self.n_buckets) {
                return None;
            }
            // Below the bucket count (a few thousand): no saturation to fear.
            q as u32 as usize
        } else {
            let k = (s / BUCKET_M).floor();
            if !(k >= 0.0 && (k as usize) < self.buckets.len()) {
                return None;
            }
            k as usize
        };
        let (a, b) = self.buckets[k];
        Some(&self.blobs[a as usize..b as usize])
    }

    /// The light left at `(s, d)` by the trees' shadows. `FAST` skips, without a root, the
    /// trees too far away to cover the point and uses the inline [`hypot`] and the bucket
    /// test of [`Renderer::bucket`]; the others are the reference (libm) path. Both give the
    /// same bits.
    fn shadow<const FAST: bool>(&self, s: f64, d: f32) -> f32 {
        let Some(sh) = self.appearance.shadows else {
            return 1.0;
        };
        let Some(blobs) = self.bucket::<FAST>(s) else {
            return 1.0;
        };
        let mut cover = 0.0f32;
        for blob in blobs {
            let (ds, dd) = (s as f32 - blob.s, d - blob.d);
            let dist = if FAST {
                // At a distance of r + P or more the cover is 0 (the clamp's floor); the
                // distance is at least either offset.
                // (Two tests for the `max` of before: the same for NaN too.)
                let reach = blob.r + PENUMBRA_M;
                if ds.abs() >= reach || dd.abs() >= reach {
                    continue;
                }
                hypot(ds, dd)
            } else {
                ds.hypot(dd)
            };
            let c = ((blob.r - dist) / PENUMBRA_M + 0.5).clamp(0.0, 1.0);
            cover = cover.max(c);
        }
        1.0 - sh.darkness as f32 * cover
    }

    /// Whether a pixel whose centre is at `(s, d)` with footprint `r` may hold an edge.
    fn edgy<const FAST: bool>(&self, s: f64, d: f32, r: f32) -> bool {
        if !r.is_finite() || self.line_edgy::<FAST>(s, d, r) {
            return true;
        }
        if let Some(sh) = self.appearance.shadows {
            if sh.darkness > 0.0 {
                if let Some(blobs) = self.bucket::<FAST>(s) {
                    for blob in blobs {
                        let (ds, dd) = (s as f32 - blob.s, d - blob.d);
                        let dist = if FAST {
                            // Farther than r + footprint + P (and a centimetre for rounding)
                            // from the crown's centre: no edge of it in the footprint.
                            // (Two tests for the `max` of before: the same for NaN too.)
                            let reach = blob.r + r + PENUMBRA_M + 0.01;
                            if ds.abs() > reach || dd.abs() > reach {
                                continue;
                            }
                            hypot(ds, dd)
                        } else {
                            ds.hypot(dd)
                        };
                        if (dist - blob.r).abs() < r + PENUMBRA_M {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }

    /// [`Renderer::edgy`] (fast path) and, for a pixel that is not edgy, the light its centre
    /// keeps under the trees ([`Renderer::shadow`]): `None` where it may hold an edge. The
    /// pixel's crowns are walked once for both: a crown too far for an edge of it to be in
    /// the footprint is too far to shade the centre (its reach for shading, `r_crown + P`,
    /// is below the edge test's `r_crown + r + P + 0.01`), and each value is computed as the
    /// two functions do.
    fn edgy_shadow(&self, s: f64, d: f32, r: f32) -> Option<f32> {
        if !r.is_finite() || self.line_edgy::<true>(s, d, r) {
            return None;
        }
        let Some(sh) = self.appearance.shadows else {
            return Some(1.0);
        };
        let Some(blobs) = self.bucket::<true>(s) else {
            return Some(1.0);
        };
        let mut cover = 0.0f32;
        let edges = sh.darkness > 0.0;
        for blob in blobs {
            let (ds, dd) = (s as f32 - blob.s, d - blob.d);
            let reach = blob.r + r + PENUMBRA_M + 0.01;
            if ds.abs() > reach || dd.abs() > reach {
                continue;
            }
            let dist = hypot(ds, dd);
            if edges && (dist - blob.r).abs() < r + PENUMBRA_M {
                return None;
            }
            let reach = blob.r + PENUMBRA_M;
            if ds.abs() >= reach || dd.abs() >= reach {
                continue;
            }
            let c = ((blob.r - dist) / PENUMBRA_M + 0.5).clamp(0.0, 1.0);
            cover = cover.max(c);
        }
        Some(1.0 - sh.darkness as f32 * cover)
    }

    /// Whether a pixel at `(s, d)` with footprint `r` may hold a road or line edge or a
    /// dash end or worn patch (the tests of [`Renderer::edgy`] before the shadows').
    fn line_edgy<const FAST: bool>(&self, s: f64, d: f32, r: f32) -> bool {
        let near = |a: f32| (d - a).abs() <= r;
        if FAST {
            // The eight edges (road and lines) at once, without a branch each: the same
            // differences and comparisons, whose order does not change their OR.
            let mut hit = false;
            for &a in &self.edges {
                hit |= near(a);
            }
            if hit {
                return true;
            }
        } else if near(self.road_half) || near(-self.road_half) {
            return true;
        }
        for &(c, hw, is_centre) in &self.lines {
            if FAST && !self.dashed && self.appearance.wear <= 0.0 {
                break;
            }
            if !FAST && (near(c - hw) || near(c + hw)) {
                return true;
            }
            if is_centre && self.dashed && (d - c).abs() <= hw + r {
                let (dash, period) = self.dash;
                let phase = phase(s, period);
                let r = f64::from(r);
                if phase < r || (phase - dash).abs() < r || period - phase < r {
                    return true;
                }
            }
            if self.appearance.wear > 0.0 && (d - c).abs() <= hw + r {
                return true;
            }
        }
        false
    }

    /// The paint at `(s, d)`, if any.
    fn paint<const FAST: bool>(&self, s: f64, d: f32) -> Option<Paint> {
        for (k, &(c, hw, is_centre)) in self.lines.iter().enumerate() {
            if (d - c).abs() > hw {
                continue;
            }
            if is_centre && self.dashed && phase(s, self.dash.1) >= self.dash.0 {
                return None;
            }
            if self.appearance.wear > 0.0 {
                // Worn patches about 0.4 m long and a line wide.
                let cell = if FAST {
                    floor64(s / 0.4)
                } else {
                    (s / 0.4).floor()
                } as i64;
                let key = self.appearance.seed ^ ((cell as u64) << 2) ^ k as u64;
                if unit(key) < self.appearance.wear {
                    return None;
                }
            }
            return Some(if is_centre {
                self.appearance.centre_paint
            } else {
                self.appearance.edge_paint
            });
        }
        None
    }

    /// The colour of the ground at world point `(x, y)`, in daylight.
    fn shade<const FAST: bool>(&self, x: f64, y: f64) -> [f32; 3] {
        self.shade_at::<FAST>(x, y, self.locate(x, y))
    }

    /// The colour at `(x, y)` whose place on the track is `p`.
    fn shade_at<const FAST: bool>(&self, x: f64, y: f64, p: Option<TrackPoint>) -> [f32; 3] {
        let t = self.appearance.texture as f32 * self.texture::<FAST>(x as f32, y as f32);
        let Some(p) = p else {
            return [78.0 + t, 104.0 + t, 56.0 + t];
        };
        let d = p.d_m as f32;
        let base = self.base_at::<FAST>(t, p.s_m, d);
        let k = self.shadow::<FAST>(p.s_m, d);
        [base[0] * k, base[1] * k, base[2] * k]
    }

    /// [`Renderer::shade_at`] on the track with the light `k` left by the trees known.
    fn shade_lit(&self, x: f64, y: f64, p: TrackPoint, k: f32) -> [f32; 3] {
        let t = self.appearance.texture as f32 * self.texture::<true>(x as f32, y as f32);
        let base = self.base_at::<true>(t, p.s_m, p.d_m as f32);
        [base[0] * k, base[1] * k, base[2] * k]
    }

    /// The ground's colour in daylight without shadows at `(s, d)`, of texture `t`.
    #[inline]
    fn base_at<const FAST: bool>(&self, t: f32, s: f64, d: f32) -> [f32; 3] {
        if d.abs() > self.road_half {
            [78.0 + t, 104.0 + t, 56.0 + t]
        } else if let Some(paint) = self.paint::<FAST>(s, d) {
            let c = paint.rgb();
            let t = 0.4 * t;
            [c[0] + t, c[1] + t, c[2] + t]
        } else {
            let g = self.appearance.asphalt_grey as f32 + t;
            [g, g, g + 2.0]
        }
    }

    /// Renders the camera frame for the vehicle at `pose` (rear axle `x_m`, `y_m`, `yaw_rad`)
    /// into `out` (resized to the camera); `frame` seeds the sensor noise.
    ///
    /// Blocks of rows are shaded in parallel (rayon's pool); the sensor noise, one chain of
    /// hashes through the frame, is drawn meanwhile on one thread, and each block adds its
    /// noise as soon as the chain has passed it (one pass over the frame, no frame-sized buffer
    /// of colours). The bytes do not depend on the number of threads, and equal
    /// [`Renderer::render_reference`]'s.
    pub fn render(&self, pose: (f64, f64, f64), frame: u64, out: &mut Rgb) {
        use rayon::prelude::*;
        out.resize(self.width, self.height);
        let w = self.width;
        if w == 0 || self.height == 0 {
            return;
        }
        let rot = pose.2.sin_cos();
        let sigma = self.noise_sigma;
        if sigma <= 0.0 {
            out.data
                .par_chunks_mut(3 * w * ROWS)
                .enumerate()
                .for_each(|(c, bytes)| {
                    for (r, row) in bytes.chunks_exact_mut(3 * w).enumerate() {
                        let v = c * ROWS + r;
                        for (u, px) in row.chunks_exact_mut(3).enumerate() {
                            let rgb = self.lit(pose, rot, v * w + u, self.sky[v]);
                            for (o, ch) in px.iter_mut().zip(rgb) {
                                // `as` saturates: below 0 is 0, above 255 is 255.
                                *o = (ch + 0.5) as u8;
                            }
                        }
                    }
                });
            return;
        }
        let mut rng = hash(self.appearance.seed ^ frame.wrapping_mul(0xA24B_AED4_963E_E407));
        if rayon::current_num_threads() == 1 {
            // One thread: one pass, the noise drawn as it goes; the parallel path's two frame
            // buffers and third pass buy nothing where no other core overlaps them.
            for (v, row) in out.data.chunks_exact_mut(3 * w).enumerate() {
                for (u, px) in row.chunks_exact_mut(3).enumerate() {
                    let rgb = self.lit(pose, rot, v * w + u, self.sky[v]);
                    rng = hash(rng);
                    let n = noise_of(rng, sigma);
                    for (o, ch) in px.iter_mut().zip(rgb) {
                        // `as` saturates: below 0 is 0, above 255 is 255.
                        *o = (ch + n + 0.5) as u8;
                    }
                }
            }
            return;
        }
        // Two threads or more: one draws the noise chain into `noise`, telling how far it got
        // in `ready`, while the pool shades blocks of rows; a block, shaded, waits (rarely: the
        // chain is many times faster than the shading) for its noise and writes its bytes.
        // The waits cannot deadlock: the chain runs on one thread without ever yielding to
        // the pool, so it is always either done or advancing.
        let mut own = Vec::new();
        let mut borrowed = take_scratch();
        let noise = borrowed.as_mut().unwrap_or(&mut own);
        let n = w * self.height;
        if noise.len() < n {
            noise.resize_with(n, || AtomicU32::new(0));
        }
        let noise = &noise[..n];
        let ready = AtomicUsize::new(0);
        let block = w * ROWS;
        rayon::join(
            || {
                for (c, part) in noise.chunks(block).enumerate() {
                    for v in part {
                        rng = hash(rng);
                        v.store(noise_of(rng, sigma).to_bits(), Ordering::Relaxed);
                    }
                    ready.store(c * block + part.len(), Ordering::Release);
                }
            },
            || {
                out.data
                    .par_chunks_mut(3 * block)
                    .enumerate()
                    .for_each(|(c, bytes)| {
                        LIT.with(|cell| {
                            let mut own = Vec::new();
                            let mut held = cell.try_borrow_mut().ok();
                            let lit = held.as_deref_mut().unwrap_or(&mut own);
                            lit.clear();
                            for r in 0..bytes.len() / (3 * w) {
                                let v = c * ROWS + r;
                                let sky = self.sky[v];
                                lit.extend((0..w).map(|u| self.lit(pose, rot, v * w + u, sky)));
                            }
                            let (start, end) = (c * block, c * block + lit.len());
                            wait_until(&ready, end);
                            for ((px, rgb), nz) in bytes
                                .chunks_exact_mut(3)
                                .zip(lit.iter())
                                .zip(&noise[start..end])
                            {
                                let n = f32::from_bits(nz.load(Ordering::Relaxed));
                                for (o, &ch) in px.iter_mut().zip(rgb) {
                                    // `as` saturates: below 0 is 0, above 255 is 255.
                                    *o = (ch + n + 0.5) as u8;
                                }
                            }
                        });
                    });
            },
        );
        put_back_scratch(borrowed);
    }

    /// [`Renderer::render`] of the pixels `drawn` lists alone (what a lane pipeline's
    /// bird's-eye view reads, `BirdsEye::source_pixels`); the others are left black. A drawn
    /// pixel has the bytes [`Renderer::render`] gives it, its sensor noise included (the noise
    /// chain still passes every pixel before the last drawn one), so a pipeline that reads only
    /// those pixels sees the same frame: a closed loop that needs the frame only for its lane
    /// pipeline draws the fifth of the shuttle camera's pixels its view samples. A list made
    /// for another frame size draws the whole frame.
    pub fn render_read(
        &self,
        pose: (f64, f64, f64),
        frame: u64,
        out: &mut Rgb,
        drawn: &DrawnPixels,
    ) {
        use rayon::prelude::*;
        let w = self.width;
        if (drawn.width, drawn.height) != (w, self.height) || w == 0 {
            self.render(pose, frame, out);
            return;
        }
        // Emptied first, so that the resize's own zeroing blacks every pixel (one pass).
        out.data.clear();
        out.resize(w, self.height);
        let rot = pose.2.sin_cos();
        let sigma = self.noise_sigma;
        let shade = |&(k, v): &(u32, u32)| self.lit(pose, rot, k as usize, self.sky[v as usize]);
        let pixels = &drawn.pixels;
        let block = w * ROWS;
        // Pixel `k`'s bytes in its block's bytes `bytes` (block `c`).
        let put = |bytes: &mut [u8], c: usize, k: u32, rgb: [f32; 3], n: f32| {
            let o = 3 * (k as usize - c * block);
            for (o, ch) in bytes[o..o + 3].iter_mut().zip(rgb) {
                // `as` saturates: below 0 is 0, above 255 is 255.
                *o = (ch + n + 0.5) as u8;
            }
        };
        if sigma <= 0.0 {
            out.data
                .par_chunks_mut(3 * block)
                .enumerate()
                .for_each(|(c, bytes)| {
                    for p in &pixels[drawn.blocks[c]..drawn.blocks[c + 1]] {
                        put(bytes, c, p.0, shade(p), 0.0);
                    }
                });
            return;
        }
        let first = self.noise_seed(frame);
        // This frame's noise, if it was started ahead ([`Renderer::draw_noise_ahead`]), and
        // its place among the job's frames; and whether this call must draw it (no job, or
        // one its task had not started: claimed here, the task then skips it).
        let (ahead, draw_here) = self.ahead_for(frame, drawn);
        let one_thread = rayon::current_num_threads() == 1;
        if one_thread && ahead.is_none() {
            // The chain's value for pixel `k` is its `k + 1`-th hash: `passed` hashes so far.
            let (mut rng, mut passed) = (first, 0usize);
            let mut noise_at = move |k: u32| {
                while passed <= k as usize {
                    rng = hash(rng);
                    passed += 1;
                }
                noise_of(rng, sigma)
            };
            for (c, bytes) in out.data.chunks_mut(3 * block).enumerate() {
                for p in &pixels[drawn.blocks[c]..drawn.blocks[c + 1]] {
                    let rgb = shade(p);
                    put(bytes, c, p.0, rgb, noise_at(p.0));
                }
            }
            return;
        }
        // As in `render`: one thread draws the drawn pixels' noise (the chain through every
        // pixel) into `noise`, one entry a drawn pixel, telling how far it got in `ready`,
        // while the pool shades blocks of rows and writes each once its noise is there. A
        // chain started ahead is drawn on the pool already: the blocks wait on it alone.
        let mut own = Vec::new();
        let mut borrowed = None;
        let own_ready = AtomicUsize::new(0);
        if one_thread && draw_here {
            // Claimed here on a pool of one: its frames' chains first, as its task would.
            if let Some((job, _)) = &ahead {
                job.draw();
            }
        }
        let n = pixels.len();
        let (noise, ready) = match &ahead {
            Some((job, i)) => (&job.noise[i * n..(i + 1) * n], &job.ready),
            None => {
                borrowed = take_scratch();
                let noise = borrowed.as_mut().unwrap_or(&mut own);
                if noise.len() < pixels.len() {
                    noise.resize_with(pixels.len(), || AtomicU32::new(0));
                }
                (&noise[..pixels.len()], &own_ready)
            }
        };
        let mut shade_blocks = || {
            out.data
                .par_chunks_mut(3 * block)
                .enumerate()
                .for_each(|(c, bytes)| {
                    let (start, end) = (drawn.blocks[c], drawn.blocks[c + 1]);
                    LIT.with(|cell| {
                        let mut own = Vec::new();
                        let mut held = cell.try_borrow_mut().ok();
                        let lit = held.as_deref_mut().unwrap_or(&mut own);
                        lit.clear();
                        lit.extend(pixels[start..end].iter().map(shade));
                        wait_until(ready, end);
                        for ((p, &rgb), nz) in pixels[start..end]
                            .iter()
                            .zip(lit.iter())
                            .zip(&noise[start..end])
                        {
                            put(
                                bytes,
                                c,
                                p.0,
                                rgb,
                                f32::from_bits(nz.load(Ordering::Relaxed)),
                            );
                        }
                    });
                });
        };
        if draw_here && !one_thread {
            rayon::join(
                || match &ahead {
                    // Claimed here before the pool's task started: all its frames, at about
                    // the cost of one (their chains interleaved).
                    Some((job, _)) => job.draw(),
                    None => draw_noise([first], sigma, drawn, noise, ready),
                },
                shade_blocks,
            );
        } else {
            shade_blocks();
        }
        put_back_scratch(borrowed);
    }

    /// The first hash of frame `frame`'s sensor-noise chain.
    fn noise_seed(&self, frame: u64) -> u64 {
        hash(self.appearance.seed ^ frame.wrapping_mul(0xA24B_AED4_963E_E407))
    }

    /// Starts drawing the sensor noise of frame `frame` and the [`AHEAD_FRAMES`] - 1 after it
    /// for the pixels `drawn` lists, on rayon's pool, so that [`Renderer::render_read`] of
    /// those frames and that list finds it drawn (or being drawn) instead of drawing it itself:
    /// the frames' bytes are the same either way. A frame's noise is one chain of hashes
    /// through the frame, which no thread can split, and it depends on the frame's number
    /// alone, not on the pose: a closed loop calls this for the next frame when it has drawn
    /// one, and the pool draws the chains while the loop's serial parts (the pipeline's
    /// tracking, the controller, the vehicle) leave a core free. The frames' chains are drawn
    /// together, interleaved: a chain waits on its multiplications, and three keep the core
    /// busy for the time of one. Nothing is started where the frame is one the last job
    /// covers already; the job started last is kept; a frame with no noise, or a list made for
    /// another frame size, starts nothing.
    pub fn draw_noise_ahead(&self, frame: u64, drawn: &DrawnPixels) {
        let sigma = self.noise_sigma;
        // On the only thread of its pool, a task spawned here could not run before the
        // frame needs it (the frame would claim it), and would hold its job until the pool is
        // free: nothing to gain.
        let alone = rayon::current_thread_index().is_some() && rayon::current_num_threads() == 1;
        if sigma <= 0.0
            || alone
            || (drawn.width, drawn.height) != (self.width, self.height)
            || drawn.pixels.is_empty()
        {
            return;
        }
        let mut slot = self.ahead.slot();
        if slot
            .as_ref()
            .is_some_and(|job| self.job_covers(job, frame, drawn).is_some())
        {
            return;
        }
        let firsts = std::array::from_fn(|i| self.noise_seed(frame.wrapping_add(i as u64)));
        let job = Arc::new(NoiseJob {
            frame,
            firsts,
            sigma,
            drawn: drawn.clone(),
            noise: (0..AHEAD_FRAMES * drawn.pixels.len())
                .map(|_| AtomicU32::new(0))
                .collect(),
            ready: AtomicUsize::new(0),
            claimed: AtomicBool::new(false),
        });
        if let Some(old) = slot.replace(Arc::clone(&job)) {
            // Not taken: its task need not draw it.
            old.claimed.store(true, Ordering::Release);
        }
        drop(slot);
        // The task holds the job weakly: a job given up or taken is freed at once, not when
        // its task comes off the pool's queue.
        let job = Arc::downgrade(&job);
        rayon::spawn(move || {
            if let Some(job) = job.upgrade() {
                if !job.claimed.swap(true, Ordering::AcqRel) {
                    job.draw();
                }
            }
        });
    }

    /// The frames whose sensor noise was started ahead ([`Renderer::draw_noise_ahead`]) and
    /// is waiting in the renderer for their [`Renderer::render_read`]: `None` when none is.
    /// Frame numbers wrap: across the last one the range's end is below its start.
    #[must_use]
    pub fn noise_ahead_frames(&self) -> Option<std::ops::Range<u64>> {
        self.ahead
            .slot()
            .as_ref()
            .map(|job| job.frame..job.frame.wrapping_add(AHEAD_FRAMES as u64))
    }

    /// The place of frame `frame` among `job`'s frames, if the job is this renderer's noise
    /// of that frame for the pixels `drawn`.
    fn job_covers(&self, job: &NoiseJob, frame: u64, drawn: &DrawnPixels) -> Option<usize> {
        // The job was made by this renderer (a clone starts with an empty slot), whose seed
        // and noise never change: the frame and the list decide.
        let i = usize::try_from(frame.wrapping_sub(job.frame)).ok()?;
        (i < AHEAD_FRAMES && job.drawn.same_as(drawn)).then_some(i)
    }

    /// The noise started ahead for frame `frame` and the pixels `drawn`, with the frame's
    /// place among the job's frames, and whether the caller must draw it: `(None, true)`
    /// where none was or it was for other frames or another list (the slot is then emptied);
    /// `true` with a job its task had not started, claimed here. The job stays in its slot
    /// for its later frames.
    ///
    /// The claim is made with the slot locked: a job is given up (marked claimed, so that
    /// its task skips it) only as it leaves the slot, also under the lock, so a job found
    /// claimed here is being drawn or is drawn. Claimed after the unlock, a job given up in
    /// between by another thread's [`Renderer::draw_noise_ahead`] would look drawn and never
    /// be: the frame's blocks would wait on it for ever.
    fn ahead_for(&self, frame: u64, drawn: &DrawnPixels) -> (Option<(Arc<NoiseJob>, usize)>, bool) {
        let mut slot = self.ahead.slot();
        let Some(job) = slot.as_ref() else {
            return (None, true);
        };
        let Some(i) = self.job_covers(job, frame, drawn) else {
            if let Some(job) = slot.take() {
                job.claimed.store(true, Ordering::Release);
            }
            return (None, true);
        };
        let draw_here = !job.claimed.swap(true, Ordering::AcqRel);
        let job = if i + 1 == AHEAD_FRAMES {
            slot.take()
        } else {
            Some(Arc::clone(job))
        };
        (job.map(|job| (job, i)), draw_here)
    }

    /// Pixel `k`'s colour at `pose` (whose yaw's sine and cosine are `rot`), lit, before the
    /// sensor noise; `sky` is its row's sky colour (passed in, so that no pixel divides to
    /// find its row).
    #[inline(always)]
    fn lit(&self, pose: (f64, f64, f64), rot: (f64, f64), k: usize, sky: [f32; 3]) -> [f32; 3] {
        let (sin, cos) = rot;
        let to_world = |p: [f32; 2]| {
            let (a, b) = (f64::from(p[0]), f64::from(p[1]));
            (pose.0 + cos * a - sin * b, pose.1 + sin * a + cos * b)
        };
        let c = self.centre[k];
        let rgb = if c[0].is_nan() && c[2].is_finite() {
            sky
        } else {
            let centre = (!c[0].is_nan()).then(|| to_world([c[0], c[1]]));
            let loc = centre.and_then(|(x, y)| self.locate(x, y).map(|p| (x, y, p)));
            // `None`: edgy; else the centre's light under the trees (1 off the track).
            let plain = match loc {
                Some((_, _, p)) => self.edgy_shadow(p.s_m, p.d_m as f32, c[2]),
                None => c[2].is_finite().then_some(1.0),
            };
            if let Some(k) = plain {
                match loc {
                    Some((x, y, p)) => self.shade_lit(x, y, p, k),
                    None => {
                        let (x, y) = centre.unwrap_or((0.0, 0.0));
                        self.shade_at::<true>(x, y, None)
                    }
                }
            } else {
                let mut acc = [0.0f32; 3];
                for &s in &self.subsamples[k * self.n_sub..(k + 1) * self.n_sub] {
                    let col = if s[0].is_nan() {
                        sky
                    } else {
                        let (x, y) = to_world(s);
                        self.shade::<true>(x, y)
                    };
                    acc[0] += col[0];
                    acc[1] += col[1];
                    acc[2] += col[2];
                }
                let n = self.n_sub as f32;
                [acc[0] / n, acc[1] / n, acc[2] / n]
            }
        };
        let l = self.light[k];
        [rgb[0] * l, rgb[1] * l, rgb[2] * l]
    }

    /// [`Renderer::render`] as it was first written: one pixel after another on the calling
    /// thread, the noise drawn as it goes, libm's `hypotf` and `floor`. Kept as the reference
    /// the fast path is tested against (they give the same bytes).
    pub fn render_reference(&self, pose: (f64, f64, f64), frame: u64, out: &mut Rgb) {
        out.resize(self.width, self.height);
        let (sin, cos) = pose.2.sin_cos();
        let to_world = |p: [f32; 2]| {
            let (a, b) = (f64::from(p[0]), f64::from(p[1]));
            (pose.0 + cos * a - sin * b, pose.1 + sin * a + cos * b)
        };
        let mut rng = hash(self.appearance.seed ^ frame.wrapping_mul(0xA24B_AED4_963E_E407));
        let sigma = self.noise_sigma;
        for v in 0..self.height {
            let sky = self.sky[v];
            for u in 0..self.width {
                let k = v * self.width + u;
                let c = self.centre[k];
                let mut rgb = if c[0].is_nan() && c[2].is_finite() {
                    sky
                } else {
                    let centre = (!c[0].is_nan()).then(|| to_world([c[0], c[1]]));
                    let loc = centre.and_then(|(x, y)| self.locate(x, y).map(|p| (x, y, p)));
                    let edgy = match loc {
                        Some((_, _, p)) => self.edgy::<false>(p.s_m, p.d_m as f32, c[2]),
                        None => !c[2].is_finite(),
                    };
                    if edgy {
                        let mut acc = [0.0f32; 3];
                        for &s in &self.subsamples[k * self.n_sub..(k + 1) * self.n_sub] {
                            let col = if s[0].is_nan() {
                                sky
                            } else {
                                let (x, y) = to_world(s);
                                self.shade::<false>(x, y)
                            };
                            acc[0] += col[0];
                            acc[1] += col[1];
                            acc[2] += col[2];
                        }
                        let n = self.n_sub as f32;
                        [acc[0] / n, acc[1] / n, acc[2] / n]
                    } else {
                        match loc {
                            Some((x, y, p)) => self.shade_at::<false>(x, y, Some(p)),
                            None => {
                                let (x, y) = centre.unwrap_or((0.0, 0.0));
                                self.shade_at::<false>(x, y, None)
                            }
                        }
                    }
                };
                let l = self.light[k];
                if sigma > 0.0 {
                    // Approximately Gaussian: the sum of two uniforms, scaled to the sigma.
                    rng = hash(rng);
                    let a =
                        (rng & 0xFFFF) as f32 / 65535.0 + ((rng >> 16) & 0xFFFF) as f32 / 65535.0;
                    let n = (a - 1.0) * sigma * 2.449;
                    for ch in &mut rgb {
                        *ch = *ch * l + n;
                    }
                } else {
                    for ch in &mut rgb {
                        *ch *= l;
                    }
                }
                let o = 3 * k;
                for (i, ch) in rgb.iter().enumerate() {
                    // `as` saturates: below 0 is 0, above 255 is 255.
                    out.data[o + i] = (ch + 0.5) as u8;
                }
            }
        }
    }
}

/// A pixel's sensor noise, grey levels, from its hash `rng` in the frame's chain:
/// approximately Gaussian, the sum of two uniforms scaled to the standard deviation `sigma`.
#[inline]
fn noise_of(rng: u64, sigma: f32) -> f32 {
    let a = (rng & 0xFFFF) as f32 / 65535.0 + ((rng >> 16) & 0xFFFF) as f32 / 65535.0;
    (a - 1.0) * sigma * 2.449
}

/// Draws the sensor noise of `K` frames for the pixels `drawn` lists into `noise` (frame `i`'s
/// entry for drawn pixel `j` at `i x count + j`, as `f32` bits), from each frame's first hash
/// `firsts[i]`: a chain passes every pixel of the frame up to the last drawn one, since pixel
/// `k`'s value is the chain's `k + 1`-th hash. The `K` chains advance together, so that one
/// chain's multiplications overlap the others'. After each block of rows it stores in `ready`
/// how many pixels' entries are drawn (in every frame). It waits on nothing, so a block
/// waiting on it cannot deadlock.
fn draw_noise<const K: usize>(
    firsts: [u64; K],
    sigma: f32,
    drawn: &DrawnPixels,
    noise: &[AtomicU32],
    ready: &AtomicUsize,
) {
    let count = drawn.pixels.len();
    let (mut rng, mut passed) = (firsts, 0usize);
    for ends in drawn.blocks.windows(2) {
        for (j, p) in drawn.pixels[ends[0]..ends[1]].iter().enumerate() {
            while passed <= p.0 as usize {
                for r in &mut rng {
                    *r = hash(*r);
                }
                passed += 1;
            }
            for (i, &r) in rng.iter().enumerate() {
                noise[i * count + ends[0] + j]
                    .store(noise_of(r, sigma).to_bits(), Ordering::Relaxed);
            }
        }
        ready.store(ends[1], Ordering::Release);
    }
}

/// Frames a job of [`Renderer::draw_noise_ahead`] draws the noise of.
pub const AHEAD_FRAMES: usize = 3;

/// The sensor noise of [`AHEAD_FRAMES`] frames in a row for a list of drawn pixels, drawn
/// ahead of the frames on rayon's pool ([`Renderer::draw_noise_ahead`]).
struct NoiseJob {
    /// The first frame's number.
    frame: u64,
    /// The first hash of each frame's chain.
    firsts: [u64; AHEAD_FRAMES],
    /// The noise's standard deviation, grey levels.
    sigma: f32,
    /// The pixels it is drawn for.
    drawn: DrawnPixels,
    /// Per frame, per drawn pixel, its noise (`f32` bits).
    noise: Vec<AtomicU32>,
    /// For how many drawn pixels the noise is drawn (in every frame).
    ready: AtomicUsize,
    /// Whether a thread has taken on drawing it (the pool's task or the frame's render), or
    /// it is no longer wanted: it is drawn once, by whoever claims it first.
    claimed: AtomicBool,
}

impl NoiseJob {
    /// Draws its frames' noise (by whoever claimed it).
    fn draw(&self) {
        draw_noise(
            self.firsts,
            self.sigma,
            &self.drawn,
            &self.noise,
            &self.ready,
        );
    }
}

/// A renderer's slot for the one job of noise drawn ahead. A clone of a renderer starts
/// with an empty slot (the noise is the same, so nothing is lost but the head start).
#[derive(Default)]
struct AheadSlot(Mutex<Option<Arc<NoiseJob>>>);

impl AheadSlot {
    /// The slot, locked (a panic elsewhere while it was held leaves a job that is still
    /// whole: its noise is only read once it is marked drawn).
    fn slot(&self) -> MutexGuard<'_, Option<Arc<NoiseJob>>> {
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl Clone for AheadSlot {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl std::fmt::Debug for AheadSlot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let frame = self.slot().as_ref().map(|job| job.frame);
        f.debug_tuple("AheadSlot").field(&frame).finish()
    }
}

/// Rows one parallel task shades.
const ROWS: usize = 4;

/// Waits until the noise chain has got to `end` (`ready`): spinning a little, then yielding.
/// It cannot deadlock: the chain runs on one thread without ever yielding to the pool.
fn wait_until(ready: &AtomicUsize, end: usize) {
    let mut spins = 0u32;
    while ready.load(Ordering::Acquire) < end {
        spins += 1;
        if spins < 64 {
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

/// The calling thread's noise buffer, taken out of its slot for one frame (so that a frame
/// rendered on this thread meanwhile, by a pool thread waiting in `join`, gets its own);
/// `None` where the slot is in use.
fn take_scratch() -> Option<Vec<AtomicU32>> {
    SCRATCH.with(|cell| {
        cell.try_borrow_mut()
            .map(|mut slot| std::mem::take(&mut *slot))
            .ok()
    })
}

/// Puts a buffer [`take_scratch`] gave back in the thread's slot.
fn put_back_scratch(kept: Option<Vec<AtomicU32>>) {
    if let Some(kept) = kept {
        SCRATCH.with(|cell| {
            if let Ok(mut slot) = cell.try_borrow_mut() {
                *slot = kept;
            }
        });
    }
}

/// The pixels of a frame that [`Renderer::render_read`] draws: their indices in row order,
/// with their rows, grouped as the renderer shades them (blocks of rows).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DrawnPixels {
    width: usize,
    height: usize,
    /// Per drawn pixel: its index (row by row) and its row (kept, so that no pixel divides
    /// to find its row's sky colour). Shared, so that noise drawn ahead for the list keeps
    /// it without a copy.
    pixels: Arc<Vec<(u32, u32)>>,
    /// Per block of [`ROWS`] rows, where its pixels start in `pixels`, and then their end.
    blocks: Vec<usize>,
}

impl DrawnPixels {
    /// The pixels `flags` sets (one flag a pixel, row by row) of a `width` x `height` frame;
    /// a list of flags of another length than the frame's sets every pixel.
    #[must_use]
    pub fn new(flags: &[bool], width: usize, height: usize) -> Self {
        // No camera is larger (`lane_vision::camera::MAX_IMAGE_SIDE_PX`); a list for a larger
        // frame is empty and of no frame's size, so the renderer draws the whole frame.
        let side = lane_vision::camera::MAX_IMAGE_SIDE_PX as usize;
        if width > side || height > side {
            return Self::default();
        }
        let n = width * height;
        let all = flags.len() != n;
        let mut pixels = Vec::new();
        let mut blocks = vec![0];
        for v in 0..height {
            for u in 0..width {
                let k = v * width + u;
                if all || flags[k] {
                    // A frame is at most 4096 x 4096 pixels (the camera's limit).
                    pixels.push((k as u32, v as u32));
                }
            }
            if (v + 1) % ROWS == 0 || v + 1 == height {
                blocks.push(pixels.len());
            }
        }
        Self {
            width,
            height,
            pixels: Arc::new(pixels),
            blocks,
        }
    }

    /// Whether `other` lists the same pixels of a frame of the same size (a clone of this
    /// list is recognised without comparing its pixels).
    fn same_as(&self, other: &Self) -> bool {
        (self.width, self.height, &self.blocks) == (other.width, other.height, &other.blocks)
            && (Arc::ptr_eq(&self.pixels, &other.pixels) || self.pixels == other.pixels)
    }

    /// How many pixels are drawn.
    #[must_use]
    pub fn count(&self) -> usize {
        self.pixels.len()
    }
}

thread_local! {
    /// Per calling thread: a frame's noise (as `f32` bits), kept from frame to frame.
    static SCRATCH: std::cell::RefCell<Vec<AtomicU32>> = const { std::cell::RefCell::new(Vec::new()) };
    /// Per pool thread: a block of rows' lit colours.
    static LIT: std::cell::RefCell<Vec<[f32; 3]>> = const { std::cell::RefCell::new(Vec::new()) };
}
