//! The io layer: wire types and transports between the executive and the two
//! sides of the loop (a local process over shared memory, or a flight board
//! over serial or CAN).
//!
//! This crate is a placeholder until the executive issue lands: it owns
//! nothing yet and must not grow model or control code.
#![no_std]
