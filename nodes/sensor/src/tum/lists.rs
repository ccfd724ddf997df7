//! TUM list files and their association: `rgb.txt` / `depth.txt` (`timestamp filename`, `#`
//! comments) paired by nearest stamp, or a ready-made `associations.txt`
//! (`rgb_stamp rgb_file depth_stamp depth_file`, the output of TUM's `associate.py rgb.txt depth.txt`).
use crate::error::SourceError;
use arlight_core::Stamp;
use std::path::{Component, Path, PathBuf};

/// One line of `rgb.txt` or `depth.txt`; `file` is relative to the dataset folder.
#[derive(Debug, Clone, PartialEq)]
pub struct ListEntry {
    pub stamp: Stamp,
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
    /// In color stamp order, each color and each depth image used at most once.
    pub pairs: Vec<FramePair>,
    /// Color images without a depth image within the tolerance.
    pub unmatched: Vec<ListEntry>,
}

const LIST_FIX: &str = "each line is `timestamp filename` (`#` starts a comment)";
const ASSOC_FIX: &str =
    "each line is `rgb_stamp rgb_file depth_stamp depth_file` (TUM associate.py rgb.txt depth.txt)";
const DUPLICATE_FIX: &str =
    "a list holds one image per stamp: delete the line that names the wrong image";
const OUTSIDE_FIX: &str = "image paths are relative to the dataset folder and stay in it (a symlink inside it may point anywhere); set `sensor.allow_outside_paths: true` to read images elsewhere";

/// How a list file is read: `path` names it in errors.
#[derive(Debug, Clone, Copy)]
pub struct ListFile<'a> {
    pub path: &'a Path,
    /// Accept image paths that leave the dataset folder (see [`stays_inside`]).
    pub allow_outside_paths: bool,
}

impl ListFile<'_> {
    fn line_error(&self, line: usize, reason: String, fix: &'static str) -> SourceError {
        SourceError::ListLine {
            path: self.path.to_owned(),
            line,
            reason,
            fix,
        }
    }

    /// Splits list text into numbered lines of `n` fields, skipping blanks and `#` comments.
    fn fields<'t>(
        &'t self,
        text: &'t str,
        n: usize,
        fix: &'static str,
    ) -> impl Iterator<Item = Result<(usize, Vec<&'t str>), SourceError>> + 't {
        text.lines().enumerate().filter_map(move |(i, line)| {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                return None;
            }
            let f: Vec<&str> = line.split_whitespace().collect();
            Some(if f.len() == n {
                Ok((i + 1, f))
            } else {
                Err(self.line_error(
                    i + 1,
                    format!("expected {n} fields, found {}", f.len()),
                    fix,
                ))
            })
        })
    }

    fn entry(
        &self,
        stamp: &str,
        file: &str,
        line: usize,
        fix: &'static str,
    ) -> Result<ListEntry, SourceError> {
        let stamp =
            Stamp::parse_seconds(stamp).map_err(|e| self.line_error(line, e.to_string(), fix))?;
        let file = PathBuf::from(file);
        if !self.allow_outside_paths && !stays_inside(&file) {
            return Err(self.line_error(
                line,
                format!("image path `{}` leaves the dataset folder", file.display()),
                OUTSIDE_FIX,
            ));
        }
        Ok(ListEntry { stamp, file })
    }

    /// Entries in stamp order, refusing two with one stamp. Lists are sorted because TUM's
    /// `associate.py` sorts them too, and a list merged from two recordings or edited by hand
    /// is still a valid sequence. A repeated stamp is refused, not resolved: `associate.py`
    /// silently keeps the last of the two lines, keeping the first would disagree with it, and
    /// the list cannot say which image the camera took at that instant — so the error names
    /// both lines and the owner decides.
    fn in_stamp_order<T>(
        &self,
        mut numbered: Vec<(usize, T)>,
        stamp: impl Fn(&T) -> Stamp,
    ) -> Result<Vec<T>, SourceError> {
        // Stable: of two equal stamps, the earlier line stays first.
        numbered.sort_by_key(|(_, a)| stamp(a));
        if let Some(w) = numbered
            .windows(2)
            .find(|w| stamp(&w[0].1) == stamp(&w[1].1))
        {
            return Err(self.line_error(
                w[1].0,
                format!(
                    "stamp {} repeats the stamp of {}:{}",
                    stamp(&w[0].1),
                    self.path.display(),
                    w[0].0
                ),
                DUPLICATE_FIX,
            ));
        }
        Ok(numbered.into_iter().map(|(_, entry)| entry).collect())
    }

    /// Parses `rgb.txt` / `depth.txt` text into entries in stamp order.
    pub fn parse_list(&self, text: &str) -> Result<Vec<ListEntry>, SourceError> {
        let numbered = self
            .fields(text, 2, LIST_FIX)
            .map(|r| {
                let (line, f) = r?;
                Ok((line, self.entry(f[0], f[1], line, LIST_FIX)?))
            })
            .collect::<Result<Vec<_>, SourceError>>()?;
        self.in_stamp_order(numbered, |e| e.stamp)
    }

    /// Parses `associations.txt` text into pairs in color stamp order.
    pub fn parse_associations(&self, text: &str) -> Result<Association, SourceError> {
        let numbered = self
            .fields(text, 4, ASSOC_FIX)
            .map(|r| {
                let (line, f) = r?;
                let pair = FramePair {
                    rgb: self.entry(f[0], f[1], line, ASSOC_FIX)?,
                    depth: self.entry(f[2], f[3], line, ASSOC_FIX)?,
                };
                Ok((line, pair))
            })
            .collect::<Result<Vec<_>, SourceError>>()?;
        Ok(Association {
            pairs: self.in_stamp_order(numbered, |p| p.rgb.stamp)?,
            unmatched: Vec::new(),
        })
    }
}

/// Whether `file`, taken from the dataset folder, stays inside it: relative, and no `..` climbs
/// above the folder. A list is data that may come from anywhere, and one naming `/etc/passwd` or
/// `../../other/x.png` would have the sensor read files its owner never meant to publish. The
/// rule is judged on the text, not by resolving symlinks: a link inside the folder is the
/// folder owner's own choice (`arlight eval`'s noiseless twins link `rgb/` to another render).
pub fn stays_inside(file: &Path) -> bool {
    let mut depth = 0usize;
    for c in file.components() {
        match c {
            Component::Normal(_) => depth += 1,
            Component::CurDir => {}
            Component::ParentDir => match depth.checked_sub(1) {
                Some(d) => depth = d,
                None => return false,
            },
            Component::RootDir | Component::Prefix(_) => return false,
        }
    }
    true
}

/// Pairs each color image with a depth image at most `tolerance` seconds away, as TUM's
/// `associate.py` does: candidate pairs are taken closest first, so each image is used at most
/// once and a dropped depth frame leaves its color image unmatched instead of stealing a
/// neighbour's depth. Pairs come in the order of `rgb` ([`ListFile::parse_list`] sorts it).
pub fn associate(rgb: &[ListEntry], depth: &[ListEntry], tolerance: f64) -> Association {
    let mut out = Association::default();
    let mut by_stamp: Vec<&ListEntry> = depth.iter().collect();
    by_stamp.sort_by_key(|d| d.stamp);

    let mut candidates = Vec::new();
    for (i, c) in rgb.iter().enumerate() {
        let first = by_stamp.partition_point(|d| c.stamp.seconds_since(d.stamp) > tolerance);
        for (j, d) in by_stamp.iter().enumerate().skip(first) {
            let apart = d.stamp.seconds_since(c.stamp);
            if apart > tolerance {
                break;
            }
            candidates.push((apart.abs(), i, j));
        }
    }
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));

    let mut match_of: Vec<Option<usize>> = vec![None; rgb.len()];
    let mut depth_used = vec![false; by_stamp.len()];
    for (_, i, j) in candidates {
        if match_of[i].is_none() && !depth_used[j] {
            match_of[i] = Some(j);
            depth_used[j] = true;
        }
    }
    for (c, m) in rgb.iter().zip(match_of) {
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
                stamp: Stamp::from_secs_f64(stamp),
                file: PathBuf::from(format!("{dir}/{stamp:.6}.png")),
            })
            .collect()
    }

    fn list(path: &str) -> ListFile<'_> {
        ListFile {
            path: Path::new(path),
            allow_outside_paths: false,
        }
    }

    #[test]
    fn parses_lists_with_comments() {
        let text = "# color images\n# timestamp filename\n\n1.5 rgb/a.png\n  2.25   rgb/b.png  \n";
        let got = list("rgb.txt").parse_list(text).unwrap();
        assert_eq!(got, {
            let mut e = entries(&[1.5, 2.25], "rgb");
            e[0].file = "rgb/a.png".into();
            e[1].file = "rgb/b.png".into();
            e
        });
    }

    #[test]
    fn list_errors_name_file_and_line() {
        let err = list("/d/rgb.txt")
            .parse_list("# x\n1.0 a.png\n2.0\n")
            .unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.starts_with("/d/rgb.txt:3: expected 2 fields, found 1"),
            "{msg}"
        );
        assert!(msg.contains("timestamp filename"), "{msg}");
        let err = list("depth.txt").parse_list("nan a.png\n").unwrap_err();
        assert!(err
            .to_string()
            .contains("`nan` is not a time stamp in seconds"));
    }

    #[test]
    fn lists_are_sorted_by_stamp() {
        let got = list("rgb.txt")
            .parse_list("2.0 rgb/2.png\n1.0 rgb/1.png\n3.0 rgb/3.png\n")
            .unwrap();
        let stamps: Vec<f64> = got.iter().map(|e| e.stamp.secs_f64()).collect();
        assert_eq!(stamps, vec![1.0, 2.0, 3.0]);
        assert_eq!(got[0].file, PathBuf::from("rgb/1.png"));
        let a = list("associations.txt")
            .parse_associations("2.0 rgb/2.png 2.01 depth/2.png\n1.0 rgb/1.png 1.01 depth/1.png\n")
            .unwrap();
        let got: Vec<(f64, f64)> = a
            .pairs
            .iter()
            .map(|p| (p.rgb.stamp.secs_f64(), p.depth.stamp.secs_f64()))
            .collect();
        assert_eq!(got, vec![(1.0, 1.01), (2.0, 2.01)]);
    }

    #[test]
    fn a_repeated_stamp_names_both_lines() {
        let text = "# rgb\n1.0 rgb/a.png\n2.0 rgb/b.png\n1.000 rgb/c.png\n";
        let msg = list("/d/rgb.txt").parse_list(text).unwrap_err().to_string();
        assert!(
            msg.starts_with("/d/rgb.txt:4: stamp 1.000000 repeats the stamp of /d/rgb.txt:2; a list holds one image per stamp"),
            "{msg}"
        );
        let text = "1.0 rgb/a.png 1.0 depth/a.png\n1.0 rgb/b.png 1.1 depth/b.png\n";
        let msg = list("/d/associations.txt")
            .parse_associations(text)
            .unwrap_err()
            .to_string();
        assert!(
            msg.starts_with(
                "/d/associations.txt:2: stamp 1.000000 repeats the stamp of /d/associations.txt:1"
            ),
            "{msg}"
        );
    }

    #[test]
    fn paths_must_stay_in_the_dataset_folder() {
        for inside in ["rgb/a.png", "./rgb/a.png", "rgb/../depth/a.png", "a.png"] {
            assert!(stays_inside(Path::new(inside)), "{inside}");
        }
        for outside in ["/etc/passwd", "../x.png", "rgb/../../x.png", "./../x.png"] {
            assert!(!stays_inside(Path::new(outside)), "{outside}");
        }
        let text = "1.0 rgb/a.png\n2.0 ../../outside/x.png\n";
        let msg = list("/d/rgb.txt").parse_list(text).unwrap_err().to_string();
        assert!(
            msg.starts_with(
                "/d/rgb.txt:2: image path `../../outside/x.png` leaves the dataset folder; "
            ),
            "{msg}"
        );
        assert!(msg.contains("sensor.allow_outside_paths: true"), "{msg}");
        let text = "1.0 rgb/a.png 1.0 /etc/passwd\n";
        let msg = list("/d/associations.txt")
            .parse_associations(text)
            .unwrap_err()
            .to_string();
        assert!(
            msg.starts_with("/d/associations.txt:1: image path `/etc/passwd` leaves"),
            "{msg}"
        );
        let allowed = ListFile {
            allow_outside_paths: true,
            ..list("rgb.txt")
        };
        let got = allowed.parse_list("1.0 /data/shared/x.png\n").unwrap();
        assert_eq!(got[0].file, PathBuf::from("/data/shared/x.png"));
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
            .map(|p| (p.rgb.stamp.secs_f64(), p.depth.stamp.secs_f64()))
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
        assert!(a.unmatched.is_empty());
    }

    #[test]
    fn a_missing_depth_frame_leaves_its_color_unmatched() {
        let rgb = entries(&[0.0, 0.0333, 0.0667, 0.1], "rgb");
        let depth = entries(&[0.001, 0.0342, 0.1012], "depth"); // 0.0667's depth was dropped
        let a = associate(&rgb, &depth, 0.02);
        let got: Vec<(f64, f64)> = a
            .pairs
            .iter()
            .map(|p| (p.rgb.stamp.secs_f64(), p.depth.stamp.secs_f64()))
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
        assert_eq!(a.pairs[0].rgb.stamp.secs_f64(), 1.015);
        assert_eq!(a.unmatched, entries(&[1.0], "rgb"));
    }

    #[test]
    fn tolerance_is_configurable() {
        let rgb = entries(&[0.0, 0.4, 0.5, 1.0], "rgb");
        let depth = entries(&[0.05, 0.45, 0.55, 1.05], "depth");
        assert_eq!(associate(&rgb, &depth, 0.02).pairs.len(), 0);
        assert_eq!(associate(&rgb, &depth, 0.06).pairs.len(), 4);
    }

    #[test]
    fn associations_file_is_read_as_is() {
        let text = "# assoc\n1.0 rgb/1.png 1.01 depth/1.png\n2.0 rgb/2.png 1.99 depth/2.png\n";
        let a = list("associations.txt").parse_associations(text).unwrap();
        assert_eq!(a.pairs.len(), 2);
        assert_eq!(a.pairs[1].depth.stamp.secs_f64(), 1.99);
        assert_eq!(a.pairs[1].depth.file, PathBuf::from("depth/2.png"));
        let err = list("associations.txt").parse_associations("1.0 rgb/1.png\n");
        assert!(err.unwrap_err().to_string().contains("expected 4 fields"));
    }
}
