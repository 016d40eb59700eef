//! JSON5 text read as a `serde_json` value tree, so that the typed reading after it is strict.
//!
//! Why not `json5::from_str` into the typed struct: the json5 crate then reads every number as
//! an f64 and casts it to the field's type, so `1.9` in an integer field is 1, `-1` is 0 and an
//! overflow saturates, all without a word; and it reads a struct from an array of its fields
//! in order. Read through its self-describing path instead, integers stay integers and
//! fractions stay fractions, and `serde_json`'s typed reading of the tree refuses a value of
//! the wrong type or range, naming the key. Two things a `serde_json` tree cannot hold are
//! refused here, with their key: NaN and the infinities (no option takes them), and a key
//! given twice (a map would keep one of them silently).

use serde::de::{Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::Value;

/// A JSON5 value as written.
enum Raw {
    Null,
    Bool(bool),
    Int(i64),
    Unsigned(u64),
    Float(f64),
    Text(String),
    List(Vec<Raw>),
    Map(Vec<(String, Raw)>),
}

impl<'de> Deserialize<'de> for Raw {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct RawVisitor;

        impl<'de> Visitor<'de> for RawVisitor {
            type Value = Raw;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON5 value")
            }

            fn visit_unit<E>(self) -> Result<Raw, E> {
                Ok(Raw::Null)
            }

            fn visit_none<E>(self) -> Result<Raw, E> {
                Ok(Raw::Null)
            }

            fn visit_bool<E>(self, v: bool) -> Result<Raw, E> {
                Ok(Raw::Bool(v))
            }

            fn visit_i64<E>(self, v: i64) -> Result<Raw, E> {
                Ok(Raw::Int(v))
            }

            fn visit_u64<E>(self, v: u64) -> Result<Raw, E> {
                Ok(Raw::Unsigned(v))
            }

            fn visit_f64<E>(self, v: f64) -> Result<Raw, E> {
                Ok(Raw::Float(v))
            }

            fn visit_str<E>(self, v: &str) -> Result<Raw, E> {
                Ok(Raw::Text(v.to_owned()))
            }

            fn visit_string<E>(self, v: String) -> Result<Raw, E> {
                Ok(Raw::Text(v))
            }

            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Raw, A::Error> {
                let mut items = Vec::new();
                while let Some(item) = seq.next_element()? {
                    items.push(item);
                }
                Ok(Raw::List(items))
            }

            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Raw, A::Error> {
                let mut entries = Vec::new();
                while let Some(entry) = map.next_entry::<String, Raw>()? {
                    entries.push(entry);
                }
                Ok(Raw::Map(entries))
            }
        }

        deserializer.deserialize_any(RawVisitor)
    }
}

/// The key path of a child: `planner.threshold`, `robot.spec.torso.joints[0]`.
fn child(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

fn to_value(raw: Raw, path: &str) -> Result<Value, String> {
    Ok(match raw {
        Raw::Null => Value::Null,
        Raw::Bool(b) => Value::Bool(b),
        Raw::Int(i) => Value::from(i),
        Raw::Unsigned(u) => Value::from(u),
        Raw::Float(f) => match serde_json::Number::from_f64(f) {
            Some(n) => Value::Number(n),
            None => return Err(format!("{path} is {f}: no option takes NaN or an infinity")),
        },
        Raw::Text(s) => Value::String(s),
        Raw::List(items) => {
            Value::Array(items.into_iter().enumerate().map(|(i, item)| to_value(item, &format!("{path}[{i}]"))).collect::<Result<_, _>>()?)
        }
        Raw::Map(entries) => {
            let mut map = serde_json::Map::new();
            for (key, item) in entries {
                let at = child(path, &key);
                if map.contains_key(&key) {
                    return Err(format!("{at} is given twice"));
                }
                let item = to_value(item, &at)?;
                map.insert(key, item);
            }
            Value::Object(map)
        }
    })
}

/// Reads JSON5 `text` into a value tree: a syntax error is json5's message with its line and
/// column; NaN, infinities and keys given twice are refused with their key path.
pub fn parse(text: &str) -> Result<Value, String> {
    let raw: Raw = json5::from_str(text).map_err(|e| match e.to_string() {
        // json5 reads whole numbers as i64 and names nothing when one does not fit.
        m if m == "error parsing integer" => "a whole number is too large for any option (or not a number)".to_owned(),
        m => m,
    })?;
    to_value(raw, "")
}

/// Reads JSON5 `text` that must be an object into `T`, strictly: a value of the wrong type or
/// out of the type's range is refused with its key path (`limits.max_objects: invalid type:
/// floating point `1.5`, expected usize`), and so is a top level that is not an object (which
/// serde would read as the struct's fields in order). `what` says what the object holds,
/// for that message.
pub fn from_object_text<T: serde::de::DeserializeOwned>(text: &str, what: &str) -> Result<T, String> {
    let value = parse(text)?;
    let kind = match &value {
        Value::Object(_) => None,
        Value::Array(_) => Some("an array"),
        Value::Null => Some("null"),
        Value::Bool(_) => Some("a boolean"),
        Value::Number(_) => Some("a number"),
        Value::String(_) => Some("a string"),
    };
    if let Some(kind) = kind {
        return Err(format!("it must be an object ({{...}}) of {what}, not {kind}"));
    }
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        if path == "." {
            e.inner().to_string()
        } else {
            format!("{path}: {}", e.inner())
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Limits {
        count: usize,
        seconds: u64,
        #[serde(default)]
        ratio: f64,
    }

    #[derive(Debug, PartialEq, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Top {
        limits: Limits,
    }

    fn read(text: &str) -> Result<Top, String> {
        from_object_text(text, "sections")
    }

    #[test]
    fn values_are_read_as_written_and_wrong_ones_are_named() {
        let ok = read("{limits: {count: 3, seconds: 0x10, ratio: 2}} // a comment").unwrap();
        assert_eq!(ok, Top { limits: Limits { count: 3, seconds: 16, ratio: 2.0 } });
        for (text, says) in [
            ("{limits: {count: 1.5, seconds: 1}}", "limits.count: invalid type: floating point `1.5`, expected usize"),
            ("{limits: {count: 1, seconds: -1}}", "limits.seconds: invalid value: integer `-1`, expected u64"),
            ("{limits: {count: 'many', seconds: 1}}", "limits.count: invalid type: string \"many\", expected usize"),
            ("{limits: {count: 1, seconds: 1, ratio: NaN}}", "limits.ratio is NaN: no option takes NaN or an infinity"),
            ("{limits: {count: 1, seconds: 1, ratio: -Infinity}}", "limits.ratio is -inf: no option takes NaN or an infinity"),
            ("{limits: {count: 1, count: 2, seconds: 1}}", "limits.count is given twice"),
            ("{limits: {count: 1, seconds: 1, extra: 0}}", "limits.extra: unknown field `extra`"),
            ("[{count: 1, seconds: 1}]", "it must be an object ({...}) of sections, not an array"),
            ("7", "it must be an object ({...}) of sections, not a number"),
        ] {
            let err = read(text).unwrap_err();
            assert!(err.starts_with(says), "{text}: {err}");
        }
        // Too large for any integer type; broken text is told in json5's words, with the place.
        assert!(read("{limits: {count: 18446744073709551616, seconds: 1}}").unwrap_err().contains("too large for any option"));
        assert!(read("{limits: {count: 1,, }}").unwrap_err().contains("--> 1:20"));
    }
}
