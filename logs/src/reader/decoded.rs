//! One message of a log, decoded by its topic into what the reader puts
//! together: the protobuf messages this version writes. The JSON of older
//! logs decodes to the same shapes (see `json`). Pure: bytes in, values out.

use prost::Message;

use crate::foxglove::{self, Frame};
use crate::record::{Actuators, CycleLog, Level, Pose, RunInfo};
use crate::schema::{self, octohil};
use crate::timing::{CycleStatus, CycleTiming};
use crate::writer::topics;

/// What one message says, by kind.
pub enum Decoded {
    /// `/octohil/run`.
    Run(RunInfo),
    /// `/octohil/cycle`: the cycle's record, without its times, poses,
    /// timing and actuators.
    Cycle(Box<CycleLog>),
    /// `/octohil/timing` of a cycle.
    Timing(u64, CycleTiming, CycleStatus),
    /// `/octohil/actuators` of a cycle.
    Actuators(u64, Box<Actuators>),
    /// `/octohil/environment` of a cycle.
    Environment(u64, crate::record::Environment),
    /// Poses from `world`, by child frame (`/tf`, or the older `/tf/body`
    /// and `/tf/desired`), of the message's cycle.
    Poses(Vec<(Frame, Pose)>),
    /// `/events`: how serious, and `kind: detail`.
    Event(Level, String),
    /// A topic the reader does not need (the drawing, another program's).
    Other,
}

/// A protobuf message of `topic`.
pub fn protobuf(topic: &str, data: &[u8]) -> Result<Decoded, String> {
    let e = |e: prost::DecodeError| e.to_string();
    Ok(match topic {
        topics::RUN => Decoded::Run(schema::run_info_of(
            octohil::RunInfo::decode(data).map_err(e)?,
        )),
        topics::CYCLE => Decoded::Cycle(Box::new(schema::cycle_of(
            &octohil::Cycle::decode(data).map_err(e)?,
        )?)),
        topics::TIMING => {
            let m = octohil::Timing::decode(data).map_err(e)?;
            let (t, s) = schema::timing_of(&m);
            Decoded::Timing(m.cycle, t, s)
        }
        topics::ENVIRONMENT => {
            let m = octohil::Environment::decode(data).map_err(e)?;
            Decoded::Environment(m.cycle, schema::environment_of(&m)?)
        }
        topics::ACTUATORS => {
            let m = octohil::Actuators::decode(data).map_err(e)?;
            Decoded::Actuators(m.cycle, Box::new(schema::actuators_of(&m)?))
        }
        topics::TF => {
            let m = ::foxglove::messages::FrameTransforms::decode(data).map_err(e)?;
            Decoded::Poses(
                m.transforms
                    .iter()
                    .map(|t| (Frame::of(&t.child_frame_id), foxglove::pose_of(t)))
                    .collect(),
            )
        }
        topics::EVENTS => {
            let m = ::foxglove::messages::Log::decode(data).map_err(e)?;
            let level = Level::from_foxglove(u8::try_from(m.level).unwrap_or(u8::MAX));
            Decoded::Event(level, m.message)
        }
        _ => Decoded::Other,
    })
}
