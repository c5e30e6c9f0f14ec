//! The integration tests of hst-scenario: one binary, a module per concern.

mod scenarios;
