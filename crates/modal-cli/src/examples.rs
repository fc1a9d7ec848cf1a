//! The built-in example cases, embedded in the binary.

/// (name, one-line description, case-file text).
pub const EXAMPLES: &[(&str, &str, &str)] = &[
    (
        "ssb-mode1",
        "thesis 5.2.2.1: simply supported beam, mode 1 by IMSC (pole placement, optimal R = 0.001), actuator node 11",
        include_str!("examples/ssb-mode1.toml"),
    ),
    (
        "ssb-modes12",
        "thesis 5.2.2.2: simply supported beam, modes 1-2 by coupled pole placement with one actuator at node 14",
        include_str!("examples/ssb-modes12.toml"),
    ),
    (
        "bracket-mode1",
        "thesis 5.3.2.1 analogue: CalculiX bracket, mode 1 by IMSC, co-located / cross-axis / non-co-located sensors",
        include_str!("examples/bracket-mode1.toml"),
    ),
    (
        "bracket-modes12",
        "thesis 5.3.2.2 analogue: CalculiX bracket, modes 1-2 with two actuators and two sensors in X and Y",
        include_str!("examples/bracket-modes12.toml"),
    ),
    (
        "bracket-local",
        "thesis 5.3.2.3 analogue: CalculiX bracket, local flange mode 5 controlled, which other modes drop too",
        include_str!("examples/bracket-local.toml"),
    ),
    (
        "ssb-spillover-filter",
        "beyond the thesis: mode-1 observer at 5x destabilised by observation spillover, stabilised by a 50 Hz low-pass prefilter",
        include_str!("examples/ssb-spillover-filter.toml"),
    ),
];

/// The default example of `modalspace run`.
pub const DEFAULT: &str = "ssb-mode1";

/// The text of a built-in example.
pub fn lookup(name: &str) -> Option<&'static str> {
    EXAMPLES.iter().find(|(n, _, _)| *n == name).map(|(_, _, t)| *t)
}
