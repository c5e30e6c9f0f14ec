//! # hst-fmu
//!
//! hst's plant, controller and closed loop as FMI 2.0 Co-Simulation FMUs,
//! for Simulink, OpenModelica, Dymola, FMPy and every other importer.
//!
//! One shared library (`crate-type = "cdylib"`) serves all three parts:
//! an FMU carries it as `binaries/<platform>/<modelIdentifier>.so` with its
//! `modelDescription.xml` and, in `resources/`, the part (`fmu.toml`) and
//! the scenario (`scenario.toml`, complete, as `hst show` prints it). At
//! `fmi2Instantiate` the library reads them, checks the GUID against them,
//! and builds the scenario; the parameters the master sets are applied as
//! `key=value` overrides at initialisation, so they are validated as on
//! the command line.
//!
//! * [`variables`]: the variables of each part, one list for both the
//!   description and the library.
//! * [`model_description`]: `modelDescription.xml` and the GUID.
//! * [`package`]: the `.fmu` (what `hst fmu` calls).
//! * [`fmi2`]: the C functions of the running FMU (`instance`: what they
//!   drive).

pub mod fmi2;
mod instance;
pub mod model_description;
pub mod package;
pub mod variables;

/// The resource naming the part and the scenario.
pub const MANIFEST: &str = "fmu.toml";
/// The resource holding the scenario.
pub const SCENARIO: &str = "scenario.toml";
