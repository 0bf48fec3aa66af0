//! RIHS01 type hashes (REP 2011) of the suite's message types, computed from their `.msg`
//! definitions as `rosidl_generator_type_description` does. Jazzy and later peers advertise
//! these in discovery, `ros2 topic info -v` prints them, and rosbag2 stores them as
//! `type_description_hash`.
//!
//! The hash is the SHA-256 of the type description — the type's fields (name, type id,
//! capacity, string capacity, nested type name) and those of every type it references,
//! sorted by name — serialized as Python's `json.dumps(..., separators=(", ", ": "))`.

use std::collections::BTreeMap;

use sha2::{Digest, Sha256};

use crate::{RosMessage, DEFINITION_SEPARATOR};

/// Why a definition has no type hash.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TypeHashError {
    #[error("{type_name}: field line {line:?} is not `TYPE NAME`")]
    Field { type_name: String, line: String },
    #[error("{type_name}: unknown field type {field_type:?}")]
    FieldType {
        type_name: String,
        field_type: String,
    },
    #[error("{type_name}: references {nested}, which the definition does not contain")]
    Missing { type_name: String, nested: String },
}

/// One field's type in a type description.
#[derive(Debug, Clone, PartialEq, Eq)]
struct FieldType {
    type_id: u32,
    capacity: u64,
    string_capacity: u64,
    nested_type_name: String,
}

/// The RIHS01 hash of `T`, e.g. `RIHS01_f49fb3ae…` for `std_msgs/msg/Header`.
pub fn rihs01<T: RosMessage>() -> Result<String, TypeHashError> {
    rihs01_of_definition(T::TYPE_NAME, &T::definition())
}

/// The RIHS01 hash of `type_name` from its full `ros2msg` definition (as
/// [`RosMessage::definition`] gives it: the type's text, then `MSG: pkg/Type` sections).
pub fn rihs01_of_definition(type_name: &str, definition: &str) -> Result<String, TypeHashError> {
    let mut texts: BTreeMap<String, String> = BTreeMap::new();
    let mut sections = definition.split(DEFINITION_SEPARATOR);
    texts.insert(
        type_name.to_string(),
        sections.next().unwrap_or_default().to_string(),
    );
    for s in sections {
        let s = s.trim_start_matches('\n');
        let (head, body) = s.split_once('\n').unwrap_or((s, ""));
        let name = head.trim().trim_start_matches("MSG:").trim();
        texts.insert(full_name(name), body.to_string());
    }
    let mut fields: BTreeMap<String, Vec<(String, FieldType)>> = BTreeMap::new();
    for (name, text) in &texts {
        fields.insert(name.clone(), parse_fields(name, text)?);
    }
    // every type the root references, transitively
    let mut refs = std::collections::BTreeSet::new();
    let mut queue: Vec<String> = nested_of(&fields[type_name]);
    while let Some(t) = queue.pop() {
        let f = fields.get(&t).ok_or_else(|| TypeHashError::Missing {
            type_name: type_name.to_string(),
            nested: t.clone(),
        })?;
        if refs.insert(t.clone()) {
            queue.extend(nested_of(f));
        }
    }
    let describe = |name: &str| {
        let fs: Vec<String> = fields[name]
            .iter()
            .map(|(n, t)| {
                format!(
                    "{{\"name\": {}, \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": {}}}}}",
                    json_str(n),
                    t.type_id,
                    t.capacity,
                    t.string_capacity,
                    json_str(&t.nested_type_name)
                )
            })
            .collect();
        format!(
            "{{\"type_name\": {}, \"fields\": [{}]}}",
            json_str(name),
            fs.join(", ")
        )
    };
    let referenced: Vec<String> = refs.iter().map(|r| describe(r)).collect();
    let repr = format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        describe(type_name),
        referenced.join(", ")
    );
    let digest = Sha256::digest(repr.as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    Ok(format!("RIHS01_{hex}"))
}

fn nested_of(fields: &[(String, FieldType)]) -> Vec<String> {
    fields
        .iter()
        .filter(|(_, t)| !t.nested_type_name.is_empty())
        .map(|(_, t)| t.nested_type_name.clone())
        .collect()
}

/// `pkg/Type` → `pkg/msg/Type`; full names stay.
fn full_name(name: &str) -> String {
    match name.split('/').collect::<Vec<_>>()[..] {
        [pkg, ty] => format!("{pkg}/msg/{ty}"),
        _ => name.to_string(),
    }
}

/// The fields of one `.msg` text (constants and comments left out; an empty message gets
/// rosidl's placeholder member).
fn parse_fields(type_name: &str, text: &str) -> Result<Vec<(String, FieldType)>, TypeHashError> {
    let package = type_name.split('/').next().unwrap_or_default();
    let mut out = Vec::new();
    for raw in text.lines() {
        let line = raw.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        let mut words = line.split_whitespace();
        let (Some(ty), Some(name)) = (words.next(), words.next()) else {
            return Err(TypeHashError::Field {
                type_name: type_name.into(),
                line: raw.into(),
            });
        };
        if name.contains('=') || words.next().is_some_and(|w| w.starts_with('=')) {
            continue; // a constant
        }
        let t = field_type(ty, package).ok_or_else(|| TypeHashError::FieldType {
            type_name: type_name.into(),
            field_type: ty.into(),
        })?;
        out.push((name.to_string(), t));
    }
    if out.is_empty() {
        out.push((
            "structure_needs_at_least_one_member".into(),
            FieldType {
                type_id: 3,
                capacity: 0,
                string_capacity: 0,
                nested_type_name: String::new(),
            },
        ));
    }
    Ok(out)
}

/// A `.msg` field type (`float64[]`, `string<=8`, `geometry_msgs/Point[3]`, `Header`, ...)
/// as rosidl's type description has it.
fn field_type(spec: &str, package: &str) -> Option<FieldType> {
    let (base, offset, capacity) = match spec.find('[') {
        None => (spec, 0, 0),
        Some(i) => {
            let inner = spec[i + 1..].strip_suffix(']')?;
            if inner.is_empty() {
                (&spec[..i], 144, 0)
            } else if let Some(n) = inner.strip_prefix("<=") {
                (&spec[..i], 96, n.parse().ok()?)
            } else {
                (&spec[..i], 48, inner.parse().ok()?)
            }
        }
    };
    let (base, string_capacity) = match base.split_once("<=") {
        Some((b, n)) => (b, n.parse().ok()?),
        None => (base, 0),
    };
    let bounded = string_capacity > 0;
    let (id, nested) = match base {
        "int8" => (2, ""),
        "uint8" | "char" => (3, ""),
        "int16" => (4, ""),
        "uint16" => (5, ""),
        "int32" => (6, ""),
        "uint32" => (7, ""),
        "int64" => (8, ""),
        "uint64" => (9, ""),
        "float32" => (10, ""),
        "float64" => (11, ""),
        "bool" => (15, ""),
        "byte" => (16, ""),
        "string" if bounded => (21, ""),
        "string" => (17, ""),
        "wstring" if bounded => (22, ""),
        "wstring" => (18, ""),
        _ => (1, base),
    };
    let nested_type_name = match (id, nested) {
        (1, "Header") => "std_msgs/msg/Header".to_string(),
        (1, n) if n.contains('/') => full_name(n),
        (1, n) if n.chars().next().is_some_and(char::is_uppercase) => {
            format!("{package}/msg/{n}")
        }
        (1, _) => return None,
        _ => String::new(),
    };
    Some(FieldType {
        type_id: id + offset,
        capacity,
        string_capacity,
        nested_type_name,
    })
}

/// A JSON string as Python's `json.dumps(ensure_ascii=True)` writes it.
fn json_str(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 || (c as u32) > 0x7e => {
                let mut buf = [0u16; 2];
                for u in c.encode_utf16(&mut buf) {
                    out.push_str(&format!("\\u{u:04x}"));
                }
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hashes printed by rosidl for the Jazzy wheels (`share/<pkg>/msg/<Type>.json`).
    #[test]
    fn standard_types_hash_as_rosidl_does() {
        assert_eq!(
            rihs01::<crate::builtin_interfaces::Time>().unwrap(),
            "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197"
        );
        assert_eq!(
            rihs01::<crate::std_msgs::Header>().unwrap(),
            "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01"
        );
    }

    #[test]
    fn field_types_follow_the_type_description_ids() {
        let t = |s| field_type(s, "pkg").unwrap();
        assert_eq!(t("float64[]").type_id, 155);
        assert_eq!((t("float64[9]").type_id, t("float64[9]").capacity), (59, 9));
        assert_eq!(
            (t("int32[<=5]").type_id, t("int32[<=5]").capacity),
            (102, 5)
        );
        assert_eq!(
            (t("string<=8").type_id, t("string<=8").string_capacity),
            (21, 8)
        );
        assert_eq!(t("Header").nested_type_name, "std_msgs/msg/Header");
        assert_eq!(t("Point").nested_type_name, "pkg/msg/Point");
        assert_eq!(
            t("geometry_msgs/Point[]").nested_type_name,
            "geometry_msgs/msg/Point"
        );
        assert_eq!(t("geometry_msgs/Point[]").type_id, 145);
        assert_eq!(t("byte").type_id, 16);
        assert_eq!(t("char").type_id, 3);
        assert!(field_type("float64[x]", "pkg").is_none());
    }
}
