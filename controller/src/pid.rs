//! The paper's incremental PID (eqs 3-6..3-11), in two forms.
//!
//! With cte[n-1] = cte[n-2] = 0 at start:
//! `p = cte[n] - cte[n-1]`, `i = cte[n]`, `d = cte[n] - 2 cte[n-1] + cte[n-2]`,
//! `du = -(Kp p + Ki i + Kd d)`.
//! - [`PidForm::Literal`] sends `du` itself, as eq 3-11 is written: it then acts as a
//!   proportional term on CTE with gain Ki, a derivative term with gain Kp and a second
//!   difference with gain Kd. The paper's gains were tuned for this form; it is the default.
//! - [`PidForm::Accumulated`] sends `u[n] = u[n-1] + du`, the usual velocity-form PID. The limits
//!   clamp the accumulated value itself, so it cannot wind up beyond them (clamping anti-windup).
//!
//! Gains are per control period (the paper's), not per second: retune them when the frame rate
//! changes.

use serde::{Deserialize, Serialize};

/// The two readings of eq 3-11.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum PidForm {
    /// Eq 3-11 exactly: the increment is the output.
    #[default]
    Literal,
    /// The increment is added to the previous output, which is clamped (anti-windup).
    Accumulated,
}

/// Gains and limits of the PID, as written in a controller's RON configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidConfig {
    /// Gain on the first difference of CTE (eq 3-6).
    pub kp: f64,
    /// Gain on CTE itself (eq 3-7).
    pub ki: f64,
    /// Gain on the second difference of CTE (eq 3-8).
    pub kd: f64,
    /// Which reading of eq 3-11.
    #[serde(default)]
    pub form: PidForm,
    /// Output limit, road-wheel degrees (+-).
    #[serde(default = "default_max_deg")]
    pub max_deg: f64,
    /// Output rate limit, degrees per second (none when absent).
    #[serde(default)]
    pub max_rate_deg_s: Option<f64>,
}

fn default_max_deg() -> f64 {
    35.0
}

impl PidConfig {
    /// Checks that gains are finite and limits positive.
    ///
    /// # Errors
    /// A sentence naming the bad parameter.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [("kp", self.kp), ("ki", self.ki), ("kd", self.kd)] {
            if !v.is_finite() {
                return Err(format!("pid.{name} must be a finite number, got {v}"));
            }
        }
        if !(self.max_deg > 0.0 && self.max_deg.is_finite()) {
            return Err(format!("pid.max_deg must be > 0, got {}", self.max_deg));
        }
        if let Some(r) = self.max_rate_deg_s {
            if !(r > 0.0 && r.is_finite()) {
                return Err(format!("pid.max_rate_deg_s must be > 0, got {r}"));
            }
        }
        Ok(())
    }
}

/// The incremental PID's state.
#[derive(Debug, Clone, PartialEq)]
pub struct IncrementalPid {
    config: PidConfig,
    cte_1: f64,
    cte_2: f64,
    output_deg: f64,
}

impl IncrementalPid {
    /// A PID at rest (cte[n-1] = cte[n-2] = 0, output 0).
    #[must_use]
    pub fn new(config: PidConfig) -> Self {
        Self {
            config,
            cte_1: 0.0,
            cte_2: 0.0,
            output_deg: 0.0,
        }
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &PidConfig {
        &self.config
    }

    /// One control period: the steering command (road-wheel degrees, > 0 left) for `cte`.
    /// A non-finite `cte` leaves the state untouched and returns the last output.
    pub fn update(&mut self, cte: f64, dt_s: f64) -> f64 {
        if !cte.is_finite() {
            return self.output_deg;
        }
        let c = &self.config;
        let p = cte - self.cte_1;
        let i = cte;
        let d = cte - 2.0 * self.cte_1 + self.cte_2;
        self.cte_2 = self.cte_1;
        self.cte_1 = cte;
        let du = -(c.kp * p + c.ki * i + c.kd * d);
        let raw = match c.form {
            PidForm::Literal => du,
            PidForm::Accumulated => self.output_deg + du,
        };
        let mut out = raw.clamp(-c.max_deg, c.max_deg);
        if let Some(rate) = c.max_rate_deg_s {
            let step = rate * dt_s.max(0.0);
            out = out.clamp(self.output_deg - step, self.output_deg + step);
        }
        self.output_deg = out;
        out
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.cte_1 = 0.0;
        self.cte_2 = 0.0;
        self.output_deg = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(form: PidForm) -> PidConfig {
        PidConfig {
            kp: 10.0,
            ki: 14.0,
            kd: 1.0,
            form,
            max_deg: 35.0,
            max_rate_deg_s: None,
        }
    }

    // cte = 0.1, 0.2, 0.2, 0.0 with (Kp, Ki, Kd) = (10, 14, 1), by hand:
    // n=1: p 0.1, i 0.1, d 0.1 -> du = -(1.0 + 1.4 + 0.1) = -2.5
    // n=2: p 0.1, i 0.2, d 0.0 -> du = -(1.0 + 2.8 + 0.0) = -3.8
    // n=3: p 0.0, i 0.2, d -0.1 -> du = -(0.0 + 2.8 - 0.1) = -2.7
    // n=4: p -0.2, i 0.0, d -0.2 -> du = -(-2.0 + 0.0 - 0.2) = 2.2
    const CTE: [f64; 4] = [0.1, 0.2, 0.2, 0.0];

    #[test]
    fn literal_form_matches_the_hand_computed_sequence() {
        let mut pid = IncrementalPid::new(cfg(PidForm::Literal));
        let out: Vec<f64> = CTE.iter().map(|&e| pid.update(e, 0.05)).collect();
        for (a, b) in out.iter().zip([-2.5, -3.8, -2.7, 2.2]) {
            assert!((a - b).abs() < 1e-12, "{out:?}");
        }
    }

    #[test]
    fn accumulated_form_sums_the_increments() {
        let mut pid = IncrementalPid::new(cfg(PidForm::Accumulated));
        let out: Vec<f64> = CTE.iter().map(|&e| pid.update(e, 0.05)).collect();
        for (a, b) in out.iter().zip([-2.5, -6.3, -9.0, -6.8]) {
            assert!((a - b).abs() < 1e-12, "{out:?}");
        }
    }

    #[test]
    fn limits_clamp_and_prevent_windup() {
        let mut pid = IncrementalPid::new(PidConfig {
            max_deg: 5.0,
            ..cfg(PidForm::Accumulated)
        });
        for _ in 0..50 {
            assert!(pid.update(1.0, 0.05) >= -5.0);
        }
        assert_eq!(pid.update(1.0, 0.05), -5.0);
        // Clamped at the limit, the state did not wind up: one negative error moves it at once.
        assert!(pid.update(-1.0, 0.05) > -5.0);

        let mut pid = IncrementalPid::new(PidConfig {
            max_rate_deg_s: Some(20.0),
            ..cfg(PidForm::Literal)
        });
        assert!(
            (pid.update(1.0, 0.05) + 1.0).abs() < 1e-12,
            "20 deg/s over 0.05 s is 1 deg"
        );
    }

    #[test]
    fn reset_and_non_finite_input() {
        let mut pid = IncrementalPid::new(cfg(PidForm::Literal));
        let first = pid.update(0.1, 0.05);
        pid.update(0.3, 0.05);
        assert_eq!(pid.update(f64::NAN, 0.05), pid.update(f64::INFINITY, 0.05));
        pid.reset();
        assert_eq!(pid.update(0.1, 0.05), first);
        assert!(cfg(PidForm::Literal).validate().is_ok());
        assert!(PidConfig {
            ki: f64::NAN,
            ..cfg(PidForm::Literal)
        }
        .validate()
        .is_err());
    }
}
