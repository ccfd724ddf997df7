//! `docs/results.md`: the measured tables, each section written by the command that measured it
//! (`arlight bench --report docs`, `arlight eval --suite default --report docs`, …), so no number
//! in the docs is typed by hand. A section sits between `<!-- KEY -->` and `<!-- end KEY -->`,
//! where KEY is the command; writing a section replaces the one with the same KEY and leaves
//! the others as they are. Each section names the command line, the commit and the machine.
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// The file's opening, written when it does not exist yet.
const PREAMBLE: &str = "# Results\n\nEvery section below is written by the command named in \
                        its heading, with the commit and the machine it ran on; rerun that \
                        command to update it.\n";

/// Replaces (or appends) the section `key` of `dir/results.md`: a `## title` heading, the
/// command line, commit and machine, then `body` (markdown tables).
pub fn write_section(dir: &Path, key: &str, title: &str, body: &str) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join("results.md");
    let old = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => PREAMBLE.into(),
        Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
    };
    let (begin, end) = (format!("<!-- {key} -->"), format!("<!-- end {key} -->"));
    let section = format!(
        "{begin}\n## {title}\n\n`{}` at commit {}, {}.\n\n{}\n{end}\n",
        command_line(),
        commit(),
        machine(),
        body.trim_end()
    );
    let text = match (old.find(&begin), old.find(&end)) {
        (Some(b), Some(e)) if e > b => {
            let after = &old[e + end.len()..];
            format!("{}{section}{}", &old[..b], after.trim_start_matches('\n'))
        }
        _ => format!("{}\n\n{section}", old.trim_end()),
    };
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// This process's command line as a user would type it: `arlight` and its arguments, with the
/// values of `--out` and `--report` (where the results went, not what was measured) left out.
fn command_line() -> String {
    let mut words = vec!["arlight".to_string()];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--out" || a == "--report" {
            args.next();
        } else if !(a.starts_with("--out=") || a.starts_with("--report=")) {
            words.push(a);
        }
    }
    words.join(" ")
}

/// The checkout's commit, `+changes` when tracked files differ from it — other than the
/// results files themselves, which one report command leaves changed for the next; "unknown
/// commit" outside a git checkout.
fn commit() -> String {
    let root = crate::demo::root();
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(&root)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
    };
    match git(&["rev-parse", "--short", "HEAD"]) {
        Some(hash) => match git(&[
            "status",
            "--porcelain",
            "--untracked-files=no",
            "--",
            ".",
            ":(exclude,glob)**/results.md",
        ]) {
            Some(s) if !s.is_empty() => format!("{hash}+changes"),
            _ => hash,
        },
        None => "unknown commit".into(),
    }
}

/// The CPU model, how many threads this process may run, and the vector instructions it uses.
fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|c| {
            c.lines()
                .find_map(|l| l.strip_prefix("model name"))
                .map(|l| l.trim_start_matches([' ', '\t', ':']).to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let threads = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{model}, {threads} threads, {}", vector_isa())
}

/// The widest vector instructions this binary was built to use (`.cargo/config.toml` builds for
/// the building CPU): the kernels' speed depends on it as much as on the CPU.
fn vector_isa() -> &'static str {
    if cfg!(target_feature = "avx512f") {
        "AVX-512"
    } else if cfg!(target_feature = "avx2") {
        "AVX2"
    } else if cfg!(target_feature = "sse4.1") {
        "SSE4.1"
    } else {
        "SSE2"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The markdown tables of `text`: each a list of rows, each row its cells (trimmed), the
    /// separator row left out. Errors name the line of a table whose rows disagree in width or
    /// whose second row is not a separator.
    fn tables(text: &str) -> Result<Vec<Vec<Vec<String>>>, String> {
        let cells = |line: &str| -> Vec<String> {
            let inner = line.trim().trim_start_matches('|').trim_end_matches('|');
            inner.split('|').map(|c| c.trim().to_owned()).collect()
        };
        let mut out = Vec::new();
        let lines: Vec<(usize, &str)> = text.lines().enumerate().collect();
        let mut i = 0;
        while i < lines.len() {
            if !lines[i].1.trim_start().starts_with('|') {
                i += 1;
                continue;
            }
            let header = cells(lines[i].1);
            let sep = lines.get(i + 1).map(|l| cells(l.1)).unwrap_or_default();
            let is_sep = |c: &String| !c.is_empty() && c.chars().all(|ch| matches!(ch, '-' | ':'));
            if sep.len() != header.len() || !sep.iter().all(is_sep) {
                return Err(format!("line {}: a table without a separator row", i + 2));
            }
            let mut table = vec![header.clone()];
            i += 2;
            while i < lines.len() && lines[i].1.trim_start().starts_with('|') {
                let row = cells(lines[i].1);
                if row.len() != header.len() {
                    return Err(format!(
                        "line {}: {} cells under a header of {}",
                        lines[i].0 + 1,
                        row.len(),
                        header.len()
                    ));
                }
                table.push(row);
                i += 1;
            }
            out.push(table);
        }
        Ok(out)
    }

    #[test]
    fn sections_replace_their_own_and_keep_the_others() {
        let dir = tempfile::tempdir().unwrap();
        write_section(dir.path(), "arlight a", "A", "| x |\n|---|\n| 1 |\n").unwrap();
        write_section(dir.path(), "arlight b", "B", "| y |\n|---|\n| 2 |\n").unwrap();
        let path = write_section(dir.path(), "arlight a", "A", "| x |\n|---|\n| 3 |\n").unwrap();
        let text = std::fs::read_to_string(path).unwrap();
        assert_eq!(text.matches("<!-- arlight a -->").count(), 1, "{text}");
        assert!(text.contains("| 3 |") && !text.contains("| 1 |") && text.contains("| 2 |"));
        assert!(
            text.find("## A").unwrap() < text.find("## B").unwrap(),
            "{text}"
        );
        assert!(text.starts_with("# Results"), "{text}");
    }

    #[test]
    fn tables_are_read_and_ragged_ones_refused() {
        let t = tables("text\n| a | b |\n|---|--:|\n| 1 | 2 |\n\n| c |\n|---|\n").unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t[0], vec![vec!["a", "b"], vec!["1", "2"]]);
        assert!(tables("| a | b |\n|---|---|\n| 1 |\n")
            .unwrap_err()
            .contains("line 3"));
        assert!(tables("| a |\n| 1 |\n").is_err());
    }

    /// The committed docs/results.md: every section is opened and closed by its command's
    /// markers, its heading's line names the command, commit and machine, and every table parses
    /// with at least one row of numbers.
    #[test]
    fn committed_results_name_their_command_and_their_tables_parse() {
        let path = crate::demo::root().join("docs/results.md");
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!(
                "{}: {e}; write it with `arlight bench --report docs`",
                path.display()
            )
        });
        let keys: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("<!-- ")?.strip_suffix(" -->"))
            .filter(|k| !k.starts_with("end "))
            .collect();
        assert!(keys.len() >= 2, "{keys:?}");
        for key in keys {
            assert!(key.starts_with("arlight "), "{key}");
            let begin = text.find(&format!("<!-- {key} -->")).unwrap();
            let end = text
                .find(&format!("<!-- end {key} -->"))
                .unwrap_or_else(|| panic!("section `{key}` is not closed"));
            let section = &text[begin..end];
            assert!(
                section.contains("\n`arlight ") && section.contains("` at commit "),
                "section `{key}` does not name its command and commit"
            );
            let tables = tables(section).unwrap_or_else(|e| panic!("section `{key}`: {e}"));
            assert!(!tables.is_empty(), "section `{key}` has no table");
            for t in tables {
                assert!(t.len() >= 2, "section `{key}`: a table without rows: {t:?}");
                let numeric = t[1..]
                    .iter()
                    .flatten()
                    .any(|c| c.split([' ', '/']).any(|w| w.parse::<f64>().is_ok()));
                assert!(numeric, "section `{key}`: a table without numbers: {t:?}");
            }
            assert!(!section.contains("NaN"), "section `{key}` has NaN");
        }
    }
}
