//! Tracks as data: a start pose and a sequence of straights and circular arcs, with the road
//! cross-section (width, edge lines, centre line). The true path is the centre line.
//!
//! Coordinates: a world frame with x east-like, y north-like, yaw counter-clockwise from x
//! (ISO 8855 handedness). Along the track, `s` is the arc length of the centre line from the
//! start; `d` is the signed lateral offset from it, > 0 to the left of the driving direction.

use std::f64::consts::{PI, TAU};
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::{within, SimError};
use lane_vision::span::{Problem, Seg};

/// One piece of the centre line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Element {
    /// A straight of `length_m` metres.
    Straight {
        /// Length, metres.
        length_m: f64,
    },
    /// A circular arc of `radius_m` metres turning `angle_deg` degrees (> 0 to the left).
    Arc {
        /// Radius, metres.
        radius_m: f64,
        /// Turn, degrees, > 0 counter-clockwise (left).
        angle_deg: f64,
    },
}

/// The start of the centre line in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    /// Metres.
    pub x_m: f64,
    /// Metres.
    pub y_m: f64,
    /// Heading, degrees counter-clockwise from x.
    pub yaw_deg: f64,
}

/// A track as written in RON (`park-sim/tracks/*.ron`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackConfig {
    /// Name shown in reports.
    pub name: String,
    /// Road width between the outer edges of the edge lines' centres, metres (3.5).
    #[serde(default = "road_width")]
    pub road_width_m: f64,
    /// Width of each painted line, metres (0.15).
    #[serde(default = "line_width")]
    pub line_width_m: f64,
    /// Where the centre line starts.
    pub start: StartPose,
    /// The centre line, piece by piece.
    pub elements: Vec<Element>,
    /// The last element ends where the first starts, with the same heading (a loop).
    #[serde(default)]
    pub closed: bool,
}

impl TrackConfig {
    /// An open track of `elements` from the origin heading along x, with the park's road (3.5 m,
    /// 0.15 m lines).
    #[must_use]
    pub fn open(name: &str, elements: Vec<Element>) -> Self {
        Self {
            name: name.to_string(),
            road_width_m: road_width(),
            line_width_m: line_width(),
            start: StartPose {
                x_m: 0.0,
                y_m: 0.0,
                yaw_deg: 0.0,
            },
            elements,
            closed: false,
        }
    }
}

/// Longest track, metres: a run's time, the renderer's shadow tables and the reference path
/// grow with it (the park loop is 558.5 m).
pub const MAX_TRACK_LENGTH_M: f64 = 10_000.0;
/// Most elements a track may have.
pub const MAX_ELEMENTS: usize = 1000;
/// Most 1 m cells of the grid that locates points (the track's bounding box grown by
/// [`NEAR_ROAD_M`] and a little more): 32 MiB of ranges.
pub const MAX_GRID_CELLS: usize = 4_000_000;
/// Most cell-segment distances the grid is built from (cells x elements), so that no track
/// takes more than a second or so to build.
pub const MAX_GRID_WORK: usize = 100_000_000;

impl TrackConfig {
    /// Checks the numbers (the geometry that depends on them, the closure and the grid's
    /// size, is checked by [`Track::new`]): a road 4 line widths to 20 m wide with lines of
    /// (0, 1] m, a finite start within 1000 km, 1 to [`MAX_ELEMENTS`] elements of positive
    /// finite length, arcs of a radius above half the road and at most 100 km turning at most
    /// a full turn, and at most [`MAX_TRACK_LENGTH_M`] in all.
    ///
    /// # Errors
    /// The first value out of range, with its path (`elements[3].length_m`).
    pub fn check(&self) -> Result<(), Problem> {
        let c = self;
        let at = |name| vec![Seg::Field(name)];
        if !(c.line_width_m > 0.0 && c.line_width_m <= 1.0) {
            return Err(Problem::new(
                at("line_width_m"),
                format!("must lie in (0, 1] m, got {}", c.line_width_m),
            ));
        }
        if !(c.road_width_m > 4.0 * c.line_width_m && c.road_width_m <= 20.0) {
            return Err(Problem::new(
                at("road_width_m"),
                format!(
                    "road_width_m {} must be finite, at most 20 m and more than four line widths ({} m)",
                    c.road_width_m, c.line_width_m
                ),
            ));
        }
        let start = [Seg::Field("start")];
        within("x_m", c.start.x_m, -1e6, 1e6).map_err(|p| p.under(&start))?;
        within("y_m", c.start.y_m, -1e6, 1e6).map_err(|p| p.under(&start))?;
        within("yaw_deg", c.start.yaw_deg, -360.0, 360.0).map_err(|p| p.under(&start))?;
        if c.elements.is_empty() || c.elements.len() > MAX_ELEMENTS {
            return Err(Problem::new(
                at("elements"),
                format!(
                    "a track needs 1 to {MAX_ELEMENTS} elements, got {}",
                    c.elements.len()
                ),
            ));
        }
        let mut total = 0.0;
        for (i, e) in c.elements.iter().enumerate() {
            let here = |name| vec![Seg::Field("elements"), Seg::Index(i), Seg::Field(name)];
            let length = match *e {
                Element::Straight { length_m } => {
                    if !(length_m > 0.0 && length_m <= MAX_TRACK_LENGTH_M) {
                        return Err(Problem::new(
                            here("length_m"),
                            format!(
                                "length must be finite and in (0, {MAX_TRACK_LENGTH_M}] m (got {length_m} m)"
                            ),
                        ));
                    }
                    length_m
                }
                Element::Arc {
                    radius_m,
                    angle_deg,
                } => {
                    if !(radius_m > c.road_width_m / 2.0 && radius_m <= 100_000.0) {
                        return Err(Problem::new(
                            here("radius_m"),
                            format!(
                                "radius_m {radius_m} must exceed half the road width and be at most 100 km"
                            ),
                        ));
                    }
                    if !(angle_deg != 0.0 && angle_deg.abs() <= 360.0) {
                        return Err(Problem::new(
                            here("angle_deg"),
                            format!("must be non-zero and turn at most 360 deg, got {angle_deg}"),
                        ));
                    }
                    radius_m * angle_deg.to_radians().abs()
                }
            };
            total += length;
            if !(length > 0.0 && total <= MAX_TRACK_LENGTH_M) {
                return Err(Problem::new(
                    vec![Seg::Field("elements"), Seg::Index(i)],
                    format!(
                        "the track is {total} m long up to here, more than {MAX_TRACK_LENGTH_M} m (or an element of length {length} m)"
                    ),
                ));
            }
        }
        Ok(())
    }
}

fn road_width() -> f64 {
    3.5
}
fn line_width() -> f64 {
    0.15
}

/// Where a point lies relative to the track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackPoint {
    /// Arc length of the nearest centre-line point, metres.
    pub s_m: f64,
    /// Signed lateral offset, metres, > 0 left of the driving direction.
    pub d_m: f64,
}

#[derive(Debug, Clone, Copy)]
struct Segment {
    s0: f64,
    length: f64,
    x0: f64,
    y0: f64,
    heading0: f64,
    /// Signed curvature, 1/m, > 0 left; 0 for straights.
    curvature: f64,
    cx: f64,
    cy: f64,
    /// Direction of the radius vector to the start, as (cos, sin) (arcs).
    radial0: (f64, f64),
    /// The start heading as (sin, cos).
    dir0: (f64, f64),
    /// The arc's span as (cos, sin).
    span_cs: (f64, f64),
    /// End point.
    end: (f64, f64),
    /// The arc's radius `1 / |curvature|`, its turning sign and its span `length / radius`,
    /// rad, kept so that a query divides nothing (the same values the query computed).
    radius: f64,
    sign: f64,
    span: f64,
}

impl Segment {
    /// Pose at arc length `t` into the segment.
    fn at(&self, t: f64) -> (f64, f64, f64) {
        if self.curvature == 0.0 {
            let (s, c) = self.heading0.sin_cos();
            (self.x0 + t * c, self.y0 + t * s, self.heading0)
        } else {
            let h = self.heading0 + self.curvature * t;
            let r = 1.0 / self.curvature;
            (self.cx + r * h.sin(), self.cy - r * h.cos(), h)
        }
    }

    /// `(t, d, distance)`: arc length into the segment (clamped), signed offset, distance.
    fn locate(&self, x: f64, y: f64) -> (f64, f64, f64) {
        self.locate_with::<false, false>(x, y)
    }

    /// [`Segment::locate`], with the arc's angle from a polynomial `atan2` when `FAST` (within
    /// 2e-5 rad: 0.4 mm along a 20 m arc; for the renderer, whose every pixel asks).
    #[inline]
    fn locate_with<const FAST: bool, const NO_S: bool>(&self, x: f64, y: f64) -> (f64, f64, f64) {
        if self.curvature == 0.0 {
            let (s, c) = self.dir0;
            let (px, py) = (x - self.x0, y - self.y0);
            let t = px * c + py * s;
            let d = py * c - px * s;
            if t < 0.0 {
                (0.0, d, (px * px + py * py).sqrt())
            } else if t > self.length {
                let (ex, ey) = (px - self.length * c, py - self.length * s);
                (self.length, d, (ex * ex + ey * ey).sqrt())
            } else {
                (t, d, d.abs())
            }
        } else {
            let (r, sign) = (self.radius, self.sign);
            let (qx, qy) = (x - self.cx, y - self.cy);
            let q = (qx * qx + qy * qy).sqrt();
            // The angle of the radius vector, measured in the turning direction from the start:
            // the vector rotated back by the start's angle, so no angle needs wrapping twice.
            let (c0, s0) = self.radial0;
            let (rx, ry) = (qx * c0 + qy * s0, qy * c0 - qx * s0);
            let span = self.span;
            if NO_S && span <= std::f64::consts::PI {
                // Within the span without an angle: on the turning side of the start radius
                // and not past the end radius. The arc length is then left at NaN: the renderer
                // asks this way only when nothing it draws depends on it.
                let ry = sign * ry;
                let (c1, s1) = self.span_cs;
                if ry >= 0.0 && ry * c1 - rx * s1 <= 0.0 {
                    let d = sign * (r - q);
                    return (f64::NAN, d, d.abs());
                }
            }
            let mut theta = if FAST {
                atan2_approx(sign * ry, rx)
            } else {
                (sign * ry).atan2(rx)
            };
            if theta < 0.0 {
                theta += TAU;
            }
            let d = sign * (r - q);
            if theta <= span {
                (theta * r, d, d.abs())
            } else {
                // Past the end or before the start: the nearer end point.
                let (ex, ey) = self.end;
                let de = ((x - ex).powi(2) + (y - ey).powi(2)).sqrt();
                let ds = ((x - self.x0).powi(2) + (y - self.y0).powi(2)).sqrt();
                if de < ds {
                    (self.length, d, de)
                } else {
                    (0.0, d, ds)
                }
            }
        }
    }
}

/// `atan2(y, x)` from a minimax polynomial of `atan` on [0, 1], within 2e-5 rad (measured
/// 1.15e-5).
fn atan2_approx(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = if ax > ay { (ay, ax) } else { (ax, ay) };
    if hi == 0.0 {
        return 0.0;
    }
    let a = lo / hi;
    let s = a * a;
    let mut r =
        ((((0.020_835_1 * s - 0.085_133) * s + 0.180_141) * s - 0.330_299_5) * s + 0.999_866) * a;
    if ay > ax {
        r = std::f64::consts::FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = std::f64::consts::PI - r;
    }
    if y < 0.0 {
        -r
    } else {
        r
    }
}

/// A track ready for queries: its segments and a grid of the segments near each cell.
#[derive(Debug, Clone)]
pub struct Track {
    config: TrackConfig,
    segments: Vec<Segment>,
    length_m: f64,
    grid: Grid,
}

/// Segments near each 1 m cell of the world, so that a point is located in constant time.
#[derive(Debug, Clone)]
struct Grid {
    x0: f64,
    y0: f64,
    inv_cell: f64,
    nx: usize,
    /// `nx` and the number of rows as floats, for the bounds test.
    nx_f: f64,
    ny_f: f64,
    /// Per cell: a range into `items`.
    ranges: Vec<(u32, u32)>,
    items: Vec<u16>,
}

/// How far from the centre line the grid keeps segments, metres; farther is off the road
/// world (grass).
pub const NEAR_ROAD_M: f64 = 12.0;

impl Track {
    /// Reads a track from RON; `file` names it in messages.
    ///
    /// # Errors
    /// A syntax error with its position, or a geometry the checks of [`Track::new`] refuse.
    pub fn from_ron(text: &str, file: &str) -> Result<Self, SimError> {
        let config: TrackConfig = crate::parse_ron(text, file)?;
        Self::build(config).map_err(|p| SimError::located(text, file, &p))
    }

    /// Reads a track file.
    ///
    /// # Errors
    /// An unreadable or invalid file.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        Self::from_ron(&crate::read(path)?, &path.display().to_string())
    }

    /// Builds the geometry.
    ///
    /// # Errors
    /// What [`TrackConfig::check`] refuses, a `closed` track whose end misses its start by
    /// more than 1 cm, or one whose grid would exceed [`MAX_GRID_CELLS`] or
    /// [`MAX_GRID_WORK`].
    pub fn new(config: TrackConfig) -> Result<Self, String> {
        Self::build(config).map_err(|p| p.to_string())
    }

    fn build(config: TrackConfig) -> Result<Self, Problem> {
        config.check()?;
        let mut segments = Vec::with_capacity(config.elements.len());
        let (mut x, mut y) = (config.start.x_m, config.start.y_m);
        let mut h = config.start.yaw_deg.to_radians();
        let mut s0 = 0.0;
        for e in &config.elements {
            let (length, curvature) = match *e {
                Element::Straight { length_m } => (length_m, 0.0),
                Element::Arc {
                    radius_m,
                    angle_deg,
                } => (
                    radius_m * angle_deg.to_radians().abs(),
                    angle_deg.signum() / radius_m,
                ),
            };
            let (cx, cy) = if curvature == 0.0 {
                (0.0, 0.0)
            } else {
                let r = 1.0 / curvature;
                (x - r * h.sin(), y + r * h.cos())
            };
            let a0 = (y - cy).atan2(x - cx);
            let mut seg = Segment {
                s0,
                length,
                x0: x,
                y0: y,
                heading0: h,
                curvature,
                cx,
                cy,
                radial0: (a0.cos(), a0.sin()),
                dir0: h.sin_cos(),
                span_cs: {
                    let a = length * curvature.abs();
                    (a.cos(), a.sin())
                },
                end: (0.0, 0.0),
                radius: 1.0 / curvature.abs(),
                sign: curvature.signum(),
                span: length / (1.0 / curvature.abs()),
            };
            (x, y, h) = seg.at(length);
            seg.end = (x, y);
            s0 += length;
            segments.push(seg);
        }
        if config.closed {
            let gap = (x - config.start.x_m).hypot(y - config.start.y_m);
            let turn = (h - config.start.yaw_deg.to_radians() + PI).rem_euclid(TAU) - PI;
            if gap > 0.01 || turn.abs() > 1e-4 {
                return Err(Problem::new(
                    vec![Seg::Field("closed")],
                    format!(
                        "the last element ends {gap:.3} m and {:.3} deg away from the start",
                        turn.to_degrees()
                    ),
                ));
            }
        }
        let grid =
            Grid::build(&segments).map_err(|m| Problem::new(vec![Seg::Field("elements")], m))?;
        Ok(Self {
            config,
            segments,
            length_m: s0,
            grid,
        })
    }

    /// The track as written.
    #[must_use]
    pub fn config(&self) -> &TrackConfig {
        &self.config
    }

    /// Length of the centre line, metres.
    #[must_use]
    pub fn length_m(&self) -> f64 {
        self.length_m
    }

    /// Whether the track is a loop.
    #[must_use]
    pub fn closed(&self) -> bool {
        self.config.closed
    }

    /// The centre line's pose `(x, y, heading_rad)` at arc length `s_m` (wrapped on a loop,
    /// clamped otherwise).
    #[must_use]
    pub fn pose_at(&self, s_m: f64) -> (f64, f64, f64) {
        let s = if self.config.closed {
            s_m.rem_euclid(self.length_m)
        } else {
            s_m.clamp(0.0, self.length_m)
        };
        let k = self
            .segments
            .partition_point(|g| g.s0 <= s)
            .saturating_sub(1);
        let g = &self.segments[k];
        g.at((s - g.s0).min(g.length))
    }

    /// Centre-line points every `step_m` metres, for a reference path.
    #[must_use]
    pub fn polyline(&self, step_m: f64) -> Vec<(f64, f64)> {
        let n = (self.length_m / step_m.max(1e-3)).ceil() as usize;
        (0..=n)
            .map(|i| {
                let (x, y, _) = self.pose_at(self.length_m * i as f64 / n as f64);
                (x, y)
            })
            .collect()
    }

    /// Where `(x, y)` lies: the nearest centre-line point's arc length and the signed offset;
    /// `None` farther than [`NEAR_ROAD_M`] from the centre line.
    #[must_use]
    pub fn locate(&self, x: f64, y: f64) -> Option<TrackPoint> {
        self.locate_with::<false, false>(x, y)
    }

    /// [`Track::locate`] for the renderer: arc angles from a polynomial `atan2` (arc length
    /// within 0.4 mm on a 20 m arc; the offset is exact).
    #[must_use]
    #[inline]
    pub fn locate_approx(&self, x: f64, y: f64) -> Option<TrackPoint> {
        self.locate_with::<true, false>(x, y)
    }

    /// [`Track::locate_approx`] when the arc length is not needed: inside an arc of at most
    /// 180 deg no angle is computed and `s_m` is NaN.
    #[must_use]
    #[inline]
    pub fn offset_approx(&self, x: f64, y: f64) -> Option<TrackPoint> {
        self.locate_with::<true, true>(x, y)
    }

    #[inline]
    fn locate_with<const FAST: bool, const NO_S: bool>(
        &self,
        x: f64,
        y: f64,
    ) -> Option<TrackPoint> {
        let candidates = self.grid.at(x, y)?;
        let mut best: Option<(f64, TrackPoint)> = None;
        for &k in candidates {
            let g = &self.segments[usize::from(k)];
            let (t, d, dist) = g.locate_with::<FAST, NO_S>(x, y);
            if best.is_none_or(|b| dist < b.0) {
                best = Some((
                    dist,
                    TrackPoint {
                        s_m: g.s0 + t,
                        d_m: d,
                    },
                ));
            }
        }
        best.map(|b| b.1)
    }
}

impl Grid {
    const CELL_M: f64 = 1.0;

    /// # Errors
    /// A grid of more than [`MAX_GRID_CELLS`] cells or [`MAX_GRID_WORK`] distances to build.
    fn build(segments: &[Segment]) -> Result<Self, String> {
        // Bounding box of the centre line, grown by the near-road margin.
        let (mut xmin, mut ymin, mut xmax, mut ymax) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for g in segments {
            let n = (g.length / 0.5).ceil().max(1.0) as usize;
            for i in 0..=n {
                let (x, y, _) = g.at(g.length * i as f64 / n as f64);
                xmin = xmin.min(x);
                ymin = ymin.min(y);
                xmax = xmax.max(x);
                ymax = ymax.max(y);
            }
        }
        let m = NEAR_ROAD_M + 2.0;
        let (x0, y0) = (xmin - m, ymin - m);
        let cell = Self::CELL_M;
        let (nxf, nyf) = (
            ((xmax + m - x0) / cell).ceil() + 1.0,
            ((ymax + m - y0) / cell).ceil() + 1.0,
        );
        // In floats: a track spread over kilometres gives more cells than the budget long
        // before any integer overflows.
        let cells = nxf * nyf;
        if !(cells <= MAX_GRID_CELLS as f64
            && cells * segments.len() as f64 <= MAX_GRID_WORK as f64)
        {
            return Err(format!(
                "the track spreads over {nxf} x {nyf} m: a grid of {cells} cells for {} elements (at most {MAX_GRID_CELLS} cells and {MAX_GRID_WORK} cells x elements)",
                segments.len()
            ));
        }
        let (nx, ny) = (nxf as usize, nyf as usize);
        let mut ranges = Vec::with_capacity(nx * ny);
        let mut items = Vec::new();
        // A point in a cell is within half a diagonal of its centre: any segment that can be
        // the nearest one to such a point is within min + diagonal of the centre.
        let reach = cell * std::f64::consts::SQRT_2;
        let mut dists = Vec::with_capacity(segments.len());
        for j in 0..ny {
            for i in 0..nx {
                let (cx, cy) = (x0 + (i as f64 + 0.5) * cell, y0 + (j as f64 + 0.5) * cell);
                dists.clear();
                dists.extend(segments.iter().map(|g| g.locate(cx, cy).2));
                let min = dists.iter().copied().fold(f64::INFINITY, f64::min);
                let start = items.len() as u32;
                if min <= NEAR_ROAD_M + reach {
                    for (k, &d) in dists.iter().enumerate() {
                        if d <= min + reach {
                            items.push(k as u16);
                        }
                    }
                }
                ranges.push((start, items.len() as u32));
            }
        }
        Ok(Self {
            x0,
            y0,
            inv_cell: 1.0 / cell,
            nx,
            nx_f: nx as f64,
            ny_f: ny as f64,
            ranges,
            items,
        })
    }

    #[inline]
    fn at(&self, x: f64, y: f64) -> Option<&[u16]> {
        let i = (x - self.x0) * self.inv_cell;
        let j = (y - self.y0) * self.inv_cell;
        // Non-negative here, so truncation is the floor (and cheaper than `floor`); and for
        // `i >= 0`, `floor(i) < nx` is `i < nx`, so the bounds are tested on the floats
        // (the same cells as testing the truncated indices), and the indices, below the
        // grid's size, are truncated without the saturation of a 64-bit conversion.
        if !(i >= 0.0 && j >= 0.0 && i < self.nx_f && j < self.ny_f) {
            return None;
        }
        let (i, j) = (i as u32 as usize, j as u32 as usize);
        let (a, b) = self.ranges[j * self.nx + i];
        (a < b).then(|| &self.items[a as usize..b as usize])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn turn() -> Track {
        Track::new(TrackConfig::open(
            "t",
            vec![
                Element::Straight { length_m: 10.0 },
                Element::Arc {
                    radius_m: 5.0,
                    angle_deg: 90.0,
                },
                Element::Straight { length_m: 10.0 },
            ],
        ))
        .unwrap()
    }

    #[test]
    fn arc_geometry_and_signs() {
        let t = turn();
        let (x, y, h) = t.pose_at(10.0 + 5.0 * std::f64::consts::FRAC_PI_2);
        assert!((x - 15.0).abs() < 1e-9 && (y - 5.0).abs() < 1e-9, "{x} {y}");
        assert!((h - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // Left of the straight is +y.
        let p = t.locate(5.0, 0.5).unwrap();
        assert!((p.d_m - 0.5).abs() < 1e-12 && (p.s_m - 5.0).abs() < 1e-12);
        // Inside the left turn (towards the centre (10, 5)) is left.
        let p = t
            .locate(10.0 + 4.0 * 0.5_f64.sqrt(), 5.0 - 4.0 * 0.5_f64.sqrt())
            .unwrap();
        assert!((p.d_m - 1.0).abs() < 1e-9, "{p:?}");
        assert!((p.s_m - (10.0 + 5.0 * std::f64::consts::FRAC_PI_4)).abs() < 1e-9);
        assert!(t.locate(200.0, 0.0).is_none());
    }

    #[test]
    fn locate_inverts_pose_at_everywhere() {
        let t = turn();
        let mut s = 0.05;
        while s < t.length_m() - 0.05 {
            let (x, y, h) = t.pose_at(s);
            for d in [-3.0, -1.75, 0.0, 0.4, 1.75, 3.0] {
                let p = t.locate(x - d * h.sin(), y + d * h.cos()).unwrap();
                assert!((p.d_m - d).abs() < 1e-9, "s {s} d {d}: {p:?}");
                assert!((p.s_m - s).abs() < 1e-9, "s {s} d {d}: {p:?}");
            }
            s += 0.37;
        }
    }

    #[test]
    fn the_polynomial_atan2_is_within_2e_5() {
        let mut worst = 0.0f64;
        for i in 0..3600 {
            let a = f64::from(i) * 0.1;
            let (y, x) = a.to_radians().sin_cos();
            for r in [0.01, 1.0, 300.0] {
                worst = worst.max((atan2_approx(r * y, r * x) - (r * y).atan2(r * x)).abs());
            }
        }
        assert!(worst < 2e-5, "{worst}");
        let t = turn();
        let (x, y, _) = t.pose_at(12.0);
        let (a, b) = (
            t.locate(x + 0.3, y + 0.2).unwrap(),
            t.locate_approx(x + 0.3, y + 0.2).unwrap(),
        );
        assert!((a.s_m - b.s_m).abs() < 1e-4 && (a.d_m - b.d_m).abs() < 1e-12);
        // Without the arc length: the same offset, everywhere around the turn.
        let mut s = 0.1;
        while s < t.length_m() {
            let (x, y, h) = t.pose_at(s);
            for d in [-2.0, -0.5, 0.0, 1.0, 2.5] {
                let (px, py) = (x - d * h.sin(), y + d * h.cos());
                let (e, f) = (t.locate(px, py).unwrap(), t.offset_approx(px, py).unwrap());
                assert!((e.d_m - f.d_m).abs() < 1e-9, "s {s} d {d}: {e:?} {f:?}");
            }
            s += 0.29;
        }
    }

    #[test]
    fn closure_is_checked() {
        let mut c = turn().config().clone();
        c.closed = true;
        let e = Track::new(c).unwrap_err();
        assert!(e.contains("closed"), "{e}");
    }
}
