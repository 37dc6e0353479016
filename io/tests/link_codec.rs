//! Properties of the octolink codec: every message survives serial and CAN
//! framing; corrupted, truncated, reordered or duplicated frames never turn
//! into a different message; arbitrary bytes never panic a decoder.

use io::link::can::{split_message, CanKind, Reassembler, BOARD_NODE, HOST_NODE};
use io::link::message::{Hello, HelloAck, HelloStatus};
use io::link::serial::{encode_frame, FrameDecoder, MAX_ENCODED_FRAME};
use io::link::slcan::{self, Line, LineDecoder};
use io::link::{Body, Message, Precision, Role, StateBody, TimeBlock, WrenchBody};
use proptest::prelude::*;

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>(),
        -1e3..1e3f64,
        Just(0.0),
        Just(-0.0),
        Just(f64::NAN),
        Just(f64::INFINITY)
    ]
}

fn numbers<const N: usize>() -> impl Strategy<Value = [f64; N]> {
    proptest::collection::vec(number(), N).prop_map(|v| {
        let mut a = [0.0; N];
        a.copy_from_slice(&v);
        a
    })
}

fn time() -> impl Strategy<Value = TimeBlock> {
    (any::<u64>(), any::<u64>()).prop_map(|(rx_ns, tx_ns)| TimeBlock { rx_ns, tx_ns })
}

fn body() -> impl Strategy<Value = Body> {
    let state = (
        time(),
        numbers::<3>(),
        numbers::<4>(),
        numbers::<3>(),
        numbers::<3>(),
        any::<bool>(),
    )
        .prop_map(
            |(time, position, attitude, velocity, angular_velocity, true_state)| {
                Body::State(StateBody {
                    time,
                    position,
                    attitude,
                    velocity,
                    angular_velocity,
                    true_state,
                })
            },
        );
    let wrench = (
        time(),
        numbers::<6>(),
        proptest::option::of((numbers::<6>(), numbers::<6>())),
    )
        .prop_map(|(time, wrench, extended)| {
            Body::Wrench(WrenchBody {
                time,
                wrench,
                extended,
            })
        });
    let role = prop_oneof![Just(Role::Controller), Just(Role::Plant)];
    let precision = prop_oneof![Just(Precision::F64), Just(Precision::F32)];
    let hello = (
        role.clone(),
        precision.clone(),
        any::<u32>(),
        any::<u32>(),
        any::<u32>(),
    )
        .prop_map(|(role, precision, rate_mhz, planned_cycles, session)| {
            Body::Hello(Hello {
                version: 1,
                role,
                precision,
                rate_mhz,
                planned_cycles,
                session,
            })
        });
    let ack = (role, precision, any::<u32>(), any::<u8>()).prop_map(
        |(role, precision, session, status)| {
            Body::HelloAck(HelloAck {
                version: 1,
                role,
                precision,
                session,
                status: HelloStatus::from_u8(status),
            })
        },
    );
    prop_oneof![
        4 => state,
        4 => wrench,
        1 => hello,
        1 => ack,
        1 => (any::<u64>(), 0u8..2).prop_map(|(clock_ns, status)| Body::Heartbeat { clock_ns, status }),
        1 => any::<u64>().prop_map(|t1| Body::TimeSync { t1 }),
        1 => (any::<u64>(), any::<u64>(), any::<u64>()).prop_map(|(t1, t2, t3)| Body::TimeSyncReply { t1, t2, t3 }),
        1 => (0u8..3).prop_map(|reason| Body::Bye { reason }),
    ]
}

fn message() -> impl Strategy<Value = Message> {
    (
        any::<u32>(),
        prop_oneof![Just(Precision::F64), Just(Precision::F32)],
        any::<bool>(),
        body(),
    )
        .prop_map(|(cycle, precision, fallback, body)| {
            let numeric = matches!(body, Body::State(_) | Body::Wrench(_));
            Message {
                cycle,
                // Only STATE and WRENCH carry a precision or a fallback bit.
                precision: if numeric { precision } else { Precision::F64 },
                fallback: numeric && fallback,
                body,
            }
        })
}

/// What the receiver should get back: f32 messages carry rounded numbers.
fn as_received(m: &Message) -> Message {
    let round = |xs: &mut [f64]| {
        if m.precision == Precision::F32 {
            for x in xs {
                *x = f64::from(*x as f32);
            }
        }
    };
    let mut m = *m;
    match &mut m.body {
        Body::State(s) => {
            round(&mut s.position);
            round(&mut s.attitude);
            round(&mut s.velocity);
            round(&mut s.angular_velocity);
        }
        Body::Wrench(w) => {
            round(&mut w.wrench);
            if let Some((a, b)) = &mut w.extended {
                round(a);
                round(b);
            }
        }
        _ => {}
    }
    m
}

/// Equality that treats NaN as equal to itself, bit for bit.
fn same(a: &Message, b: &Message) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

fn serial_decode_all(bytes: &[u8]) -> Vec<Message> {
    let mut d = FrameDecoder::new();
    bytes
        .iter()
        .filter_map(|&b| d.push(b))
        .filter_map(Result::ok)
        .collect()
}

fn can_frames(m: &Message, kind: CanKind) -> Vec<Vec<u8>> {
    let mut frames = Vec::new();
    split_message(m, kind, HOST_NODE, BOARD_NODE, |_, d| {
        frames.push(d.to_vec())
    })
    .expect("splits");
    frames
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn every_message_survives_a_serial_frame(m in message()) {
        let mut out = [0u8; MAX_ENCODED_FRAME];
        let n = encode_frame(&m, &mut out).expect("fits");
        prop_assert_eq!(n, m.len() + 6);
        let got = serial_decode_all(&out[..n]);
        prop_assert_eq!(got.len(), 1);
        prop_assert!(same(&got[0], &as_received(&m)), "{:?} != {:?}", got[0], m);
    }

    #[test]
    fn flipped_bits_in_a_serial_frame_never_give_another_message(
        m in message(),
        flips in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..8), 1..6),
    ) {
        let mut out = [0u8; MAX_ENCODED_FRAME];
        let n = encode_frame(&m, &mut out).expect("fits");
        let mut bad = out[..n].to_vec();
        for (i, bit) in &flips {
            let at = i.index(n - 1); // keep the delimiter: the frame's end
            bad[at] ^= 1 << bit;
        }
        for got in serial_decode_all(&bad) {
            prop_assert!(same(&got, &as_received(&m)), "accepted a corrupted frame as {:?}", got);
        }
    }

    #[test]
    fn truncated_serial_frames_are_never_accepted(m in message(), cut in any::<prop::sample::Index>()) {
        let mut out = [0u8; MAX_ENCODED_FRAME];
        let n = encode_frame(&m, &mut out).expect("fits");
        let keep = cut.index(n - 1);
        let mut bad = out[..keep].to_vec();
        bad.push(0);
        prop_assert!(serial_decode_all(&bad).is_empty());
    }

    #[test]
    fn garbage_before_a_frame_costs_nothing_but_the_garbage(
        m in message(),
        garbage in proptest::collection::vec(any::<u8>(), 0..700),
    ) {
        let mut stream = garbage;
        stream.push(0);
        let mut out = [0u8; MAX_ENCODED_FRAME];
        let n = encode_frame(&m, &mut out).expect("fits");
        stream.extend_from_slice(&out[..n]);
        let got = serial_decode_all(&stream);
        prop_assert!(got.last().is_some_and(|g| same(g, &as_received(&m))), "the frame after garbage was lost");
    }

    #[test]
    fn every_message_survives_can_transfers(m in message(), fd in any::<bool>()) {
        let kind = if fd { CanKind::Fd } else { CanKind::Classic };
        let frames = can_frames(&m, kind);
        let mut r = Reassembler::new();
        let mut got = Vec::new();
        for f in &frames {
            let most = if fd { 64 } else { 8 };
            prop_assert!(f.len() <= most, "{} bytes", f.len());
            if let Some(x) = r.push(f) {
                got.push(x);
            }
        }
        prop_assert_eq!(got.len(), 1);
        let got = got[0].expect("reassembles");
        prop_assert!(same(&got, &as_received(&m)));
    }

    #[test]
    fn lost_duplicated_or_reordered_can_frames_never_give_another_message(
        m in message(),
        fd in any::<bool>(),
        edits in proptest::collection::vec((0u8..3, any::<prop::sample::Index>(), any::<prop::sample::Index>()), 1..4),
    ) {
        let kind = if fd { CanKind::Fd } else { CanKind::Classic };
        let mut frames = can_frames(&m, kind);
        for (op, a, b) in &edits {
            let (i, j) = (a.index(frames.len()), b.index(frames.len()));
            match op {
                0 if frames.len() > 1 => { frames.remove(i); }
                1 => { let f = frames[i].clone(); frames.insert(j, f); }
                _ => frames.swap(i, j),
            }
        }
        let mut r = Reassembler::new();
        for f in &frames {
            if let Some(Ok(got)) = r.push(f) {
                prop_assert!(same(&got, &as_received(&m)), "accepted {:?}", got);
            }
        }
    }

    #[test]
    fn slcan_lines_carry_can_frames(id in 0u32..(1 << 29), data in proptest::collection::vec(any::<u8>(), 0..=8)) {
        let mut out = [0u8; slcan::MAX_LINE];
        let n = slcan::encode_frame(id, &data, &mut out).expect("fits");
        prop_assert_eq!(n, 11 + 2 * data.len());
        let mut d = LineDecoder::new();
        let got: Vec<_> = out[..n].iter().filter_map(|&b| d.push(b)).collect();
        prop_assert_eq!(got.len(), 1);
        match got[0] {
            Ok(Line::Frame { id: i, extended: true, len, data: bytes }) => {
                prop_assert_eq!(i, id);
                prop_assert_eq!(&bytes[..usize::from(len)], &data[..]);
            }
            other => prop_assert!(false, "{:?}", other),
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic_a_decoder(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let mut serial = FrameDecoder::new();
        let mut lines = LineDecoder::new();
        let mut can = Reassembler::new();
        for &b in &bytes {
            let _ = serial.push(b);
            let _ = lines.push(b);
        }
        for chunk in bytes.chunks(8) {
            let _ = can.push(chunk);
        }
        let _ = Message::decode(&bytes);
        let _ = Message::decode_padded(&bytes);
    }
}
