//! Foxglove's well-known messages, in their JSON encoding, and the JSON
//! Schemas that name them: what makes Foxglove's 3D panel show the vehicle,
//! its target and the drawing of the octorotor with no set-up.
//!
//! Owns the message shapes (`foxglove.FrameTransform`, `FrameTransforms`,
//! `foxglove.SceneUpdate`, `foxglove.Log`), their schemas and the drawing of
//! the vehicle. The schemas list the fields this project writes, not every
//! field Foxglove defines; Foxglove recognises a message by its schema name
//! and reads the fields present. Nothing here touches a file.

use serde::{Deserialize, Serialize};

use crate::record::Pose;

/// The fixed frame: inertial, z up (MATH.md's convention, and Foxglove's).
pub const WORLD: &str = "world";
/// The vehicle's body frame.
pub const BODY: &str = "body";
/// The desired pose's frame.
pub const DESIRED: &str = "desired";

/// A time as Foxglove's JSON encoding writes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: u64,
    /// Nanoseconds, below 1e9.
    pub nsec: u32,
}

impl Time {
    /// From nanoseconds since the Unix epoch.
    #[must_use]
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }

    /// Back to nanoseconds.
    #[must_use]
    pub fn ns(&self) -> u64 {
        self.sec * 1_000_000_000 + u64::from(self.nsec)
    }
}

/// `foxglove.Vector3`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl From<[f64; 3]> for Vector3 {
    fn from(v: [f64; 3]) -> Self {
        Self {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }
}

/// `foxglove.Quaternion` (Foxglove's order is x, y, z, w).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Quaternion {
    /// From the project's `[w, x, y, z]`.
    #[must_use]
    pub fn from_wxyz(q: [f64; 4]) -> Self {
        Self {
            x: q[1],
            y: q[2],
            z: q[3],
            w: q[0],
        }
    }

    /// Back to `[w, x, y, z]`.
    #[must_use]
    pub fn wxyz(&self) -> [f64; 4] {
        [self.w, self.x, self.y, self.z]
    }

    /// A rotation by `angle` about z.
    #[must_use]
    pub fn about_z(angle: f64) -> Self {
        let h = angle / 2.0;
        Self {
            x: 0.0,
            y: 0.0,
            z: h.sin(),
            w: h.cos(),
        }
    }

    const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };
}

/// `foxglove.Pose`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FoxPose {
    /// Position.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

impl From<&Pose> for FoxPose {
    fn from(p: &Pose) -> Self {
        Self {
            position: p.position.into(),
            orientation: Quaternion::from_wxyz(p.attitude),
        }
    }
}

impl From<&FoxPose> for Pose {
    fn from(p: &FoxPose) -> Self {
        Self {
            position: [p.position.x, p.position.y, p.position.z],
            attitude: p.orientation.wxyz(),
        }
    }
}

/// `foxglove.FrameTransform`: the pose of `child_frame_id` in
/// `parent_frame_id`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameTransform<'a> {
    /// When.
    pub timestamp: Time,
    /// Parent frame.
    pub parent_frame_id: &'a str,
    /// Child frame.
    pub child_frame_id: &'a str,
    /// Child origin in the parent frame.
    pub translation: Vector3,
    /// Child axes in the parent frame.
    pub rotation: Quaternion,
}

impl<'a> FrameTransform<'a> {
    /// `world -> child` at `pose`.
    #[must_use]
    pub fn from_world(child: &'a str, time_ns: u64, pose: &Pose) -> Self {
        let p = FoxPose::from(pose);
        Self {
            timestamp: Time::from_ns(time_ns),
            parent_frame_id: WORLD,
            child_frame_id: child,
            translation: p.position,
            rotation: p.orientation,
        }
    }

    /// The pose this transform carries.
    #[must_use]
    pub fn pose(&self) -> Pose {
        Pose::from(&FoxPose {
            position: self.translation,
            orientation: self.rotation,
        })
    }
}

/// `foxglove.FrameTransforms`: several transforms in one message (the
/// log's `/tf`, one message a cycle instead of one per frame).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameTransforms<'a> {
    /// The transforms.
    #[serde(borrow)]
    pub transforms: [FrameTransform<'a>; 2],
}

/// `foxglove.Log`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Log<'a> {
    /// When.
    pub timestamp: Time,
    /// 1 debug, 2 info, 3 warning, 4 error, 5 fatal.
    pub level: u8,
    /// `kind: detail`.
    pub message: std::borrow::Cow<'a, str>,
    /// Who logged it.
    pub name: &'a str,
    /// Source file (unused: empty).
    pub file: &'a str,
    /// Source line (unused: 0).
    pub line: u32,
}

/// `foxglove.Color`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Color {
    /// Red, 0..1.
    pub r: f64,
    /// Green, 0..1.
    pub g: f64,
    /// Blue, 0..1.
    pub b: f64,
    /// Opacity, 0..1.
    pub a: f64,
}

/// `foxglove.CubePrimitive`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cube {
    /// Centre and orientation.
    pub pose: FoxPose,
    /// Edge lengths.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CylinderPrimitive` (axis along z).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cylinder {
    /// Centre and orientation.
    pub pose: FoxPose,
    /// Bounding box: diameter in x and y, height in z.
    pub size: Vector3,
    /// Bottom face scale, 0..1.
    pub bottom_scale: f64,
    /// Top face scale, 0..1.
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.ArrowPrimitive` (points along its pose's +x).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Arrow {
    /// Tail and direction.
    pub pose: FoxPose,
    /// Shaft length.
    pub shaft_length: f64,
    /// Shaft diameter.
    pub shaft_diameter: f64,
    /// Head length.
    pub head_length: f64,
    /// Head diameter.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.Duration`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    /// Seconds.
    pub sec: i64,
    /// Nanoseconds.
    pub nsec: u32,
}

/// `foxglove.SceneEntity`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneEntity {
    /// When.
    pub timestamp: Time,
    /// The frame the primitives are in.
    pub frame_id: String,
    /// Identity: a later entity with the same id replaces this one.
    pub id: String,
    /// Zero: stays until replaced.
    pub lifetime: Duration,
    /// Follow the frame as it moves.
    pub frame_locked: bool,
    /// Boxes.
    pub cubes: Vec<Cube>,
    /// Cylinders.
    pub cylinders: Vec<Cylinder>,
    /// Arrows.
    pub arrows: Vec<Arrow>,
    /// Key-value pairs about the entity (none). This and the five empty
    /// lists below are required by Foxglove's schema, drawn or not.
    pub metadata: Vec<KeyValue>,
    /// Spheres (none).
    pub spheres: Vec<serde_json::Value>,
    /// Lines (none).
    pub lines: Vec<serde_json::Value>,
    /// Triangle lists (none).
    pub triangles: Vec<serde_json::Value>,
    /// Texts (none).
    pub texts: Vec<serde_json::Value>,
    /// Models (none).
    pub models: Vec<serde_json::Value>,
}

/// `foxglove.KeyValuePair`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeyValue {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// `foxglove.SceneUpdate`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneUpdate {
    /// Removals (none here).
    pub deletions: Vec<serde_json::Value>,
    /// Entities to show.
    pub entities: Vec<SceneEntity>,
}

/// Height of a rotor disc as drawn [m].
const DISC_THICKNESS_M: f64 = 0.01;
/// Vertical distance of each rotor of a coaxial pair from the arm [m].
const COAXIAL_OFFSET_M: f64 = 0.035;

/// The octorotor in its body frame: a hub, four arms in an X (45°, 135°,
/// 225°, 315°, MATH.md D21), a coaxial pair of rotor discs at each tip
/// (upper light, lower dark) and a red arrow along body +x. Only the arm
/// length comes from the model; the rest is drawing. The discs' diameter
/// (0.6 of the arm) keeps neighbouring pairs apart.
#[must_use]
pub fn octorotor(arm_length_m: f64, time_ns: u64) -> SceneUpdate {
    let l = arm_length_m;
    let grey = Color {
        r: 0.25,
        g: 0.25,
        b: 0.28,
        a: 1.0,
    };
    let at = |x: f64, y: f64, z: f64, orientation: Quaternion| FoxPose {
        position: Vector3 { x, y, z },
        orientation,
    };
    let mut cubes = vec![Cube {
        pose: at(0.0, 0.0, 0.0, Quaternion::IDENTITY),
        size: Vector3 {
            x: 0.3 * l,
            y: 0.3 * l,
            z: 0.2 * l,
        },
        color: grey,
    }];
    let mut cylinders = Vec::new();
    for i in 0..4 {
        let angle = std::f64::consts::FRAC_PI_4 + f64::from(i) * std::f64::consts::FRAC_PI_2;
        let (s, c) = angle.sin_cos();
        cubes.push(Cube {
            pose: at(c * l / 2.0, s * l / 2.0, 0.0, Quaternion::about_z(angle)),
            size: Vector3 {
                x: l,
                y: 0.08 * l,
                z: 0.08 * l,
            },
            color: grey,
        });
        for (z, shade) in [(COAXIAL_OFFSET_M, 0.85), (-COAXIAL_OFFSET_M, 0.45)] {
            cylinders.push(Cylinder {
                pose: at(c * l, s * l, z, Quaternion::IDENTITY),
                size: Vector3 {
                    x: 1.2 * l,
                    y: 1.2 * l,
                    z: DISC_THICKNESS_M,
                },
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Color {
                    r: 0.2 * shade,
                    g: 0.5 * shade,
                    b: shade,
                    a: 0.6,
                },
            });
        }
    }
    let heading = Arrow {
        pose: at(0.0, 0.0, 0.0, Quaternion::IDENTITY),
        shaft_length: 0.8 * l,
        shaft_diameter: 0.05 * l,
        head_length: 0.25 * l,
        head_diameter: 0.15 * l,
        color: Color {
            r: 0.9,
            g: 0.1,
            b: 0.1,
            a: 1.0,
        },
    };
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Time::from_ns(time_ns),
            frame_id: BODY.to_string(),
            id: "octorotor".to_string(),
            lifetime: Duration { sec: 0, nsec: 0 },
            frame_locked: true,
            cubes,
            cylinders,
            arrows: vec![heading],
            metadata: Vec::new(),
            spheres: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }],
    }
}

/// JSON Schemas of the messages this project writes, by schema name.
pub mod schemas {
    /// `foxglove.FrameTransforms`.
    pub const FRAME_TRANSFORMS: &str = include_str!("../schemas/foxglove.FrameTransforms.json");
    /// `foxglove.SceneUpdate`.
    pub const SCENE_UPDATE: &str = include_str!("../schemas/foxglove.SceneUpdate.json");
    /// `foxglove.Log`.
    pub const LOG: &str = include_str!("../schemas/foxglove.Log.json");
    /// The run's description.
    pub const RUN_INFO: &str = include_str!("../schemas/octohil.RunInfo.json");
    /// The per-cycle record.
    pub const CYCLE: &str = include_str!("../schemas/octohil.Cycle.json");
    /// The per-cycle timing and status.
    pub const TIMING: &str = include_str!("../schemas/octohil.Timing.json");
    /// A motor-level board's commands, rotor speeds and sensor samples.
    pub const ACTUATORS: &str = include_str!("../schemas/octohil.Actuators.json");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_split_into_seconds_and_nanoseconds() {
        let t = Time::from_ns(1_700_000_000_123_456_789);
        assert_eq!((t.sec, t.nsec), (1_700_000_000, 123_456_789));
        assert_eq!(t.ns(), 1_700_000_000_123_456_789);
    }

    #[test]
    fn poses_survive_the_foxglove_quaternion_order() {
        let p = Pose {
            position: [1.0, -2.0, 3.5],
            attitude: [0.5, 0.5, -0.5, 0.5],
        };
        let t = FrameTransform::from_world(BODY, 7, &p);
        assert_eq!(t.rotation.w, 0.5);
        assert_eq!(t.rotation.y, -0.5);
        assert_eq!(t.pose(), p);
    }

    #[test]
    fn the_drawing_has_four_arms_and_eight_rotors_at_the_arm_length() {
        let s = octorotor(0.225, 0);
        let e = &s.entities[0];
        assert_eq!(e.frame_id, BODY);
        assert!(e.frame_locked);
        assert_eq!(e.cylinders.len(), 8);
        assert_eq!(e.cubes.len(), 5);
        for c in &e.cylinders {
            let r = c.pose.position.x.hypot(c.pose.position.y);
            assert!((r - 0.225).abs() < 1e-12, "{r}");
        }
        let above = e
            .cylinders
            .iter()
            .filter(|c| c.pose.position.z > 0.0)
            .count();
        assert_eq!(above, 4, "one upper and one lower rotor per arm");
    }

    #[test]
    fn every_schema_is_json_and_names_its_message() {
        for (name, text) in [
            ("foxglove.FrameTransforms", schemas::FRAME_TRANSFORMS),
            ("foxglove.SceneUpdate", schemas::SCENE_UPDATE),
            ("foxglove.Log", schemas::LOG),
            ("octohil.RunInfo", schemas::RUN_INFO),
            ("octohil.Cycle", schemas::CYCLE),
            ("octohil.Timing", schemas::TIMING),
        ] {
            let v: serde_json::Value = serde_json::from_str(text).expect(name);
            assert_eq!(v["title"], name);
            assert_eq!(v["type"], "object");
        }
    }
}
