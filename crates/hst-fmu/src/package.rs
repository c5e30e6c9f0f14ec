//! `hst fmu`: a scenario and a part packed with the shared library into an
//! `.fmu` (a zip: `modelDescription.xml`, `binaries/<platform>/<id>.<ext>`,
//! `resources/fmu.toml`, `resources/scenario.toml` and the files the
//! scenario names), written atomically.

use crate::model_description::{guid, model_description, Header};
use crate::variables::{variables, Part};
use hst_scenario::Scenario;
use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};

/// Why an FMU was not written.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct PackageError(String);

/// The FMI platform folder of this build (`linux64`, `darwin64`, `win64`).
pub fn platform() -> Result<&'static str, PackageError> {
    match (std::env::consts::OS, cfg!(target_pointer_width = "64")) {
        ("linux", true) => Ok("linux64"),
        ("macos", true) => Ok("darwin64"),
        ("windows", true) => Ok("win64"),
        (os, _) => Err(PackageError(format!(
            "FMI 2.0 names no platform folder for {os} on this word size"
        ))),
    }
}

/// The shared library's file name as cargo builds it (`libhst_fmu.so`).
pub fn library_file_name() -> String {
    format!(
        "{}hst_fmu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    )
}

/// Why the shared library to pack was not found ([`find_library`]).
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// The library named is no file.
    #[error("the FMU library {}: no such file", .0.display())]
    NoSuchFile(PathBuf),
    /// Where the running program is cannot be told.
    #[error("cannot tell where hst runs from: {0}")]
    NoProgram(std::io::Error),
    /// None is named, and none is beside the running program.
    #[error(
        "the FMU library {name} is neither at {} nor at {}: build it (the package \
         hst-fmu, release profile), or name it",
        .candidates[0].display(),
        .candidates[1].display()
    )]
    NotBuilt {
        /// Its file name ([`library_file_name`]).
        name: String,
        /// Where it was looked for.
        candidates: [PathBuf; 2],
    },
}

/// Where the shared library is: `given`, or beside the running program
/// (where `cargo build` puts it: the target folder, or its `deps/` when it
/// was built as a dependency of `hst`; of both, the one built last).
pub fn find_library(given: Option<&Path>) -> Result<PathBuf, LibraryError> {
    if let Some(p) = given {
        return if p.is_file() {
            Ok(p.to_path_buf())
        } else {
            Err(LibraryError::NoSuchFile(p.to_path_buf()))
        };
    }
    let exe = std::env::current_exe().map_err(LibraryError::NoProgram)?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    let name = library_file_name();
    let candidates = [dir.join(&name), dir.join("deps").join(&name)];
    let modified = |p: &PathBuf| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    candidates
        .iter()
        .filter(|p| p.is_file())
        .max_by_key(|p| modified(p))
        .cloned()
        .ok_or(LibraryError::NotBuilt { name, candidates })
}

/// The largest shared library packed, bytes.
const MAX_LIBRARY_BYTES: u64 = 512 << 20;

/// What to pack.
pub struct FmuSpec<'a> {
    /// The part.
    pub part: Part,
    /// The scenario's name (a built-in's or the file's).
    pub scenario_name: &'a str,
    /// The scenario, validated.
    pub scenario: &'a Scenario,
    /// The shared library ([`find_library`]).
    pub library: &'a Path,
}

/// What was packed: for the command to print.
pub struct Packed {
    /// The FMU's GUID.
    pub guid: String,
    /// Variables of each causality: inputs, outputs, parameters.
    pub counts: [usize; 3],
    /// The FMU's size, bytes.
    pub bytes: u64,
}

fn io(what: &str) -> impl Fn(std::io::Error) -> PackageError + '_ {
    move |e| PackageError(format!("{what}: {e}"))
}

/// Packs `spec` into the FMU `out`, atomically (a failure leaves `out` as
/// it was).
pub fn write_fmu(out: &Path, spec: &FmuSpec<'_>) -> Result<Packed, PackageError> {
    let platform = platform()?;
    // the files the scenario names go into resources/, named relative
    let mut scenario = spec.scenario.clone();
    let mut files: Vec<(&str, PathBuf)> = Vec::new();
    if let Some(csv) = scenario.reference.csv.take() {
        files.push(("reference.csv", PathBuf::from(csv)));
        scenario.reference.csv = Some("reference.csv".into());
    }
    if let Some(csv) = scenario.controller.inputs_csv.take() {
        files.push(("inputs.csv", PathBuf::from(csv)));
        scenario.controller.inputs_csv = Some("inputs.csv".into());
    }
    if let Some(csv) = scenario.operator.as_mut().and_then(|o| o.csv.take()) {
        files.push(("operator.csv", PathBuf::from(csv)));
        if let Some(o) = scenario.operator.as_mut() {
            o.csv = Some("operator.csv".into());
        }
    }
    let text = scenario.to_toml();
    let guid = guid(spec.part, &text);
    let vars = variables(spec.part, spec.scenario);
    let xml = model_description(
        &Header {
            part: spec.part,
            scenario_name: spec.scenario_name,
            scenario_description: &spec.scenario.description,
            guid: &guid,
            stop_time_s: spec.scenario.duration_s,
            step_size_s: spec.scenario.controller.sample_time_s,
        },
        &vars,
    );
    let manifest = format!(
        "# what this FMU is: read by its library at fmi2Instantiate\npart = {:?}\nscenario = {:?}\n",
        spec.part.name(),
        spec.scenario_name
    );
    let library_len = std::fs::metadata(spec.library)
        .map_err(io(&spec.library.display().to_string()))?
        .len();
    if library_len > MAX_LIBRARY_BYTES {
        return Err(PackageError(format!(
            "{}: {library_len} bytes, more than the {MAX_LIBRARY_BYTES} an FMU library may have",
            spec.library.display()
        )));
    }
    let library = std::fs::read(spec.library).map_err(io(&spec.library.display().to_string()))?;

    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default());
    let binary = format!(
        "binaries/{platform}/{}{}",
        spec.part.model_identifier(),
        std::env::consts::DLL_SUFFIX
    );
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), xml.into_bytes()),
        (binary, library),
        (
            format!("resources/{}", crate::MANIFEST),
            manifest.into_bytes(),
        ),
        (format!("resources/{}", crate::SCENARIO), text.into_bytes()),
    ];
    for (name, path) in files {
        let bytes = std::fs::read(&path).map_err(io(&path.display().to_string()))?;
        entries.push((format!("resources/{name}"), bytes));
    }
    for (name, bytes) in &entries {
        let zerr = |e: zip::result::ZipError| PackageError(format!("packing {name}: {e}"));
        zip.start_file(name.as_str(), options).map_err(zerr)?;
        zip.write_all(bytes).map_err(io(name))?;
    }
    let bytes = zip
        .finish()
        .map_err(|e| PackageError(format!("packing the FMU: {e}")))?
        .into_inner();
    hst_io::atomic::write_atomic(out, &bytes).map_err(io(&out.display().to_string()))?;
    let count = |c| vars.iter().filter(|v| v.causality == c).count();
    use crate::variables::Causality::{Input, Output, Parameter};
    Ok(Packed {
        guid,
        counts: [count(Input), count(Output), count(Parameter)],
        bytes: bytes.len() as u64,
    })
}
