//! Measured data in: a test-rig or vehicle log ([`log`]) replayed through a
//! scenario's plant ([`plant`], [`replay`]), compared channel by channel
//! ([`channels`]), and the plant's parameters fitted to it ([`fit`]).

pub mod channels;
pub mod fit;
pub mod log;
pub mod plant;
pub mod replay;
