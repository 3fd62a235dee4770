//! Why a scenario could not be read, and the one-line messages that name the file, the line
//! and the field (from TOML's and serde's errors, in the words of the file).

use super::builtin;
use serde_path_to_error::Segment;
use thiserror::Error;

/// Why a scenario could not be read. Every variant displays as one line naming the file.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScenarioError {
    /// The file could not be read (not found, permission denied, a directory…).
    #[error("{file}: {reason}")]
    Read {
        /// The file, as its path was given.
        file: String,
        /// Why it could not be read.
        reason: String,
    },
    /// The file is not UTF-8 text (binary data).
    #[error("{file}: not a UTF-8 text file (invalid byte at offset {offset}, line {line})")]
    NotUtf8 {
        /// The file.
        file: String,
        /// Byte offset of the first invalid byte.
        offset: usize,
        /// Its line (1-based).
        line: usize,
    },
    /// The file is not valid TOML.
    #[error(
        "{file}: TOML syntax error at line {line}, column {column}: {}",
        geometry::short_numbers(message)
    )]
    Syntax {
        /// The file.
        file: String,
        /// Line of the error (1-based).
        line: usize,
        /// Column of the error (1-based, in characters).
        column: usize,
        /// The parser's message, on one line.
        message: String,
    },
    /// A field is missing, unknown, of the wrong type or has an invalid value.
    #[error("{file}: {field}: {}", geometry::short_numbers(reason))]
    Field {
        /// The file.
        file: String,
        /// The field, as `[table] field` (`[camera] fx`).
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A name that is neither a file nor a built-in scenario.
    #[error("{name}: no such file, and not a built-in scenario (built-ins: {})", builtin::names().join(", "))]
    UnknownBuiltin {
        /// The name given.
        name: String,
    },
}

/// The paths of the keys that hold tables (shown as `[table]` in messages).
const TABLES: [&str; 18] = [
    "camera",
    "initial",
    "scene",
    "servo",
    "noise",
    "trifocal",
    "trifocal.reference",
    "trifocal-fov",
    "homography",
    "all-tensor",
    "all-tensor.reference",
    "tensor-pbvs",
    "tensor-pbvs.reference",
    "2.5d",
    "ibvs",
    "pbvs",
    "render",
    "tracker",
];

pub(super) fn io_reason(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "file not found".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        std::io::ErrorKind::IsADirectory => "is a directory, not a scenario file".into(),
        _ => format!("cannot read: {}", one_line(&e.to_string())),
    }
}

/// Collapses whitespace runs (including newlines) into single spaces.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// 1-based line and column (in characters) of a byte offset.
pub(super) fn line_column(text: &[u8], offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let column = String::from_utf8_lossy(&before[line_start..])
        .chars()
        .count()
        + 1;
    (line, column)
}

pub(super) fn syntax_error(file: &str, text: &str, e: &toml::de::Error) -> ScenarioError {
    let (line, column) = e
        .span()
        .map_or((1, 1), |s| line_column(text.as_bytes(), s.start));
    ScenarioError::Syntax {
        file: file.to_string(),
        line,
        column,
        message: one_line(e.message()),
    }
}

pub(super) fn field_error(
    file: &str,
    text: &str,
    e: &serde_path_to_error::Error<toml::de::Error>,
) -> ScenarioError {
    let mut keys: Vec<String> = Vec::new();
    for segment in e.path().iter() {
        match segment {
            Segment::Map { key } => keys.push(key.clone()),
            Segment::Seq { index } => match keys.last_mut() {
                Some(k) => k.push_str(&format!("[{index}]")),
                None => keys.push(format!("[{index}]")),
            },
            Segment::Enum { variant } => keys.push(variant.clone()),
            Segment::Unknown => keys.push("?".into()),
        }
    }
    let message = one_line(e.inner().message());
    let line = e
        .inner()
        .span()
        .map(|s| line_column(text.as_bytes(), s.start).0);
    let at_line = |reason: String| match line {
        Some(l) => format!("{reason} (line {l})"),
        None => reason,
    };
    let reason = if let Some(name) = quoted_after(&message, "missing field `") {
        keys.push(name.to_string());
        let what = if TABLES.contains(&keys.join(".").as_str()) {
            "table"
        } else {
            "field"
        };
        format!("missing {what} (required)")
    } else if let Some(name) = quoted_after(&message, "unknown field `") {
        if keys.last().map(String::as_str) != Some(name) {
            keys.push(name.to_string());
        }
        let rest = &message["unknown field `".len() + name.len() + 1..];
        at_line(format!("unknown field{rest}").replace('`', ""))
    } else {
        at_line(plain_expected(&message).replace('`', ""))
    };
    ScenarioError::Field {
        file: file.to_string(),
        field: field_label(&keys),
        reason,
    }
}

/// Replaces the Rust type names serde puts after `expected` with TOML words.
fn plain_expected(message: &str) -> String {
    let Some(at) = message.rfind("expected ") else {
        return message.to_string();
    };
    let (head, expected) = message.split_at(at + "expected ".len());
    let plain = match expected {
        "u8" | "u16" | "u32" | "u64" | "usize" => "a non-negative integer",
        "i8" | "i16" | "i32" | "i64" | "isize" => "an integer",
        "f32" | "f64" => "a number",
        "a sequence" => "an array",
        other => other,
    };
    format!("{head}{plain}")
}

/// `missing field `fx`` → `fx` for the prefix `missing field ``.
fn quoted_after<'a>(message: &'a str, prefix: &str) -> Option<&'a str> {
    let rest = message.strip_prefix(prefix)?;
    rest.find('`').map(|end| &rest[..end])
}

/// `["camera", "fx"]` → `[camera] fx`; `["scene", "points[3]"]` → `[scene] points[3]`;
/// `["camera"]` → `[camera]`; `["name"]` → `name`.
pub(super) fn field_label(keys: &[String]) -> String {
    let bare: Vec<&str> = keys
        .iter()
        .map(|k| k.split('[').next().unwrap_or(k))
        .collect();
    if keys.is_empty() {
        return "(document)".into();
    }
    if keys.iter().all(|k| !k.contains('[')) && TABLES.contains(&bare.join(".").as_str()) {
        return format!("[{}]", keys.join("."));
    }
    match keys.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, tables)) => format!("[{}] {last}", tables.join(".")),
        None => "(document)".into(),
    }
}
