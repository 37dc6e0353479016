//! The JSON encoding of the logs written before issue 22 (JSON messages
//! with JSON Schemas): still read, so a log someone kept from then gives
//! its figures and replays. Only decoding: nothing writes JSON any more.
//! The shapes are those the old writer serialised; `tests/data/json-log`
//! holds a log it wrote.

use serde::Deserialize;

use super::decoded::Decoded;
use crate::foxglove::Frame;
use crate::record::{Actuators, CycleLog, Level, Pose, RunInfo};
use crate::timing::{CycleStatus, CycleTiming};
use crate::writer::topics;

/// `foxglove.Vector3` and `foxglove.Quaternion`, as one (w absent in a
/// vector).
#[derive(Deserialize)]
struct Xyzw {
    x: f64,
    y: f64,
    z: f64,
    #[serde(default)]
    w: f64,
}

/// `foxglove.FrameTransform`, the fields read.
#[derive(Deserialize)]
struct FrameTransform {
    child_frame_id: String,
    translation: Xyzw,
    rotation: Xyzw,
}

impl FrameTransform {
    fn pose(&self) -> (Frame, Pose) {
        let (p, q) = (&self.translation, &self.rotation);
        let pose = Pose {
            position: [p.x, p.y, p.z],
            attitude: [q.w, q.x, q.y, q.z],
        };
        (Frame::of(&self.child_frame_id), pose)
    }
}

/// `foxglove.FrameTransforms`.
#[derive(Deserialize)]
struct FrameTransforms {
    transforms: Vec<FrameTransform>,
}

/// `foxglove.Log`, the fields read.
#[derive(Deserialize)]
struct Log {
    level: u8,
    message: String,
}

/// `/octohil/timing` as the old writer flattened it.
#[derive(Deserialize)]
struct Timing {
    cycle: u64,
    #[serde(flatten)]
    timing: CycleTiming,
    status: CycleStatus,
}

/// `/octohil/actuators` as the old writer flattened it.
#[derive(Deserialize)]
struct ActuatorsMessage {
    cycle: u64,
    #[serde(flatten)]
    actuators: Actuators,
}

/// A JSON message of `topic`.
pub fn decode(topic: &str, data: &[u8]) -> Result<Decoded, String> {
    fn parse<'a, T: Deserialize<'a>>(data: &'a [u8]) -> Result<T, String> {
        serde_json::from_slice(data).map_err(|e| e.to_string())
    }
    Ok(match topic {
        topics::RUN => Decoded::Run(parse::<RunInfo>(data)?),
        topics::CYCLE => Decoded::Cycle(Box::new(parse::<CycleLog>(data)?)),
        topics::TIMING => {
            let t: Timing = parse(data)?;
            Decoded::Timing(t.cycle, t.timing, t.status)
        }
        topics::ACTUATORS => {
            let a: ActuatorsMessage = parse(data)?;
            Decoded::Actuators(a.cycle, Box::new(a.actuators))
        }
        topics::TF => Decoded::Poses(
            parse::<FrameTransforms>(data)?
                .transforms
                .iter()
                .map(FrameTransform::pose)
                .collect(),
        ),
        topics::TF_BODY | topics::TF_DESIRED => {
            Decoded::Poses(vec![parse::<FrameTransform>(data)?.pose()])
        }
        topics::EVENTS => {
            let e: Log = parse(data)?;
            Decoded::Event(Level::from_foxglove(e.level), e.message)
        }
        _ => Decoded::Other,
    })
}
