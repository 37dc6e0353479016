//! Between the pure cores' types and the wire types: one place, so every
//! role converts the same way and a round trip is exact.

use controller::Command;
use io::wire::VehicleState;
use plant::nalgebra::{Quaternion, Vector3};
use plant::{DualVector, Measurement};

/// A measurement as it travels.
#[must_use]
pub fn to_wire(m: &Measurement) -> VehicleState {
    let q = &m.attitude;
    VehicleState {
        position_m: m.position.into(),
        attitude_wxyz: [q.w, q.i, q.j, q.k],
        velocity_mps: m.velocity.into(),
        angular_velocity_radps: m.angular_velocity.into(),
    }
}

/// A measurement from the wire.
#[must_use]
pub fn from_wire(s: &VehicleState) -> Measurement {
    let a = s.attitude_wxyz;
    Measurement {
        position: Vector3::from(s.position_m),
        attitude: Quaternion::new(a[0], a[1], a[2], a[3]),
        velocity: Vector3::from(s.velocity_mps),
        angular_velocity: Vector3::from(s.angular_velocity_radps),
    }
}

/// A command from its three wire arrays.
#[must_use]
pub fn command(wrench: [f64; 6], unsaturated: [f64; 6], surface: [f64; 6]) -> Command {
    Command {
        wrench: DualVector::from_array(wrench),
        unsaturated: DualVector::from_array(unsaturated),
        surface: DualVector::from_array(surface),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measurement_round_trip_is_exact() {
        let m = Measurement {
            position: Vector3::new(0.1, -2.0, 3.5),
            attitude: Quaternion::new(0.6, 0.0, 0.8, 0.0),
            velocity: Vector3::new(1e-300, 2.0, -0.0),
            angular_velocity: Vector3::new(std::f64::consts::PI, 0.0, 1.0),
        };
        let back = from_wire(&to_wire(&m));
        assert_eq!(back.position, m.position);
        assert_eq!(back.attitude, m.attitude);
        assert_eq!(back.velocity, m.velocity);
        assert_eq!(back.angular_velocity, m.angular_velocity);
    }
}
