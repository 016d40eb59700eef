//! Turning received bytes into messages, with the size limit and clear errors.

use clearway_proto::{ErrorCode, ErrorMsg};
use serde::de::DeserializeOwned;

/// Refuses payloads over `max_bytes`.
pub fn check_size(bytes: &[u8], max_bytes: usize) -> Result<(), ErrorMsg> {
    if bytes.len() > max_bytes {
        return Err(ErrorMsg {
            code: ErrorCode::PayloadTooLarge,
            message: format!("the payload has {} bytes; the limit is {max_bytes}", bytes.len()),
        });
    }
    Ok(())
}

/// Decodes a JSON message of type `T`, which is a JSON object on the wire; `what` names it in
/// the error ("scene", "feedback").
///
/// serde_json refuses NaN literals and numbers that overflow to infinity ("number out of
/// range"), so every decoded float is finite. It would also read a struct from a JSON array
/// of its fields in order (`["T"]` for `{"object": "T"}`), which the schemas do not allow and
/// no sender means: anything but an object is refused first.
pub fn decode_json<T: DeserializeOwned>(bytes: &[u8], max_bytes: usize, what: &str) -> Result<T, ErrorMsg> {
    check_size(bytes, max_bytes)?;
    if bytes.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
        let start = String::from_utf8_lossy(&bytes[..bytes.len().min(20)]).into_owned();
        return Err(ErrorMsg {
            code: ErrorCode::MalformedPayload,
            message: format!("the {what} must be a JSON object {{...}}; the payload starts with {start:?}"),
        });
    }
    serde_json::from_slice(bytes).map_err(|e| ErrorMsg {
        code: ErrorCode::MalformedPayload,
        message: format!("the {what} is not valid: {e}"),
    })
}

/// Reads a scene file: a scene object, or a fixture whose `scene` field is one. Anything
/// but an object is refused for the reason [`decode_json`] gives (serde would read a scene
/// from an array of its fields in order).
pub fn decode_scene_file(text: &str) -> Result<clearway_proto::SceneMsg, String> {
    let doc: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let scene = match doc.get("scene") {
        Some(inner) => inner.clone(),
        None => doc,
    };
    if !scene.is_object() {
        return Err("a scene file holds a scene object {\"objects\": [...]}, or a fixture whose \"scene\" is one".to_owned());
    }
    serde_json::from_value(scene).map_err(|e| format!("not a scene: {e}"))
}

/// The longest message of an error reply, a rejection or a plan status, in characters.
/// Messages quote the input they refuse (a verb, an id, a key), and input can be as long as
/// the payload limit: a reply must not echo a megabyte back, nor a log line hold it.
pub const MAX_MESSAGE_CHARS: usize = 1000;

/// `message` cut to [`MAX_MESSAGE_CHARS`]: its start and its end (where messages say what
/// would be right), with how much was left out between them.
pub fn bounded(message: &str) -> String {
    let count = message.chars().count();
    if count <= MAX_MESSAGE_CHARS {
        return message.to_owned();
    }
    let (head, tail) = (MAX_MESSAGE_CHARS * 7 / 10, MAX_MESSAGE_CHARS / 5);
    let start: String = message.chars().take(head).collect();
    let end: String = message.chars().skip(count - tail).collect();
    format!("{start} [... {} characters left out ...] {end}", count - head - tail)
}

/// [`bounded`] for an error.
pub fn bounded_error(error: ErrorMsg) -> ErrorMsg {
    ErrorMsg { message: bounded(&error.message), ..error }
}

/// Serialises a message for the wire.
pub fn encode_json<T: serde::Serialize>(message: &T) -> Vec<u8> {
    // Serialising our own plain data types cannot fail (string keys, no custom serialisers);
    // an empty payload would be refused by every client.
    serde_json::to_vec(message).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use clearway_proto::SceneMsg;

    /// A scene file is a scene object or a fixture with one; arrays, read by position, are
    /// refused at either level.
    #[test]
    fn scene_files_are_objects() {
        let fixture = include_str!("../../../tests/fixtures/scenes/paper-exp1.json");
        assert_eq!(decode_scene_file(fixture).unwrap().objects.len(), 4);
        assert!(decode_scene_file(r#"{"objects": []}"#).unwrap().objects.is_empty());
        for text in ["[]", "[[], null, null, null]", r#"{"scene": [[], null, null, null]}"#, "7"] {
            assert!(decode_scene_file(text).unwrap_err().starts_with("a scene file holds a scene object"), "{text}");
        }
        assert!(decode_scene_file(r#"{"objects": [], "colour": 1}"#).unwrap_err().starts_with("not a scene: unknown field `colour`"));
    }

    #[test]
    fn malformed_too_large_and_overflowing_payloads_are_refused() {
        let err = decode_json::<SceneMsg>(b"{\"objects\": [", 100, "scene").unwrap_err();
        assert_eq!(err.code, ErrorCode::MalformedPayload);
        assert!(err.message.starts_with("the scene is not valid"));
        let err = decode_json::<SceneMsg>(b"{\"objects\": []}", 5, "scene").unwrap_err();
        assert_eq!(err.code, ErrorCode::PayloadTooLarge);
        let huge = br#"{"objects":[{"id":"a","label":"c","position":[1e400,0,0],"shape":{"type":"cylinder","radius":0.1,"height":0.1}}]}"#;
        assert_eq!(decode_json::<SceneMsg>(huge, 1000, "scene").unwrap_err().code, ErrorCode::MalformedPayload);
        let nan = br#"{"objects":[{"id":"a","label":"c","position":[NaN,0,0],"shape":{"type":"cylinder","radius":0.1,"height":0.1}}]}"#;
        assert_eq!(decode_json::<SceneMsg>(nan, 1000, "scene").unwrap_err().code, ErrorCode::MalformedPayload);
        let wrong = br#"{"objects":[{"id":"a","label":"c","position":"here","shape":{"type":"cylinder","radius":0.1,"height":0.1}}]}"#;
        assert_eq!(decode_json::<SceneMsg>(wrong, 1000, "scene").unwrap_err().code, ErrorCode::MalformedPayload);
        let array = decode_json::<clearway_proto::ExplainRequest>(b" [\"T\"]", 100, "explain request").unwrap_err();
        assert_eq!(array.code, ErrorCode::MalformedPayload);
        assert!(array.message.contains("the explain request must be a JSON object {...}; the payload starts with \" [\\\"T\\\"]\""), "{}", array.message);
        let ok = decode_json::<SceneMsg>(b"{\"objects\": []}", 100, "scene").unwrap();
        assert!(ok.objects.is_empty());
    }

    #[test]
    fn long_messages_keep_their_start_and_end() {
        assert_eq!(bounded("short"), "short");
        let exact = "é".repeat(MAX_MESSAGE_CHARS);
        assert_eq!(bounded(&exact), exact);
        let long = format!("unknown verb {:?}; known verbs: grasp, take", "x".repeat(1_000_000));
        let cut = bounded(&long);
        assert!(cut.chars().count() < MAX_MESSAGE_CHARS + 60, "{}", cut.len());
        assert!(cut.starts_with("unknown verb \"xxx"), "{cut}");
        assert!(cut.ends_with("; known verbs: grasp, take"), "{cut}");
        assert!(cut.contains(&format!("[... {} characters left out ...]", long.chars().count() - 900)), "{cut}");
    }
}
