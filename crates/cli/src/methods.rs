//! `--method NAME`: the registry's methods ([`servo::Method`]) as a clap value.

use servo::Method;

/// Parses a method name for clap, listing the known names on error.
pub fn parse_method(s: &str) -> Result<Method, servo::UnknownMethod> {
    Method::from_name(s)
}
