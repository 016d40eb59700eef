//! From a `command` payload to a `PlanRequest`: natural-style text or JSON, parsed, the
//! arms and checks settled, the target resolved against a world snapshot.

use std::sync::Arc;

use clearway_proto::{ArmName, ChecksMode, ErrorCode, ErrorMsg, StructuredCommand, TextCommand, WorldMsg};

use super::backend::PlanningBackend;
use super::categories::Kinds;
use super::parser::{parse_command, ParseError};
use super::payload::check_size;
use super::resolve::{in_hand, is_movable, objects_still_fitting, resolve_target, TargetQuery};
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
    /// The answer when the target names no object, because the sentence joined several
    /// objects with "and" or "or" ([`ParsedCommand::several`](super::parser::ParsedCommand::several)).
    pub several: Option<ErrorMsg>,
}

fn parse_error(e: ParseError) -> ErrorMsg {
    ErrorMsg { code: e.code(), message: e.to_string() }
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

/// The arms of a text command that also has an `arms` field: the text's hand, which must be
/// one the field allows ("with the left hand" and `["right", "left"]` is the left arm), or
/// whichever is given.
fn text_and_field_arms(text: Option<Vec<ArmName>>, field: Option<Vec<ArmName>>) -> Result<Option<Vec<ArmName>>, ErrorMsg> {
    match (text, field) {
        (Some(said), Some(allowed)) => {
            if said.iter().all(|a| allowed.contains(a)) {
                Ok(Some(said))
            } else {
                let names = |arms: &[ArmName]| arms.iter().map(|a| format!("{:?}", a.as_str())).collect::<Vec<_>>().join(", ");
                Err(ErrorMsg {
                    code: ErrorCode::InvalidValue,
                    message: format!(
                        "the text asks for the {} hand, but \"arms\" allows only [{}]; leave out one of the two, or make them agree",
                        said.iter().map(|a| a.as_str()).collect::<Vec<_>>().join(" or the "),
                        names(&allowed)
                    ),
                })
            }
        }
        (said, allowed) => Ok(said.or(allowed)),
    }
}

/// Refuses blank fields of a structured target (`{"id": ""}`, a label of spaces, an
/// attribute without a name or value): they name nothing, and an empty id would otherwise
/// be looked up as one.
fn check_target_fields(spec: &clearway_proto::TargetSpec) -> Result<(), ErrorMsg> {
    let blank = |s: &str| s.trim().is_empty();
    let field = if spec.id.as_deref().is_some_and(blank) {
        Some("the target's \"id\"".to_owned())
    } else if spec.label.as_deref().is_some_and(blank) {
        Some("the target's \"label\"".to_owned())
    } else if spec.kind.as_deref().is_some_and(blank) {
        Some("the target's \"kind\"".to_owned())
    } else {
        spec.attributes.iter().find(|(k, v)| blank(k) || blank(v)).map(|(k, v)| format!("the target's attribute {k:?}: {v:?}"))
    };
    match field {
        Some(field) => Err(ErrorMsg { code: ErrorCode::InvalidValue, message: format!("{field} is blank; give a value or leave it out") }),
        // The other objects of its place, and the objects not meant, are targets too.
        None => {
            let others = spec.place.iter().flat_map(|p| p.of.as_deref().into_iter().chain(p.and.as_deref()));
            others.chain(&spec.except).try_for_each(check_target_fields)
        }
    }
}

fn from_text(text: &str, arms: Option<Vec<ArmName>>, checks: Option<ChecksMode>, kinds: &Arc<Kinds>) -> Result<CommandInput, ErrorMsg> {
    let parsed = parse_command(text).map_err(parse_error)?;
    Ok(CommandInput {
        target: TargetQuery::from_command(&parsed, kinds),
        arms: settle_arms(text_and_field_arms(parsed.arms, arms)?)?,
        checks: checks.unwrap_or_default(),
        several: parsed.several.map(parse_error),
    })
}

/// Decodes a command payload: a JSON object is a `CommandMsg`; anything else (plain text, or
/// a JSON string) is a natural-style sentence.
///
/// A payload whose first non-blank character is `{` is meant as JSON, so it must be a valid
/// JSON object: broken JSON is refused with serde's line and column instead of being read as
/// a sentence. The form is chosen by its key (`task` for a structured command, else `text`),
/// so that an error names the field of that form that is wrong. Kinds of object are read
/// with `kinds` (the built-in ones and the config's).
pub fn decode_command(bytes: &[u8], max_bytes: usize, kinds: &Arc<Kinds>) -> Result<CommandInput, ErrorMsg> {
    check_size(bytes, max_bytes)?;
    let malformed = |message: String| ErrorMsg { code: ErrorCode::MalformedPayload, message };
    const FORMS: &str = "send {\"text\": \"grasp the cup\"} or {\"task\": \"grasp\", \"target\": {\"label\": \"cup\"}}, \
                         optionally with \"arms\" ([\"right\", \"left\"]) and \"checks\" (\"full\" or \"heuristic\")";
    // A byte-order mark some editors put first is no part of the command.
    let bytes = bytes.strip_prefix("\u{FEFF}".as_bytes()).unwrap_or(bytes);
    let first = bytes.iter().find(|b| !b.is_ascii_whitespace());
    let meant_as_object = first == Some(&b'{');
    match serde_json::from_slice::<serde_json::Value>(bytes) {
        Ok(serde_json::Value::Object(fields)) => {
            check_field_types(&fields).map_err(|e| malformed(format!("{e}; {FORMS}")))?;
            if fields.contains_key("task") {
                let c: StructuredCommand = serde_json::from_slice(bytes)
                    .map_err(|e| malformed(format!("the structured command is not valid: {e}; {FORMS}")))?;
                check_target_fields(&c.target)?;
                let target = TargetQuery::from_spec_with(&c.target, kinds)?;
                if target.is_empty() {
                    return Err(ErrorMsg { code: ErrorCode::EmptyCommand, message: "the target names no id, label, attribute or place".into() });
                }
                Ok(CommandInput { target, arms: settle_arms(c.arms)?, checks: c.checks.unwrap_or_default(), several: None })
            } else if fields.contains_key("text") {
                let c: TextCommand =
                    serde_json::from_slice(bytes).map_err(|e| malformed(format!("the text command is not valid: {e}; {FORMS}")))?;
                from_text(&c.text, c.arms, c.checks, kinds)
            } else {
                let keys: Vec<&str> = fields.keys().map(String::as_str).collect();
                Err(malformed(format!("a command object needs a \"text\" or a \"task\" field (it has {keys:?}); {FORMS}")))
            }
        }
        Err(e) if meant_as_object => Err(malformed(format!("the command starts like a JSON object but is not valid JSON: {e}; {FORMS}"))),
        Ok(serde_json::Value::Array(_)) => Err(malformed(format!("a command is text or a JSON object, not a JSON array; {FORMS}"))),
        Ok(serde_json::Value::String(text)) => from_text(&text, None, None, kinds),
        _ => {
            let text = std::str::from_utf8(bytes).map_err(|e| malformed(format!("the command is not UTF-8 text: {e}")))?;
            from_text(text, None, None, kinds)
        }
    }
}

/// The JSON type each command field must have, checked before serde so that the error
/// names the field (serde names the type it expected, at a column).
fn check_field_types(fields: &serde_json::Map<String, serde_json::Value>) -> Result<(), String> {
    use serde_json::Value;
    let strings = |v: &Value| v.as_array().is_some_and(|a| a.iter().all(Value::is_string));
    // (field, the type it must have, the test of that type)
    type Rule<'a> = (&'a str, &'a str, &'a dyn Fn(&Value) -> bool);
    let rules: [Rule; 5] = [
        ("text", "a string", &Value::is_string),
        ("task", "a string (\"grasp\")", &Value::is_string),
        ("target", "an object ({\"id\": ...} or {\"label\": ..., \"attributes\": {...}})", &Value::is_object),
        ("arms", "a list of \"right\" and \"left\"", &strings),
        ("checks", "\"full\" or \"heuristic\"", &Value::is_string),
    ];
    // `arms` and `checks` are optional: null means "not given", as the schema says.
    let nullable = |name: &str, v: &Value| v.is_null() && matches!(name, "arms" | "checks");
    for (name, expected, fits) in rules {
        if let Some(value) = fields.get(name).filter(|v| !fits(v) && !nullable(name, v)) {
            let mut shown = value.to_string();
            if shown.chars().count() > 40 {
                shown = shown.chars().take(40).collect::<String>() + "...";
            }
            return Err(format!("the command's \"{name}\" must be {expected}, not {shown}"));
        }
    }
    Ok(())
}

/// The allowed arms whose hand is empty in `world`: a hand that holds an object cannot
/// grasp another, nor move obstacles, until perception sees its object back on the table.
pub fn free_arms(arms: &[ArmName], world: &WorldMsg) -> Result<Vec<ArmName>, ErrorMsg> {
    let holding = |arm: ArmName| world.held.iter().find(|h| h.arm == arm).map(|h| h.object.id.as_str());
    let free: Vec<ArmName> = arms.iter().copied().filter(|&a| holding(a).is_none()).collect();
    if free.is_empty() {
        let held: Vec<String> = arms
            .iter()
            .filter_map(|&a| holding(a).map(|id| format!("the {} hand holds {id:?}", a.as_str())))
            .collect();
        return Err(ErrorMsg {
            code: ErrorCode::HandOccupied,
            message: format!(
                "no free hand for this command: {}; a hand is emptied when perception reports its object on the table again, or deletes it",
                held.join(" and ")
            ),
        });
    }
    Ok(free)
}

/// The arms that plans being executed still need, each with the id of such a plan.
pub type BusyArms = Vec<(ArmName, String)>;

/// The allowed arms that are free ([`free_arms`]) and not needed by a plan being executed:
/// a plan for such an arm could not start until that plan is over, and its world would have
/// changed by then. When every free arm is busy, the command is refused.
pub fn available_arms(arms: &[ArmName], world: &WorldMsg, busy: &[(ArmName, String)]) -> Result<Vec<ArmName>, ErrorMsg> {
    let free = free_arms(arms, world)?;
    let busy_with = |arm: ArmName| busy.iter().find(|(a, _)| *a == arm).map(|(_, plan)| plan.as_str());
    let available: Vec<ArmName> = free.iter().copied().filter(|&a| busy_with(a).is_none()).collect();
    if available.is_empty() {
        let taken: Vec<String> =
            free.iter().filter_map(|&a| busy_with(a).map(|plan| format!("the {} arm is executing plan {plan}", a.as_str()))).collect();
        return Err(ErrorMsg {
            code: ErrorCode::HandOccupied,
            message: format!("no free arm for this command: {}; send it again when that is done or failed", taken.join(" and ")),
        });
    }
    Ok(available)
}

/// Resolves the command's target in `world` (ranking ambiguous matches with the backend),
/// with the arms narrowed to those whose hand is empty and that no executing plan needs.
pub fn plan_request(input: &CommandInput, world: &WorldMsg, busy: &[(ArmName, String)], backend: &dyn PlanningBackend) -> Result<PlanRequest, ErrorMsg> {
    let arms = available_arms(&input.arms, world, busy)?;
    let resolution = resolve_target(world, &input.target, |candidates| backend.rank_candidates(world, candidates, &arms))
        .map_err(|e| match &input.several {
            Some(several) if e.code == ErrorCode::UnknownTarget => several.clone(),
            _ => e,
        })?;
    Ok(PlanRequest {
        target: resolution.target,
        alternatives: resolution.alternatives,
        arms,
        checks: input.checks,
        words: input.target.clone(),
    })
}

/// The request of a plan being replaced, brought up to the current `world`: only free hands
/// that no executing plan needs take part, and the target must still fit the command's words (but for a place said in
/// them: see [`objects_still_fitting`]). A target that left the
/// table, that no longer fits them (perception now calls the green bottle red), or that is
/// fixed in place now, gives way to the most accessible movable object that does fit; when
/// none does, the replan is refused. Alternatives that left, stopped fitting or became fixed
/// are dropped.
pub fn refresh_request(request: &PlanRequest, world: &WorldMsg, busy: &[(ArmName, String)], backend: &dyn PlanningBackend) -> Result<PlanRequest, ErrorMsg> {
    let arms = available_arms(&request.arms, world, busy)?;
    let fitting = objects_still_fitting(world, &request.words);
    if fitting.contains(&request.target) && is_movable(world, &request.target) {
        let mut refreshed = PlanRequest { arms, ..request.clone() };
        refreshed.alternatives.retain(|id| fitting.contains(id) && is_movable(world, id));
        return Ok(refreshed);
    }
    let why = if fitting.contains(&request.target) {
        format!("{:?} is fixed in place now (movable: false)", request.target)
    } else if world.objects.iter().any(|o| o.id == request.target) {
        format!("{:?} no longer fits \"{}\"", request.target, request.words)
    } else {
        in_hand(world, &request.target).unwrap_or_else(|| format!("{:?} is no longer on the table", request.target))
    };
    let resolution = resolve_target(world, &request.words, |candidates| backend.rank_candidates(world, candidates, &arms))
        .map_err(|e| ErrorMsg { code: e.code, message: format!("{why}, and {}", e.message) })?;
    Ok(PlanRequest { target: resolution.target, alternatives: resolution.alternatives, arms, ..request.clone() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_json_text_and_structured_payloads_decode() {
        let plain = decode_command(b"grasp the green bottle with the right hand", 1000, &Kinds::built_in()).unwrap();
        assert_eq!(plain.arms, vec![ArmName::Right]);
        assert_eq!(plain.target.attributes.get("color").map(String::as_str), Some("green"));
        assert_eq!(plain.checks, ChecksMode::Full);
        let json_string = decode_command(br#""grasp the green bottle with the right hand""#, 1000, &Kinds::built_in()).unwrap();
        assert_eq!(json_string, plain);
        let text = decode_command(br#"{"text": "grasp the green bottle", "arms": ["left"], "checks": "heuristic"}"#, 1000, &Kinds::built_in()).unwrap();
        assert_eq!(text.arms, vec![ArmName::Left]);
        assert_eq!(text.checks, ChecksMode::Heuristic);
        let structured = decode_command(br#"{"task": "grasp", "target": {"id": "T"}}"#, 1000, &Kinds::built_in()).unwrap();
        assert_eq!(structured.target.id.as_deref(), Some("T"));
        assert_eq!(structured.arms, vec![ArmName::Right, ArmName::Left]);
    }

    #[test]
    fn a_hand_in_the_text_must_be_one_the_arms_field_allows() {
        let arms = |b: &[u8]| decode_command(b, 1000, &Kinds::built_in()).map(|c| c.arms);
        assert_eq!(arms(br#"{"text": "grasp T with the left hand", "arms": ["right", "left"]}"#), Ok(vec![ArmName::Left]));
        assert_eq!(arms(br#"{"text": "grasp T with the left hand", "arms": ["left"]}"#), Ok(vec![ArmName::Left]));
        assert_eq!(arms(br#"{"text": "grasp T", "arms": ["left"]}"#), Ok(vec![ArmName::Left]));
        let err = arms(br#"{"text": "grasp T with the left hand", "arms": ["right"]}"#).unwrap_err();
        assert_eq!(err.code, ErrorCode::InvalidValue);
        assert!(err.message.contains("the text asks for the left hand, but \"arms\" allows only [\"right\"]"), "{}", err.message);
        let both = arms(br#"{"text": "grasp T with either hand", "arms": ["right"]}"#).unwrap_err();
        assert!(both.message.contains("asks for the right or the left hand"), "{}", both.message);
    }

    #[test]
    fn blank_structured_target_fields_are_refused() {
        for (payload, field) in [
            (&br#"{"task": "grasp", "target": {"id": ""}}"#[..], "the target's \"id\" is blank"),
            (br#"{"task": "grasp", "target": {"id": "T", "label": "  "}}"#, "the target's \"label\" is blank"),
            (br#"{"task": "grasp", "target": {"label": "cup", "attributes": {"color": ""}}}"#, "the target's attribute \"color\": \"\" is blank"),
            (br#"{"task": "grasp", "target": {"attributes": {" ": "red"}}}"#, "the target's attribute \" \": \"red\" is blank"),
            (br#"{"task": "grasp", "target": {"kind": " "}}"#, "the target's \"kind\" is blank"),
            (br#"{"task": "grasp", "target": {"label": "cup", "except": [{"label": ""}]}}"#, "the target's \"label\" is blank"),
            (br#"{"task": "grasp", "target": {"label": "cup", "place": {"relation": "between", "of": {"label": "jar"}, "and": {"id": ""}}}}"#, "the target's \"id\" is blank"),
        ] {
            let err = decode_command(payload, 1000, &Kinds::built_in()).unwrap_err();
            assert_eq!(err.code, ErrorCode::InvalidValue);
            assert!(err.message.contains(field), "{}", err.message);
        }
    }

    #[test]
    fn bad_payloads_get_their_codes() {
        let code = |b: &[u8]| decode_command(b, 100, &Kinds::built_in()).unwrap_err().code;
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
        assert_eq!(code(br#"["grasp", "T"]"#), ErrorCode::MalformedPayload);
        let bom = decode_command("\u{FEFF}{\"text\": \"grasp the green bottle\", \"arms\": [\"left\"]}".as_bytes(), 1000, &Kinds::built_in()).unwrap();
        assert_eq!(bom.arms, vec![ArmName::Left]);
    }

    #[test]
    fn broken_json_is_refused_and_errors_name_the_field() {
        let err = |b: &[u8]| decode_command(b, 1000, &Kinds::built_in()).unwrap_err();
        for broken in [&br#"{"text": "grasp the green bottle",}"#[..], br#"{"text": "grasp T" "arms": ["left"]}"#, b"{'text': 'grasp T'}", b"{grasp T}", br#"  {"task": "grasp", "#] {
            let e = err(broken);
            assert_eq!(e.code, ErrorCode::MalformedPayload, "{}", String::from_utf8_lossy(broken));
            assert!(e.message.contains("not valid JSON") && e.message.contains("column"), "{}", e.message);
        }
        let e = err(br#"{"text": "grasp T", "arms": ["Left"]}"#);
        assert_eq!(e.code, ErrorCode::MalformedPayload);
        assert!(e.message.contains("text command") && e.message.contains("unknown variant `Left`"), "{}", e.message);
        let nulls = decode_command(br#"{"text": "grasp T", "arms": null, "checks": null}"#, 1000, &Kinds::built_in()).unwrap();
        assert_eq!(nulls, decode_command(br#"{"text": "grasp T"}"#, 1000, &Kinds::built_in()).unwrap(), "null is \"not given\"");
        assert!(err(br#"{"text": null}"#).message.contains("\"text\" must be a string"));
        let e = err(br#"{"text": "grasp T", "checks": 1}"#);
        assert!(e.message.contains(r#"the command's "checks" must be "full" or "heuristic", not 1"#), "{}", e.message);
        let e = err(br#"{"text": "grasp T", "arms": "left"}"#);
        assert!(e.message.contains(r#""arms" must be a list of "right" and "left", not "left""#), "{}", e.message);
        let e = err(br#"{"task": "grasp", "target": "T"}"#);
        assert!(e.message.contains(r#""target" must be an object"#), "{}", e.message);
        let e = err(br#"{"task": "Grasp", "target": {"id": "T"}}"#);
        assert!(e.message.contains("structured command") && e.message.contains("unknown variant `Grasp`"), "{}", e.message);
        let e = err(br#"{"task": "grasp"}"#);
        assert!(e.message.contains("missing field `target`"), "{}", e.message);
        let e = err(br#"{"target": {"id": "T"}}"#);
        assert!(e.message.contains(r#"needs a "text" or a "task" field (it has ["target"])"#), "{}", e.message);
    }

    #[test]
    fn a_hand_that_holds_an_object_takes_no_part_in_the_plan() {
        use clearway_proto::{HeldMsg, ObjectMsg};
        let object = |id: &str| -> ObjectMsg {
            let wire = serde_json::json!({"id": id, "label": "cup", "position": [0.6, 0.0, 0.0],
                                          "shape": {"type": "cylinder", "radius": 0.03, "height": 0.1}});
            serde_json::from_value(wire).unwrap()
        };
        let mut world = WorldMsg {
            robot: "justin".into(),
            revision: 3,
            table: crate::service::world_model::default_table(),
            objects: vec![object("a")],
            held: vec![HeldMsg { arm: ArmName::Right, object: object("T"), hold: None }],
        };
        let both = [ArmName::Right, ArmName::Left];
        assert_eq!(free_arms(&both, &world).unwrap(), vec![ArmName::Left]);
        let e = free_arms(&[ArmName::Right], &world).unwrap_err();
        assert_eq!(e.code, ErrorCode::HandOccupied);
        assert!(e.message.contains("the right hand holds \"T\""), "{}", e.message);
        world.held.push(HeldMsg { arm: ArmName::Left, object: object("U"), hold: None });
        let e = free_arms(&both, &world).unwrap_err();
        assert!(e.message.contains("the right hand holds \"T\" and the left hand holds \"U\""), "{}", e.message);
        world.held.clear();
        assert_eq!(free_arms(&both, &world).unwrap(), both.to_vec());
        // An arm that an executing plan needs takes no part; with none left, the command is refused.
        let busy = vec![(ArmName::Right, "p-7".to_owned())];
        assert_eq!(available_arms(&both, &world, &busy).unwrap(), vec![ArmName::Left]);
        let e = available_arms(&[ArmName::Right], &world, &busy).unwrap_err();
        assert_eq!(e.code, ErrorCode::HandOccupied);
        assert!(e.message.contains("the right arm is executing plan p-7"), "{}", e.message);
    }
}
