//! `hst fmu`: a scenario's plant, controller or closed loop as an FMU.

use super::{input, out};
use crate::cli::{FmuArgs, PartArg};
use hst_fmu::package::{find_library, write_fmu, FmuSpec, LibraryError};
use hst_fmu::variables::Part;
use hst_scenario::ScenarioSource;

/// The library not found, as `hst` says it: with the flag that names it,
/// and the command that builds it.
fn library_error(e: LibraryError) -> anyhow::Error {
    match e {
        LibraryError::NoSuchFile(p) => anyhow::anyhow!("--library {}: no such file", p.display()),
        LibraryError::NotBuilt {
            name,
            candidates: [beside, deps],
        } => anyhow::anyhow!(
            "the FMU library {name} is neither at {} nor at {}: build it with `cargo build \
             --release -p hst-fmu`, or name it with --library",
            beside.display(),
            deps.display()
        ),
        e => e.into(),
    }
}

/// `hst fmu`.
pub fn fmu(args: &FmuArgs) -> anyhow::Result<()> {
    let (name, src) = ScenarioSource::from_arg(&args.scenario)?;
    let scenario = src.build(&args.overrides.set)?;
    let part = match args.part {
        PartArg::Plant => Part::Plant,
        PartArg::Controller => Part::Controller,
        PartArg::ClosedLoop => Part::ClosedLoop,
    };
    if args.out.extension().and_then(|e| e.to_str()) != Some("fmu") {
        return Err(input(format!(
            "--out {}: an FMU's file name ends in .fmu",
            args.out.display()
        )));
    }
    let library = find_library(args.library.as_deref()).map_err(library_error)?;
    let packed = write_fmu(
        &args.out,
        &FmuSpec {
            part,
            scenario_name: &name,
            scenario: &scenario,
            library: &library,
        },
    )?;
    let [inputs, outputs, parameters] = packed.counts;
    out!(
        "wrote {} ({} bytes): FMI 2.0 co-simulation, {} of scenario {name}, GUID {}\n  \
         {inputs} inputs, {outputs} outputs, {parameters} parameters; step {} s\n",
        args.out.display(),
        packed.bytes,
        part.name(),
        packed.guid,
        scenario.controller.sample_time_s
    );
    Ok(())
}
