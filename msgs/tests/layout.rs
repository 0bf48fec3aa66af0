//! The Rust structs have exactly the layout their definition text describes: same field names,
//! same order, same primitive types, sequences / fixed arrays where the .msg says so, nested
//! messages of the right type; and every definition is complete (each referenced type has a
//! `MSG:` section whose text is that type's own text).

use std::collections::BTreeMap;

use crate::common::Sample;
use hsr_handover_msgs::msgdef::{parse_msg, split_definition};
use hsr_handover_msgs::{field_names, RosMessage, DEFINITION_SEPARATOR};
use serde::ser::{self, Serialize};

/// What a value serializes as.
#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Prim(&'static str),
    Seq(Option<Box<Kind>>),
    Array(usize, Box<Kind>),
    Struct(&'static str, Vec<(&'static str, Kind)>),
}

#[derive(Debug)]
struct KindError(String);
impl std::fmt::Display for KindError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for KindError {}
impl ser::Error for KindError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        KindError(msg.to_string())
    }
}

struct KindSer;

struct SeqKind {
    first: Option<Kind>,
    tuple_len: Option<usize>,
}
struct StructKind {
    name: &'static str,
    fields: Vec<(&'static str, Kind)>,
}

macro_rules! prim {
    ($f:ident, $t:ty, $n:literal) => {
        fn $f(self, _v: $t) -> Result<Kind, KindError> {
            Ok(Kind::Prim($n))
        }
    };
}

impl ser::Serializer for KindSer {
    type Ok = Kind;
    type Error = KindError;
    type SerializeSeq = SeqKind;
    type SerializeTuple = SeqKind;
    type SerializeTupleStruct = ser::Impossible<Kind, KindError>;
    type SerializeTupleVariant = ser::Impossible<Kind, KindError>;
    type SerializeMap = ser::Impossible<Kind, KindError>;
    type SerializeStruct = StructKind;
    type SerializeStructVariant = ser::Impossible<Kind, KindError>;

    prim!(serialize_bool, bool, "bool");
    prim!(serialize_i8, i8, "int8");
    prim!(serialize_i16, i16, "int16");
    prim!(serialize_i32, i32, "int32");
    prim!(serialize_i64, i64, "int64");
    prim!(serialize_u8, u8, "uint8");
    prim!(serialize_u16, u16, "uint16");
    prim!(serialize_u32, u32, "uint32");
    prim!(serialize_u64, u64, "uint64");
    prim!(serialize_f32, f32, "float32");
    prim!(serialize_f64, f64, "float64");
    prim!(serialize_str, &str, "string");
    fn serialize_char(self, _v: char) -> Result<Kind, KindError> {
        Err(KindError("char has no ROS equivalent".into()))
    }
    fn serialize_bytes(self, _v: &[u8]) -> Result<Kind, KindError> {
        Ok(Kind::Seq(Some(Box::new(Kind::Prim("uint8")))))
    }
    fn serialize_none(self) -> Result<Kind, KindError> {
        Err(KindError("Option has no ROS equivalent".into()))
    }
    fn serialize_some<T: ?Sized + Serialize>(self, _v: &T) -> Result<Kind, KindError> {
        Err(KindError("Option has no ROS equivalent".into()))
    }
    fn serialize_unit(self) -> Result<Kind, KindError> {
        Err(KindError("unit".into()))
    }
    fn serialize_unit_struct(self, _n: &'static str) -> Result<Kind, KindError> {
        Err(KindError("unit struct".into()))
    }
    fn serialize_unit_variant(
        self,
        _n: &'static str,
        _i: u32,
        _v: &'static str,
    ) -> Result<Kind, KindError> {
        Err(KindError("enum".into()))
    }
    fn serialize_newtype_struct<T: ?Sized + Serialize>(
        self,
        _n: &'static str,
        _v: &T,
    ) -> Result<Kind, KindError> {
        Err(KindError("newtype".into()))
    }
    fn serialize_newtype_variant<T: ?Sized + Serialize>(
        self,
        _n: &'static str,
        _i: u32,
        _variant: &'static str,
        _v: &T,
    ) -> Result<Kind, KindError> {
        Err(KindError("enum".into()))
    }
    fn serialize_seq(self, _len: Option<usize>) -> Result<SeqKind, KindError> {
        Ok(SeqKind {
            first: None,
            tuple_len: None,
        })
    }
    fn serialize_tuple(self, len: usize) -> Result<SeqKind, KindError> {
        Ok(SeqKind {
            first: None,
            tuple_len: Some(len),
        })
    }
    fn serialize_tuple_struct(
        self,
        _n: &'static str,
        _l: usize,
    ) -> Result<Self::SerializeTupleStruct, KindError> {
        Err(KindError("tuple struct".into()))
    }
    fn serialize_tuple_variant(
        self,
        _n: &'static str,
        _i: u32,
        _v: &'static str,
        _l: usize,
    ) -> Result<Self::SerializeTupleVariant, KindError> {
        Err(KindError("enum".into()))
    }
    fn serialize_map(self, _l: Option<usize>) -> Result<Self::SerializeMap, KindError> {
        Err(KindError("map".into()))
    }
    fn serialize_struct(self, name: &'static str, _l: usize) -> Result<StructKind, KindError> {
        Ok(StructKind {
            name,
            fields: Vec::new(),
        })
    }
    fn serialize_struct_variant(
        self,
        _n: &'static str,
        _i: u32,
        _v: &'static str,
        _l: usize,
    ) -> Result<Self::SerializeStructVariant, KindError> {
        Err(KindError("enum".into()))
    }
}

impl SeqKind {
    fn add<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), KindError> {
        let k = v.serialize(KindSer)?;
        match &self.first {
            None => self.first = Some(k),
            Some(first) if *first != k && !matches!(first, Kind::Struct(..)) => {
                return Err(KindError(format!("mixed element kinds {first:?} / {k:?}")))
            }
            _ => {}
        }
        Ok(())
    }
}

impl ser::SerializeSeq for SeqKind {
    type Ok = Kind;
    type Error = KindError;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), KindError> {
        self.add(v)
    }
    fn end(self) -> Result<Kind, KindError> {
        Ok(Kind::Seq(self.first.map(Box::new)))
    }
}

impl ser::SerializeTuple for SeqKind {
    type Ok = Kind;
    type Error = KindError;
    fn serialize_element<T: ?Sized + Serialize>(&mut self, v: &T) -> Result<(), KindError> {
        self.add(v)
    }
    fn end(self) -> Result<Kind, KindError> {
        let len = self.tuple_len.unwrap_or(0);
        let elem = self
            .first
            .ok_or_else(|| KindError("empty fixed array".into()))?;
        Ok(Kind::Array(len, Box::new(elem)))
    }
}

impl ser::SerializeStruct for StructKind {
    type Ok = Kind;
    type Error = KindError;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), KindError> {
        self.fields.push((key, v.serialize(KindSer)?));
        Ok(())
    }
    fn end(self) -> Result<Kind, KindError> {
        Ok(Kind::Struct(self.name, self.fields))
    }
}

/// Checks that `kind` is what the .msg type `ros_type` (as written in a field) describes.
fn check_kind(ros_type: &str, kind: &Kind, context: &str) {
    if let Some(open) = ros_type.find('[') {
        let elem_type = &ros_type[..open];
        let bound = &ros_type[open + 1..ros_type.len() - 1];
        if bound.is_empty() || bound.starts_with("<=") {
            match kind {
                Kind::Seq(Some(elem)) => check_kind(elem_type, elem, context),
                Kind::Seq(None) => panic!("{context}: sample has an empty sequence; fill it"),
                other => panic!("{context}: {ros_type} expects a sequence, got {other:?}"),
            }
        } else {
            let n: usize = bound.parse().expect("array bound");
            match kind {
                Kind::Array(len, elem) => {
                    assert_eq!(*len, n, "{context}: array length");
                    check_kind(elem_type, elem, context);
                }
                other => panic!("{context}: {ros_type} expects an array, got {other:?}"),
            }
        }
        return;
    }
    let prim = match ros_type {
        "byte" | "char" => Some("uint8"),
        "bool" | "int8" | "uint8" | "int16" | "uint16" | "int32" | "uint32" | "int64"
        | "uint64" | "float32" | "float64" | "string" => Some(ros_type),
        _ => None,
    };
    match (prim, kind) {
        (Some(p), Kind::Prim(k)) => assert_eq!(p, *k, "{context}"),
        (Some(p), other) => panic!("{context}: expected {p}, got {other:?}"),
        (None, Kind::Struct(name, _)) => {
            let short = ros_type.rsplit('/').next().unwrap_or(ros_type);
            assert_eq!(short, *name, "{context}: nested type");
        }
        (None, other) => panic!("{context}: expected message {ros_type}, got {other:?}"),
    }
}

fn check_type<T: RosMessage + Sample>() {
    let name = T::TYPE_NAME;
    let spec = parse_msg(T::msg_text()).unwrap_or_else(|e| panic!("{name}: {e}"));
    let msg_names: Vec<&str> = spec.fields.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(field_names::<T>(), msg_names, "{name}: field names / order");

    let kind = T::sample()
        .serialize(KindSer)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let Kind::Struct(_, fields) = kind else {
        panic!("{name}: not a struct")
    };
    assert_eq!(fields.len(), spec.fields.len(), "{name}: field count");
    for ((rust_name, k), f) in fields.iter().zip(&spec.fields) {
        assert_eq!(*rust_name, f.name, "{name}");
        check_kind(&f.type_name, k, &format!("{name}.{}", f.name));
    }
}

#[test]
fn rust_structs_match_their_msg_text() {
    macro_rules! check {
        ($t:ty) => {
            check_type::<$t>()
        };
    }
    for_all_types!(check);
}

/// All `MSG_TEXT`s by short name (`pkg/Type`), to check the sections of each definition.
fn all_texts() -> BTreeMap<String, &'static str> {
    let mut map = BTreeMap::new();
    macro_rules! add {
        ($t:ty) => {
            map.insert(
                <$t as RosMessage>::section_name(),
                <$t as RosMessage>::msg_text(),
            );
        };
    }
    for_all_types!(add);
    map
}

fn check_definition<T: RosMessage>(texts: &BTreeMap<String, &'static str>) {
    let name = T::TYPE_NAME;
    let def = T::definition();
    let sections = split_definition(&def);
    assert_eq!(sections[0].1, T::msg_text(), "{name}: root section");
    let mut present = vec![T::section_name()];
    for (section, text) in &sections[1..] {
        let section = section
            .as_ref()
            .unwrap_or_else(|| panic!("{name}: separator without MSG: line"));
        assert!(!present.contains(section), "{name}: {section} twice");
        assert_eq!(
            texts.get(section).copied(),
            Some(text.as_str()),
            "{name}: section {section}"
        );
        present.push(section.clone());
    }
    // Every referenced message type has a section.
    for (_, text) in &sections {
        for field in parse_msg(text).expect("parses").fields {
            let base = field.type_name.split('[').next().unwrap_or_default();
            if base.contains('/') {
                assert!(
                    present.iter().any(|p| p == base),
                    "{name}: {base} has no MSG: section"
                );
            }
        }
    }
    assert_eq!(
        def.matches(DEFINITION_SEPARATOR).count(),
        sections.len() - 1,
        "{name}"
    );
}

#[test]
fn definitions_are_complete_and_consistent() {
    let texts = all_texts();
    macro_rules! check {
        ($t:ty) => {
            check_definition::<$t>(&texts)
        };
    }
    for_all_types!(check);
}
