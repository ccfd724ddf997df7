//! TUM list files and their association: `rgb.txt` / `depth.txt` (`timestamp filename`, `#`
//! comments) paired by nearest stamp, or a ready-made `associations.txt`
//! (`rgb_stamp rgb_file depth_stamp depth_file`, the output of TUM's `associate.py rgb.txt depth.txt`).
use crate::error::SourceError;
use std::path::{Path, PathBuf};

/// One line of `rgb.txt` or `depth.txt`; `file` is relative to the dataset folder.
#[derive(Debug, Clone, PartialEq)]
pub struct ListEntry {
    pub stamp: f64,
    pub file: PathBuf,
}

/// A color image and the depth image that goes with it.
#[derive(Debug, Clone, PartialEq)]
pub struct FramePair {
    pub rgb: ListEntry,
    pub depth: ListEntry,
}

/// The frames of a sequence, and the color images that did not make it (logged at open).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Association {
    /// In stamp order, each color and each depth image used at most once.
    pub pairs: Vec<FramePair>,
    /// Color images without a depth image within the tolerance.
    pub unmatched: Vec<ListEntry>,
    /// Color images whose stamp is not after the previous one (a clock jump or an edited file);
    /// real-time pacing cannot play time backwards, so they are left out.
    pub out_of_order: Vec<ListEntry>,
}

const LIST_FIX: &str = "each line is `timestamp filename` (`#` starts a comment)";
const ASSOC_FIX: &str =
    "each line is `rgb_stamp rgb_file depth_stamp depth_file` (TUM associate.py rgb.txt depth.txt)";

/// Splits list text into numbered lines of `n` fields, skipping blanks and `#` comments.
fn fields<'a>(
    text: &'a str,
    path: &'a Path,
    n: usize,
    fix: &'static str,
) -> impl Iterator<Item = Result<(usize, Vec<&'a str>), SourceError>> + 'a {
    text.lines().enumerate().filter_map(move |(i, line)| {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            return None;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        Some(if f.len() == n {
            Ok((i + 1, f))
        } else {
            Err(SourceError::ListLine {
                path: path.to_owned(),
                line: i + 1,
                reason: format!("expected {n} fields, found {}", f.len()),
                fix,
            })
        })
    })
}

fn stamp(s: &str, path: &Path, line: usize, fix: &'static str) -> Result<f64, SourceError> {
    s.parse::<f64>()
        .ok()
        .filter(|t| t.is_finite())
        .ok_or_else(|| SourceError::ListLine {
            path: path.to_owned(),
            line,
            reason: format!("timestamp `{s}` is not a finite number"),
            fix,
        })
}

/// Parses `rgb.txt` / `depth.txt` text; `path` names the file in errors.
pub fn parse_list(text: &str, path: &Path) -> Result<Vec<ListEntry>, SourceError> {
    fields(text, path, 2, LIST_FIX)
        .map(|r| {
            let (line, f) = r?;
            Ok(ListEntry {
                stamp: stamp(f[0], path, line, LIST_FIX)?,
                file: PathBuf::from(f[1]),
            })
        })
        .collect()
}

/// Parses `associations.txt` text into pairs, keeping only those in increasing color stamp.
pub fn parse_associations(text: &str, path: &Path) -> Result<Association, SourceError> {
    let mut all = Vec::new();
    for r in fields(text, path, 4, ASSOC_FIX) {
        let (line, f) = r?;
        all.push(FramePair {
            rgb: ListEntry {
                stamp: stamp(f[0], path, line, ASSOC_FIX)?,
                file: PathBuf::from(f[1]),
            },
            depth: ListEntry {
                stamp: stamp(f[2], path, line, ASSOC_FIX)?,
                file: PathBuf::from(f[3]),
            },
        });
    }
    let mut out = Association::default();
    for pair in all {
        match out.pairs.last() {
            Some(prev) if pair.rgb.stamp <= prev.rgb.stamp => out.out_of_order.push(pair.rgb),
            _ => out.pairs.push(pair),
        }
    }
    Ok(out)
}

/// Pairs each color image with a depth image at most `tolerance` seconds away, as TUM's
/// `associate.py` does: candidate pairs are taken closest first, so each image is used at most
/// once and a dropped depth frame leaves its color image unmatched instead of stealing a
/// neighbour's depth.
pub fn associate(rgb: &[ListEntry], depth: &[ListEntry], tolerance: f64) -> Association {
    let mut out = Association::default();
    let mut color: Vec<&ListEntry> = Vec::with_capacity(rgb.len());
    for e in rgb {
        match color.last() {
            Some(prev) if e.stamp <= prev.stamp => out.out_of_order.push(e.clone()),
            _ => color.push(e),
        }
    }
    let mut by_stamp: Vec<&ListEntry> = depth.iter().collect();
    by_stamp.sort_by(|a, b| a.stamp.total_cmp(&b.stamp));

    let mut candidates = Vec::new();
    for (i, c) in color.iter().enumerate() {
        let first = by_stamp.partition_point(|d| d.stamp < c.stamp - tolerance);
        for (j, d) in by_stamp.iter().enumerate().skip(first) {
            if d.stamp > c.stamp + tolerance {
                break;
            }
            candidates.push(((c.stamp - d.stamp).abs(), i, j));
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));

    let mut match_of: Vec<Option<usize>> = vec![None; color.len()];
    let mut depth_used = vec![false; by_stamp.len()];
    for (_, i, j) in candidates {
        if match_of[i].is_none() && !depth_used[j] {
            match_of[i] = Some(j);
            depth_used[j] = true;
        }
    }
    for (c, m) in color.into_iter().zip(match_of) {
        match m {
            Some(j) => out.pairs.push(FramePair {
                rgb: c.clone(),
                depth: by_stamp[j].clone(),
            }),
            None => out.unmatched.push(c.clone()),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(stamps: &[f64], dir: &str) -> Vec<ListEntry> {
        stamps
            .iter()
            .map(|&stamp| ListEntry {
                stamp,
                file: PathBuf::from(format!("{dir}/{stamp:.6}.png")),
            })
            .collect()
    }

    #[test]
    fn parses_lists_with_comments() {
        let text = "# color images\n# timestamp filename\n\n1.5 rgb/a.png\n  2.25   rgb/b.png  \n";
        let got = parse_list(text, Path::new("rgb.txt")).unwrap();
        assert_eq!(got, {
            let mut e = entries(&[1.5, 2.25], "rgb");
            e[0].file = "rgb/a.png".into();
            e[1].file = "rgb/b.png".into();
            e
        });
    }

    #[test]
    fn list_errors_name_file_and_line() {
        let err = parse_list("# x\n1.0 a.png\n2.0\n", Path::new("/d/rgb.txt")).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.starts_with("/d/rgb.txt:3: expected 2 fields, found 1"),
            "{msg}"
        );
        assert!(msg.contains("timestamp filename"), "{msg}");
        let err = parse_list("nan a.png\n", Path::new("depth.txt")).unwrap_err();
        assert!(err.to_string().contains("`nan` is not a finite number"));
    }

    #[test]
    fn jittered_stamps_pair_with_their_nearest_depth() {
        let rgb = entries(&[0.0, 0.0333, 0.0667, 0.1, 0.1333], "rgb");
        // Depth runs 7–12 ms off the color clock, as on a Kinect v1.
        let depth = entries(&[0.009, 0.0243, 0.0785, 0.109, 0.1215], "depth");
        let a = associate(&rgb, &depth, 0.02);
        let got: Vec<(f64, f64)> = a
            .pairs
            .iter()
            .map(|p| (p.rgb.stamp, p.depth.stamp))
            .collect();
        assert_eq!(
            got,
            vec![
                (0.0, 0.009),
                (0.0333, 0.0243),
                (0.0667, 0.0785),
                (0.1, 0.109),
                (0.1333, 0.1215)
            ]
        );
        assert!(a.unmatched.is_empty() && a.out_of_order.is_empty());
    }

    #[test]
    fn a_missing_depth_frame_leaves_its_color_unmatched() {
        let rgb = entries(&[0.0, 0.0333, 0.0667, 0.1], "rgb");
        let depth = entries(&[0.001, 0.0342, 0.1012], "depth"); // 0.0667's depth was dropped
        let a = associate(&rgb, &depth, 0.02);
        let got: Vec<(f64, f64)> = a
            .pairs
            .iter()
            .map(|p| (p.rgb.stamp, p.depth.stamp))
            .collect();
        assert_eq!(got, vec![(0.0, 0.001), (0.0333, 0.0342), (0.1, 0.1012)]);
        assert_eq!(a.unmatched, entries(&[0.0667], "rgb"));
    }

    #[test]
    fn each_depth_is_used_once_closest_first() {
        // Both color images are within tolerance of the one depth image; the closer one wins.
        let a = associate(
            &entries(&[1.0, 1.015], "rgb"),
            &entries(&[1.012], "depth"),
            0.02,
        );
        assert_eq!(a.pairs.len(), 1);
        assert_eq!(a.pairs[0].rgb.stamp, 1.015);
        assert_eq!(a.unmatched, entries(&[1.0], "rgb"));
    }

    #[test]
    fn tolerance_is_configurable_and_out_of_order_color_is_dropped() {
        let rgb = entries(&[0.0, 0.5, 0.4, 1.0], "rgb");
        let depth = entries(&[0.05, 0.55, 0.45, 1.05], "depth");
        assert_eq!(associate(&rgb, &depth, 0.02).pairs.len(), 0);
        let a = associate(&rgb, &depth, 0.06);
        assert_eq!(a.pairs.len(), 3);
        assert_eq!(a.out_of_order, entries(&[0.4], "rgb"));
    }

    #[test]
    fn associations_file_is_read_as_is() {
        let text = "# assoc\n1.0 rgb/1.png 1.01 depth/1.png\n2.0 rgb/2.png 1.99 depth/2.png\n";
        let a = parse_associations(text, Path::new("associations.txt")).unwrap();
        assert_eq!(a.pairs.len(), 2);
        assert_eq!(a.pairs[1].depth.stamp, 1.99);
        assert_eq!(a.pairs[1].depth.file, PathBuf::from("depth/2.png"));
        let err = parse_associations("1.0 rgb/1.png\n", Path::new("associations.txt"));
        assert!(err.unwrap_err().to_string().contains("expected 4 fields"));
    }
}
