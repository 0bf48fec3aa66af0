//! Parsing and normalising `.msg` / `ros2msg` definition text (enough for checks and tests:
//! fields, constants, `MSG:` sections; not a full rosidl parser).

/// A field of a message: `type name [default]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Field {
    /// Type as written, e.g. `float64`, `float64[36]`, `geometry_msgs/Point[]`.
    pub type_name: String,
    /// Field name.
    pub name: String,
}

/// A constant of a message: `type NAME=value`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Constant {
    /// Type, e.g. `uint8`.
    pub type_name: String,
    /// Constant name.
    pub name: String,
    /// Value as written (trimmed).
    pub value: String,
}

/// Fields and constants of one message.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct MsgSpec {
    /// Fields in order.
    pub fields: Vec<Field>,
    /// Constants in order.
    pub constants: Vec<Constant>,
}

/// Removes a `#` comment (outside quotes) and surrounding whitespace.
fn strip_comment(line: &str) -> &str {
    let mut in_quote: Option<char> = None;
    for (i, ch) in line.char_indices() {
        match (in_quote, ch) {
            (None, '"') | (None, '\'') => in_quote = Some(ch),
            (Some(q), c) if c == q => in_quote = None,
            (None, '#') => return line[..i].trim(),
            _ => {}
        }
    }
    line.trim()
}

/// Parses the text of one message (no `MSG:` sections).
pub fn parse_msg(text: &str) -> Result<MsgSpec, String> {
    let mut spec = MsgSpec::default();
    for (lineno, raw) in text.lines().enumerate() {
        let line = strip_comment(raw);
        if line.is_empty() {
            continue;
        }
        let mut parts = line.splitn(2, char::is_whitespace);
        let type_name = parts.next().unwrap_or_default().to_owned();
        let rest = parts.next().unwrap_or_default().trim();
        if rest.is_empty() {
            return Err(format!("line {}: no field name in {raw:?}", lineno + 1));
        }
        if let Some((name, value)) = rest.split_once('=') {
            spec.constants.push(Constant {
                type_name,
                name: name.trim().to_owned(),
                value: value.trim().to_owned(),
            });
        } else {
            let name = rest
                .split_whitespace()
                .next()
                .unwrap_or_default()
                .to_owned();
            spec.fields.push(Field { type_name, name });
        }
    }
    Ok(spec)
}

/// Splits a full `ros2msg` definition into `(type, text)` sections: the first with type `None`
/// (the root), then one per `MSG: pkg/Type` section.
pub fn split_definition(definition: &str) -> Vec<(Option<String>, String)> {
    let mut sections = vec![(None, String::new())];
    let mut lines = definition.lines().peekable();
    while let Some(line) = lines.next() {
        if line.trim_end().len() == 80 && line.trim_end().chars().all(|c| c == '=') {
            let name = lines
                .peek()
                .and_then(|l| l.trim().strip_prefix("MSG:"))
                .map(|n| n.trim().to_owned());
            if name.is_some() {
                lines.next();
            }
            sections.push((name, String::new()));
            continue;
        }
        if let Some((_, text)) = sections.last_mut() {
            text.push_str(line);
            text.push('\n');
        }
    }
    sections
}

/// Normalises a definition for comparison "modulo whitespace and comments": comments and
/// blank lines removed, runs of whitespace collapsed, `NAME = value` written `NAME=value`.
pub fn normalize_definition(definition: &str) -> String {
    let mut out = Vec::new();
    for raw in definition.lines() {
        let line = strip_comment(raw);
        if line.is_empty() {
            continue;
        }
        let collapsed = line.split_whitespace().collect::<Vec<_>>().join(" ");
        let normalized = match collapsed.split_once('=') {
            Some((a, b)) if !collapsed.starts_with("MSG:") && !a.is_empty() => {
                format!("{}={}", a.trim_end(), b.trim_start())
            }
            _ => collapsed,
        };
        out.push(normalized);
    }
    out.join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_fields_constants_and_comments() {
        let spec = parse_msg(
            "# comment\nint32 A = -1 # note\nuint8 B=2\nfloat64 x 0\nstring s \"a#b\"\n\ngeometry_msgs/Point[] pts  # c\n",
        )
        .expect("parses");
        assert_eq!(
            spec.constants
                .iter()
                .map(|c| (c.name.as_str(), c.value.as_str()))
                .collect::<Vec<_>>(),
            [("A", "-1"), ("B", "2")]
        );
        assert_eq!(
            spec.fields
                .iter()
                .map(|f| (f.type_name.as_str(), f.name.as_str()))
                .collect::<Vec<_>>(),
            [
                ("float64", "x"),
                ("string", "s"),
                ("geometry_msgs/Point[]", "pts")
            ]
        );
        assert!(parse_msg("float64\n").is_err());
    }

    #[test]
    fn normalizes() {
        assert_eq!(
            normalize_definition("# x\n  int32   A =  1 \n\nfloat64  x # y\n"),
            "int32 A=1\nfloat64 x"
        );
    }

    #[test]
    fn splits_sections() {
        let sep = "=".repeat(80);
        let text = format!("a/B b\n{sep}\nMSG: a/B\nint32 x\n");
        let s = split_definition(&text);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0], (None, "a/B b\n".to_owned()));
        assert_eq!(s[1], (Some("a/B".to_owned()), "int32 x\n".to_owned()));
    }
}
