//! The built-in tables, embedded in the binary: the scenarios of
//! `scenarios/*.toml` and the tuned gains of `gains/*.toml`.

/// The built-in scenarios: name, TOML text.
#[rustfmt::skip]
pub const BUILTIN: [(&str, &str); 8] = [
    ("paper", include_str!("../../../scenarios/paper.toml")),
    ("paper-leak", include_str!("../../../scenarios/paper-leak.toml")),
    ("nominal", include_str!("../../../scenarios/nominal.toml")),
    ("paper-two-line", include_str!("../../../scenarios/paper-two-line.toml")),
    ("relief", include_str!("../../../scenarios/relief.toml")),
    ("short-loading-cycle", include_str!("../../../scenarios/short-loading-cycle.toml")),
    ("shuttle", include_str!("../../../scenarios/shuttle.toml")),
    ("hill-hold", include_str!("../../../scenarios/hill-hold.toml")),
];

/// The TOML text of a built-in scenario.
pub fn builtin(name: &str) -> Option<&'static str> {
    named(&BUILTIN, name)
}

/// The tuned gains that ship with hst (`gains/<kind>.toml`, written by
/// `hst tune`), as TOML fragments a scenario includes with
/// `include = ["gains:<kind>"]`.
pub const TUNED_GAINS: [(&str, &str); 5] = [
    (
        "smc-observer",
        include_str!("../../../gains/smc-observer.toml"),
    ),
    ("smc", include_str!("../../../gains/smc.toml")),
    (
        "inverse-dynamics",
        include_str!("../../../gains/inverse-dynamics.toml"),
    ),
    (
        "super-twisting",
        include_str!("../../../gains/super-twisting.toml"),
    ),
    (
        "pi-scheduled",
        include_str!("../../../gains/pi-scheduled.toml"),
    ),
];

/// The shipped tuned gains of a controller kind.
pub fn tuned_gains(kind: &str) -> Option<&'static str> {
    named(&TUNED_GAINS, kind)
}

/// The text of `name` in a built-in table of `(name, text)`.
pub fn named(table: &[(&str, &'static str)], name: &str) -> Option<&'static str> {
    table.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}
