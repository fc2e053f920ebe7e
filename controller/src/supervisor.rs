//! The safety supervisor: the last word on every steering frame between the controller and the
//! sink, like an actuator's limiter.
//!
//! Every frame the loop hands it a proposal: a road-wheel angle from the controller, or the
//! fault that kept the controller from giving one (a bad frame, a lost lane, a controller error,
//! a caught panic). What leaves the supervisor is always finite and within the angle and rate
//! limits of [`SteeringLimits`]. A fault holds the last command for `hold_frames` frames in a
//! row, then commands straight wheels with the stop request until a good proposal comes back;
//! a non-finite angle is a fault like any other. There is no path from a fault to "keep the
//! last angle forever".

use crate::steering::{SteeringCommand, SteeringLimits, SteeringStage};

/// Why a frame has no usable controller output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The camera frame could not be read or measured.
    BadFrame,
    /// The lane measurement says the lane is lost.
    LaneLost,
    /// The lane was measured on less evidence than the loop's `min_confidence` asks for.
    LowConfidence,
    /// The controller returned an error (no rule fired, a missing input, ...).
    Controller,
    /// The controller returned a NaN or infinite angle.
    NonFinite,
    /// A stage panicked; the panic was caught and the stage's state reset.
    Panic,
}

/// Faults counted over a run, by kind, and the frames sent with the stop request.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FaultCounts {
    /// Frames that could not be read or measured.
    pub bad_frame: u64,
    /// Frames with a lost lane.
    pub lane_lost: u64,
    /// Frames whose lane rested on less evidence than `min_confidence`.
    pub low_confidence: u64,
    /// Frames whose controller returned an error.
    pub controller: u64,
    /// Frames whose controller returned a non-finite angle.
    pub non_finite: u64,
    /// Frames where a stage panicked.
    pub panic: u64,
    /// Frames sent with the stop request (straight wheels).
    pub stop_frames: u64,
}

impl FaultCounts {
    fn count(&mut self, fault: Fault) {
        match fault {
            Fault::BadFrame => self.bad_frame += 1,
            Fault::LaneLost => self.lane_lost += 1,
            Fault::LowConfidence => self.low_confidence += 1,
            Fault::Controller => self.controller += 1,
            Fault::NonFinite => self.non_finite += 1,
            Fault::Panic => self.panic += 1,
        }
    }
}

/// What the supervisor sends for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The limited command.
    pub command: SteeringCommand,
    /// Whether the stop request goes with it.
    pub stopping: bool,
    /// The fault of this frame, if any.
    pub fault: Option<Fault>,
}

/// The supervisor's state: the limits, the faults in a row, and the counts.
#[derive(Debug, Clone)]
pub struct Supervisor {
    steering: SteeringStage,
    hold_frames: u32,
    faults_in_row: u32,
    counts: FaultCounts,
}

impl Supervisor {
    /// A supervisor with straight wheels, holding the last command for `hold_frames` faulty
    /// frames before it stops.
    #[must_use]
    pub fn new(limits: SteeringLimits, hold_frames: u32) -> Self {
        Self {
            steering: SteeringStage::new(limits),
            hold_frames,
            faults_in_row: 0,
            counts: FaultCounts::default(),
        }
    }

    /// The frame to send for `proposal` (a road-wheel angle, degrees, > 0 left, or the fault
    /// that replaced it) over a period of `dt_s` seconds.
    pub fn decide(&mut self, proposal: Result<f64, Fault>, dt_s: f64) -> Decision {
        let proposal = match proposal {
            Ok(deg) if !deg.is_finite() => Err(Fault::NonFinite),
            p => p,
        };
        match proposal {
            Ok(deg) => {
                self.faults_in_row = 0;
                Decision {
                    command: self.steering.apply(deg, dt_s),
                    stopping: false,
                    fault: None,
                }
            }
            Err(fault) => {
                self.counts.count(fault);
                self.faults_in_row = self.faults_in_row.saturating_add(1);
                let stopping = self.faults_in_row > self.hold_frames;
                let target = if stopping {
                    0.0
                } else {
                    self.steering.last_deg()
                };
                if stopping {
                    self.counts.stop_frames += 1;
                }
                Decision {
                    command: self.steering.apply(target, dt_s),
                    stopping,
                    fault: Some(fault),
                }
            }
        }
    }

    /// Whether the last frame was sent with the stop request (so a good frame after it starts
    /// the controller afresh).
    #[must_use]
    pub fn stopped(&self) -> bool {
        self.faults_in_row > self.hold_frames
    }

    /// The steering limits every command is held to.
    #[must_use]
    pub fn limits(&self) -> &SteeringLimits {
        self.steering.limits()
    }

    /// The counts so far.
    #[must_use]
    pub fn counts(&self) -> FaultCounts {
        self.counts
    }

    /// The frame every run ends with: straight wheels, with the stop request.
    #[must_use]
    pub fn final_command() -> SteeringCommand {
        SteeringCommand {
            road_wheel_deg: 0.0,
            steering_wheel_deg: 0.0,
            limited: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sup() -> Supervisor {
        Supervisor::new(SteeringLimits::default(), 3)
    }

    #[test]
    fn a_fault_holds_then_stops_then_recovers() {
        let mut s = sup();
        for _ in 0..20 {
            s.decide(Ok(-20.0), 0.05);
        }
        let held = s.decide(Err(Fault::Controller), 0.05);
        assert_eq!(held.command.road_wheel_deg, -20.0);
        assert!(!held.stopping);
        s.decide(Err(Fault::Controller), 0.05);
        s.decide(Err(Fault::Controller), 0.05);
        let d = s.decide(Err(Fault::Controller), 0.05);
        assert!(d.stopping, "the fourth fault in a row stops");
        assert!(
            (d.command.road_wheel_deg + 18.5).abs() < 1e-12,
            "towards straight within the rate"
        );
        for _ in 0..30 {
            let d = s.decide(Err(Fault::Controller), 0.05);
            assert!(d.stopping, "a fault that goes on never ends the stop");
        }
        assert_eq!(
            s.decide(Err(Fault::LaneLost), 0.05).command.road_wheel_deg,
            0.0
        );
        assert!(s.stopped());
        let d = s.decide(Ok(1.0), 0.05);
        assert!(!d.stopping && !s.stopped());
        assert_eq!(s.counts().controller, 34);
        assert_eq!(s.counts().lane_lost, 1);
        assert_eq!(s.counts().stop_frames, 32);
    }

    #[test]
    fn non_finite_angles_are_faults() {
        let mut s = sup();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let d = s.decide(Ok(bad), 0.05);
            assert_eq!(d.fault, Some(Fault::NonFinite));
            assert!(d.command.road_wheel_deg.is_finite());
        }
        assert_eq!(s.counts().non_finite, 3);
        assert!(s.decide(Ok(f64::NAN), 0.05).stopping);
    }

    #[test]
    fn output_is_always_within_the_limits() {
        let limits = SteeringLimits::default();
        let mut s = Supervisor::new(limits, 2);
        let proposals = [
            Ok(1e300),
            Ok(-1e300),
            Err(Fault::Panic),
            Ok(f64::MAX),
            Err(Fault::BadFrame),
            Err(Fault::BadFrame),
            Err(Fault::BadFrame),
            Ok(f64::MIN),
        ];
        let mut last = 0.0_f64;
        for _ in 0..50 {
            for p in proposals {
                let c = s.decide(p, 0.05).command;
                assert!(c.road_wheel_deg.abs() <= limits.max_road_wheel_deg);
                assert!((c.road_wheel_deg - last).abs() <= limits.max_rate_deg_s * 0.05 + 1e-9);
                last = c.road_wheel_deg;
            }
        }
    }
}
