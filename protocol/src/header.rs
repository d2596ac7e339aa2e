//! Frame 0 of every message: the JSON header (README "Encoding").
//!
//! Writing is canonical (fixed key order, no whitespace, `f64` in shortest round-trip
//! scientific form) so that the Rust and Python encoders agree byte for byte; reading accepts
//! any valid JSON object and checks every field's type and value.

use crate::ProtocolError;
use serde_json::{Map, Value};

/// The canonical text of an `f64` in a header: shortest round-trip scientific form,
/// `format!("{:e}", x)` (`1e-3`, `2.5e0`, `-0e0`). Only finite values are valid JSON.
pub fn format_f64(x: f64) -> String {
    format!("{x:e}")
}

/// Builds a canonical header: `{"type":…,"version":1` then the fields in call order.
pub(crate) struct HeaderWriter {
    text: String,
}

impl HeaderWriter {
    pub(crate) fn new(kind: &str) -> Self {
        let mut writer = HeaderWriter {
            text: String::from("{"),
        };
        writer.push_key("type");
        writer.text.push_str(&json_string(kind));
        writer.push_key("version");
        writer.text.push_str(&crate::VERSION.to_string());
        writer
    }

    fn push_key(&mut self, key: &str) {
        if self.text.len() > 1 {
            self.text.push(',');
        }
        self.text.push_str(&json_string(key));
        self.text.push(':');
    }

    pub(crate) fn string(mut self, key: &str, value: &str) -> Self {
        self.push_key(key);
        self.text.push_str(&json_string(value));
        self
    }

    pub(crate) fn integer(mut self, key: &str, value: u64) -> Self {
        self.push_key(key);
        self.text.push_str(&value.to_string());
        self
    }

    pub(crate) fn number(mut self, key: &'static str, value: f64) -> Result<Self, ProtocolError> {
        if !value.is_finite() {
            return Err(ProtocolError::Encode(format!(
                "header field `{key}` is not finite ({value})"
            )));
        }
        self.push_key(key);
        self.text.push_str(&format_f64(value));
        Ok(self)
    }

    pub(crate) fn finish(mut self) -> Vec<u8> {
        self.text.push('}');
        self.text.into_bytes()
    }
}

fn json_string(s: &str) -> String {
    // serde_json escapes `"`, `\`, and control characters, and writes other characters as
    // UTF-8: the same as Python's `json.dumps(s, ensure_ascii=False)`.
    serde_json::to_string(s).expect("serialising a str cannot fail")
}

/// A parsed header whose fields are taken out one by one, then checked for leftovers.
pub(crate) struct HeaderReader {
    pub(crate) kind: String,
    fields: Map<String, Value>,
}

impl HeaderReader {
    pub(crate) fn parse(frame: &[u8]) -> Result<Self, ProtocolError> {
        let value: Value =
            serde_json::from_slice(frame).map_err(|e| ProtocolError::Json(e.to_string()))?;
        let Value::Object(mut fields) = value else {
            return Err(ProtocolError::NotAnObject);
        };
        match fields.remove("version") {
            None => return Err(ProtocolError::MissingField("version")),
            Some(v) if v.as_u64() == Some(crate::VERSION) => {}
            Some(v) => {
                return Err(ProtocolError::Version {
                    got: v.to_string(),
                    expected: crate::VERSION,
                })
            }
        }
        let kind = match fields.remove("type") {
            None => return Err(ProtocolError::MissingField("type")),
            Some(Value::String(s)) => s,
            Some(other) => {
                return Err(ProtocolError::BadField {
                    field: "type",
                    expected: "a string",
                    got: other.to_string(),
                })
            }
        };
        Ok(HeaderReader { kind, fields })
    }

    fn take(&mut self, field: &'static str) -> Result<Value, ProtocolError> {
        self.fields
            .remove(field)
            .ok_or(ProtocolError::MissingField(field))
    }

    pub(crate) fn string(&mut self, field: &'static str) -> Result<String, ProtocolError> {
        match self.take(field)? {
            Value::String(s) => Ok(s),
            other => Err(ProtocolError::BadField {
                field,
                expected: "a string",
                got: other.to_string(),
            }),
        }
    }

    pub(crate) fn integer(&mut self, field: &'static str) -> Result<u64, ProtocolError> {
        let value = self.take(field)?;
        value.as_u64().ok_or(ProtocolError::BadField {
            field,
            expected: "a non-negative integer",
            got: value.to_string(),
        })
    }

    /// A finite number (JSON cannot carry NaN or infinity; huge literals overflow to them).
    pub(crate) fn number(&mut self, field: &'static str) -> Result<f64, ProtocolError> {
        let value = self.take(field)?;
        match value.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(ProtocolError::BadField {
                field,
                expected: "a finite number",
                got: value.to_string(),
            }),
        }
    }

    /// Fails if a field was not taken: unknown fields are errors, not ignored.
    pub(crate) fn finish(self) -> Result<(), ProtocolError> {
        match self.fields.keys().next() {
            None => Ok(()),
            Some(field) => Err(ProtocolError::UnknownField {
                kind: self.kind,
                field: field.clone(),
            }),
        }
    }
}
