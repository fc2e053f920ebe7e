//! How well a run tracked the true path (the centre line): cross-track errors at the front
//! axle, the rear axle and the midpoint between them, lane departure, steering fluctuation and
//! the tightest radius driven.

use serde::Serialize;

/// One control period of a run, as the per-frame CSV writes it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Sample {
    /// Simulated time, seconds.
    pub time_s: f64,
    /// Rear axle, world, metres.
    pub x_m: f64,
    /// Rear axle, world, metres.
    pub y_m: f64,
    /// Heading, degrees.
    pub yaw_deg: f64,
    /// Arc length of the rear axle along the track, metres.
    pub s_m: f64,
    /// Signed cross-track error of the front axle, metres, > 0 left of the path.
    pub front_m: f64,
    /// Of the rear axle.
    pub rear_m: f64,
    /// Of the midpoint between the axles.
    pub mid_m: f64,
    /// The road-wheel angle the actuator holds, degrees, > 0 left.
    pub steer_deg: f64,
    /// The angle commanded in this period, degrees.
    pub command_deg: f64,
    /// What a perfect lane measurement would have said: the centre line's lateral position
    /// at the far point, metres, > 0 right (NaN when not in reach).
    pub true_eod_m: f64,
    /// ... and its tangent there, degrees, > 0 turning right.
    pub true_eoa_deg: f64,
}

/// Running statistics of a run, updated every physics step and every frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Metrics {
    max: [f64; 3],
    sum_sq: [f64; 3],
    steps: u64,
    /// Whether a corner of the body was outside an edge line at some step.
    pub left_road: bool,
    /// First time the body left the road, seconds.
    pub left_road_at_s: Option<f64>,
    /// Largest lateral offset of a body corner, metres.
    pub max_corner_m: f64,
    commands: Vec<f64>,
    yaws: Vec<f64>,
    /// Per control period.
    pub samples: Vec<Sample>,
}

/// The summary of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Maximal |cross-track error| at the front axle, metres.
    pub front_max_m: f64,
    /// RMS cross-track error at the front axle, metres.
    pub front_rms_m: f64,
    /// At the rear axle.
    pub rear_max_m: f64,
    /// At the rear axle.
    pub rear_rms_m: f64,
    /// At the midpoint between the axles.
    pub mid_max_m: f64,
    /// At the midpoint between the axles.
    pub mid_rms_m: f64,
    /// A body corner crossed an edge line.
    pub left_road: bool,
    /// When it first did, seconds.
    pub left_road_at_s: Option<f64>,
    /// Largest lateral offset of a body corner from the path, metres.
    pub max_corner_m: f64,
    /// Standard deviation of the frame-to-frame change of the commanded angle, degrees.
    pub steer_fluctuation_deg: f64,
    /// RMS of the frame-to-frame change of the commanded angle, degrees per frame:
    /// `sqrt(mean((c[k] - c[k-1])^2))` over the run's `n - 1` changes (0 with fewer than two
    /// frames). Unlike [`Summary::steer_fluctuation_deg`] it keeps the mean change, so a
    /// steady ramp counts; it is the fluctuation measure of the paper's first claim (README,
    /// docs/simulator.md).
    pub steer_change_rms_deg: f64,
    /// The high-frequency energy of the command: RMS of its second difference,
    /// `sqrt(mean((c[k+1] - 2 c[k] + c[k-1])^2))` over the run's `n - 2` interior frames,
    /// degrees per frame squared (0 with fewer than three frames). The second difference is a
    /// high-pass filter with gain `4 sin^2(pi f / rate)`: 0 at a constant or a ramp, 4 at the
    /// Nyquist frequency (10 Hz at 20 Hz), below 0.1 under 1 Hz at 20 Hz — so it weighs the
    /// frame-to-frame zig-zag and not the slow steering a curve needs.
    pub steer_second_diff_rms_deg: f64,
    /// The tightest radius driven over any 1 s, metres.
    pub tightest_radius_m: f64,
    /// Frames.
    pub frames: usize,
}

impl Metrics {
    /// Records one physics step: the signed errors `[front, rear, mid]` and the largest body
    /// corner offset.
    pub fn step(&mut self, errors: [f64; 3], corner_m: f64, road_half_m: f64, time_s: f64) {
        for (i, e) in errors.iter().enumerate() {
            self.max[i] = self.max[i].max(e.abs());
            self.sum_sq[i] += e * e;
        }
        self.steps += 1;
        self.max_corner_m = self.max_corner_m.max(corner_m);
        if corner_m > road_half_m && !self.left_road {
            self.left_road = true;
            self.left_road_at_s = Some(time_s);
        }
    }

    /// Records one control period.
    pub fn frame(&mut self, sample: Sample) {
        self.commands.push(sample.command_deg);
        self.yaws.push(sample.yaw_deg.to_radians());
        self.samples.push(sample);
    }

    /// The summary; `rate_hz` and `speed_mps` give the radius window.
    #[must_use]
    pub fn summary(&self, rate_hz: f64, speed_mps: f64) -> Summary {
        let n = self.steps.max(1) as f64;
        let rms = |i: usize| (self.sum_sq[i] / n).sqrt();
        let diffs: Vec<f64> = self.commands.windows(2).map(|w| w[1] - w[0]).collect();
        let fluct = if diffs.len() > 1 {
            let m = diffs.iter().sum::<f64>() / diffs.len() as f64;
            (diffs.iter().map(|d| (d - m).powi(2)).sum::<f64>() / (diffs.len() - 1) as f64).sqrt()
        } else {
            0.0
        };
        let rms_of = |v: &[f64]| {
            if v.is_empty() {
                0.0
            } else {
                (v.iter().map(|d| d * d).sum::<f64>() / v.len() as f64).sqrt()
            }
        };
        let second: Vec<f64> = diffs.windows(2).map(|w| w[1] - w[0]).collect();
        let window = (rate_hz.round() as usize).max(1);
        let mut tightest = f64::INFINITY;
        // Saturating: an infinite rate makes a window of `usize::MAX` frames.
        for w in self.yaws.windows(window.saturating_add(1)) {
            let turn = (w[window] - w[0]).abs();
            if turn > 1e-6 {
                tightest = tightest.min(speed_mps * window as f64 / rate_hz / turn);
            }
        }
        Summary {
            front_max_m: self.max[0],
            front_rms_m: rms(0),
            rear_max_m: self.max[1],
            rear_rms_m: rms(1),
            mid_max_m: self.max[2],
            mid_rms_m: rms(2),
            left_road: self.left_road,
            left_road_at_s: self.left_road_at_s,
            max_corner_m: self.max_corner_m,
            steer_fluctuation_deg: fluct,
            steer_change_rms_deg: rms_of(&diffs),
            steer_second_diff_rms_deg: rms_of(&second),
            tightest_radius_m: tightest,
            frames: self.samples.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_a_known_run() {
        let mut m = Metrics::default();
        m.step([0.3, -0.1, 0.1], 1.0, 1.75, 0.0);
        m.step([-0.4, 0.1, -0.1], 1.9, 1.75, 0.1);
        for (i, c) in [0.0, 1.0, 0.0, 1.0].iter().enumerate() {
            m.frame(Sample {
                command_deg: *c,
                yaw_deg: 9.0 * i as f64,
                ..Sample::default()
            });
        }
        let s = m.summary(1.0, 1.0);
        assert!((s.front_max_m - 0.4).abs() < 1e-12);
        assert!((s.front_rms_m - 0.125f64.sqrt()).abs() < 1e-12);
        assert!(s.left_road && s.left_road_at_s == Some(0.1));
        assert!((s.max_corner_m - 1.9).abs() < 1e-12);
        // Diffs +1, -1, +1: mean 1/3, sample std sqrt(4/3).
        assert!((s.steer_fluctuation_deg - (4.0f64 / 3.0).sqrt()).abs() < 1e-12);
        // Changes +1, -1, +1: RMS 1. Second differences -2, +2: RMS 2.
        assert!((s.steer_change_rms_deg - 1.0).abs() < 1e-12);
        assert!((s.steer_second_diff_rms_deg - 2.0).abs() < 1e-12);
        // 9 deg per 1 m: radius 1 / (9 deg in rad).
        assert!((s.tightest_radius_m - 1.0 / 9f64.to_radians()).abs() < 1e-9);
    }

    fn commands(c: &[f64]) -> Summary {
        let mut m = Metrics::default();
        for &c in c {
            m.frame(Sample {
                command_deg: c,
                ..Sample::default()
            });
        }
        m.summary(20.0, 1.0)
    }

    #[test]
    fn fluctuation_measures_on_synthetic_commands() {
        // A ramp of 0.5 deg a frame: every change is 0.5 (RMS 0.5, standard deviation 0), no
        // second difference.
        let ramp: Vec<f64> = (0..50).map(|k| 0.5 * f64::from(k)).collect();
        let s = commands(&ramp);
        assert!((s.steer_change_rms_deg - 0.5).abs() < 1e-12);
        assert!(s.steer_fluctuation_deg.abs() < 1e-12);
        assert!(s.steer_second_diff_rms_deg.abs() < 1e-9);
        // A Nyquist zig-zag of amplitude a: changes +-2a, second differences +-4a.
        let a = 0.3;
        let zig: Vec<f64> = (0..40).map(|k| if k % 2 == 0 { a } else { -a }).collect();
        let s = commands(&zig);
        assert!((s.steer_change_rms_deg - 2.0 * a).abs() < 1e-12);
        assert!((s.steer_second_diff_rms_deg - 4.0 * a).abs() < 1e-12);
        // A slow sine (0.25 Hz at 20 Hz) of the same amplitude: the second difference's gain
        // 4 sin^2(pi f / rate) = 4 sin^2(pi / 80) ~ 0.0062, so its RMS is ~0.0062 a / sqrt 2.
        let slow: Vec<f64> = (0..800)
            .map(|k| a * (2.0 * std::f64::consts::PI * 0.25 * f64::from(k) / 20.0).sin())
            .collect();
        let s = commands(&slow);
        let gain = 4.0 * (std::f64::consts::PI / 80.0).sin().powi(2);
        assert!((s.steer_second_diff_rms_deg - gain * a / 2f64.sqrt()).abs() < 1e-3 * a);
        assert!(s.steer_second_diff_rms_deg < 0.01 * commands(&zig).steer_second_diff_rms_deg);
        // Fewer than two or three frames: 0, not NaN.
        let s = commands(&[1.0]);
        assert_eq!(
            (s.steer_change_rms_deg, s.steer_second_diff_rms_deg),
            (0.0, 0.0)
        );
        let s = commands(&[1.0, 2.0]);
        assert_eq!(
            (s.steer_change_rms_deg, s.steer_second_diff_rms_deg),
            (1.0, 0.0)
        );
    }
}
