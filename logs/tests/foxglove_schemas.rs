//! The `foxglove.*` channels of a log are Foxglove's own messages: their
//! schema records hold exactly the descriptors the `foxglove` crate ships
//! (generated from Foxglove's schemas), and every message decodes as that
//! message with what the panels need in it.

use std::collections::BTreeMap;

mod common;

use foxglove::messages::{FrameTransforms, Log, SceneUpdate};
use foxglove::Encode;
use logs::{CycleLog, EventLog, Level, LogOptions, LogSink};
use prost::Message;

/// The crate's descriptors of `T`.
fn shipped<T: Encode>() -> Vec<u8> {
    T::get_schema().expect("a schema").data.into_owned()
}

#[test]
fn every_foxglove_channel_carries_foxglove_s_descriptors_and_decodes() {
    let path = common::temp("schemas.mcap");
    let info = common::run_info("fdsm", "default", "realtime", 50);
    let sink =
        LogSink::create(&path, &info, BTreeMap::new(), &LogOptions::default()).expect("create");
    for k in 0..50 {
        sink.push_waiting(&CycleLog {
            cycle: k,
            log_time_ns: 1_000_000_000 + k * 1_000_000,
            ..CycleLog::default()
        });
    }
    assert!(sink.push_event(&EventLog {
        cycle: 3,
        log_time_ns: 1_003_000_000,
        level: Level::Warning,
        kind: "fallback_applied",
        detail: "last good wrench held",
    }));
    sink.finish(Vec::new()).expect("finish");
    let bytes = std::fs::read(&path).expect("read");
    let expected: BTreeMap<&str, Vec<u8>> = [
        ("foxglove.FrameTransforms", shipped::<FrameTransforms>()),
        ("foxglove.Log", shipped::<Log>()),
        ("foxglove.SceneUpdate", shipped::<SceneUpdate>()),
    ]
    .into_iter()
    .collect();
    let mut checked: BTreeMap<String, usize> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        let Some(s) = m
            .channel
            .schema
            .as_ref()
            .filter(|s| s.name.starts_with("foxglove."))
        else {
            continue;
        };
        assert_eq!(s.encoding, "protobuf");
        assert_eq!(
            Some(&s.data.to_vec()),
            expected.get(s.name.as_str()),
            "{}: not the foxglove crate's descriptors",
            s.name
        );
        match s.name.as_str() {
            "foxglove.FrameTransforms" => {
                let t = FrameTransforms::decode(&m.data[..]).expect("decodes");
                let frames: Vec<_> = t
                    .transforms
                    .iter()
                    .map(|t| t.child_frame_id.as_str())
                    .collect();
                assert_eq!(frames, ["body", "desired", "vehicle"]);
                for t in &t.transforms {
                    assert_eq!(t.parent_frame_id, "world");
                    let stamp = t.timestamp.expect("stamped").total_nanos();
                    assert_eq!(stamp, m.log_time, "a transform is stamped at its cycle");
                }
            }
            "foxglove.Log" => {
                let l = Log::decode(&m.data[..]).expect("decodes");
                assert_eq!(l.level(), foxglove::messages::log::Level::Warning);
                assert_eq!(l.message, "fallback_applied: last good wrench held");
            }
            "foxglove.SceneUpdate" => {
                let u = SceneUpdate::decode(&m.data[..]).expect("decodes");
                let e = &u.entities[0];
                assert_eq!((e.frame_id.as_str(), e.frame_locked), ("body", true));
                assert_eq!(e.cylinders.len(), 8);
            }
            other => panic!("an unexpected Foxglove schema {other}"),
        }
        *checked.entry(s.name.clone()).or_default() += 1;
    }
    assert_eq!(checked.len(), 3, "{checked:?}");
    assert_eq!(checked["foxglove.FrameTransforms"], 50);
}
