//! [`Sweep`]: a validated campaign. The spec with its scenario resolved (a
//! built-in or a file beside the spec, the controller's tuned gains), every
//! varied key checked against that scenario, the size, and the scenario at
//! the centre of the box (`scenario.toml`). What is checked is described in
//! `docs/campaigns.md`.

use std::path::{Path, PathBuf};

use super::plan::{Key, Plan};
use super::runs_csv::value_text;
use super::{
    builtin_sweep, metric_index, Layout, RunInputs, RunRow, SweepError, SweepSpec, Variation,
    BUILTIN_SWEEPS, METRIC_NAMES,
};
use hst_io::input::read_text;
use hst_scenario::{ControllerKind, Scenario, ScenarioError, ScenarioSource, BUILTIN};

/// Campaigns larger than this are refused (a typo in `runs`, most likely).
pub const MAX_RUNS: u64 = 1_000_000_000;

/// A validated campaign: the spec with its scenario resolved.
#[derive(Clone, Debug)]
pub struct Sweep {
    name: String,
    text: String,
    spec: SweepSpec,
    layout: Layout,
    source: ScenarioSource,
    plan: Plan,
    /// Whether `set` or `[vary]` give `sensors.seed` (or all of `sensors`).
    seed_given: bool,
    centre_toml: String,
}

impl Sweep {
    /// A built-in sweep by name.
    pub fn builtin(name: &str) -> Option<Result<Self, SweepError>> {
        builtin_sweep(name).map(|text| Self::from_toml(text, name, None))
    }

    /// A spec file (a regular file of at most
    /// [`MAX_FILE_BYTES`](hst_io::input::MAX_FILE_BYTES)); its `scenario`,
    /// if a file, is looked up beside it.
    pub fn file(path: &Path) -> Result<Self, SweepError> {
        let text = read_text(path).map_err(|e| SweepError::Spec {
            source_name: path.display().to_string(),
            message: format!("cannot read the spec: {e}"),
        })?;
        Self::from_toml(&text, &path.display().to_string(), path.parent())
    }

    /// A sweep as a user names it: a built-in sweep, else a spec file.
    /// Returns the short name (the built-in's, or the file's stem: for output
    /// folders) and the sweep.
    pub fn from_arg(arg: &str) -> Result<(String, Self), SweepError> {
        if let Some(result) = Self::builtin(arg) {
            return Ok((arg.to_string(), result?));
        }
        let path = Path::new(arg);
        if !path.exists() {
            let names: Vec<&str> = BUILTIN_SWEEPS.iter().map(|(n, _)| *n).collect();
            return Err(SweepError::Spec {
                source_name: arg.to_string(),
                message: format!("neither a built-in sweep ({}) nor a file", names.join(", ")),
            });
        }
        let name = path
            .file_stem()
            .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned());
        Ok((name, Self::file(path)?))
    }

    /// Parses and validates a spec; `dir` is where a scenario file is looked up.
    pub fn from_toml(text: &str, name: &str, dir: Option<&Path>) -> Result<Self, SweepError> {
        let spec = SweepSpec::from_toml(text, name)?;
        let source = resolve_scenario(&spec, dir).map_err(|m| spec_err(name, m))?;
        Self::with_source(text, name, spec, source)
    }

    /// The campaign of a folder: its spec text (`name` for errors) on its
    /// `scenario.toml`, which holds the resolved scenario (tuned gains
    /// included). The plan is the one the campaign was run with, so its
    /// rows can be checked where the spec's own scenario file is not at
    /// hand (merge).
    pub(super) fn from_folder(text: &str, name: &str, scenario: &str) -> Result<Self, SweepError> {
        let spec = SweepSpec::from_toml(text, name)?;
        let source = ScenarioSource::from_toml(scenario, &spec.scenario, None)
            .map_err(|e| spec_err(name, format!("`scenario`: {e}")))?;
        Self::with_source(text, name, spec, source)
    }

    /// The spec checked against its resolved scenario.
    fn with_source(
        text: &str,
        name: &str,
        spec: SweepSpec,
        source: ScenarioSource,
    ) -> Result<Self, SweepError> {
        let err = |message: String| spec_err(name, message);
        check_fixed(&spec, &source).map_err(err)?;
        let keys = check_keys(&spec, &source).map_err(err)?;
        let plan = Plan::new(spec.seed, keys, spec.runs.unwrap_or(1));
        if plan.total > MAX_RUNS {
            return Err(err(format!(
                "{} runs: more than {MAX_RUNS} (check `runs` and the grids)",
                plan.total
            )));
        }
        let gives_seed = |key: &str| key == "sensors" || key == "sensors.seed";
        let seed_given = spec
            .set
            .iter()
            .filter_map(|o| o.split_once('='))
            .any(|(k, _)| gives_seed(k.trim()))
            || spec.vary.0.iter().any(|(k, _)| gives_seed(k));
        let mut sweep = Sweep {
            name: name.to_string(),
            text: text.to_string(),
            layout: Layout::of(&spec),
            spec,
            source,
            plan,
            seed_given,
            centre_toml: String::new(),
        };
        sweep.centre_toml = sweep.centre_scenario().map_err(err)?;
        Ok(sweep)
    }

    /// `scenario.toml`, once every key at its centre and each grid value
    /// with the others there give a valid scenario. Nothing in it may depend
    /// on how the spec was named on the command line: its hash identifies
    /// the campaign across machines.
    fn centre_scenario(&self) -> Result<String, String> {
        let centre = self.plan.centre();
        let sc = self
            .source
            .build(&self.overrides(0, &centre))
            .map_err(|e| {
                format!(
                    "the scenario with every varied key at its centre ({}): {e}",
                    self.describe(&centre)
                )
            })?;
        for (j, k) in self.plan.keys.iter().enumerate() {
            if let Variation::Grid(values) = &k.variation {
                for v in values.iter().skip(1) {
                    let mut vals = centre.clone();
                    vals[j] = v.clone();
                    self.source.build(&self.overrides(0, &vals)).map_err(|e| {
                        format!(
                            "[vary] `{}`: grid value {v} with the other keys at their centre: {e}",
                            k.name
                        )
                    })?;
                }
            }
        }
        Ok(format!(
            "# The scenario of this sweep with every varied key at its centre{}.\n{}",
            if self.plan.keys.is_empty() {
                String::new()
            } else {
                format!(" ({})", self.describe(&centre))
            },
            sc.to_toml()
        ))
    }

    /// `key = value, …` of the varied keys, as `runs.csv` writes the values.
    fn describe(&self, values: &[toml::Value]) -> String {
        self.plan
            .keys
            .iter()
            .zip(values)
            .map(|(k, v)| format!("{} = {}", k.name, value_text(v)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The overrides of a run: its noise seed, `set`, the varied values.
    fn overrides(&self, sensors_seed: u64, values: &[toml::Value]) -> Vec<String> {
        let mut o = Vec::with_capacity(1 + self.spec.set.len() + values.len());
        o.push(format!("sensors.seed={sensors_seed}"));
        o.extend(self.spec.set.iter().cloned());
        for (k, v) in self.plan.keys.iter().zip(values) {
            o.push(format!("{}={}", k.name, override_text(v)));
        }
        o
    }

    /// The name it was loaded under (built-in name or file).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The spec as parsed.
    pub fn spec(&self) -> &SweepSpec {
        &self.spec
    }

    /// The spec's text, as given.
    pub fn spec_text(&self) -> &str {
        &self.text
    }

    /// Keys and bounds.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Runs in the whole campaign.
    pub fn total_runs(&self) -> u64 {
        self.plan.total
    }

    /// Grid points (1 without grid keys).
    pub fn grid_points(&self) -> u64 {
        self.plan.total / self.plan.draws
    }

    /// Draws per grid point.
    pub fn draws(&self) -> u64 {
        self.plan.draws
    }

    /// `scenario.toml`: the resolved scenario with every key at its centre.
    pub fn centre_toml(&self) -> &str {
        &self.centre_toml
    }

    /// What run `index` gets (the order: `docs/campaigns.md`).
    pub fn run_inputs(&self, index: u64) -> RunInputs {
        self.plan.inputs(index)
    }

    /// The scenario of run `index`, as it runs (for `hst run` of one run).
    pub fn scenario_of(&self, index: u64) -> Result<Scenario, ScenarioError> {
        self.scenario_for(&self.run_inputs(index))
    }

    /// Whether `row` has the seed and the varied values that the plan gives
    /// run `row.index` (what can be recomputed without running it); why
    /// not if it has not.
    pub(super) fn check_row(&self, row: &RunRow) -> Result<(), String> {
        let inputs = self.run_inputs(row.index);
        for ((key, value), text) in self.plan.keys.iter().zip(&inputs.values).zip(&row.values) {
            let planned = value_text(value);
            if *text != planned {
                return Err(format!(
                    "run {}: `{}` is {text}, but the campaign's plan gives {planned} (edited?)",
                    row.index, key.name
                ));
            }
        }
        // The scenario's seed is the derived one unless `set` or `[vary]`
        // give it; a run whose scenario is invalid has the derived one.
        let seed = if self.seed_given {
            self.scenario_for(&inputs)
                .map_or(inputs.sensors_seed, |sc| sc.sensors.seed)
        } else {
            inputs.sensors_seed
        };
        if row.seed != seed {
            return Err(format!(
                "run {}: the seed is {}, but the campaign's plan gives {seed} (edited?)",
                row.index, row.seed
            ));
        }
        Ok(())
    }

    /// The scenario of a run with these inputs.
    pub(super) fn scenario_for(&self, inputs: &RunInputs) -> Result<Scenario, ScenarioError> {
        self.source
            .build(&self.overrides(inputs.sensors_seed, &inputs.values))
    }
}

/// A [`SweepError::Spec`] of the spec `name`.
fn spec_err(name: &str, message: String) -> SweepError {
    SweepError::Spec {
        source_name: name.to_string(),
        message,
    }
}

/// A value as the text of an override: floats as `{:e}` (which
/// round-trips), anything else as TOML.
fn override_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format!("{f:e}"),
        other => other.to_string(),
    }
}

/// The spec's scenario (a built-in, else a file relative to `dir`) with
/// the `controller`'s tuned gains.
fn resolve_scenario(spec: &SweepSpec, dir: Option<&Path>) -> Result<ScenarioSource, String> {
    let source = match ScenarioSource::builtin(&spec.scenario) {
        Some(s) => s.map_err(|e| format!("`scenario`: {e}"))?,
        None => {
            let path = match dir {
                Some(d) if !Path::new(&spec.scenario).is_absolute() => d.join(&spec.scenario),
                _ => PathBuf::from(&spec.scenario),
            };
            if !path.exists() {
                let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
                return Err(format!(
                    "`scenario` = \"{}\": neither a built-in scenario ({}) nor a file ({})",
                    spec.scenario,
                    names.join(", "),
                    path.display()
                ));
            }
            // Named as written in the spec, so that the rows' error
            // messages do not depend on the folder hst runs in.
            ScenarioSource::file_named(&path, &spec.scenario)
                .map_err(|e| format!("`scenario`: {e}"))?
        }
    };
    let Some(c) = &spec.controller else {
        return Ok(source);
    };
    let kind = ControllerKind::from_name(c)
        .filter(|k| *k != ControllerKind::OpenLoop)
        .ok_or_else(|| {
            let names: Vec<&str> = ControllerKind::CLOSED_LOOP
                .iter()
                .map(|k| k.name())
                .collect();
            format!(
                "`controller` = \"{c}\": not a closed-loop kind (one of {})",
                names.join(", ")
            )
        })?;
    source
        .with_tuned_gains(kind)
        .map_err(|e| format!("`controller`: {e}"))
}

/// `runs`, `[bounds]` and `set` (its entries well-formed, its keys known).
fn check_fixed(spec: &SweepSpec, source: &ScenarioSource) -> Result<(), String> {
    if spec.runs == Some(0) {
        return Err("`runs` = 0: needs at least one draw (or omit it for a pure grid)".into());
    }
    for (key, bound) in &spec.bounds {
        if metric_index(key).is_none() {
            return Err(format!(
                "[bounds] `{key}`: not a metric (one of {})",
                METRIC_NAMES.join(", ")
            ));
        }
        if !bound.is_finite() {
            return Err(format!("[bounds] `{key}` = {bound}: must be finite"));
        }
    }
    match source.build(&spec.set) {
        Err(e) if !matches!(e, ScenarioError::Invalid { .. }) => Err(format!("`set`: {e}")),
        _ => Ok(()),
    }
}

/// The varied keys, each found in the scenario with a value of its type:
/// built with it alone (and `set`) at its centre, or at each grid value. A
/// random key that only takes integers is drawn rounded.
fn check_keys(spec: &SweepSpec, source: &ScenarioSource) -> Result<Vec<Key>, String> {
    let mut keys = Vec::with_capacity(spec.vary.0.len());
    for (name, variation) in &spec.vary.0 {
        let try_value = |v: &toml::Value| {
            let mut o = spec.set.clone();
            o.push(format!("{name}={}", override_text(v)));
            match source.build(&o) {
                Ok(_) | Err(ScenarioError::Invalid { .. }) => Ok(()),
                Err(e) => Err(e),
            }
        };
        let mut key = Key {
            name: name.clone(),
            variation: variation.clone(),
            integer: false,
        };
        if let Variation::Grid(values) = variation {
            for v in values {
                try_value(v).map_err(|e| format!("[vary] `{name}`: grid value {v}: {e}"))?;
            }
        } else if let Err(e) = try_value(&key.centre()) {
            key.integer = true;
            if try_value(&key.centre()).is_err() {
                return Err(format!("[vary] `{name}`: {e}"));
            }
        }
        keys.push(key);
    }
    Ok(keys)
}
