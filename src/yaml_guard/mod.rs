//! The YAML pre-check shared by experiment and problem files: one pass over the parser's
//! events, before serde sees the text, that refuses what a configuration file never needs and
//! what made parsing slow or ambiguous, each with the line and column:
//!
//! - nesting deeper than [`MAX_DEPTH`] levels (serde_yaml's parse time grows with the square
//!   of the depth: 80k levels took 28.6 s); the pass stops at the first node past the limit,
//!   so a deep file costs no more than its first [`MAX_DEPTH`] levels;
//! - a second document (`---`) after the first;
//! - tags (`!socp`, `!!str`): serde_yaml ignored custom tags silently;
//! - anchors and aliases (`&a`, `*a`): 40k aliases of one arm expanded to gigabytes;
//! - duplicate keys in any mapping (the last one won), naming both lines;
//! - keys that are not scalars (`[a, b]: 1`, `? {..}`);
//! - a syntax error gets a hint when a tab indents a line (YAML forbids tabs in indentation).
//!
//! [`parse`] returns the document as a [`Node`] tree that keeps every node's position, for
//! typed parsing with field paths (`de`). [`check`] is the pre-check alone.

pub(crate) mod de;
mod tree;

use std::collections::HashMap;

use thiserror::Error;
use yaml_rust2::parser::{Event, Parser};
use yaml_rust2::scanner::Marker;

pub use de::{DeError, DeErrorKind, from_node};
pub use tree::{Mark, Node, Scalar, Value};

/// Deepest nesting of mappings and sequences accepted (the shipped files use at most 6).
pub const MAX_DEPTH: usize = 64;

/// Why a text was refused, at 1-based `line` and `column`.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{kind}")]
pub struct GuardError {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1.
    pub column: usize,
    /// What is wrong.
    pub kind: GuardErrorKind,
}

/// What the pre-check refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum GuardErrorKind {
    /// Not YAML; `hint` is set when a tab indents a line at or before the error.
    #[error("{message}{}", hint.as_deref().unwrap_or(""))]
    Syntax {
        /// The parser's message, without its own position.
        message: String,
        /// ` (error at line L, column C); a tab at line T, column U: YAML forbids tabs in indentation, ...`.
        hint: Option<String>,
    },
    /// Nested deeper than [`MAX_DEPTH`].
    #[error("nested more than {MAX_DEPTH} levels deep; no file of this shape needs that many (refused before parsing, which slows down with the square of the depth)")]
    TooDeep,
    /// A second document after the first.
    #[error("one YAML document expected; found a second at line {line} (remove the `---` and what follows, or split the file)")]
    SecondDocument {
        /// Line of the second document's start.
        line: usize,
    },
    /// A tag such as `!socp`.
    #[error("tag `{tag}` is not supported; write the plain value (tags are not part of the file format)")]
    Tag {
        /// The tag as written.
        tag: String,
    },
    /// An anchor `&name`.
    #[error("anchors (`&name`) are not supported; write the value out (or use the `all` block for settings shared by every arm)")]
    Anchor,
    /// An alias `*name`.
    #[error("aliases (`*name`) are not supported; write the value out (or use the `all` block for settings shared by every arm)")]
    Alias,
    /// A key given twice in one mapping.
    #[error("duplicate key `{key}`: first at line {first_line}, again at line {line}; give each key once")]
    DuplicateKey {
        /// The key.
        key: String,
        /// Line of its first occurrence.
        first_line: usize,
        /// Line of the second.
        line: usize,
    },
    /// A key that is a list or a mapping.
    #[error("a key must be a plain name, not a list or a mapping")]
    ComplexKey,
}

/// Run the pre-check on `text` only.
///
/// # Errors
/// The first [`GuardError`] in the file.
pub fn check(text: &str) -> Result<(), GuardError> {
    parse(text).map(|_| ())
}

/// Run the pre-check on `text` and return its one document (`null` at 1:1 when there is none).
///
/// # Errors
/// The first [`GuardError`] in the file.
pub fn parse(text: &str) -> Result<Node, GuardError> {
    Builder::default().run(text)
}

enum Frame {
    Seq { mark: Mark, items: Vec<Node> },
    Map { mark: Mark, entries: Vec<(Node, Node)>, key: Option<Node>, seen: HashMap<String, usize> },
}

#[derive(Default)]
struct Builder<'t> {
    text: &'t str,
    stack: Vec<Frame>,
    root: Option<Node>,
    documents: usize,
}

fn mark_of(m: &Marker) -> Mark {
    Mark::File { line: m.line(), column: m.col() + 1 }
}

fn earlier(a: Mark, b: Mark) -> Mark {
    match (a.position(), b.position()) {
        (Some(pa), Some(pb)) if pb < pa => b,
        _ => a,
    }
}

fn err(m: &Marker, kind: GuardErrorKind) -> GuardError {
    GuardError { line: m.line(), column: m.col() + 1, kind }
}

impl<'t> Builder<'t> {
    fn run(mut self, text: &'t str) -> Result<Node, GuardError> {
        let mut parser = Parser::new_from_str(text);
        loop {
            let (event, m) = parser.next_token().map_err(|e| syntax_error(text, &e))?;
            self.text = text;
            match event {
                Event::StreamEnd => break,
                Event::DocumentStart => {
                    self.documents += 1;
                    if self.documents > 1 {
                        return Err(err(&m, GuardErrorKind::SecondDocument { line: m.line() }));
                    }
                }
                Event::Alias(_) => return Err(err(&m, GuardErrorKind::Alias)),
                Event::Scalar(text, style, anchor, tag) => {
                    self.plain(&m, anchor, tag.as_ref())?;
                    let plain = matches!(style, yaml_rust2::scanner::TScalarStyle::Plain);
                    self.push(Node { value: Value::Scalar { text, plain }, mark: mark_of(&m) }, &m)?;
                }
                Event::SequenceStart(anchor, ref tag) | Event::MappingStart(anchor, ref tag) => {
                    self.plain(&m, anchor, tag.as_ref())?;
                    if self.stack.len() >= MAX_DEPTH {
                        return Err(err(&m, GuardErrorKind::TooDeep));
                    }
                    let mark = mark_of(&m);
                    self.stack.push(if matches!(event, Event::SequenceStart(..)) {
                        Frame::Seq { mark, items: Vec::new() }
                    } else {
                        Frame::Map { mark, entries: Vec::new(), key: None, seen: HashMap::new() }
                    });
                }
                Event::SequenceEnd | Event::MappingEnd => {
                    let node = match self.stack.pop() {
                        Some(Frame::Seq { mark, items }) => Node { value: Value::Seq(items), mark },
                        Some(Frame::Map { mark, entries, .. }) => Node { value: Value::Map(entries), mark },
                        None => continue,
                    };
                    self.push(node, &m)?;
                }
                Event::Nothing | Event::StreamStart | Event::DocumentEnd => {}
            }
        }
        Ok(self.root.unwrap_or(Node { value: Value::Scalar { text: String::new(), plain: true }, mark: Mark::File { line: 1, column: 1 } }))
    }

    /// Refuse anchors and tags on a node.
    fn plain(&self, m: &Marker, anchor: usize, tag: Option<&yaml_rust2::parser::Tag>) -> Result<(), GuardError> {
        if let Some(t) = tag {
            // As written: `!!int` reaches us as the handle `tag:yaml.org,2002:` and `int`.
            let written = [format!("{}{}", t.handle, t.suffix), format!("!!{}", t.suffix), format!("!{}", t.suffix)];
            let found = written.iter().find_map(|w| self.find_before(m, w).map(|p| (w.clone(), p)));
            let (tag, (line, column)) = found.unwrap_or_else(|| (written[0].clone(), (m.line(), m.col() + 1)));
            return Err(GuardError { line, column, kind: GuardErrorKind::Tag { tag } });
        }
        if anchor != 0 {
            let (line, column) = self.before(m, "&");
            return Err(GuardError { line, column, kind: GuardErrorKind::Anchor });
        }
        Ok(())
    }

    /// The position of the last `needle` before the event at `m` (the event's mark is that of
    /// the node after a tag or an anchor), within two lines; else `m`'s.
    fn before(&self, m: &Marker, needle: &str) -> (usize, usize) {
        self.find_before(m, needle).unwrap_or((m.line(), m.col() + 1))
    }

    fn find_before(&self, m: &Marker, needle: &str) -> Option<(usize, usize)> {
        let end = self.text.char_indices().nth(m.index()).map_or(self.text.len(), |(b, _)| b);
        let head = &self.text[..end];
        let b = head.rfind(needle).filter(|&b| head[b..].matches('\n').count() <= 2)?;
        let line = head[..b].matches('\n').count() + 1;
        let column = head[..b].rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        Some((line, column))
    }

    /// A finished node goes into its parent (or is the document).
    fn push(&mut self, node: Node, m: &Marker) -> Result<(), GuardError> {
        // The parser marks a block mapping where it recognised its first key (at the `:`):
        // a collection starts no later than its first child.
        if let Some(Frame::Seq { mark, items: children } ) = self.stack.last_mut()
            && children.is_empty()
        {
            *mark = earlier(*mark, node.mark);
        }
        if let Some(Frame::Map { mark, entries, key: None, .. }) = self.stack.last_mut()
            && entries.is_empty()
        {
            *mark = earlier(*mark, node.mark);
        }
        match self.stack.last_mut() {
            None => self.root = Some(node),
            Some(Frame::Seq { items, .. }) => items.push(node),
            Some(Frame::Map { entries, key, seen, .. }) => match key.take() {
                Some(k) => entries.push((k, node)),
                None => {
                    let Value::Scalar { text, .. } = &node.value else {
                        let (line, column) = node.mark.position().unwrap_or((m.line(), m.col() + 1));
                        return Err(GuardError { line, column, kind: GuardErrorKind::ComplexKey });
                    };
                    let (line, column) = node.mark.position().unwrap_or((m.line(), m.col() + 1));
                    if let Some(&first_line) = seen.get(text) {
                        let kind = GuardErrorKind::DuplicateKey { key: text.clone(), first_line, line };
                        return Err(GuardError { line, column, kind });
                    }
                    seen.insert(text.clone(), line);
                    *key = Some(node);
                }
            },
        }
        Ok(())
    }
}

/// The scanner's error at its position; when a tab indents a line at or before it, the error
/// points at that tab instead (that is what to fix) and says so.
fn syntax_error(text: &str, e: &yaml_rust2::ScanError) -> GuardError {
    let m = e.marker();
    let (line, column) = (m.line().max(1), m.col() + 1);
    let message = e.info().to_owned();
    if message == "recursion limit exceeded" {
        // The scanner's own limit on flow nesting (255), reached while it looked ahead.
        return GuardError { line, column, kind: GuardErrorKind::TooDeep };
    }
    // A tab on the error's line, or indenting a line up to the next one (the scanner may stop
    // on the line before the tabbed one, in a plain scalar's continuation).
    let lines: Vec<&str> = text.lines().collect();
    let on_line = lines.get(line - 1).and_then(|l| l.find('\t')).map(|c| (line, c + 1));
    let mut indented = lines.iter().enumerate().take(line + 1).filter_map(|(i, l)| {
        let indent = &l[..l.len() - l.trim_start_matches([' ', '\t']).len()];
        indent.find('\t').map(|c| (i + 1, c + 1))
    });
    match on_line.or_else(|| indented.next_back()) {
        Some((tl, tc)) => {
            let hint = format!(
                " (error at line {line}, column {column}); a tab at line {tl}, column {tc}: YAML forbids tabs in indentation, indent (and separate keys from values) with spaces"
            );
            GuardError { line: tl, column: tc, kind: GuardErrorKind::Syntax { message, hint: Some(hint) } }
        }
        None => GuardError { line, column, kind: GuardErrorKind::Syntax { message, hint: None } },
    }
}
