//! The io layer: the messages of a cycle and the transports that carry them
//! between the executive and the two sides of the loop.
//!
//! - [`wire`] (`no_std`): the `#[repr(C)]` message layouts and status bits;
//! - [`transport`] (`std`): the send / receive-with-deadline contract every
//!   backend keeps;
//! - [`ipc`] (feature `ipc`, default): iceoryx2 shared memory.
//!
//! Serial, SLCAN and SocketCAN backends and the framed wire protocol come
//! with the flight-board issue. This crate knows nothing of the model or the
//! control laws.
#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(feature = "ipc")]
pub mod ipc;
#[cfg(feature = "std")]
pub mod transport;
pub mod wire;
