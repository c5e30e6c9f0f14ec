//! The integration tests of hst-fmu: one binary, a module per concern.

mod fmu;
