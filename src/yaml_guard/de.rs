//! Typed parsing of a [`Node`] tree with serde, where every error keeps the dotted path
//! (`trajectory.waypoints.1.positon`) and the [`Mark`] of the offending node: the key for an
//! unknown key, the value for a wrong type or shape, the mapping for a missing key.
//!
//! serde_yaml loses both inside buffered enums (internally tagged or untagged: serde reads
//! them into its own content tree first), which put every error inside `trajectory` at line 1,
//! column 1. Here the tree is ours, so a buffered enum would still lose the place; the types
//! parsed this way deserialize their enums by hand (see `experiment::trajectory::spec`).

use std::fmt;

use serde::de::{self, DeserializeSeed, IntoDeserializer, Visitor};

use super::tree::{Node, Scalar, Value};
use super::Mark;

/// Parse `node` as `T`.
///
/// # Errors
/// The first [`DeError`], with its path and mark.
pub fn from_node<'de, T: de::Deserialize<'de>>(node: &'de Node) -> Result<T, DeError> {
    T::deserialize(NodeDe { node, path: Vec::new() })
}

/// A typed-parse error: what, where (`mark`) and at which field (`path`, dotted segments).
#[derive(Debug, Clone, PartialEq)]
pub struct DeError {
    /// The path from the root (`["trajectory", "waypoints", "1", "positon"]`).
    pub path: Vec<String>,
    /// The offending node's origin; `None` only before it bubbled out of a node.
    pub mark: Option<Mark>,
    /// What is wrong.
    pub kind: DeErrorKind,
}

/// What a typed parse refused.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum DeErrorKind {
    /// A value of the wrong type: `found` (`the string "fast"`), `expected` (serde's wording,
    /// e.g. `f64`).
    InvalidType { found: String, expected: String },
    /// A value of the right type that is not allowed.
    InvalidValue { found: String, expected: String },
    /// A list of the wrong length.
    InvalidLength { len: usize, expected: String },
    /// An unknown key, with the valid ones.
    UnknownField { field: String, expected: &'static [&'static str] },
    /// An unknown enum name, with the valid ones.
    UnknownVariant { variant: String, expected: &'static [&'static str] },
    /// A required key is absent.
    MissingField { field: &'static str },
    /// Anything else.
    Custom(String),
}

impl DeError {
    fn new(kind: DeErrorKind) -> DeError {
        DeError { path: Vec::new(), mark: None, kind }
    }

    /// Give a fresh error its place (the innermost node it bubbled out of).
    fn at(mut self, path: &[String], mark: Mark) -> DeError {
        if self.mark.is_none() {
            self.path = path.to_vec();
            self.mark = Some(mark);
        }
        self
    }

    /// The dotted path (`trajectory.waypoints.1.positon`; empty at the root).
    pub fn field(&self) -> String {
        self.path.join(".")
    }
}

fn one_of(names: &[&str]) -> String {
    match names {
        [] => "no key here".to_owned(),
        _ => format!("expected one of {}", names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")),
    }
}

impl fmt::Display for DeErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DeErrorKind::InvalidType { found, expected } => write!(f, "invalid type: {found}, expected {expected}"),
            DeErrorKind::InvalidValue { found, expected } => write!(f, "invalid value: {found}, expected {expected}"),
            DeErrorKind::InvalidLength { len, expected } => write!(f, "invalid length {len}, expected {expected}"),
            DeErrorKind::UnknownField { field, expected } => write!(f, "unknown field `{field}`, {}", one_of(expected)),
            DeErrorKind::UnknownVariant { variant, expected } => {
                write!(f, "unknown variant `{variant}`, {}", one_of(expected))
            }
            DeErrorKind::MissingField { field } => write!(f, "missing field `{field}`"),
            DeErrorKind::Custom(m) => f.write_str(m),
        }
    }
}

impl fmt::Display for DeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.path.is_empty() {
            write!(f, "{}: ", self.field())?;
        }
        self.kind.fmt(f)
    }
}

impl std::error::Error for DeError {}

fn unexpected(u: &de::Unexpected<'_>) -> String {
    match u {
        de::Unexpected::Str(s) => format!("the string \"{s}\""),
        // Debug form: a whole decimal keeps its point (`1000.0`, what YAML read for `1e3`).
        de::Unexpected::Float(x) => format!("the number {x:?}"),
        de::Unexpected::Unsigned(x) => format!("the number {x}"),
        de::Unexpected::Signed(x) => format!("the number {x}"),
        de::Unexpected::Bool(b) => format!("`{b}`"),
        de::Unexpected::Unit | de::Unexpected::Option => "nothing (an empty value)".to_owned(),
        de::Unexpected::Seq => "a list".to_owned(),
        de::Unexpected::Map => "a mapping (keys and values)".to_owned(),
        other => other.to_string(),
    }
}

impl de::Error for DeError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        DeError::new(DeErrorKind::Custom(msg.to_string()))
    }
    fn invalid_type(unexp: de::Unexpected<'_>, exp: &dyn de::Expected) -> Self {
        DeError::new(DeErrorKind::InvalidType { found: unexpected(&unexp), expected: exp.to_string() })
    }
    fn invalid_value(unexp: de::Unexpected<'_>, exp: &dyn de::Expected) -> Self {
        DeError::new(DeErrorKind::InvalidValue { found: unexpected(&unexp), expected: exp.to_string() })
    }
    fn invalid_length(len: usize, exp: &dyn de::Expected) -> Self {
        DeError::new(DeErrorKind::InvalidLength { len, expected: exp.to_string() })
    }
    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        DeError::new(DeErrorKind::UnknownVariant { variant: variant.to_owned(), expected })
    }
    fn unknown_field(field: &str, expected: &'static [&'static str]) -> Self {
        DeError::new(DeErrorKind::UnknownField { field: field.to_owned(), expected })
    }
    fn missing_field(field: &'static str) -> Self {
        DeError::new(DeErrorKind::MissingField { field })
    }
}

/// The deserializer of one node at `path`.
struct NodeDe<'a> {
    node: &'a Node,
    path: Vec<String>,
}

impl<'a> NodeDe<'a> {
    fn place<T>(&self, r: Result<T, DeError>) -> Result<T, DeError> {
        r.map_err(|e| e.at(&self.path, self.node.mark))
    }

    fn child(&self, node: &'a Node, step: String) -> NodeDe<'a> {
        let mut path = self.path.clone();
        path.push(step);
        NodeDe { node, path }
    }
}

impl<'de> de::Deserializer<'de> for NodeDe<'de> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        let r = match &self.node.value {
            Value::Scalar { .. } => match self.node.scalar().unwrap_or(Scalar::Null) {
                Scalar::Null => v.visit_unit(),
                Scalar::Bool(b) => v.visit_bool(b),
                Scalar::Int(i) => v.visit_i64(i),
                Scalar::UInt(u) => v.visit_u64(u),
                Scalar::Float(x) => v.visit_f64(x),
                Scalar::Str(s) => v.visit_borrowed_str(s),
            },
            Value::Seq(items) => {
                let mut seq = SeqDe { items: items.iter().enumerate(), parent: &self, count: 0 };
                let out = v.visit_seq(&mut seq);
                match out {
                    Ok(value) if seq.items.len() > 0 => {
                        let _ = value;
                        let expected = ExpectedLen(seq.count);
                        Err(de::Error::invalid_length(items.len(), &expected))
                    }
                    other => other,
                }
            }
            Value::Map(entries) => v.visit_map(MapDe { entries: entries.iter(), parent: &self, value: None }),
        };
        self.place(r)
    }

    fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        if matches!(self.node.scalar(), Some(Scalar::Null)) {
            let r = v.visit_none();
            self.place(r)
        } else {
            v.visit_some(self)
        }
    }

    fn deserialize_str<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        // A plain number or boolean where a string is wanted is taken as written.
        match (&self.node.value, self.node.scalar()) {
            (Value::Scalar { text, .. }, Some(s)) if s != Scalar::Null => {
                let r = v.visit_borrowed_str(text.as_str());
                self.place(r)
            }
            _ => self.deserialize_any(v),
        }
    }

    fn deserialize_string<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        self.deserialize_str(v)
    }

    fn deserialize_identifier<V: Visitor<'de>>(self, v: V) -> Result<V::Value, DeError> {
        self.deserialize_str(v)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(self, _name: &'static str, v: V) -> Result<V::Value, DeError> {
        v.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, DeError> {
        let r = match &self.node.value {
            Value::Scalar { text, .. } => v.visit_enum(text.as_str().into_deserializer()),
            Value::Map(entries) if entries.len() == 1 => {
                let (k, val) = &entries[0];
                let child = self.child(val, key_text(k).to_owned());
                v.visit_enum(EnumDe { key: k, value: child })
            }
            _ => return self.deserialize_any(v),
        };
        self.place(r)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        v: V,
    ) -> Result<V::Value, DeError> {
        // serde's structs also take a list of their fields in order; a file names its keys.
        if let Value::Seq(_) = self.node.value {
            let e = <DeError as de::Error>::invalid_type(de::Unexpected::Seq, &v);
            return self.place(Err(e));
        }
        self.deserialize_any(v)
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char bytes byte_buf unit unit_struct
        seq tuple tuple_struct map ignored_any
    }
}

struct ExpectedLen(usize);

impl de::Expected for ExpectedLen {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "a list of {} entries", self.0)
    }
}

fn key_text(k: &Node) -> &str {
    match &k.value {
        Value::Scalar { text, .. } => text,
        _ => "",
    }
}

struct SeqDe<'a, 'p> {
    items: std::iter::Enumerate<std::slice::Iter<'a, Node>>,
    parent: &'p NodeDe<'a>,
    count: usize,
}

impl<'de> de::SeqAccess<'de> for &mut SeqDe<'de, '_> {
    type Error = DeError;
    fn next_element_seed<T: DeserializeSeed<'de>>(&mut self, seed: T) -> Result<Option<T::Value>, DeError> {
        match self.items.next() {
            None => Ok(None),
            Some((i, node)) => {
                self.count += 1;
                seed.deserialize(self.parent.child(node, i.to_string())).map(Some)
            }
        }
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.items.len())
    }
}

struct MapDe<'a, 'p> {
    entries: std::slice::Iter<'a, (Node, Node)>,
    parent: &'p NodeDe<'a>,
    value: Option<(&'a Node, &'a Node)>,
}

impl<'de> de::MapAccess<'de> for MapDe<'de, '_> {
    type Error = DeError;
    fn next_key_seed<K: DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, DeError> {
        let Some((k, v)) = self.entries.next() else { return Ok(None) };
        self.value = Some((k, v));
        // A key's own errors (unknown field) sit at the key, with the key in the path.
        let at_key = self.parent.child(k, key_text(k).to_owned());
        let r = seed.deserialize(NodeDe { node: k, path: at_key.path.clone() });
        r.map(Some).map_err(|e| e.at(&at_key.path, k.mark))
    }
    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, DeError> {
        let (k, v) = self.value.take().ok_or_else(|| <DeError as de::Error>::custom("value before key"))?;
        seed.deserialize(self.parent.child(v, key_text(k).to_owned()))
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.entries.len())
    }
}

struct EnumDe<'a> {
    key: &'a Node,
    value: NodeDe<'a>,
}

impl<'de> de::EnumAccess<'de> for EnumDe<'de> {
    type Error = DeError;
    type Variant = NodeDe<'de>;
    fn variant_seed<V: DeserializeSeed<'de>>(self, seed: V) -> Result<(V::Value, NodeDe<'de>), DeError> {
        let name = seed.deserialize(key_text(self.key).into_deserializer())?;
        Ok((name, self.value))
    }
}

impl<'de> de::VariantAccess<'de> for NodeDe<'de> {
    type Error = DeError;
    fn unit_variant(self) -> Result<(), DeError> {
        de::Deserialize::deserialize(self)
    }
    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, DeError> {
        seed.deserialize(self)
    }
    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, v: V) -> Result<V::Value, DeError> {
        de::Deserializer::deserialize_any(self, v)
    }
    fn struct_variant<V: Visitor<'de>>(self, _fields: &'static [&'static str], v: V) -> Result<V::Value, DeError> {
        de::Deserializer::deserialize_any(self, v)
    }
}
