//! The JSON reading every document shares: one value and nothing after it,
//! no key given twice in any object, and every error located (the field
//! path, the line and the column) as a [`FormatError::Invalid`].

use crate::error::FormatError;
use crate::locate::locate;
use serde::de::{self, DeserializeOwned, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde::Deserializer;
use serde_json::{Map, Value};
use std::collections::HashSet;

/// serde_json's message without its trailing " at line L column C" (given separately).
pub(crate) fn bare_message(e: &serde_json::Error) -> String {
    let s = e.to_string();
    let tail = format!(" at line {} column {}", e.line(), e.column());
    s.strip_suffix(&tail).unwrap_or(&s).to_string()
}

/// The message of text after a document's JSON value.
pub const TRAILING: &str =
    "unexpected text after the JSON value: a document holds one JSON value and nothing after it";

pub(crate) fn invalid(
    origin: &str,
    field: String,
    (line, column): (usize, usize),
    message: String,
) -> FormatError {
    FormatError::Invalid {
        origin: origin.to_string(),
        field,
        // serde_json says column 0 (and line 0) at the very start of the text.
        line: line.max(1),
        column: column.max(1),
        message,
    }
}

/// Visits a JSON value, refusing a key given twice; keeps the value when `KEEP`.
struct Strict<const KEEP: bool>;

impl<'de, const KEEP: bool> DeserializeSeed<'de> for Strict<KEEP> {
    type Value = Value;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de, const KEEP: bool> de::Deserialize<'de> for StrictValue<KEEP> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Strict::<KEEP>.deserialize(d).map(StrictValue)
    }
}

/// A [`Value`] read by [`Strict`] (so that serde_path_to_error tracks its path).
struct StrictValue<const KEEP: bool>(Value);

impl<'de, const KEEP: bool> Visitor<'de> for Strict<KEEP> {
    type Value = Value;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(if KEEP { Value::Bool(v) } else { Value::Null })
    }
    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(if KEEP { v.into() } else { Value::Null })
    }
    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(if KEEP { v.into() } else { Value::Null })
    }
    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(if KEEP { v.into() } else { Value::Null })
    }
    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(if KEEP { v.into() } else { Value::Null })
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        while let Some(StrictValue::<KEEP>(v)) = seq.next_element()? {
            if KEEP {
                items.push(v);
            }
        }
        Ok(Value::Array(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut keys = HashSet::new();
        let mut object = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if !keys.insert(key.clone()) {
                // Refused inside the value, so that the error's path ends with the key.
                return map.next_value_seed(Twice(key));
            }
            let StrictValue::<KEEP>(v) = map.next_value()?;
            if KEEP {
                object.insert(key, v);
            }
        }
        Ok(Value::Object(object))
    }
}

/// The value of a key given twice: refused.
struct Twice(String);

impl<'de> DeserializeSeed<'de> for Twice {
    type Value = Value;
    fn deserialize<D: Deserializer<'de>>(self, _: D) -> Result<Value, D::Error> {
        Err(de::Error::custom(format!(
            "the key `{}` is given twice in this object: give each key once",
            self.0
        )))
    }
}

/// What is wrong in a JSON text, and where: the field path, the line and the column.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}line {line}, column {column}: {message}", if field.is_empty() { String::new() } else { format!("field `{field}`, ") })]
pub struct Located {
    /// Field path (`pushes[0].t`); empty at the top level.
    pub field: String,
    /// Line (1-based) of the field's value, or where the parser stopped.
    pub line: usize,
    /// Column (1-based).
    pub column: usize,
    /// What is wrong, without the place.
    pub message: String,
}

impl Located {
    fn new(field: String, (line, column): (usize, usize), message: String) -> Located {
        Located {
            field,
            // serde_json says column 0 (and line 0) at the very start of the text.
            line: line.max(1),
            column: column.max(1),
            message,
        }
    }

    /// The error of the file (or document kind) `origin`.
    pub fn in_file(self, origin: &str) -> FormatError {
        invalid(origin, self.field, (self.line, self.column), self.message)
    }
}

/// A `T` read straight from `text`, which holds one JSON value and nothing
/// after it; an error names the field path and serde_json's own line and
/// column (a syntax error, a mistyped value, an unknown or missing field),
/// found by the path where serde has none. The reader of every input file:
/// specs, robot parameters, scenarios, documents, manifests and sweeps.
pub fn read_located<T: DeserializeOwned>(text: &str) -> Result<T, Located> {
    let mut de = serde_json::Deserializer::from_str(text);
    // Documents nest a few levels; serde_json's own limit (128) bounds the rest.
    let value = serde_path_to_error::deserialize::<_, T>(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        // "." is the top level, "?" a place serde could not name (the end of the text).
        let field = if path == "." || path == "?" {
            String::new()
        } else {
            path
        };
        let message = if inner.is_eof() && text.trim().is_empty() {
            "the text is empty: expected a JSON value".to_string()
        } else {
            bare_message(&inner)
        };
        let at = match inner.line() {
            // An error raised outside the parser (a key given twice): found by its path.
            0 => locate(text, &field),
            line => (line, inner.column()),
        };
        Located::new(field, at, message)
    })?;
    // `{…} xyz`, `{…}{}` or `{…}\0`: one JSON value and nothing but white space after it.
    de.end()
        .map_err(|e| Located::new(String::new(), (e.line(), e.column()), TRAILING.into()))?;
    Ok(value)
}

/// [`read_located`], its error that of the file (or document kind) `origin`.
pub fn read_typed<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, FormatError> {
    read_located(text).map_err(|e| e.in_file(origin))
}

/// Check that `text` is one JSON value, no object in it giving a key twice,
/// and nothing after it (without building the value).
pub fn check_strict(text: &str, origin: &str) -> Result<(), FormatError> {
    read_typed::<StrictValue<false>>(text, origin).map(drop)
}

/// `text` as one JSON [`Value`], no object in it giving a key twice, nothing after it.
pub fn parse_value(text: &str, origin: &str) -> Result<Value, FormatError> {
    read_typed::<StrictValue<true>>(text, origin).map(|v| v.0)
}

/// A `T` from `value`, which was read from `text`: an error names the field
/// path (`prefix` first, as `jobs[2].`) and where it is in `text`.
pub fn from_value<T: DeserializeOwned>(
    value: Value,
    text: &str,
    origin: &str,
    prefix: &str,
) -> Result<T, FormatError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let field = match path.as_str() {
            "." | "?" => prefix.trim_end_matches('.').to_string(),
            p => format!("{prefix}{p}"),
        };
        invalid(
            origin,
            field.clone(),
            locate(text, &field),
            bare_message(&inner),
        )
    })
}

/// A `T` from `text` by the rules above: [`parse_value`], then [`from_value`].
pub fn from_text<T: DeserializeOwned>(text: &str, origin: &str) -> Result<T, FormatError> {
    let value = parse_value(text, origin)?;
    from_value(value, text, origin, "")
}

/// A value of an internally tagged enum (`{"kind": "plan", ...}`) read with
/// the field paths of its variant's fields: the tag is taken out and the
/// rest goes to `variant(tag, object)`, which deserializes the variant's
/// own struct with [`from_value`].
pub fn tagged<T>(
    value: Value,
    tag: &str,
    at: &str,
    expected: &str,
    variant: impl FnOnce(&str, Value) -> Result<T, FormatError>,
    located: impl Fn(String, String) -> FormatError,
) -> Result<T, FormatError> {
    let Value::Object(mut object) = value else {
        return Err(located(
            at.trim_end_matches('.').to_string(),
            format!("expected a JSON object with `{tag}` ({expected})"),
        ));
    };
    let kind = match object.remove(tag) {
        Some(Value::String(k)) => k,
        Some(other) => {
            return Err(located(
                format!("{at}{tag}"),
                format!("is {other}, expected {expected}"),
            ))
        }
        None => {
            return Err(located(
                at.trim_end_matches('.').to_string(),
                format!("missing field `{tag}` ({expected})"),
            ))
        }
    };
    variant(&kind, Value::Object(object))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field_and_line(e: FormatError) -> (String, usize, usize, String) {
        match e {
            FormatError::Invalid {
                field,
                line,
                column,
                message,
                ..
            } => (field, line, column, message),
            e => panic!("{e}"),
        }
    }

    #[test]
    fn a_key_given_twice_is_refused_anywhere_with_its_place() {
        let text = "{\"a\": {\"b\": 1,\n \"b\": 2}}";
        let (field, line, _, message) = field_and_line(parse_value(text, "t").unwrap_err());
        assert_eq!((field.as_str(), line), ("a.b", 2), "{message}");
        assert!(message.contains("`b` is given twice"), "{message}");
        assert!(check_strict(text, "t").is_err());
        let list = "[{\"x\": 1}, {\"x\": 1, \"x\": 1}]";
        let (field, ..) = field_and_line(check_strict(list, "t").unwrap_err());
        assert_eq!(field, "[1].x");
        // The same key in two objects is fine.
        assert!(parse_value("[{\"x\": 1}, {\"x\": 2}]", "t").is_ok());
    }

    #[test]
    fn text_after_the_value_and_empty_text_are_refused() {
        for text in ["{} x", "{}{}", "[1] 2", "{}\0"] {
            let (_, _, _, message) = field_and_line(parse_value(text, "t").unwrap_err());
            assert_eq!(message, TRAILING, "{text:?}");
        }
        let (_, _, _, message) = field_and_line(parse_value("  ", "t").unwrap_err());
        assert!(message.contains("empty"), "{message}");
    }

    #[test]
    fn typed_errors_name_the_field_and_its_column() {
        #[derive(serde::Deserialize, Debug)]
        #[allow(dead_code)]
        struct Job {
            seed: u64,
        }
        let text = r#"{"seed": -1}"#;
        let (field, line, column, message) =
            field_and_line(from_text::<Job>(text, "m.jsonl").unwrap_err());
        assert_eq!((field.as_str(), line, column), ("seed", 1, 10));
        assert!(message.contains("-1"), "{message}");
        let v = parse_value(r#"{"seed": "x"}"#, "t").unwrap();
        let (field, ..) = field_and_line(from_value::<Job>(v, "", "t", "jobs[3].").unwrap_err());
        assert_eq!(field, "jobs[3].seed");
    }
}
