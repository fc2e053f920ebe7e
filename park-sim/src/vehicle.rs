//! Vehicle models: a kinematic bicycle (default) and a dynamic bicycle with linear tyres, both
//! behind a steering actuator with first-order lag and a rate limit. Speed is held constant.
//!
//! The state's pose is the rear axle's, in the world frame; a road-wheel angle > 0 turns left.

use lane_vision::span::{Problem, Seg};
use serde::{Deserialize, Serialize};

use crate::within;

/// Which equations move the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Model {
    /// No tyre slip: yaw rate = v tan(delta) / wheelbase.
    Kinematic,
    /// Linear tyres (lateral force = cornering stiffness x slip angle), for the faster runs.
    Dynamic {
        /// Mass, kg.
        mass_kg: f64,
        /// Yaw moment of inertia, kg m^2.
        yaw_inertia_kg_m2: f64,
        /// Distance of the centre of mass ahead of the rear axle, metres.
        cg_ahead_of_rear_m: f64,
        /// Front axle cornering stiffness, N/rad.
        front_stiffness_n_per_rad: f64,
        /// Rear axle cornering stiffness, N/rad.
        rear_stiffness_n_per_rad: f64,
    },
}

/// The simulated shuttle (design.md: wheelbase 2.0 m, width 1.4 m, 35 deg).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleParams {
    /// Wheelbase, metres.
    pub wheelbase_m: f64,
    /// Body width, metres.
    pub width_m: f64,
    /// Body length ahead of the front axle, metres.
    pub front_overhang_m: f64,
    /// Body length behind the rear axle, metres.
    pub rear_overhang_m: f64,
    /// The camera's position ahead of the rear axle, metres (on the centreline).
    pub camera_ahead_m: f64,
    /// Largest road-wheel angle, degrees.
    pub max_steer_deg: f64,
    /// Steering actuator time constant, seconds.
    pub actuator_lag_s: f64,
    /// Steering actuator rate limit, degrees per second.
    pub actuator_rate_deg_s: f64,
    /// The equations of motion.
    pub model: Model,
    /// How much further down than its file says the simulated camera really looks, degrees
    /// (> 0 pitched down more; a bumped camera): the renderer uses the file's camera with this
    /// pitch added, the lane pipeline still reads the file. 0 by default; within 10 deg; needs
    /// a `Mounted` camera.
    pub camera_pitch_error_deg: f64,
    /// How much further right than its file says the simulated camera really looks, degrees
    /// (> 0 right), as [`VehicleParams::camera_pitch_error_deg`].
    pub camera_yaw_error_deg: f64,
}

impl Default for VehicleParams {
    /// The park shuttle: camera above the front axle, 0.1 s actuator lag, 60 deg/s.
    fn default() -> Self {
        Self {
            wheelbase_m: 2.0,
            width_m: 1.4,
            front_overhang_m: 0.45,
            rear_overhang_m: 0.35,
            camera_ahead_m: 2.0,
            max_steer_deg: 35.0,
            actuator_lag_s: 0.1,
            actuator_rate_deg_s: 60.0,
            model: Model::Kinematic,
            camera_pitch_error_deg: 0.0,
            camera_yaw_error_deg: 0.0,
        }
    }
}

impl VehicleParams {
    /// Checks the numbers: a wheelbase and width of (0, 20] m, overhangs of [0, 20] m, the
    /// camera within 20 m of the rear axle, a steering limit of (0, 89) deg, a rate limit of
    /// (0, 10000] deg/s, a lag of [0, 10] s, camera angle errors within 10 deg, and a dynamic model's finite positive mass,
    /// inertia and stiffnesses with the centre of mass between the axles. Paths are relative
    /// to the parameters (`wheelbase_m`).
    ///
    /// # Errors
    /// The first value out of range, with its field.
    pub fn check(&self) -> Result<(), Problem> {
        let at = |name| vec![Seg::Field(name)];
        for (name, v, hi) in [
            ("wheelbase_m", self.wheelbase_m, 20.0),
            ("width_m", self.width_m, 20.0),
            ("max_steer_deg", self.max_steer_deg, 89.0),
            ("actuator_rate_deg_s", self.actuator_rate_deg_s, 10_000.0),
        ] {
            if !(v > 0.0 && v <= hi) {
                return Err(Problem::new(
                    at(name),
                    format!("must be finite, > 0 and at most {hi} (got {v})"),
                ));
            }
        }
        if self.max_steer_deg >= 89.0 {
            return Err(Problem::new(
                at("max_steer_deg"),
                format!("must be < 89 deg (got {})", self.max_steer_deg),
            ));
        }
        within("front_overhang_m", self.front_overhang_m, 0.0, 20.0)?;
        within("rear_overhang_m", self.rear_overhang_m, 0.0, 20.0)?;
        within("camera_ahead_m", self.camera_ahead_m, -20.0, 20.0)?;
        within("actuator_lag_s", self.actuator_lag_s, 0.0, 10.0)?;
        within(
            "camera_pitch_error_deg",
            self.camera_pitch_error_deg,
            -10.0,
            10.0,
        )?;
        within(
            "camera_yaw_error_deg",
            self.camera_yaw_error_deg,
            -10.0,
            10.0,
        )?;
        if let Model::Dynamic {
            mass_kg,
            yaw_inertia_kg_m2,
            cg_ahead_of_rear_m,
            front_stiffness_n_per_rad,
            rear_stiffness_n_per_rad,
        } = self.model
        {
            let ok = [
                mass_kg,
                yaw_inertia_kg_m2,
                front_stiffness_n_per_rad,
                rear_stiffness_n_per_rad,
            ]
            .iter()
            .all(|v| *v > 0.0 && v.is_finite());
            if !(ok && cg_ahead_of_rear_m > 0.0 && cg_ahead_of_rear_m < self.wheelbase_m) {
                return Err(Problem::new(
                    at("model"),
                    "Dynamic needs finite positive mass, inertia and stiffnesses and the centre of mass between the axles",
                ));
            }
        }
        Ok(())
    }

    /// [`VehicleParams::check`] as a message starting `vehicle:`.
    ///
    /// # Errors
    /// A value out of range, named.
    pub fn validate(&self) -> Result<(), String> {
        self.check().map_err(|p| format!("vehicle: {p}"))
    }
}

/// The vehicle's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VehicleState {
    /// Rear axle, world frame, metres.
    pub x_m: f64,
    /// Rear axle, world frame, metres.
    pub y_m: f64,
    /// Heading, radians counter-clockwise from x.
    pub yaw_rad: f64,
    /// Road-wheel angle, radians, > 0 left.
    pub steer_rad: f64,
    /// Lateral velocity of the centre of mass, m/s (dynamic model).
    pub vy_mps: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate_rps: f64,
}

/// A vehicle: parameters and state.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// The parameters.
    pub params: VehicleParams,
    /// The state.
    pub state: VehicleState,
}

impl Vehicle {
    /// A vehicle at rest pose `(x, y, yaw)` with straight wheels.
    #[must_use]
    pub fn new(params: VehicleParams, x_m: f64, y_m: f64, yaw_rad: f64) -> Self {
        Self {
            params,
            state: VehicleState {
                x_m,
                y_m,
                yaw_rad,
                ..VehicleState::default()
            },
        }
    }

    /// A world point given in the vehicle frame (`ahead_m` forward of the rear axle,
    /// `left_m` to the left).
    #[must_use]
    pub fn point(&self, ahead_m: f64, left_m: f64) -> (f64, f64) {
        let (s, c) = self.state.yaw_rad.sin_cos();
        (
            self.state.x_m + c * ahead_m - s * left_m,
            self.state.y_m + s * ahead_m + c * left_m,
        )
    }

    /// The body's four corners in the world frame.
    #[must_use]
    pub fn corners(&self) -> [(f64, f64); 4] {
        let p = &self.params;
        let (f, r, w) = (
            p.wheelbase_m + p.front_overhang_m,
            -p.rear_overhang_m,
            p.width_m / 2.0,
        );
        [
            self.point(f, w),
            self.point(f, -w),
            self.point(r, w),
            self.point(r, -w),
        ]
    }

    /// Advances by `dt_s` at `speed_mps` with the actuator asked for `command_deg`; a
    /// negative or non-finite step does nothing (time does not run backwards).
    pub fn step(&mut self, command_deg: f64, speed_mps: f64, dt_s: f64) {
        if !(dt_s >= 0.0 && dt_s.is_finite()) {
            return;
        }
        let p = self.params;
        let s = &mut self.state;
        // `clamp` panics on bounds out of order or NaN: parameters that skipped
        // `VehicleParams::check` give a zero range instead.
        let max = p.max_steer_deg.to_radians().abs().max(0.0);
        let target = if command_deg.is_finite() {
            command_deg.to_radians().clamp(-max, max)
        } else {
            0.0
        };
        // First-order lag, then the rate limit.
        let want = if p.actuator_lag_s > 0.0 {
            (target - s.steer_rad) * (dt_s / p.actuator_lag_s).min(1.0)
        } else {
            target - s.steer_rad
        };
        let rate = (p.actuator_rate_deg_s.to_radians() * dt_s).abs().max(0.0);
        s.steer_rad = (s.steer_rad + want.clamp(-rate, rate)).clamp(-max, max);
        let v = speed_mps;
        match p.model {
            Model::Kinematic => {
                s.yaw_rate_rps = v * s.steer_rad.tan() / p.wheelbase_m;
                s.vy_mps = 0.0;
                // The heading at mid-step: second-order exact on arcs.
                let (sy, cy) = (s.yaw_rad + 0.5 * s.yaw_rate_rps * dt_s).sin_cos();
                s.x_m += v * cy * dt_s;
                s.y_m += v * sy * dt_s;
                s.yaw_rad += s.yaw_rate_rps * dt_s;
            }
            Model::Dynamic {
                mass_kg,
                yaw_inertia_kg_m2,
                cg_ahead_of_rear_m,
                front_stiffness_n_per_rad,
                rear_stiffness_n_per_rad,
            } => {
                let (a, b) = (p.wheelbase_m - cg_ahead_of_rear_m, cg_ahead_of_rear_m);
                let vx = v.max(0.1);
                let alpha_f = s.steer_rad - (s.vy_mps + a * s.yaw_rate_rps) / vx;
                let alpha_r = -(s.vy_mps - b * s.yaw_rate_rps) / vx;
                let fy_f = front_stiffness_n_per_rad * alpha_f;
                let fy_r = rear_stiffness_n_per_rad * alpha_r;
                let dvy = (fy_f * s.steer_rad.cos() + fy_r) / mass_kg - vx * s.yaw_rate_rps;
                let dr = (a * fy_f * s.steer_rad.cos() - b * fy_r) / yaw_inertia_kg_m2;
                s.vy_mps += dvy * dt_s;
                s.yaw_rate_rps += dr * dt_s;
                // The rear axle's velocity: the centre of mass's minus the yaw rate's share.
                let vy_rear = s.vy_mps - b * s.yaw_rate_rps;
                let (sy, cy) = (s.yaw_rad + 0.5 * s.yaw_rate_rps * dt_s).sin_cos();
                s.x_m += (vx * cy - vy_rear * sy) * dt_s;
                s.y_m += (vx * sy + vy_rear * cy) * dt_s;
                s.yaw_rad += s.yaw_rate_rps * dt_s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinematic_circle_has_the_bicycle_radius_and_turns_left() {
        let mut v = Vehicle::new(VehicleParams::default(), 0.0, 0.0, 0.0);
        let delta = 2.0f64.atan2(5.0); // radius 5 m at the rear axle
        let mut centres = Vec::new();
        for i in 0..20_000 {
            v.step(delta.to_degrees(), 2.0, 1e-3);
            if i > 2000 && i % 3000 == 0 {
                let s = v.state;
                centres.push((s.x_m - 5.0 * s.yaw_rad.sin(), s.y_m + 5.0 * s.yaw_rad.cos()));
            }
        }
        // After the actuator's transient the rear axle circles one centre at 5 m, to the left.
        assert!((v.state.yaw_rate_rps - 2.0 / 5.0).abs() < 1e-9);
        for c in &centres {
            let gap = (c.0 - centres[0].0).hypot(c.1 - centres[0].1);
            assert!(gap < 1e-3, "centres {centres:?}");
        }
        assert!((v.state.steer_rad - delta).abs() < 1e-9);
    }

    #[test]
    fn actuator_obeys_its_rate_limit() {
        let mut v = Vehicle::new(VehicleParams::default(), 0.0, 0.0, 0.0);
        v.step(30.0, 2.0, 0.05);
        assert!((v.state.steer_rad.to_degrees() - 3.0).abs() < 1e-9);
        v.step(f64::NAN, 2.0, 0.05);
        assert!(v.state.steer_rad.to_degrees() < 3.0);
    }

    #[test]
    fn dynamic_matches_kinematic_at_low_lateral_acceleration() {
        let dynamic = VehicleParams {
            model: Model::Dynamic {
                mass_kg: 800.0,
                yaw_inertia_kg_m2: 900.0,
                cg_ahead_of_rear_m: 1.0,
                front_stiffness_n_per_rad: 40_000.0,
                rear_stiffness_n_per_rad: 40_000.0,
            },
            ..VehicleParams::default()
        };
        let mut k = Vehicle::new(VehicleParams::default(), 0.0, 0.0, 0.0);
        let mut d = Vehicle::new(dynamic, 0.0, 0.0, 0.0);
        for _ in 0..10_000 {
            k.step(3.0, 2.78, 1e-3);
            d.step(3.0, 2.78, 1e-3);
        }
        let gap = (k.state.x_m - d.state.x_m).hypot(k.state.y_m - d.state.y_m);
        assert!(gap < 0.2, "gap {gap}");
        assert!(gap > 0.0);
    }
}
