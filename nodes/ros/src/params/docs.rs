//! Each parameter's description and range, read from docs/parameters.md. A stage's section there
//! (`## depth_filter`) holds one table row per key, `| key | default | range | meaning |`, so the
//! meaning a user reads in the docs is the description `ros2 param describe` shows, and the
//! range written there is the one the parameter services announce and enforce: one place per
//! parameter, which the tests hold to the stage configs (every key a row, every row a key, every
//! number a range that holds its default).
use arlight_core::config::SHARED_SECTIONS;
use std::fmt;

/// docs/parameters.md, compiled in (the node answers from the docs of the build it is).
const PARAMETERS_MD: &str = include_str!("../../../../docs/parameters.md");

/// A parameter's row of docs/parameters.md.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDoc {
    /// The dotted key (`merge.lambda_d`).
    pub key: String,
    /// The meaning column as plain text (no Markdown).
    pub description: String,
    /// The range column; `None` where it reads `—` (not a number, or a number of any value).
    pub range: Option<Range>,
}

/// The values a numeric parameter may take, written `[a, b]`, `(a, b]`, `[a, ∞)` …: a square
/// bracket includes its bound, a round one excludes it. Integers and decimals alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub low: f64,
    pub low_open: bool,
    pub high: f64,
    pub high_open: bool,
}

impl Range {
    /// Whether `x` lies in the range.
    pub fn contains(&self, x: f64) -> bool {
        let above = if self.low_open {
            x > self.low
        } else {
            x >= self.low
        };
        let below = if self.high_open {
            x < self.high
        } else {
            x <= self.high
        };
        above && below
    }

    /// Whether a bound excludes a finite value, which ROS's inclusive ranges cannot say.
    pub fn has_open_finite_bound(&self) -> bool {
        self.low_open && self.low.is_finite() || self.high_open && self.high.is_finite()
    }

    fn parse(text: &str) -> Result<Self, String> {
        let bad = || format!("range `{text}` is not of the form [a, b], (a, b], [a, ∞) …");
        let (low_open, rest) = match text.chars().next() {
            Some('[') => (false, &text[1..]),
            Some('(') => (true, &text[1..]),
            _ => return Err(bad()),
        };
        let (high_open, inner) = match rest.chars().last() {
            Some(']') => (false, &rest[..rest.len() - 1]),
            Some(')') => (true, &rest[..rest.len() - 1]),
            _ => return Err(bad()),
        };
        let (a, b) = inner.split_once(',').ok_or_else(bad)?;
        let number = |s: &str| match s.trim() {
            "∞" => Ok(f64::INFINITY),
            "−∞" | "-∞" => Ok(f64::NEG_INFINITY),
            s => s.replace('−', "-").parse::<f64>().map_err(|_| bad()),
        };
        let range = Self {
            low: number(a)?,
            low_open,
            high: number(b)?,
            high_open,
        };
        if range.low.is_nan() || range.high.is_nan() || range.low > range.high {
            return Err(bad());
        }
        Ok(range)
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let bound = |x: f64| match x {
            f64::INFINITY => "∞".to_owned(),
            f64::NEG_INFINITY => "−∞".to_owned(),
            x => x.to_string(),
        };
        write!(
            f,
            "{}{}, {}{}",
            if self.low_open { '(' } else { '[' },
            bound(self.low),
            bound(self.high),
            if self.high_open { ')' } else { ']' }
        )
    }
}

/// The rows of section `## {section}` of docs/parameters.md, in table order, then those of each
/// shared section the stage reads (`## transfer`), keyed as the stage's config has them
/// (`transfer.n_directions`).
pub fn section(section: &str) -> Result<Vec<ParamDoc>, String> {
    let mut rows = parse_section(PARAMETERS_MD, section)?;
    for (shared, readers) in SHARED_SECTIONS {
        if readers.contains(&section) {
            rows.extend(
                parse_section(PARAMETERS_MD, shared)?
                    .into_iter()
                    .map(|row| ParamDoc {
                        key: format!("{shared}.{}", row.key),
                        ..row
                    }),
            );
        }
    }
    Ok(rows)
}

pub(super) fn parse_section(text: &str, section: &str) -> Result<Vec<ParamDoc>, String> {
    let heading = format!("## {section}");
    let mut lines = text.lines().skip_while(|l| l.trim_end() != heading);
    if lines.next().is_none() {
        return Err(format!("docs/parameters.md has no section `{heading}`"));
    }
    let mut rows = Vec::new();
    let mut header_seen = false;
    for line in lines.take_while(|l| !l.starts_with("## ")) {
        let Some(row) = line.strip_prefix('|') else {
            continue;
        };
        let cells = split_cells(row);
        if !header_seen {
            if cells != ["key", "default", "range", "meaning"] {
                return Err(format!(
                    "docs/parameters.md `{heading}`: the table's columns must be key | default | range | meaning, not {cells:?}"
                ));
            }
            header_seen = true;
            continue;
        }
        if cells
            .iter()
            .all(|c| c.chars().all(|ch| ch == '-' || ch == ':'))
        {
            continue;
        }
        let [key, _default, range, meaning] = cells.as_slice() else {
            return Err(format!(
                "docs/parameters.md `{heading}`: row `{line}` does not have 4 cells"
            ));
        };
        let key = key.trim_matches('`');
        let range = match range.as_str() {
            "—" => None,
            r => Some(Range::parse(r).map_err(|e| format!("docs/parameters.md `{key}`: {e}"))?),
        };
        rows.push(ParamDoc {
            key: key.to_owned(),
            description: plain(meaning),
            range,
        });
    }
    if rows.is_empty() {
        return Err(format!(
            "docs/parameters.md `{heading}` has no parameter table"
        ));
    }
    Ok(rows)
}

/// The cells of a table row (after its leading `|`), split at the pipes Markdown does not escape.
fn split_cells(row: &str) -> Vec<String> {
    let mut cells = vec![String::new()];
    let mut chars = row.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => {
                cells.last_mut().expect("one cell").push('|');
                chars.next();
            }
            '|' => cells.push(String::new()),
            c => cells.last_mut().expect("one cell").push(c),
        }
    }
    if cells.last().is_some_and(|c| c.trim().is_empty()) {
        cells.pop();
    }
    cells.into_iter().map(|c| c.trim().to_owned()).collect()
}

/// A table cell as the one line of plain text a parameter description is: code spans lose their
/// backticks, links keep their text.
fn plain(cell: &str) -> String {
    let mut out = String::new();
    let mut rest = cell;
    while let Some(open) = rest.find('[') {
        let after = &rest[open + 1..];
        match after.find("](").and_then(|mid| {
            after[mid + 2..]
                .find(')')
                .map(|close| (mid, mid + 2 + close))
        }) {
            Some((mid, close)) => {
                out.push_str(&rest[..open]);
                out.push_str(&after[..mid]);
                rest = &after[close + 1..];
            }
            None => {
                out.push_str(&rest[..=open]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out.replace('`', "")
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "# P\n\n## stage\n\ntext\n\n| key | default | range | meaning |\n|---|---|---|---|\n\
        | `merge.k` | 20 | [1, 128] | window Ωk(p) of eq 1 |\n\
        | `bias` | 0.03 | [0, ∞) | how far \\|y\\| lies, see [graph.md](graph.md#qos) |\n\
        | `backend` | `cpu` | — | `cpu` or `wgpu` |\n\n## other\n\n| key | default | range | meaning |\n|---|---|---|---|\n| `x` | 1 | (0, 1] | x |\n";

    #[test]
    fn rows_give_key_plain_description_and_range() {
        let rows = parse_section(DOC, "stage").unwrap();
        let keys: Vec<&str> = rows.iter().map(|r| r.key.as_str()).collect();
        assert_eq!(keys, ["merge.k", "bias", "backend"], "only its own section");
        assert_eq!(rows[1].description, "how far |y| lies, see graph.md");
        assert_eq!(rows[2].description, "cpu or wgpu");
        assert_eq!(rows[2].range, None);
        let k = rows[0].range.unwrap();
        assert!(k.contains(1.0) && k.contains(128.0) && !k.contains(0.0) && !k.contains(129.0));
        let bias = rows[1].range.unwrap();
        assert!(bias.contains(0.0) && bias.contains(1e30) && !bias.contains(-1e-9));
        assert_eq!(bias.to_string(), "[0, ∞)");
        let x = parse_section(DOC, "other").unwrap()[0].range.unwrap();
        assert!(!x.contains(0.0) && x.contains(1e-9) && x.contains(1.0) && !x.contains(1.01));
        assert!(x.has_open_finite_bound() && !bias.has_open_finite_bound());
    }

    #[test]
    fn malformed_tables_are_errors_naming_the_place() {
        let e = parse_section(DOC, "missing").unwrap_err();
        assert!(e.contains("## missing"), "{e}");
        let e = parse_section(&DOC.replace("[1, 128]", "1–128"), "stage").unwrap_err();
        assert!(e.contains("merge.k") && e.contains("1–128"), "{e}");
        let e = parse_section(&DOC.replace("[1, 128]", "[128, 1]"), "stage").unwrap_err();
        assert!(e.contains("merge.k"), "{e}");
        let e = parse_section(&DOC.replace("| range |", "|"), "stage").unwrap_err();
        assert!(e.contains("key | default | range | meaning"), "{e}");
    }

    /// Every stage's keys with their default values, by docs/parameters.md section.
    fn stages() -> Vec<(&'static str, Vec<(String, r2r::ParameterValue)>)> {
        use crate::params::flatten;
        vec![
            ("sensor", flatten(&arlight_sensor::SensorConfig::default())),
            ("fusion", flatten(&arlight_fusion::FusionConfig::default())),
            (
                "depth_filter",
                flatten(&arlight_depth_filter::DepthFilterConfig::default()),
            ),
            (
                "illumination",
                flatten(&arlight_illumination::IlluminationConfig::default()),
            ),
            (
                "compositor",
                flatten(&arlight_compositor::CompositorConfig::default()),
            ),
        ]
    }

    #[test]
    fn readers_of_the_transfer_section_get_its_rows_under_its_name() {
        let shared = parse_section(PARAMETERS_MD, "transfer").unwrap();
        for stage in ["illumination", "compositor"] {
            let rows = section(stage).unwrap();
            let n = rows
                .iter()
                .filter(|r| r.key.starts_with("transfer."))
                .count();
            assert_eq!(n, shared.len(), "{stage}");
            let row = rows
                .iter()
                .find(|r| r.key == "transfer.n_directions")
                .unwrap();
            assert_eq!(row.range.unwrap().to_string(), "[8, 4096]");
        }
        assert!(section("fusion")
            .unwrap()
            .iter()
            .all(|r| !r.key.contains("transfer")));
    }

    #[test]
    fn every_stage_key_has_exactly_one_row_and_every_row_a_key() {
        for (stage, keys) in stages() {
            let rows = section(stage).unwrap();
            let documented: Vec<&str> = rows.iter().map(|r| r.key.as_str()).collect();
            let declared: Vec<&str> = keys.iter().map(|(k, _)| k.as_str()).collect();
            for key in &declared {
                let n = documented.iter().filter(|d| *d == key).count();
                assert_eq!(n, 1, "`{stage}.{key}` has {n} rows in docs/parameters.md");
            }
            for key in &documented {
                assert!(
                    declared.contains(key),
                    "docs/parameters.md `## {stage}` documents `{key}`, which the config does not have: {declared:?}"
                );
            }
            for row in &rows {
                assert!(
                    !row.description.is_empty() && !row.description.contains('\n'),
                    "`{stage}.{}` needs a one-line meaning",
                    row.key
                );
            }
        }
    }

    /// Every number has a range, and its default lies in it; a range on something that is not a
    /// number would never be checked.
    #[test]
    fn every_number_has_a_range_that_holds_its_default() {
        use r2r::ParameterValue as V;
        for (stage, keys) in stages() {
            let rows = section(stage).unwrap();
            for (key, value) in keys {
                let row = rows.iter().find(|r| r.key == key).unwrap();
                let scalar = matches!(value, V::Integer(_) | V::Double(_));
                let numeric = scalar || matches!(value, V::IntegerArray(_) | V::DoubleArray(_));
                assert!(
                    !scalar || row.range.is_some(),
                    "`{stage}.{key}` = {value:?} needs a range in docs/parameters.md"
                );
                assert!(
                    numeric || row.range.is_none(),
                    "`{stage}.{key}` = {value:?} is not a number but has a range"
                );
                assert_eq!(
                    crate::params::services::out_of_range(row, &value),
                    None,
                    "`{stage}.{key}`'s default"
                );
            }
        }
    }

    /// The shipped parameter files stay inside the ranges the nodes enforce at start.
    #[test]
    fn shipped_config_files_are_in_range() {
        use arlight_core::config::ConfigFile;
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config");
        let mut checked = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "yaml") {
                continue;
            }
            let file = ConfigFile::load(&path).unwrap();
            fn check<C: serde::Serialize + serde::de::DeserializeOwned + Default>(
                file: &ConfigFile,
                stage: &str,
            ) -> Result<(), String> {
                let config: C = file.section(stage).map_err(|e| e.to_string())?;
                crate::params::check_ranges(&config, &section(stage)?).map_err(|e| e.to_string())
            }
            let results = [
                check::<arlight_sensor::SensorConfig>(&file, "sensor"),
                check::<arlight_fusion::FusionConfig>(&file, "fusion"),
                check::<arlight_depth_filter::DepthFilterConfig>(&file, "depth_filter"),
                check::<arlight_illumination::IlluminationConfig>(&file, "illumination"),
                check::<arlight_compositor::CompositorConfig>(&file, "compositor"),
            ];
            for r in results {
                assert_eq!(r, Ok(()), "{}", path.display());
            }
            checked += 1;
        }
        assert!(checked >= 4, "the shipped files in {}", dir.display());
    }
}
