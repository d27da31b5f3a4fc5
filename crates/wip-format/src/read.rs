//! The one reader of every document: the format tag first, then the typed
//! parse (serde, with the field path), then the document's own checks, each
//! error located in the text.

use crate::error::FormatError;
use crate::locate::locate;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer};
use std::path::Path;

/// What is wrong with a document held in memory, and where (a field path).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("field `{field}`: {message}")]
pub struct Problem {
    /// Field path (`states[3][2]`).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl Problem {
    /// A problem with one field.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Problem {
        Problem {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// A document with a format tag and its own consistency checks.
pub trait Document: DeserializeOwned {
    /// The format tag (`"wip-plan/1"`).
    const FORMAT: &'static str;
    /// What it is called in messages read from text (`"plan"`).
    const KIND: &'static str;
    /// Check what the types cannot: lengths, finiteness, the grid.
    fn validate(&self) -> Result<(), Problem>;

    /// Parse and check a document from JSON text; `origin` names it in errors
    /// (the file, or [`Document::KIND`]).
    fn from_json_str(text: &str, origin: &str) -> Result<Self, FormatError> {
        parse(text, origin)
    }

    /// Read, parse and check a document file; errors name the file.
    fn from_file(path: &Path) -> Result<Self, FormatError> {
        let text = crate::input::read_text(path).map_err(|source| FormatError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        parse(&text, &path.display().to_string())
    }
}

#[derive(Deserialize)]
struct Probe {
    #[serde(default)]
    format: Option<serde_json::Value>,
}

use crate::json::bare_message;

fn invalid(
    origin: &str,
    field: String,
    line: usize,
    column: usize,
    message: String,
) -> FormatError {
    crate::json::invalid(origin, field, (line, column), message)
}

fn parse<D: Document>(text: &str, origin: &str) -> Result<D, FormatError> {
    let probe: Probe = serde_json::from_str(text).map_err(|e| {
        let message = if e.is_data() {
            format!("expected a JSON object (a {} document)", D::FORMAT)
        } else {
            format!("not valid JSON: {}", bare_message(&e))
        };
        invalid(origin, String::new(), e.line(), e.column(), message)
    })?;
    let at = |field: &str| locate(text, field);
    match probe.format {
        Some(serde_json::Value::String(f)) if f == D::FORMAT => {}
        Some(other) => {
            let (l, c) = at("format");
            return Err(invalid(
                origin,
                "format".into(),
                l,
                c,
                format!(
                    "is {other}, expected \"{}\" (is this a {} file?)",
                    D::FORMAT,
                    D::KIND
                ),
            ));
        }
        None => {
            return Err(invalid(
                origin,
                "format".into(),
                1,
                1,
                format!(
                    "missing: a {} file starts with \"format\": \"{}\"",
                    D::KIND,
                    D::FORMAT
                ),
            ))
        }
    }
    let doc: D = crate::json::read_typed(text, origin)?;
    // No key given twice anywhere (serde's structs refuse their own fields
    // twice, not the keys of free-form objects such as the echoed spec).
    crate::json::check_strict(text, origin)?;
    doc.validate().map_err(|p| {
        let (l, c) = at(&p.field);
        invalid(origin, p.field, l, c, p.message)
    })?;
    Ok(doc)
}

/// serde writes NaN and infinities as `null`: read `null` back as NaN.
pub(crate) fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// [`nan_if_null`] for every entry of a list.
pub(crate) fn nan_if_null_vec<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?
        .into_iter()
        .map(|x| x.unwrap_or(f64::NAN))
        .collect())
}

/// The first non-finite entry of a table of rows, as a problem at `name[k][i]`.
pub(crate) fn check_finite_rows<const N: usize>(
    name: &str,
    rows: &[[f64; N]],
    what: &[&str; N],
) -> Result<(), Problem> {
    for (k, row) in rows.iter().enumerate() {
        if let Some(i) = row.iter().position(|v| !v.is_finite()) {
            return Err(Problem::new(
                format!("{name}[{k}][{i}]"),
                format!("{} = {} is not finite", what[i], row[i]),
            ));
        }
    }
    Ok(())
}
