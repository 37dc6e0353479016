//! octolink, the wire protocol to a flight board (`io/PROTOCOL.md`), as a
//! `no_std`, allocation-free codec: the same code runs in the executive, in
//! the board emulator and in board firmware.
//!
//! - [`message`]: the messages and their byte layout;
//! - [`crc`]: CRC-32C (serial frames) and CRC-16/CCITT-FALSE (CAN transfers);
//! - [`cobs`]: byte stuffing for serial frames;
//! - [`serial`]: serial frames and the resyncing stream decoder;
//! - [`can`]: the 29-bit CAN identifier, transfers over classic and FD
//!   frames, and their reassembly;
//! - [`slcan`]: CAN frames as Lawicel ASCII lines over a serial port;
//! - [`session`]: the lockstep's arithmetic: current, lost, duplicated,
//!   stale and early answers, and each exchange's round trip and offset;
//! - [`board`]: the board's side of a session (handshake, time sync, one
//!   answer per cycle, liveness), for firmware and for `octohil board`;
//! - [`host`]: the host's side of a session's start (`HELLO` and its
//!   repeats, the verdict on the ack, the clock probes), for the run's
//!   bridge and for `octohil conform`.
//!
//! It owns bytes and the protocol's rules only: no clock (times come in as
//! arguments), no port. Deciding what a late, stale or missing message means
//! to the loop is the executive's.

pub mod board;
pub mod can;
pub mod cobs;
pub mod crc;
pub mod host;
pub mod message;
pub mod serial;
pub mod session;
pub mod slcan;

pub use message::{
    Body, CodecError, Kind, Message, Precision, Role, StateBody, TimeBlock, WrenchBody,
};
