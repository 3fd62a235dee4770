//! Image sequences on disk, as users and ViSP's data hold them: lists of files, glob patterns
//! (`frames/*.png`) and printf patterns with a range (`image.%04d.pgm`, frames FIRST..=LAST),
//! and the decoding of one frame to 8-bit grey from PGM/PPM/PNM/PAM, PNG or JPEG, 8- or 16-bit,
//! grey or colour.
//!
//! ```
//! use vision::ImageSequence;
//! let dir = std::env::temp_dir().join(format!("vision-seq-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! for k in 1..=3 {
//!     image::GrayImage::new(4, 3).save(dir.join(format!("image.{k:04}.png"))).unwrap();
//! }
//! let pattern = dir.join("image.%04d.png");
//! let seq = ImageSequence::from_pattern(pattern.to_str().unwrap(), Some(1), None).unwrap();
//! assert_eq!(seq.len(), 3);
//! assert_eq!(seq.number(0), Some(1));
//! assert_eq!(seq.read(2).unwrap().dimensions(), (4, 3));
//! ```

use image::GrayImage;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a sequence could not be listed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SequenceError {
    /// A printf pattern that is not one integer conversion (`%d`, `%4d`, `%04d`) in a path.
    #[error("{pattern}: bad image pattern: {reason}")]
    BadPattern {
        /// The pattern as given.
        pattern: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A file of the sequence does not exist.
    #[error("{}: no such image file", path.display())]
    Missing {
        /// The file.
        path: PathBuf,
    },
    /// A pattern (printf or glob) that names no existing file.
    #[error("{pattern}: no image matches")]
    NoMatch {
        /// The pattern as given.
        pattern: String,
    },
    /// `first`/`last` given where no printf pattern is.
    #[error("--first/--last: need exactly one printf pattern such as image.%04d.pgm")]
    RangeWithoutPattern,
    /// `last` before `first`.
    #[error("--last {last} is before --first {first}")]
    EmptyRange {
        /// First image number.
        first: u64,
        /// Last image number.
        last: u64,
    },
    /// No input at all.
    #[error("no images given")]
    Empty,
}

/// Why one image could not be read.
#[derive(Debug, Error)]
pub enum ImageReadError {
    /// The file cannot be opened or read.
    #[error("{}: cannot read ({source})", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// Not one of the formats read here.
    #[error("{}: unsupported image format (reads PGM/PPM/PNM/PAM, PNG, JPEG and GIF)", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
    },
    /// A file of a supported format that does not decode.
    #[error("{}: cannot decode the image ({reason})", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// The decoder's reason.
        reason: String,
    },
}

/// The frames of an image sequence, in order: each a file and, for a printf pattern, its number.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImageSequence {
    frames: Vec<(PathBuf, Option<u64>)>,
}

impl ImageSequence {
    /// The sequence of `inputs` in order, each a file, a glob (`*`, `?`, `[…]`: its matches in
    /// natural order, `img2` before `img10`) or a printf pattern (`%d`, `%04d`). `first`/`last`
    /// bound the numbers of a single printf pattern (see [`ImageSequence::from_pattern`]).
    pub fn from_inputs(
        inputs: &[String],
        first: Option<u64>,
        last: Option<u64>,
    ) -> Result<Self, SequenceError> {
        if inputs.is_empty() {
            return Err(SequenceError::Empty);
        }
        let patterns = inputs.iter().filter(|s| printf_split(s).is_some()).count();
        if (first.is_some() || last.is_some()) && (patterns != 1 || inputs.len() != 1) {
            return Err(SequenceError::RangeWithoutPattern);
        }
        let mut frames = Vec::new();
        for input in inputs {
            if printf_split(input).is_some() && !Path::new(input).exists() {
                frames.extend(Self::from_pattern(input, first, last)?.frames);
            } else if is_glob(input) && !Path::new(input).exists() {
                frames.extend(glob_paths(input)?.into_iter().map(|p| (p, None)));
            } else {
                let path = PathBuf::from(input);
                if !path.is_file() {
                    return Err(SequenceError::Missing { path });
                }
                frames.push((path, None));
            }
        }
        Ok(ImageSequence { frames })
    }

    /// The files of a printf pattern with one integer conversion (`image.%04d.pgm`), numbers
    /// `first..=last`. Every file in an explicit range must exist. Without `last` the sequence
    /// runs from `first` to the last file before a missing number; without `first` it starts
    /// at 0, or at 1 when there is no file 0 (ViSP's sequences start at either).
    pub fn from_pattern(
        pattern: &str,
        first: Option<u64>,
        last: Option<u64>,
    ) -> Result<Self, SequenceError> {
        let parts = printf_split(pattern).ok_or_else(|| SequenceError::BadPattern {
            pattern: pattern.to_string(),
            reason: "no %d conversion".into(),
        })??;
        let first = match first {
            Some(f) => f,
            None if parts.path(0).is_file() => 0,
            None => 1,
        };
        if let Some(last) = last {
            if last < first {
                return Err(SequenceError::EmptyRange { first, last });
            }
            let frames = (first..=last)
                .map(|k| {
                    let path = parts.path(k);
                    if path.is_file() {
                        Ok((path, Some(k)))
                    } else {
                        Err(SequenceError::Missing { path })
                    }
                })
                .collect::<Result<_, _>>()?;
            return Ok(ImageSequence { frames });
        }
        let frames: Vec<_> = (first..)
            .map(|k| (parts.path(k), Some(k)))
            .take_while(|(p, _)| p.is_file())
            .collect();
        if frames.is_empty() {
            return Err(SequenceError::NoMatch {
                pattern: pattern.to_string(),
            });
        }
        Ok(ImageSequence { frames })
    }

    /// A sequence of the given files (not checked).
    pub fn from_paths(paths: impl IntoIterator<Item = PathBuf>) -> Self {
        ImageSequence {
            frames: paths.into_iter().map(|p| (p, None)).collect(),
        }
    }

    /// The number of frames.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether there is no frame.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// The file of frame `k` (0-based).
    pub fn path(&self, k: usize) -> &Path {
        &self.frames[k].0
    }

    /// The pattern number of frame `k` (`Some(first + k)` for a printf pattern).
    pub fn number(&self, k: usize) -> Option<u64> {
        self.frames[k].1
    }

    /// Every file, in order.
    pub fn paths(&self) -> impl ExactSizeIterator<Item = &Path> {
        self.frames.iter().map(|(p, _)| p.as_path())
    }

    /// Frame `k` decoded to 8-bit grey ([`read_gray`]).
    pub fn read(&self, k: usize) -> Result<GrayImage, ImageReadError> {
        read_gray(self.path(k))
    }
}

/// Reads an image file as 8-bit grey: PGM/PPM/PNM/PAM (any maxval: the decoder scales samples
/// by 255/maxval, so a 12-bit PGM with maxval 4095 uses the whole range), PNG, JPEG or GIF;
/// 16-bit samples are scaled to 8 bits and colour is converted to luma (Rec. 709 weights).
/// The format is taken from the file's content, not its name.
pub fn read_gray(path: &Path) -> Result<GrayImage, ImageReadError> {
    let io = |source| ImageReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let decode = |e: image::ImageError| ImageReadError::Decode {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let bytes = std::fs::read(path).map_err(io)?;
    let format = image::guess_format(&bytes).map_err(|_| ImageReadError::Unsupported {
        path: path.to_path_buf(),
    })?;
    if format == image::ImageFormat::Jpeg && !jpeg_is_complete(&bytes) {
        // The decoder pads a cut-off scan with grey and reports success.
        return Err(ImageReadError::Decode {
            path: path.to_path_buf(),
            reason: "truncated JPEG (the image data stops before its end-of-image marker)".into(),
        });
    }
    match image::load_from_memory_with_format(&bytes, format) {
        Ok(image) => Ok(image.into_luma8()),
        Err(image::ImageError::Unsupported(_)) => Err(ImageReadError::Unsupported {
            path: path.to_path_buf(),
        }),
        Err(e) => Err(decode(e)),
    }
}

/// Whether a JPEG's last start-of-scan (FF DA) is followed by an end-of-image marker (FF D9):
/// a file cut short has none after it (an EXIF thumbnail's own FF D9 comes before the scan).
fn jpeg_is_complete(bytes: &[u8]) -> bool {
    let last = |marker: u8| bytes.windows(2).rposition(|w| w == [0xFF, marker]);
    match (last(0xDA), last(0xD9)) {
        (Some(scan), Some(end)) => end > scan,
        _ => false,
    }
}

/// A printf pattern split at its conversion: `prefix`, the zero-padding width, `suffix`.
struct PrintfPattern {
    prefix: String,
    width: usize,
    zero: bool,
    suffix: String,
}

impl PrintfPattern {
    fn path(&self, k: u64) -> PathBuf {
        let number = if self.zero {
            format!("{k:0w$}", w = self.width)
        } else {
            format!("{k:w$}", w = self.width)
        };
        PathBuf::from(format!("{}{number}{}", self.prefix, self.suffix))
    }
}

/// `None` when `s` holds no `%` conversion; `Some(Err)` for a malformed one.
fn printf_split(s: &str) -> Option<Result<PrintfPattern, SequenceError>> {
    let bad = |reason: &str| {
        Some(Err(SequenceError::BadPattern {
            pattern: s.to_string(),
            reason: reason.to_string(),
        }))
    };
    let mut found: Option<(usize, usize, PrintfPattern)> = None;
    let bytes = s.as_bytes();
    let mut i = 0;
    let mut out = String::new();
    while i < bytes.len() {
        if bytes[i] != b'%' {
            let ch = s[i..].chars().next().unwrap();
            out.push(ch);
            i += ch.len_utf8();
            continue;
        }
        if bytes.get(i + 1) == Some(&b'%') {
            out.push('%');
            i += 2;
            continue;
        }
        let start = i;
        i += 1;
        let zero = bytes.get(i) == Some(&b'0');
        let digits_from = i;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
        let width: usize = if i > digits_from {
            match s[digits_from..i].parse() {
                Ok(w) if w <= 20 => w,
                _ => return bad("field width larger than 20"),
            }
        } else {
            0
        };
        match bytes.get(i) {
            Some(b'd') | Some(b'u') | Some(b'i') => {}
            Some(_) => {
                return bad(&format!(
                    "`{}` is not an integer conversion (use %d or %04d)",
                    &s[start..=i.min(s.len() - 1)]
                ))
            }
            None => return bad("a `%` at the end (use %d or %04d)"),
        }
        i += 1;
        if found.is_some() {
            return bad("more than one %d conversion");
        }
        found = Some((
            start,
            i,
            PrintfPattern {
                prefix: std::mem::take(&mut out),
                width,
                zero,
                suffix: String::new(),
            },
        ));
    }
    let (_, _, mut p) = found?;
    p.suffix = out;
    Some(Ok(p))
}

fn is_glob(s: &str) -> bool {
    s.contains(['*', '?', '['])
}

/// The files matching a glob, in natural order.
fn glob_paths(pattern: &str) -> Result<Vec<PathBuf>, SequenceError> {
    let entries = glob::glob(pattern).map_err(|e| SequenceError::BadPattern {
        pattern: pattern.to_string(),
        reason: e.msg.to_string(),
    })?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .filter(|p| p.is_file())
        .collect();
    if paths.is_empty() {
        return Err(SequenceError::NoMatch {
            pattern: pattern.to_string(),
        });
    }
    paths.sort_by(|a, b| natural_cmp(&a.to_string_lossy(), &b.to_string_lossy()));
    Ok(paths)
}

/// Compares two strings with runs of digits taken as numbers (`f2` < `f10`).
fn natural_cmp(a: &str, b: &str) -> std::cmp::Ordering {
    let (mut a, mut b) = (a.as_bytes(), b.as_bytes());
    loop {
        match (a.first(), b.first()) {
            (None, None) => return std::cmp::Ordering::Equal,
            (None, _) => return std::cmp::Ordering::Less,
            (_, None) => return std::cmp::Ordering::Greater,
            (Some(x), Some(y)) if x.is_ascii_digit() && y.is_ascii_digit() => {
                let run = |s: &[u8]| s.iter().take_while(|c| c.is_ascii_digit()).count();
                let (na, nb) = (run(a), run(b));
                let trim = |s: &[u8]| {
                    let z = s.iter().take_while(|&&c| c == b'0').count();
                    s[z..].to_vec()
                };
                let (da, db) = (trim(&a[..na]), trim(&b[..nb]));
                let ord = da.len().cmp(&db.len()).then_with(|| da.cmp(&db));
                if ord != std::cmp::Ordering::Equal {
                    return ord;
                }
                a = &a[na..];
                b = &b[nb..];
            }
            (Some(x), Some(y)) => {
                if x != y {
                    return x.cmp(y);
                }
                a = &a[1..];
                b = &b[1..];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("vision-seq-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn printf_patterns_parse_and_render() {
        let p = printf_split("a/image.%04d.pgm").unwrap().unwrap();
        assert_eq!(p.path(7), PathBuf::from("a/image.0007.pgm"));
        let p = printf_split("f%d_100%%.png").unwrap().unwrap();
        assert_eq!(p.path(12), PathBuf::from("f12_100%.png"));
        assert!(printf_split("plain.png").is_none());
        for bad in ["x%s.png", "x%", "%d%d.png", "x%999d"] {
            assert!(
                matches!(
                    printf_split(bad),
                    Some(Err(SequenceError::BadPattern { .. }))
                ),
                "{bad}"
            );
        }
    }

    #[test]
    fn natural_order_puts_numbers_in_numeric_order() {
        let mut v = vec!["f10.png", "f2.png", "f1.png", "f02b.png", "e.png"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(v, ["e.png", "f1.png", "f2.png", "f02b.png", "f10.png"]);
    }

    #[test]
    fn patterns_globs_and_lists_list_the_frames() {
        let dir = temp_dir("list");
        for k in [1, 2, 3, 10] {
            GrayImage::new(2, 2)
                .save(dir.join(format!("img{k}.png")))
                .unwrap();
        }
        let s = |p: &Path| p.to_str().unwrap().to_string();
        // open range: stops at the first gap (4)
        let seq = ImageSequence::from_inputs(&[s(&dir.join("img%d.png"))], None, None).unwrap();
        assert_eq!(seq.len(), 3);
        assert_eq!(seq.number(2), Some(3));
        // explicit range: a missing file is an error naming it
        let err =
            ImageSequence::from_inputs(&[s(&dir.join("img%d.png"))], Some(2), Some(5)).unwrap_err();
        assert_eq!(
            err,
            SequenceError::Missing {
                path: dir.join("img4.png")
            }
        );
        assert!(matches!(
            ImageSequence::from_pattern(&s(&dir.join("img%d.png")), Some(3), Some(2)),
            Err(SequenceError::EmptyRange { .. })
        ));
        // glob in natural order
        let seq = ImageSequence::from_inputs(&[s(&dir.join("img*.png"))], None, None).unwrap();
        let names: Vec<_> = seq
            .paths()
            .map(|p| p.file_name().unwrap().to_str().unwrap().to_string())
            .collect();
        assert_eq!(names, ["img1.png", "img2.png", "img3.png", "img10.png"]);
        assert!(matches!(
            ImageSequence::from_inputs(&[s(&dir.join("nothing*.png"))], None, None),
            Err(SequenceError::NoMatch { .. })
        ));
        // a list, in the order given; a missing file is an error
        let seq = ImageSequence::from_inputs(
            &[s(&dir.join("img10.png")), s(&dir.join("img1.png"))],
            None,
            None,
        )
        .unwrap();
        assert_eq!(seq.path(0), dir.join("img10.png"));
        assert!(matches!(
            ImageSequence::from_inputs(&[s(&dir.join("none.png"))], None, None),
            Err(SequenceError::Missing { .. })
        ));
        assert_eq!(
            ImageSequence::from_inputs(&[s(&dir.join("img1.png"))], Some(1), None),
            Err(SequenceError::RangeWithoutPattern)
        );
    }

    #[test]
    fn every_depth_and_colour_reads_as_grey() {
        let dir = temp_dir("formats");
        // 8-bit PGM, 16-bit PGM, a 12-bit PGM (maxval 4095), PPM, 16-bit PNG, colour JPEG
        let write = |name: &str, bytes: Vec<u8>| {
            let p = dir.join(name);
            std::fs::write(&p, bytes).unwrap();
            p
        };
        let pgm8 = write("a.pgm", [b"P5\n2 1\n255\n".as_slice(), &[10, 200]].concat());
        let pgm16 = write(
            "b.pgm",
            [b"P5\n2 1\n65535\n".as_slice(), &[0x0a, 0x00, 0xc8, 0x00]].concat(),
        );
        let pgm12 = write(
            "c.pgm",
            [b"P5\n2 1\n4095\n".as_slice(), &[0x00, 0xa0, 0x0c, 0x80]].concat(),
        );
        let ppm = write(
            "d.ppm",
            [b"P6\n2 1\n255\n".as_slice(), &[10, 10, 10, 200, 200, 200]].concat(),
        );
        let ascii = write("e.pgm", b"P2\n2 1\n100\n4 78\n".to_vec());
        for (p, expect) in [
            (&pgm8, [10, 200]),
            (&pgm16, [10, 200]),
            (&pgm12, [10, 200]),
            (&ppm, [10, 200]),
            (&ascii, [10, 199]),
        ] {
            let expect: [u8; 2] = expect;
            let g = read_gray(p).unwrap();
            assert_eq!(g.dimensions(), (2, 1));
            let got = [g.get_pixel(0, 0).0[0], g.get_pixel(1, 0).0[0]];
            for (a, b) in got.iter().zip(expect) {
                assert!(
                    (*a as i32 - i32::from(b)).abs() <= 1,
                    "{}: {got:?}",
                    p.display()
                );
            }
        }
        let png16 = dir.join("f.png");
        image::ImageBuffer::<image::Luma<u16>, _>::from_raw(2, 1, vec![2570u16, 51400])
            .unwrap()
            .save(&png16)
            .unwrap();
        assert_eq!(read_gray(&png16).unwrap().as_raw(), &vec![10u8, 200]);
        let jpeg = dir.join("g.jpg");
        image::RgbImage::from_pixel(8, 8, image::Rgb([200, 200, 200]))
            .save(&jpeg)
            .unwrap();
        let g = read_gray(&jpeg).unwrap();
        assert!((g.get_pixel(3, 3).0[0] as i32 - 200).abs() <= 2);
        // not an image / a truncated one
        let text = write("h.png", b"hello".to_vec());
        assert!(matches!(
            read_gray(&text),
            Err(ImageReadError::Unsupported { .. })
        ));
        let truncated = write("i.pgm", b"P5\n20 10\n255\n\x01\x02".to_vec());
        assert!(matches!(
            read_gray(&truncated),
            Err(ImageReadError::Decode { .. })
        ));
        assert!(matches!(
            read_gray(&dir.join("none.pgm")),
            Err(ImageReadError::Io { .. })
        ));
        let msg = read_gray(&text).unwrap_err().to_string();
        assert!(
            msg.contains("h.png") && msg.contains("unsupported"),
            "{msg}"
        );
        // Issue 16, row 12: a JPEG cut anywhere in its scan is an error, not a grey-padded image.
        let photo = dir.join("j.jpg");
        image::GrayImage::from_fn(64, 48, |x, y| image::Luma([((x * 7 + y * 13) % 256) as u8]))
            .save(&photo)
            .unwrap();
        let bytes = std::fs::read(&photo).unwrap();
        assert!(read_gray(&photo).is_ok());
        for keep in [bytes.len() - 2, bytes.len() / 2, bytes.len() - 40] {
            let cut = write("k.jpg", bytes[..keep].to_vec());
            let e = read_gray(&cut).unwrap_err().to_string();
            assert!(
                e.contains("k.jpg") && e.contains("truncated JPEG"),
                "{keep}: {e}"
            );
        }
    }
}
