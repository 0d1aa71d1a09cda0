//! The document as a tree whose every node knows where it came from: a place in the file, or
//! a value given outside it (a command-line override, numbered by the caller).
//!
//! Plain scalars are resolved as serde_yaml 0.9 resolves them (YAML 1.2 core schema): `~`,
//! `null` and empty are null; `true`/`false` (also `True`, `TRUE`, ...) booleans; decimal,
//! `0x`, `0o` and `0b` integers; decimal floats and `.inf`, `-.inf`, `.nan`. Quoted and block
//! scalars are strings.

/// Where a node came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A place in the file (1-based line and column).
    File {
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
    },
    /// The `n`-th value given outside the file (the caller's numbering, e.g. overrides).
    Given(usize),
}

impl Mark {
    /// `(line, column)` of a place in the file.
    pub fn position(&self) -> Option<(usize, usize)> {
        match *self {
            Mark::File { line, column } => Some((line, column)),
            Mark::Given(_) => None,
        }
    }
}

/// A node and its origin.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The content.
    pub value: Value,
    /// Where it came from.
    pub mark: Mark,
}

/// A node's content.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A scalar as written; `plain` when unquoted (and so open to resolution).
    Scalar {
        /// The text (without quotes).
        text: String,
        /// Unquoted, not a block scalar.
        plain: bool,
    },
    /// A sequence.
    Seq(Vec<Node>),
    /// A mapping, in file order (keys are scalars, unique: see [`super::parse`]).
    Map(Vec<(Node, Node)>),
}

/// A resolved scalar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scalar<'a> {
    /// `~`, `null`, empty.
    Null,
    /// `true` / `false`.
    Bool(bool),
    /// A negative integer.
    Int(i64),
    /// A non-negative integer.
    UInt(u64),
    /// A float.
    Float(f64),
    /// Anything else, and every quoted scalar.
    Str(&'a str),
}

fn resolve_int(t: &str) -> Option<Scalar<'static>> {
    let (neg, body) = match t.as_bytes().first()? {
        b'-' => (true, &t[1..]),
        b'+' => (false, &t[1..]),
        _ => (false, t),
    };
    let (radix, digits) = match body.get(..2) {
        Some("0x") => (16, &body[2..]),
        Some("0o") => (8, &body[2..]),
        Some("0b") => (2, &body[2..]),
        _ => (10, body),
    };
    if digits.is_empty() || !digits.chars().all(|c| c.is_digit(radix)) {
        return None;
    }
    let magnitude = u64::from_str_radix(digits, radix).ok();
    match (neg, magnitude) {
        (false, Some(u)) => Some(Scalar::UInt(u)),
        (true, Some(u)) if u <= i64::MAX as u64 + 1 => Some(Scalar::Int((u as i128).wrapping_neg() as i64)),
        // Too large for 64 bits: a float (decimal only).
        _ if radix == 10 => body.parse::<f64>().ok().map(|f| Scalar::Float(if neg { -f } else { f })),
        _ => None,
    }
}

fn resolve_float(t: &str) -> Option<f64> {
    match t {
        ".inf" | ".Inf" | ".INF" | "+.inf" | "+.Inf" | "+.INF" => return Some(f64::INFINITY),
        "-.inf" | "-.Inf" | "-.INF" => return Some(f64::NEG_INFINITY),
        ".nan" | ".NaN" | ".NAN" => return Some(f64::NAN),
        _ => {}
    }
    // Digits, one point, an exponent: nothing Rust alone would accept (`inf`, `nan`).
    let body = t.strip_prefix(['-', '+']).unwrap_or(t);
    let (mantissa, exponent) = match body.find(['e', 'E']) {
        Some(i) => (&body[..i], Some(&body[i + 1..])),
        None => (body, None),
    };
    let digits = mantissa.chars().filter(char::is_ascii_digit).count();
    let points = mantissa.chars().filter(|&c| c == '.').count();
    let ok_mantissa = digits > 0 && points <= 1 && digits + points == mantissa.len();
    let ok_exponent = exponent.is_none_or(|e| {
        let e = e.strip_prefix(['-', '+']).unwrap_or(e);
        !e.is_empty() && e.chars().all(|c| c.is_ascii_digit())
    });
    (ok_mantissa && ok_exponent).then(|| t.parse().ok()).flatten()
}

impl Node {
    /// A plain scalar `text` from `mark`.
    pub fn plain(text: impl Into<String>, mark: Mark) -> Node {
        Node { value: Value::Scalar { text: text.into(), plain: true }, mark }
    }

    /// The resolved scalar, or `None` for a sequence or a mapping.
    pub fn scalar(&self) -> Option<Scalar<'_>> {
        let Value::Scalar { text, plain } = &self.value else { return None };
        let t = text.as_str();
        if !plain {
            return Some(Scalar::Str(t));
        }
        Some(match t {
            "" | "~" | "null" | "Null" | "NULL" => Scalar::Null,
            "true" | "True" | "TRUE" => Scalar::Bool(true),
            "false" | "False" | "FALSE" => Scalar::Bool(false),
            _ => resolve_int(t).or_else(|| resolve_float(t).map(Scalar::Float)).unwrap_or(Scalar::Str(t)),
        })
    }

    /// Set every node's mark to `mark` (a value given outside the file).
    pub fn remark(&mut self, mark: Mark) {
        self.mark = mark;
        match &mut self.value {
            Value::Scalar { .. } => {}
            Value::Seq(items) => items.iter_mut().for_each(|n| n.remark(mark)),
            Value::Map(entries) => entries.iter_mut().for_each(|(k, v)| {
                k.remark(mark);
                v.remark(mark);
            }),
        }
    }

    /// The entry `key` of a mapping: `(key node, value node)`.
    pub fn entry(&self, key: &str) -> Option<(&Node, &Node)> {
        let Value::Map(entries) = &self.value else { return None };
        entries.iter().find(|(k, _)| matches!(&k.value, Value::Scalar { text, .. } if text == key)).map(|(k, v)| (k, v))
    }

    /// Replace the node at the dotted `path` (`distributor.method`, `trajectory.waypoints.1.time`)
    /// by `value`, creating missing mapping keys (marked like `value`); a null on the way becomes
    /// an empty mapping.
    ///
    /// # Errors
    /// Why the path does not lead anywhere (`` `duration` is a scalar, it has no key `x` ``;
    /// `` `trajectory.waypoints` has 2 items, there is no item 5 ``).
    pub fn set(&mut self, path: &[&str], value: Node) -> Result<(), String> {
        let mut node = self;
        for (depth, step) in path.iter().enumerate() {
            let here = if depth == 0 { "the file".to_owned() } else { format!("`{}`", path[..depth].join(".")) };
            if matches!(node.scalar(), Some(Scalar::Null)) {
                node.value = Value::Map(Vec::new());
            }
            node = match &mut node.value {
                Value::Map(entries) => {
                    let at = entries.iter().position(|(k, _)| matches!(&k.value, Value::Scalar { text, .. } if text == step));
                    let i = match at {
                        Some(i) => i,
                        None => {
                            entries.push((Node::plain(*step, value.mark), Node::plain("", value.mark)));
                            entries.len() - 1
                        }
                    };
                    &mut entries[i].1
                }
                Value::Seq(items) => {
                    let n = items.len();
                    let i = step
                        .parse::<usize>()
                        .map_err(|_| format!("{here} is a list; address its items by number (0 to {})", n.saturating_sub(1)))?;
                    items.get_mut(i).ok_or_else(|| {
                        format!("{here} has {n} item{}; there is no item {i}", if n == 1 { "" } else { "s" })
                    })?
                }
                Value::Scalar { .. } => return Err(format!("{here} is a single value; it has no key `{step}`")),
            };
        }
        *node = value;
        Ok(())
    }
}
