//! Line and column of a key path in a block-style YAML document, so that errors found after
//! parsing (a name the scene lacks, a value out of range) still point into the file.
//!
//! serde_yaml 0.9 reports positions only for syntax and shape errors; semantic checks run on
//! the parsed structure. [`locate`] walks the text by indentation: for the path
//! `["arms", "a7", "power_cap"]` it finds the line of `arms:`, then the first more-indented
//! `a7:` below it, then `power_cap:` below that. Sequence items are addressed by index
//! (`"2"` is the third `- ` item). Flow style (`{a: 1}`) is searched as plain text on the
//! parent's line. When a step cannot be found the position of the deepest step found is
//! returned, so an error always points at least at the enclosing block.

/// A 1-based position in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Position {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1.
    pub column: usize,
}

fn indent_of(line: &str) -> usize {
    line.len() - line.trim_start_matches(' ').len()
}

fn is_blank_or_comment(line: &str) -> bool {
    let t = line.trim_start();
    t.is_empty() || t.starts_with('#')
}

/// Does `line` (after `indent` spaces, possibly after `- `) start the mapping key `key`?
/// Returns the column (0-based) of the key.
fn key_column(line: &str, key: &str) -> Option<usize> {
    let mut start = indent_of(line);
    let mut rest = &line[start..];
    while let Some(r) = rest.strip_prefix("- ") {
        start += 2 + (r.len() - r.trim_start_matches(' ').len());
        rest = r.trim_start_matches(' ');
    }
    for quoted in [format!("{key}:"), format!("\"{key}\":"), format!("'{key}':")] {
        if rest.starts_with(&quoted) {
            let after = &rest[quoted.len()..];
            if after.is_empty() || after.starts_with(' ') || after.starts_with('\t') {
                return Some(start);
            }
        }
    }
    None
}

/// Every line where `key` starts a mapping entry (block or `- key:` style), in file order.
pub fn key_positions(text: &str, key: &str) -> Vec<Position> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !is_blank_or_comment(l))
        .filter_map(|(i, l)| key_column(l, key).map(|c| Position { line: i + 1, column: c + 1 }))
        .collect()
}

fn starts_item(line: &str) -> bool {
    line.trim_start().starts_with("- ")
}

/// The first line at or after `from` that ends a block whose owner sits at column `col`.
fn block_end(lines: &[&str], from: usize, col: usize, item: bool) -> usize {
    (from..lines.len())
        .find(|&j| {
            let l = lines[j];
            if is_blank_or_comment(l) {
                return false;
            }
            let ind = indent_of(l);
            // A key's children may be a sequence at the key's own indent.
            ind < col || (ind == col && (item || !starts_item(l)))
        })
        .unwrap_or(lines.len())
}

/// The position of `path` in `text` (see the module docs). Never fails: falls back to the
/// deepest step found, or line 1, column 1.
pub fn locate(text: &str, path: &[&str]) -> Position {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Position { line: 1, column: 1 };
    // Lines [from, to) of the current block; `owner` is the line of its key (for flow style).
    let (mut from, mut to, mut owner) = (0usize, lines.len(), None::<usize>);
    for step in path {
        let hit = if let Ok(index) = step.parse::<usize>() {
            let mut dash = None;
            let mut count = 0;
            let mut hit = None;
            for (i, line) in lines.iter().enumerate().take(to).skip(from) {
                if is_blank_or_comment(line) || !starts_item(line) {
                    continue;
                }
                let ind = indent_of(line);
                if dash.is_none_or(|d| d == ind) {
                    dash = Some(ind);
                    if count == index {
                        hit = Some((i, ind, true));
                        break;
                    }
                    count += 1;
                }
            }
            hit
        } else {
            let block = lines.iter().enumerate().take(to).skip(from);
            let keyed = block.clone().find_map(|(i, l)| key_column(l, step).map(|c| (i, c, false)));
            keyed.or_else(|| {
                // Flow style: `key: {step: 1}` on the owner's line or inside the block.
                let pat = format!("{step}:");
                owner.into_iter().chain(from..to).find_map(|i| {
                    let l = lines.get(i)?;
                    let c = l.find(&pat)?;
                    l[..c].contains('{').then_some((i, c, false))
                })
            })
        };
        let Some((i, col, item)) = hit else { return found };
        found = Position { line: i + 1, column: col + 1 };
        if item {
            from = i;
            to = block_end(&lines, i + 1, col, true);
        } else {
            from = i + 1;
            to = block_end(&lines, i + 1, col, false);
        }
        owner = Some(i);
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "\
name: demo
# a comment
arms:
  all:
    power_cap: 100
  a2:
    power_cap: 50
    weight: [1, 2]
trajectory:
  type: waypoints
  waypoints:
    - time: 1.0
      position: [0, 0, 0.1]
    - time: 0.5
      position: [0, 0, 0.2]
control: {model: native, feedback: none}
";

    #[test]
    fn finds_nested_keys() {
        assert_eq!(locate(DOC, &["name"]), Position { line: 1, column: 1 });
        assert_eq!(locate(DOC, &["arms"]), Position { line: 3, column: 1 });
        assert_eq!(locate(DOC, &["arms", "a2"]), Position { line: 6, column: 3 });
        assert_eq!(locate(DOC, &["arms", "a2", "power_cap"]), Position { line: 7, column: 5 });
        assert_eq!(locate(DOC, &["arms", "all", "power_cap"]), Position { line: 5, column: 5 });
    }

    #[test]
    fn finds_sequence_items() {
        assert_eq!(locate(DOC, &["trajectory", "waypoints", "1"]), Position { line: 14, column: 5 });
        assert_eq!(locate(DOC, &["trajectory", "waypoints", "1", "time"]), Position { line: 14, column: 7 });
        assert_eq!(locate(DOC, &["trajectory", "waypoints", "0", "position"]), Position { line: 13, column: 7 });
    }

    #[test]
    fn flow_style_and_fallback() {
        assert_eq!(locate(DOC, &["control", "feedback"]).line, 16);
        // Missing key: the deepest found step.
        assert_eq!(locate(DOC, &["arms", "a9"]), Position { line: 3, column: 1 });
        assert_eq!(locate(DOC, &["nothing"]), Position { line: 1, column: 1 });
    }
}
