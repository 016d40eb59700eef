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

/// Decodes a JSON message of type `T`; `what` names it in the error ("scene", "feedback").
///
/// serde_json refuses NaN literals and numbers that overflow to infinity ("number out of
/// range"), so every decoded float is finite.
pub fn decode_json<T: DeserializeOwned>(bytes: &[u8], max_bytes: usize, what: &str) -> Result<T, ErrorMsg> {
    check_size(bytes, max_bytes)?;
    serde_json::from_slice(bytes).map_err(|e| ErrorMsg {
        code: ErrorCode::MalformedPayload,
        message: format!("the {what} is not valid: {e}"),
    })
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
        let ok = decode_json::<SceneMsg>(b"{\"objects\": []}", 100, "scene").unwrap();
        assert!(ok.objects.is_empty());
    }
}
