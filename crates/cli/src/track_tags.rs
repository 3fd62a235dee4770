//! `track --tracker apriltag`: the AprilTags of every image ([`vision::TagDetector`]), one CSV
//! row per image and tag: `frame,file,id,u0,v0,u1,v1,u2,v2,u3,v3`, the corners in the AprilTag
//! library's order (counter-clockwise from the printed tag's bottom-left corner, image y down).

use crate::track::{csv_text, load, progress_bar, same_size, write_output, TrackArgs};
use crate::Failure;
use anyhow::anyhow;
use std::io::Write;
use vision::{TagDetection, TagDetector, TagDetectorParams, TagFamily};

/// Detects the tags of every image of the sequence and writes their corners as CSV.
pub(crate) fn track_tags(args: &TrackArgs) -> Result<(), Failure> {
    let input = |e: String| Failure::Input(anyhow!(e));
    let family = TagFamily::from_name(&args.tag_family).ok_or_else(|| {
        let known: Vec<&str> = TagFamily::ALL.iter().map(|f| f.name()).collect();
        input(format!(
            "--tag-family {}: unknown family (known: {})",
            args.tag_family,
            known.join(", ")
        ))
    })?;
    let params = TagDetectorParams {
        family,
        decimate: args.tag_decimate,
        ..Default::default()
    };
    let mut detector = TagDetector::new(params).map_err(|e| input(format!("--tag-{e}")))?;
    let seq = args.sequence.open()?;
    let first = load(seq.path(0))?;
    let bar = progress_bar(seq.len());
    let mut frames: Vec<Vec<TagDetection>> = Vec::with_capacity(seq.len());
    for k in 0..seq.len() {
        let path = seq.path(k);
        let image = if k == 0 { first.clone() } else { load(path)? };
        same_size(&image, &first, path)?;
        frames.push(detector.detect(&image));
        bar.inc(1);
    }
    bar.finish_and_clear();
    let write = |w: &mut dyn Write| -> std::io::Result<()> {
        writeln!(w, "frame,file,id,u0,v0,u1,v1,u2,v2,u3,v3")?;
        for (k, (tags, path)) in frames.iter().zip(seq.paths()).enumerate() {
            let file = csv_text(&path.display().to_string());
            for tag in tags {
                write!(w, "{k},{file},{}", tag.id)?;
                for c in &tag.corners {
                    write!(w, ",{},{}", c.x, c.y)?;
                }
                writeln!(w)?;
            }
        }
        Ok(())
    };
    write_output(args.out.as_deref(), write)
}
