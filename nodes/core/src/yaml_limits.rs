//! Bounds on YAML text before it is parsed. Parameter files are a few kilobytes; the parser's
//! time grows with the square of flow nesting (a 600 KB file of 300 000 nested `[` ran for
//! minutes before its recursion limit) and its memory with the number of elements (a 20 MB
//! list took 2 GB). Text within both bounds parses in milliseconds.

/// The largest YAML file accepted, bytes.
pub const MAX_BYTES: usize = 1 << 20;
/// The deepest nesting of flow collections (`[` and `{`) accepted.
pub const MAX_FLOW_DEPTH: usize = 32;

/// Why a text was refused, with the fix.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LimitError {
    #[error("{bytes} bytes is more than a parameter file needs (at most {MAX_BYTES}); is it the right file?")]
    TooLarge { bytes: usize },
    #[error("line {line}, column {column}: `[`/`{{` nested deeper than {MAX_FLOW_DEPTH}; write the structure flatter or in block style")]
    TooDeep { line: usize, column: usize },
}

/// `Ok` when `text` is within [`MAX_BYTES`] and [`MAX_FLOW_DEPTH`]. Brackets inside quotes and
/// comments do not count; a flow collection may span lines.
pub fn check(text: &str) -> Result<(), LimitError> {
    if text.len() > MAX_BYTES {
        return Err(LimitError::TooLarge { bytes: text.len() });
    }
    let mut depth = 0usize;
    for (index, line) in text.lines().enumerate() {
        let mut quote: Option<char> = None;
        let mut previous = ' ';
        for (column, c) in line.chars().enumerate() {
            match (quote, c) {
                (Some(q), c) if c == q => quote = None,
                (Some(_), _) => {}
                (None, '"' | '\'') => quote = Some(c),
                // A comment starts at `#` after white space (or at the start of the line).
                (None, '#') if previous.is_whitespace() => break,
                (None, '[' | '{') => {
                    depth += 1;
                    if depth > MAX_FLOW_DEPTH {
                        return Err(LimitError::TooDeep {
                            line: index + 1,
                            column: column + 1,
                        });
                    }
                }
                (None, ']' | '}') => depth = depth.saturating_sub(1),
                _ => {}
            }
            previous = c;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_files_pass_and_pathological_ones_are_refused() {
        let ok =
            "fusion:\n  volume: {resolution: 256, size: [2, 2, 2]}  # a [comment\n  s: \"[[[[\"\n";
        assert_eq!(check(ok), Ok(()));
        let nested = |n: usize| format!("fusion: {}{}\n", "[".repeat(n), "]".repeat(n));
        assert_eq!(check(&nested(MAX_FLOW_DEPTH)), Ok(()));
        assert_eq!(
            check(&nested(300_000)),
            Err(LimitError::TooDeep {
                line: 1,
                column: 9 + MAX_FLOW_DEPTH
            })
        );
        // Across lines, as YAML allows.
        let lines = format!("a: {}\n", "[\n".repeat(40));
        assert!(matches!(
            check(&lines),
            Err(LimitError::TooDeep { line: 33, .. })
        ));
        let big = format!("fusion: [{}]\n", "0,".repeat(MAX_BYTES));
        assert!(matches!(check(&big), Err(LimitError::TooLarge { .. })));
    }
}
