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
];

/// The default example of `modalspace run`.
pub const DEFAULT: &str = "ssb-mode1";

/// The text of a built-in example.
pub fn lookup(name: &str) -> Option<&'static str> {
    EXAMPLES.iter().find(|(n, _, _)| *n == name).map(|(_, _, t)| *t)
}
