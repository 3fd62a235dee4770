//! The library side of the `trifocal-servo` binary: the `serve` protocol (JSON lines in,
//! twists out), shared by the binary, its tests and its benches.

#![deny(missing_docs)]

mod serve;

pub use serve::{run_serve, ServeArgs, ServeFailure, Server, MAX_LINE_BYTES};

/// An error and its causes as one line: each cause is said once (an error whose message already
/// quotes its cause, `cannot read x: Is a directory`, is not followed by the cause again), and
/// whitespace runs, line breaks included, become single spaces.
///
/// ```
/// let e = anyhow::Error::from(std::io::Error::other("disk full")).context("cannot write a.csv: disk full");
/// assert_eq!(trifocal_servo::one_line(&e), "cannot write a.csv: disk full");
/// let e = anyhow::anyhow!("line\n 2").context("reading x");
/// assert_eq!(trifocal_servo::one_line(&e), "reading x: line 2");
/// ```
pub fn one_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        let text = text.split_whitespace().collect::<Vec<_>>().join(" ");
        if text.is_empty() || line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}
