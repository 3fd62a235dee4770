//! The built-in scenarios: the three cases of Table 1 of the paper, shipped in `scenarios/`.

/// The built-in scenarios (Table 1 of the paper), by name; the first is the default.
pub(super) const BUILTINS: [(&str, &str); 3] = [
    (
        "general-motion",
        include_str!("../../../../scenarios/general-motion.toml"),
    ),
    (
        "pure-translation",
        include_str!("../../../../scenarios/pure-translation.toml"),
    ),
    (
        "large-rotation",
        include_str!("../../../../scenarios/large-rotation.toml"),
    ),
];

/// The names of the built-in scenarios, the default first.
pub(super) fn names() -> [&'static str; 3] {
    BUILTINS.map(|(n, _)| n)
}
