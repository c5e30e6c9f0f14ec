//! `modelDescription.xml` of an FMU (FMI 2.0 Co-Simulation) and its GUID.

use crate::variables::{unit_of, Causality, Part, Unit, Value, Variable};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;

/// The FMI GUID of an FMU: a hash of the part, the scenario text it carries
/// and this crate's version, as `{8-4-4-4-12}` hex. The library computes it
/// again from its resources and refuses an FMU whose files do not agree.
pub fn guid(part: Part, scenario_toml: &str) -> String {
    let mut h = Sha256::new();
    h.update(b"hst-fmu ");
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.update(b"\n");
    h.update(part.name().as_bytes());
    h.update(b"\n");
    h.update(scenario_toml.as_bytes());
    let d = h.finalize();
    let hex: String = d[..16].iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// `s` with the five XML special characters escaped, for an attribute.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// An `xs:double` that reads back to the same `f64` (shortest round trip).
fn double(x: f64) -> String {
    format!("{x:?}")
}

/// What goes into `modelDescription.xml` beyond the variables.
pub struct Header<'a> {
    /// The part.
    pub part: Part,
    /// The scenario's name (a built-in's, or the file's).
    pub scenario_name: &'a str,
    /// Its description.
    pub scenario_description: &'a str,
    /// The GUID ([`guid`]).
    pub guid: &'a str,
    /// The default experiment: the scenario's duration and sample time, s.
    pub stop_time_s: f64,
    /// See `stop_time_s`.
    pub step_size_s: f64,
}

/// The whole `modelDescription.xml`.
pub fn model_description(h: &Header<'_>, variables: &[Variable]) -> String {
    let mut x = String::new();
    let part = h.part;
    let what = match part {
        Part::Plant => "the truth plant with its sensors (valve commands in, readings out)",
        Part::Controller => "the deployable drive controller (readings in, valve commands out)",
        Part::ClosedLoop => "the whole closed loop of hst run",
    };
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" author="hst" version="{}" generationTool="hst {}" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        escape(&format!("hst {}: {}", part.name(), h.scenario_name)),
        escape(h.guid),
        escape(&format!(
            "{what}; scenario {}: {}",
            h.scenario_name, h.scenario_description
        )),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    );
    let variable_step = part == Part::Plant;
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="{variable_step}" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#,
        part.model_identifier()
    );
    // the units the variables use, once each, in the order of first use
    let mut units: Vec<&Unit> = Vec::new();
    for v in variables {
        if let Some(u) = unit_of(&v.name) {
            if v.unit.is_some() && !units.iter().any(|w| w.name == u.name) {
                units.push(u);
            }
        }
    }
    if !units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for u in &units {
            let mut base = String::new();
            for (name, e) in ["kg", "m", "s", "rad"].iter().zip(u.exponents) {
                if e != 0 {
                    let _ = write!(base, r#" {name}="{e}""#);
                }
            }
            if u.factor != 1.0 {
                let _ = write!(base, r#" factor="{}""#, double(u.factor));
            }
            let _ = writeln!(
                x,
                r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#,
                escape(u.name)
            );
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let _ = writeln!(x, "  <LogCategories>");
    let _ = writeln!(
        x,
        r#"    <Category name="logStatusError" description="why a call failed (always logged)"/>"#
    );
    let _ = writeln!(
        x,
        r#"    <Category name="logStatusWarning" description="what the FMU did not do as asked"/>"#
    );
    let _ = writeln!(x, "  </LogCategories>");
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        double(h.stop_time_s),
        double(h.step_size_s)
    );
    let _ = writeln!(x, "  <ModelVariables>");
    for (i, v) in variables.iter().enumerate() {
        let (causality, variability, initial) = match (v.causality, v.start) {
            (Causality::Input, Value::Real(_)) => ("input", "continuous", ""),
            (Causality::Input, _) => ("input", "discrete", ""),
            (Causality::Output, Value::Real(_)) => ("output", "continuous", ""),
            (Causality::Output, _) => ("output", "discrete", ""),
            (Causality::Parameter, _) => ("parameter", "fixed", r#" initial="exact""#),
        };
        let _ = writeln!(
            x,
            r#"    <!-- {} --><ScalarVariable name="{}" valueReference="{}" causality="{causality}" variability="{variability}"{initial} description="{}">"#,
            i + 1,
            escape(&v.name),
            v.value_reference,
            escape(&v.description),
        );
        let start = |s: String| match v.causality {
            Causality::Output => String::new(),
            _ => format!(r#" start="{s}""#),
        };
        let element = match v.start {
            Value::Real(r) => {
                let unit = v
                    .unit
                    .map(|u| format!(r#" unit="{}""#, escape(u)))
                    .unwrap_or_default();
                format!("<Real{unit}{}/>", start(double(r)))
            }
            Value::Integer(n) => format!("<Integer{}/>", start(n.to_string())),
            Value::Boolean(b) => format!("<Boolean{}/>", start(b.to_string())),
        };
        let _ = writeln!(x, "      {element}");
        let _ = writeln!(x, "    </ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    // The controller's commands follow its inputs at the same instant
    // (direct feedthrough); the plant's readings and the closed loop's rows
    // follow none.
    let outputs: Vec<usize> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    let inputs: Vec<String> = variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Input)
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    let dependencies = match part {
        Part::Controller => inputs.join(" "),
        Part::Plant | Part::ClosedLoop => String::new(),
    };
    let _ = writeln!(x, "  <ModelStructure>");
    // In initialisation mode every output may depend on every parameter and
    // input: no `dependencies` attribute (FMI 2.0, 2.2.8).
    for (section, deps) in [
        ("Outputs", format!(r#" dependencies="{dependencies}""#)),
        ("InitialUnknowns", String::new()),
    ] {
        let _ = writeln!(x, "    <{section}>");
        for i in &outputs {
            let _ = writeln!(x, r#"      <Unknown index="{i}"{deps}/>"#);
        }
        let _ = writeln!(x, "    </{section}>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}
