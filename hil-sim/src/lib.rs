//! Software-in-the-loop harness: the real firmware core and the real host
//! core wired together over the real protocol, against simulated plants.

pub mod trace;
