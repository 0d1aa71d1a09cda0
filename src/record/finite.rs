//! Finiteness guard for JSON messages: finds the first NaN or infinite number in any
//! `Serialize` value and names its field.
//!
//! JSON has no NaN or infinity, and `serde_json` writes `null` for them without an error, so
//! a plot in Foxglove would silently show a gap. [`first_non_finite`] walks the value with a
//! serde `Serializer` that produces nothing but checks every `f32`/`f64` and keeps the path
//! to it: struct fields and map keys joined by `.`, sequence indices in brackets
//! (`arms[2].power`).

use std::fmt;

use serde::ser::{self, Serialize};

/// The first non-finite number in a value: its field path and the value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct NonFiniteAt {
    /// Path to the number, e.g. `arms[2].power`; `(root)` when the value itself is a number.
    pub field: String,
    pub value: f64,
}

/// Returns the first NaN or infinite `f32`/`f64` inside `value` (in serialisation order), or
/// `Ok(None)` if every number is finite. `Err` carries a custom error of `value`'s own
/// `Serialize` implementation.
pub(crate) fn first_non_finite<T: Serialize + ?Sized>(
    value: &T,
) -> Result<Option<NonFiniteAt>, String> {
    let mut checker = Checker { path: Vec::new() };
    match value.serialize(&mut checker) {
        Ok(()) => Ok(None),
        Err(CheckError::NonFinite(found)) => Ok(Some(found)),
        Err(CheckError::Custom(msg)) => Err(msg),
    }
}

enum Segment {
    Field(String),
    Index(usize),
}

struct Checker {
    path: Vec<Segment>,
}

impl Checker {
    fn render_path(&self) -> String {
        let mut out = String::new();
        for seg in &self.path {
            match seg {
                Segment::Field(name) => {
                    if !out.is_empty() {
                        out.push('.');
                    }
                    out.push_str(name);
                }
                Segment::Index(i) => out.push_str(&format!("[{i}]")),
            }
        }
        if out.is_empty() { "(root)".to_string() } else { out }
    }

    fn check(&self, value: f64) -> Result<(), CheckError> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(CheckError::NonFinite(NonFiniteAt { field: self.render_path(), value }))
        }
    }

    fn nested<T: Serialize + ?Sized>(&mut self, seg: Segment, v: &T) -> Result<(), CheckError> {
        self.path.push(seg);
        let r = v.serialize(&mut *self);
        self.path.pop();
        r
    }
}

#[derive(Debug)]
enum CheckError {
    NonFinite(NonFiniteAt),
    Custom(String),
}

impl fmt::Display for CheckError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CheckError::NonFinite(at) => write!(f, "`{}` is {}", at.field, at.value),
            CheckError::Custom(msg) => f.write_str(msg),
        }
    }
}

impl std::error::Error for CheckError {}

impl ser::Error for CheckError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        CheckError::Custom(msg.to_string())
    }
}

/// A map key rendered as a path segment (string keys as they are, others via JSON).
fn key_name<T: Serialize + ?Sized>(key: &T) -> String {
    match serde_json::to_value(key) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(_) => "?".to_string(),
    }
}

macro_rules! ok_scalars {
    ($($name:ident: $ty:ty),*) => {
        $(fn $name(self, _v: $ty) -> Result<(), CheckError> { Ok(()) })*
    };
}

impl<'a> ser::Serializer for &'a mut Checker {
    type Ok = ();
    type Error = CheckError;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    ok_scalars!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16, serialize_i32: i32,
        serialize_i64: i64, serialize_i128: i128, serialize_u8: u8, serialize_u16: u16,
        serialize_u32: u32, serialize_u64: u64, serialize_u128: u128, serialize_char: char,
        serialize_str: &str, serialize_bytes: &[u8], serialize_unit_struct: &'static str);

    fn serialize_f32(self, v: f32) -> Result<(), CheckError> {
        self.check(f64::from(v))
    }
    fn serialize_f64(self, v: f64) -> Result<(), CheckError> {
        self.check(v)
    }
    fn serialize_none(self) -> Result<(), CheckError> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), CheckError> {
        v.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), CheckError> {
        Ok(())
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), CheckError> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), CheckError> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        v: &T,
    ) -> Result<(), CheckError> {
        self.nested(Segment::Field(variant.to_string()), v)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, CheckError> {
        Ok(Compound::new(self, false))
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, CheckError> {
        Ok(Compound::new(self, false))
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, CheckError> {
        Ok(Compound::new(self, false))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, CheckError> {
        self.path.push(Segment::Field(variant.to_string()));
        Ok(Compound::new(self, true))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, CheckError> {
        Ok(Compound::new(self, false))
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, CheckError> {
        Ok(Compound::new(self, false))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, CheckError> {
        self.path.push(Segment::Field(variant.to_string()));
        Ok(Compound::new(self, true))
    }
}

/// State of one sequence, tuple, map or struct being walked.
struct Compound<'a> {
    checker: &'a mut Checker,
    /// Next sequence index.
    index: usize,
    /// Last map key seen, the path segment of the next map value.
    key: String,
    /// Whether `end` pops a variant segment pushed when this compound started.
    pops_variant: bool,
}

impl<'a> Compound<'a> {
    fn new(checker: &'a mut Checker, pops_variant: bool) -> Self {
        Compound { checker, index: 0, key: String::new(), pops_variant }
    }
    fn element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), CheckError> {
        let i = self.index;
        self.index += 1;
        self.checker.nested(Segment::Index(i), v)
    }
    fn finish(self) -> Result<(), CheckError> {
        if self.pops_variant {
            self.checker.path.pop();
        }
        Ok(())
    }
}

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = CheckError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), CheckError> {
        self.element(v)
    }
    fn end(self) -> Result<(), CheckError> {
        self.finish()
    }
}

impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = CheckError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), CheckError> {
        self.element(v)
    }
    fn end(self) -> Result<(), CheckError> {
        self.finish()
    }
}

impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = CheckError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), CheckError> {
        self.element(v)
    }
    fn end(self) -> Result<(), CheckError> {
        self.finish()
    }
}

impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = CheckError;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), CheckError> {
        self.element(v)
    }
    fn end(self) -> Result<(), CheckError> {
        self.finish()
    }
}

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = CheckError;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), CheckError> {
        self.key = key_name(key);
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), CheckError> {
        let key = std::mem::take(&mut self.key);
        self.checker.nested(Segment::Field(key), v)
    }
    fn end(self) -> Result<(), CheckError> {
        self.finish()
    }
}

impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = CheckError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        name: &'static str,
        v: &T,
    ) -> Result<(), CheckError> {
        self.checker.nested(Segment::Field(name.to_string()), v)
    }
    fn end(self) -> Result<(), CheckError> {
        self.finish()
    }
}

impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = CheckError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        name: &'static str,
        v: &T,
    ) -> Result<(), CheckError> {
        self.checker.nested(Segment::Field(name.to_string()), v)
    }
    fn end(self) -> Result<(), CheckError> {
        self.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[derive(serde::Serialize)]
    struct Arm {
        name: String,
        power: f64,
        torque: Vec<f32>,
    }

    #[derive(serde::Serialize)]
    enum Tagged {
        Wrench { force: [f64; 3] },
    }

    #[test]
    fn finite_values_pass() {
        let arm = Arm { name: "a0".into(), power: 1.0, torque: vec![1.0, 2.0] };
        assert_eq!(first_non_finite(&arm), Ok(None));
        assert_eq!(first_non_finite(&serde_json::json!({"x": [1.0, 2.5]})), Ok(None));
    }

    #[test]
    fn names_the_path() {
        let arms = vec![
            Arm { name: "a0".into(), power: 1.0, torque: vec![] },
            Arm { name: "a1".into(), power: 2.0, torque: vec![0.0, f32::INFINITY] },
        ];
        let mut top = BTreeMap::new();
        top.insert("arms", arms);
        let found = first_non_finite(&top).unwrap().unwrap();
        assert_eq!(found.field, "arms[1].torque[1]");
        assert_eq!(found.value, f64::INFINITY);

        let found =
            first_non_finite(&Tagged::Wrench { force: [0.0, f64::NAN, 0.0] }).unwrap().unwrap();
        assert_eq!(found.field, "Wrench.force[1]");
        assert!(found.value.is_nan());

        let found = first_non_finite(&f64::NEG_INFINITY).unwrap().unwrap();
        assert_eq!(found.field, "(root)");
        assert_eq!(first_non_finite(&Some(f64::NAN)).unwrap().unwrap().field, "(root)");
    }
}
