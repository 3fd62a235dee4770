//! The built-in scenarios: the three cases of Table 1 of the paper and a printed planar target,
//! shipped in `scenarios/`.

/// How many built-ins there are.
pub(super) const COUNT: usize = 4;
/// How many of them (the first) are the cases of Table 1.
pub(super) const TABLE1: usize = 3;

/// The built-in scenarios (the three cases of Table 1 of the paper, then a printed planar
/// target), by name; the first is the default.
pub(super) const BUILTINS: [(&str, &str); COUNT] = [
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
    (
        "planar-target",
        include_str!("../../../../scenarios/planar-target.toml"),
    ),
];

/// The names of the built-in scenarios, the default first.
pub(super) fn names() -> [&'static str; COUNT] {
    BUILTINS.map(|(n, _)| n)
}
