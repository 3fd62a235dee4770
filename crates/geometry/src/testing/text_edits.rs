//! Fuzzing text inputs (scenario files, calibration files): a document with numbers replaced by
//! extreme values, lines dropped or repeated, bytes overwritten, drawn by proptest.

use proptest::prelude::*;

/// Values that have broken parsers and the code behind them: huge, tiny, signed zero, not a
/// number, too large for an integer, not a number at all.
pub const EXTREME_NUMBERS: [&str; 16] = [
    "1e308",
    "-1e308",
    "0",
    "-0.0",
    "5e-324",
    "nan",
    "inf",
    "-inf",
    "4294967295",
    "1e20",
    "-1",
    "0.5",
    "1e-300",
    "18446744073709551616",
    "\"text\"",
    "[1.0, 2.0]",
];

/// One change to a document.
#[derive(Debug, Clone)]
pub enum TextEdit {
    /// The `which`-th number (modulo their count) becomes `value`.
    Number {
        /// Which number.
        which: usize,
        /// Its new text.
        value: String,
    },
    /// Line `k` (modulo the line count) is removed.
    DropLine(usize),
    /// Line `k` (modulo the line count) is written twice.
    RepeatLine(usize),
    /// Byte `at` (modulo the length) becomes `value` (applied last).
    Byte {
        /// Where.
        at: usize,
        /// The new byte.
        value: u8,
    },
}

/// A random edit: mostly numbers (extreme or any finite value), sometimes lines or bytes.
pub fn text_edit() -> impl Strategy<Value = TextEdit> {
    prop_oneof![
        6 => (any::<usize>(), prop_oneof![
            (0..EXTREME_NUMBERS.len()).prop_map(|k| EXTREME_NUMBERS[k].to_string()),
            any::<f64>().prop_filter("finite", |x| x.is_finite()).prop_map(|x| format!("{x:e}")),
        ]).prop_map(|(which, value)| TextEdit::Number { which, value }),
        1 => any::<usize>().prop_map(TextEdit::DropLine),
        1 => any::<usize>().prop_map(TextEdit::RepeatLine),
        1 => (any::<usize>(), any::<u8>()).prop_map(|(at, value)| TextEdit::Byte { at, value }),
    ]
}

/// The byte ranges of the numbers of `text` (a digit, or a minus before one, not inside a word).
pub fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        if starts && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) {
            let j = (i + 1..b.len())
                .find(|&j| !(b[j].is_ascii_digit() || b".eE-+".contains(&b[j])))
                .unwrap_or(b.len());
            spans.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    spans
}

/// `text` with `edits` applied, in order (byte overwrites last).
pub fn apply_edits(text: &str, edits: &[TextEdit]) -> Vec<u8> {
    let mut text = text.to_string();
    let mut overwrites = Vec::new();
    for e in edits {
        match e {
            TextEdit::Number { which, value } => {
                let spans = number_spans(&text);
                if let Some(&(a, b)) = spans.get(which % spans.len().max(1)) {
                    text.replace_range(a..b, value);
                }
            }
            TextEdit::DropLine(k) | TextEdit::RepeatLine(k) => {
                let mut lines: Vec<&str> = text.lines().collect();
                if lines.is_empty() {
                    continue;
                }
                let k = k % lines.len();
                if matches!(e, TextEdit::DropLine(_)) {
                    lines.remove(k);
                } else {
                    lines.insert(k, lines[k]);
                }
                text = lines.join("\n");
            }
            TextEdit::Byte { at, value } => overwrites.push((*at, *value)),
        }
    }
    let mut bytes = text.into_bytes();
    for (at, value) in overwrites {
        if !bytes.is_empty() {
            let n = bytes.len();
            bytes[at % n] = value;
        }
    }
    bytes
}

/// The longest run of digits in `message`: an error that prints 1e308 in full has 309.
pub fn longest_digit_run(message: &str) -> usize {
    message
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0)
}
