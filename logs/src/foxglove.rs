//! Foxglove's well-known messages as the log writes them: what makes the 3D
//! panel show the vehicle, its target and the drawing of the octorotor, and
//! the events panel list the executive's events, with no set-up.
//!
//! Owns the frames' names, the shapes of `/tf`, `/octorotor` and `/events`
//! built from the project's records, and the drawing of the vehicle. The
//! message types and their descriptors are the `foxglove` crate's (Foxglove's
//! own, generated from its schemas), not written again here. Nothing here
//! touches a file.

use foxglove::messages::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, Duration, FrameTransform,
    FrameTransforms, Log, Pose as FoxPose, Quaternion, SceneEntity, SceneUpdate, Timestamp,
    Vector3,
};

use crate::record::{Level, Pose};

/// The fixed frame: inertial, z up (MATH.md's convention, and Foxglove's).
pub const WORLD: &str = "world";
/// The vehicle's body frame.
pub const BODY: &str = "body";
/// The desired pose's frame.
pub const DESIRED: &str = "desired";
/// The body's origin with the world's axes (no rotation): what a 3D view
/// follows, so that following the vehicle does not turn the world with it.
pub const VEHICLE: &str = "vehicle";

/// Which of the log's frames a transform is of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Frame {
    /// [`BODY`]: the vehicle's true pose.
    Body,
    /// [`DESIRED`]: the target.
    Desired,
    /// Any other ([`VEHICLE`] repeats the body's position).
    Other,
}

impl Frame {
    /// The frame a transform to `child_frame_id` is of.
    #[must_use]
    pub fn of(child_frame_id: &str) -> Self {
        match child_frame_id {
            BODY => Self::Body,
            DESIRED => Self::Desired,
            _ => Self::Other,
        }
    }
}

/// A time in nanoseconds since the Unix epoch as Foxglove's `Timestamp`
/// (whose seconds are a u32: saturated after 2106).
#[must_use]
pub fn timestamp(ns: u64) -> Timestamp {
    let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    // Below 1e9, so the constructor has nothing to carry.
    Timestamp::new(sec, (ns % 1_000_000_000) as u32)
}

fn vector(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

/// The project's `[w, x, y, z]` in Foxglove's field order.
fn quaternion(q: [f64; 4]) -> Quaternion {
    Quaternion {
        x: q[1],
        y: q[2],
        z: q[3],
        w: q[0],
    }
}

/// A transform from `world` to `child` (allocates its frame names: build
/// one with this, then refill it with [`set_pose`]).
#[must_use]
pub fn from_world(child: &str, time_ns: u64, pose: &Pose) -> FrameTransform {
    let mut t = FrameTransform {
        parent_frame_id: WORLD.to_string(),
        child_frame_id: child.to_string(),
        ..FrameTransform::default()
    };
    set_pose(&mut t, time_ns, pose);
    t
}

/// Puts `pose` at `time_ns` into `t`, keeping its frames (no allocation).
pub fn set_pose(t: &mut FrameTransform, time_ns: u64, pose: &Pose) {
    t.timestamp = Some(timestamp(time_ns));
    t.translation = Some(vector(pose.position));
    t.rotation = Some(quaternion(pose.attitude));
}

/// The pose a transform carries (a field the message leaves out reads as
/// protobuf's default, zero).
#[must_use]
pub fn pose_of(t: &FrameTransform) -> Pose {
    let p = t.translation.unwrap_or_default();
    let q = t.rotation.unwrap_or_default();
    Pose {
        position: [p.x, p.y, p.z],
        attitude: [q.w, q.x, q.y, q.z],
    }
}

/// `/tf`'s message for a run: `world -> body`, `world -> desired` when the
/// run has a target (free flight has none), then `world -> vehicle`.
#[must_use]
pub fn transforms(with_desired: bool) -> FrameTransforms {
    let mut transforms = vec![from_world(BODY, 0, &Pose::default())];
    if with_desired {
        transforms.push(from_world(DESIRED, 0, &Pose::default()));
    }
    transforms.push(from_world(VEHICLE, 0, &Pose::default()));
    FrameTransforms { transforms }
}

/// Puts a cycle's poses at `time_ns` into a message of [`transforms`],
/// keeping its frames (no allocation).
pub fn set_poses(m: &mut FrameTransforms, time_ns: u64, vehicle: &Pose, desired: &Pose) {
    let position_only = Pose {
        position: vehicle.position,
        ..Pose::default()
    };
    for t in &mut m.transforms {
        let pose = match Frame::of(&t.child_frame_id) {
            Frame::Body => vehicle,
            Frame::Desired => desired,
            Frame::Other => &position_only,
        };
        set_pose(t, time_ns, pose);
    }
}

/// An event as `foxglove.Log`.
#[must_use]
pub fn log(time_ns: u64, level: Level, message: String) -> Log {
    Log {
        timestamp: Some(timestamp(time_ns)),
        level: i32::from(level.foxglove()),
        message,
        name: "octohil".to_string(),
        file: String::new(),
        line: 0,
    }
}

/// Height of a rotor disc as drawn [m].
const DISC_THICKNESS_M: f64 = 0.01;
/// Vertical distance of each rotor of a coaxial pair from the arm [m].
const COAXIAL_OFFSET_M: f64 = 0.035;

/// A pose in the body frame for the drawing.
fn at(x: f64, y: f64, z: f64, orientation: Quaternion) -> Option<FoxPose> {
    Some(FoxPose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(orientation),
    })
}

/// A rotation by `angle` about z.
fn about_z(angle: f64) -> Quaternion {
    let h = angle / 2.0;
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: h.sin(),
        w: h.cos(),
    }
}

const IDENTITY: Quaternion = Quaternion {
    x: 0.0,
    y: 0.0,
    z: 0.0,
    w: 1.0,
};

/// The octorotor in its body frame: a hub, four arms in an X (45°, 135°,
/// 225°, 315°, MATH.md D21), a coaxial pair of rotor discs at each tip
/// (upper light, lower dark) and a red arrow along body +x. Only the arm
/// length comes from the model; the rest is drawing. The discs' diameter
/// (0.6 of the arm) keeps neighbouring pairs apart.
#[must_use]
pub fn octorotor(arm_length_m: f64, time_ns: u64) -> SceneUpdate {
    let l = arm_length_m;
    let grey = Some(Color {
        r: 0.25,
        g: 0.25,
        b: 0.28,
        a: 1.0,
    });
    let mut cubes = vec![CubePrimitive {
        pose: at(0.0, 0.0, 0.0, IDENTITY),
        size: Some(vector([0.3 * l, 0.3 * l, 0.2 * l])),
        color: grey,
    }];
    let mut cylinders = Vec::new();
    for i in 0..4 {
        let angle = std::f64::consts::FRAC_PI_4 + f64::from(i) * std::f64::consts::FRAC_PI_2;
        let (s, c) = angle.sin_cos();
        cubes.push(CubePrimitive {
            pose: at(c * l / 2.0, s * l / 2.0, 0.0, about_z(angle)),
            size: Some(vector([l, 0.08 * l, 0.08 * l])),
            color: grey,
        });
        for (z, shade) in [(COAXIAL_OFFSET_M, 0.85), (-COAXIAL_OFFSET_M, 0.45)] {
            cylinders.push(CylinderPrimitive {
                pose: at(c * l, s * l, z, IDENTITY),
                size: Some(vector([1.2 * l, 1.2 * l, DISC_THICKNESS_M])),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(Color {
                    r: 0.2 * shade,
                    g: 0.5 * shade,
                    b: shade,
                    a: 0.6,
                }),
            });
        }
    }
    let heading = ArrowPrimitive {
        pose: at(0.0, 0.0, 0.0, IDENTITY),
        shaft_length: 0.8 * l,
        shaft_diameter: 0.05 * l,
        head_length: 0.25 * l,
        head_diameter: 0.15 * l,
        color: Some(Color {
            r: 0.9,
            g: 0.1,
            b: 0.1,
            a: 1.0,
        }),
    };
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp(time_ns)),
            frame_id: BODY.to_string(),
            id: "octorotor".to_string(),
            lifetime: Some(Duration::new(0, 0)),
            frame_locked: true,
            cubes,
            cylinders,
            arrows: vec![heading],
            ..SceneEntity::default()
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_split_into_seconds_and_nanoseconds() {
        let t = timestamp(1_700_000_000_123_456_789);
        assert_eq!((t.sec(), t.nsec()), (1_700_000_000, 123_456_789));
        assert_eq!(t.total_nanos(), 1_700_000_000_123_456_789);
    }

    #[test]
    fn poses_survive_the_foxglove_quaternion_order() {
        let p = Pose {
            position: [1.0, -2.0, 3.5],
            attitude: [0.5, 0.5, -0.5, 0.5],
        };
        let t = from_world(BODY, 7, &p);
        let q = t.rotation.unwrap_or_default();
        assert_eq!((q.w, q.y), (0.5, -0.5));
        assert_eq!(pose_of(&t), p);
    }

    #[test]
    fn free_flight_has_no_desired_frame() {
        let frames = |d| -> Vec<String> {
            transforms(d)
                .transforms
                .into_iter()
                .map(|t| t.child_frame_id)
                .collect()
        };
        assert_eq!(frames(true), [BODY, DESIRED, VEHICLE]);
        assert_eq!(frames(false), [BODY, VEHICLE]);
    }

    #[test]
    fn the_followed_frame_has_the_body_s_position_and_no_rotation() {
        let body = Pose {
            position: [1.0, 2.0, 3.0],
            attitude: [0.0, 1.0, 0.0, 0.0],
        };
        let target = Pose {
            position: [4.0, 5.0, 6.0],
            ..Pose::default()
        };
        let mut m = transforms(true);
        set_poses(&mut m, 9, &body, &target);
        let poses: Vec<Pose> = m.transforms.iter().map(pose_of).collect();
        assert_eq!(poses[0], body);
        assert_eq!(poses[1], target);
        assert_eq!(poses[2].position, body.position);
        assert_eq!(poses[2].attitude, [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(Frame::of(&m.transforms[2].child_frame_id), Frame::Other);
    }

    #[test]
    fn the_drawing_has_four_arms_and_eight_rotors_at_the_arm_length() {
        let s = octorotor(0.225, 0);
        let e = &s.entities[0];
        assert_eq!(e.frame_id, BODY);
        assert!(e.frame_locked);
        assert_eq!(e.cylinders.len(), 8);
        assert_eq!(e.cubes.len(), 5);
        let centres: Vec<Vector3> = e
            .cylinders
            .iter()
            .map(|c| c.pose.and_then(|p| p.position).unwrap_or_default())
            .collect();
        for c in &centres {
            let r = c.x.hypot(c.y);
            assert!((r - 0.225).abs() < 1e-12, "{r}");
        }
        let above = centres.iter().filter(|c| c.z > 0.0).count();
        assert_eq!(above, 4, "one upper and one lower rotor per arm");
    }
}
