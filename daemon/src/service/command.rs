//! From a `command` payload to a `PlanRequest`: natural-style text or JSON, parsed, the
//! arms and checks settled, the target resolved against a world snapshot.

use clearway_proto::{ArmName, ChecksMode, CommandMsg, ErrorCode, ErrorMsg, WorldMsg};

use super::backend::PlanningBackend;
use super::parser::{parse_command, ParseError};
use super::payload::check_size;
use super::resolve::{resolve_target, TargetQuery};
use super::PlanRequest;

/// A command before its target is resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandInput {
    /// Which object.
    pub target: TargetQuery,
    /// Arms allowed (never empty, no duplicates).
    pub arms: Vec<ArmName>,
    /// Checks to run.
    pub checks: ChecksMode,
}

fn parse_error(e: ParseError) -> ErrorMsg {
    let code = match e {
        ParseError::Empty | ParseError::NoTarget { .. } => ErrorCode::EmptyCommand,
        ParseError::UnknownVerb { .. } => ErrorCode::UnknownVerb,
    };
    ErrorMsg { code, message: e.to_string() }
}

fn settle_arms(requested: Option<Vec<ArmName>>) -> Result<Vec<ArmName>, ErrorMsg> {
    let mut arms = requested.unwrap_or_else(|| vec![ArmName::Right, ArmName::Left]);
    let mut seen = Vec::new();
    arms.retain(|a| if seen.contains(a) { false } else { seen.push(*a); true });
    if arms.is_empty() {
        return Err(ErrorMsg { code: ErrorCode::InvalidValue, message: "`arms` is empty; give \"right\", \"left\" or both".into() });
    }
    Ok(arms)
}

fn from_text(text: &str, arms: Option<Vec<ArmName>>, checks: Option<ChecksMode>) -> Result<CommandInput, ErrorMsg> {
    let parsed = parse_command(text).map_err(parse_error)?;
    Ok(CommandInput {
        target: TargetQuery::from_phrase(&parsed.target),
        arms: settle_arms(arms.or(parsed.arms))?,
        checks: checks.unwrap_or_default(),
    })
}

/// Decodes a command payload: a JSON object is a `CommandMsg`; anything else (plain text, or
/// a JSON string) is a natural-style sentence.
pub fn decode_command(bytes: &[u8], max_bytes: usize) -> Result<CommandInput, ErrorMsg> {
    check_size(bytes, max_bytes)?;
    let malformed = |message: String| ErrorMsg { code: ErrorCode::MalformedPayload, message };
    match serde_json::from_slice::<serde_json::Value>(bytes) {
        Ok(serde_json::Value::Object(_)) => {
            let command: CommandMsg = serde_json::from_slice(bytes).map_err(|e| {
                malformed(format!(
                    "the command object is not valid ({e}); send {{\"text\": \"grasp the cup\"}} or \
                     {{\"task\": \"grasp\", \"target\": {{\"label\": \"cup\"}}}}, optionally with \"arms\" and \"checks\""
                ))
            })?;
            match command {
                CommandMsg::Text(c) => from_text(&c.text, c.arms, c.checks),
                CommandMsg::Structured(c) => {
                    let target = TargetQuery::from_spec(&c.target);
                    if target.is_empty() {
                        return Err(ErrorMsg {
                            code: ErrorCode::EmptyCommand,
                            message: "the target names no id, label or attribute".into(),
                        });
                    }
                    Ok(CommandInput { target, arms: settle_arms(c.arms)?, checks: c.checks.unwrap_or_default() })
                }
            }
        }
        Ok(serde_json::Value::String(text)) => from_text(&text, None, None),
        _ => {
            let text = std::str::from_utf8(bytes).map_err(|e| malformed(format!("the command is not UTF-8 text: {e}")))?;
            from_text(text, None, None)
        }
    }
}

/// Resolves the command's target in `world` (ranking ambiguous matches with the backend).
pub fn plan_request(input: &CommandInput, world: &WorldMsg, backend: &dyn PlanningBackend) -> Result<PlanRequest, ErrorMsg> {
    let resolution = resolve_target(world, &input.target, |candidates| backend.rank_candidates(world, candidates, &input.arms))?;
    Ok(PlanRequest {
        target: resolution.target,
        alternatives: resolution.alternatives,
        arms: input.arms.clone(),
        checks: input.checks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_json_text_and_structured_payloads_decode() {
        let plain = decode_command(b"grasp the green bottle with the right hand", 1000).unwrap();
        assert_eq!(plain.arms, vec![ArmName::Right]);
        assert_eq!(plain.target.attributes.get("color").map(String::as_str), Some("green"));
        assert_eq!(plain.checks, ChecksMode::Full);
        let json_string = decode_command(br#""grasp the green bottle with the right hand""#, 1000).unwrap();
        assert_eq!(json_string, plain);
        let text = decode_command(br#"{"text": "grasp the green bottle", "arms": ["left"], "checks": "heuristic"}"#, 1000).unwrap();
        assert_eq!(text.arms, vec![ArmName::Left]);
        assert_eq!(text.checks, ChecksMode::Heuristic);
        let structured = decode_command(br#"{"task": "grasp", "target": {"id": "T"}}"#, 1000).unwrap();
        assert_eq!(structured.target.id.as_deref(), Some("T"));
        assert_eq!(structured.arms, vec![ArmName::Right, ArmName::Left]);
    }

    #[test]
    fn bad_payloads_get_their_codes() {
        let code = |b: &[u8]| decode_command(b, 100).unwrap_err().code;
        assert_eq!(code(b""), ErrorCode::EmptyCommand);
        assert_eq!(code(b"   "), ErrorCode::EmptyCommand);
        assert_eq!(code(b"throw the cup"), ErrorCode::UnknownVerb);
        assert_eq!(code(br#"{"text": 3}"#), ErrorCode::MalformedPayload);
        assert_eq!(code(br#"{"task": "throw", "target": {"id": "T"}}"#), ErrorCode::MalformedPayload);
        assert_eq!(code(br#"{"task": "grasp", "target": {}}"#), ErrorCode::EmptyCommand);
        assert_eq!(code(br#"{"text": "grasp T", "arms": []}"#), ErrorCode::InvalidValue);
        assert_eq!(code(&[0xff, 0xfe]), ErrorCode::MalformedPayload);
        assert_eq!(code(&[b'a'; 101]), ErrorCode::PayloadTooLarge);
        assert_eq!(code(b"42"), ErrorCode::UnknownVerb);
    }
}
