//! The integration tests of hst-measured: one binary, a module per concern.

mod measured;
