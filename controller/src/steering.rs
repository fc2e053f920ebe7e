//! The last stage before the actuator: road-wheel angle and rate limits, and the steering
//! ratio to the steering-wheel angle that the CAN message carries.

use serde::{Deserialize, Serialize};

/// Limits of the steering system, from the vehicle's configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteeringLimits {
    /// Largest road-wheel angle either way, degrees.
    pub max_road_wheel_deg: f64,
    /// Largest road-wheel angle rate, degrees per second.
    pub max_rate_deg_s: f64,
    /// Steering-wheel angle per road-wheel angle.
    pub steering_ratio: f64,
}

impl SteeringLimits {
    /// Checks that the limits can steer a vehicle: finite, positive, within physical ranges.
    /// Returns the offending field's name and why, for a located message.
    ///
    /// # Errors
    /// `(field, reason)` of the first limit out of range.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let range = |field: &'static str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v > lo && v <= hi {
                Ok(())
            } else {
                Err((field, format!("{v} is not in ({lo}, {hi}]")))
            }
        };
        range("max_road_wheel_deg", self.max_road_wheel_deg, 0.0, 90.0)?;
        range("max_rate_deg_s", self.max_rate_deg_s, 0.0, 2000.0)?;
        range("steering_ratio", self.steering_ratio, 0.0, 100.0)
    }
}

impl Default for SteeringLimits {
    /// The park shuttle of design.md: 35 deg, 30 deg/s, ratio 16.
    fn default() -> Self {
        Self {
            max_road_wheel_deg: 35.0,
            max_rate_deg_s: 30.0,
            steering_ratio: 16.0,
        }
    }
}

/// A command after the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteeringCommand {
    /// Road-wheel angle, degrees, > 0 turns left.
    pub road_wheel_deg: f64,
    /// Steering-wheel angle, degrees, > 0 turns left.
    pub steering_wheel_deg: f64,
    /// Whether a limit changed the request.
    pub limited: bool,
}

/// Applies [`SteeringLimits`] frame after frame (the rate limit needs the last command).
#[derive(Debug, Clone, PartialEq)]
pub struct SteeringStage {
    limits: SteeringLimits,
    last_deg: f64,
}

impl SteeringStage {
    /// A stage starting from straight wheels.
    #[must_use]
    pub fn new(limits: SteeringLimits) -> Self {
        Self {
            limits,
            last_deg: 0.0,
        }
    }

    /// Limits a requested road-wheel angle (degrees) over a period of `dt_s` seconds; a
    /// non-finite request is treated as straight wheels, within the rate limit.
    pub fn apply(&mut self, request_deg: f64, dt_s: f64) -> SteeringCommand {
        let l = &self.limits;
        let request = if request_deg.is_finite() {
            request_deg
        } else {
            0.0
        };
        let step = l.max_rate_deg_s * dt_s.max(0.0);
        // min/max rather than clamp: limits are validated on load, but a NaN or inverted limit
        // must still give a bounded angle here, never a panic on the control path.
        let out = request
            .min(l.max_road_wheel_deg)
            .max(-l.max_road_wheel_deg)
            .min(self.last_deg + step)
            .max(self.last_deg - step);
        let out = if out.is_finite() { out } else { 0.0 };
        self.last_deg = out;
        SteeringCommand {
            road_wheel_deg: out,
            steering_wheel_deg: out * l.steering_ratio,
            limited: out != request_deg,
        }
    }

    /// The limits applied.
    #[must_use]
    pub fn limits(&self) -> &SteeringLimits {
        &self.limits
    }

    /// The last command's road-wheel angle.
    #[must_use]
    pub fn last_deg(&self) -> f64 {
        self.last_deg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_and_rate_limits_then_ratio() {
        let mut s = SteeringStage::new(SteeringLimits::default());
        let c = s.apply(10.0, 0.05);
        assert!((c.road_wheel_deg - 1.5).abs() < 1e-12, "30 deg/s x 0.05 s");
        assert!((c.steering_wheel_deg - 24.0).abs() < 1e-12);
        assert!(c.limited);
        for _ in 0..100 {
            s.apply(90.0, 0.05);
        }
        assert_eq!(s.last_deg(), 35.0);
        let c = s.apply(f64::NAN, 0.05);
        assert!(
            (c.road_wheel_deg - 33.5).abs() < 1e-12,
            "towards straight, within the rate"
        );
        let c = s.apply(33.5, 0.05);
        assert!(!c.limited);
    }
}
