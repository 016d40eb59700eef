//! The natural-style command parser: "please grasp the green bottle with the right hand!" ->
//! task, target phrase, arms. Pure and small by design: a verb list, articles, politeness,
//! a hand phrase, and the rest is the target (its last word names the object by label or id,
//! the words before it are colours and other attributes). No grammar library covers this
//! closed, tiny command language better than a few lines of token matching.

use clearway_proto::{ArmName, Task};
use thiserror::Error;

/// The verbs (and verb phrases) the parser knows; all mean "grasp".
pub const KNOWN_VERBS: &[&str] =
    &["grasp", "grab", "pick up", "pick", "take", "get", "fetch", "bring me", "bring", "hand me", "lift"];

/// Colour words, read as the `color` attribute.
pub const COLOURS: &[&str] = &[
    "red", "green", "blue", "yellow", "orange", "purple", "violet", "pink", "brown", "black", "white", "grey",
    "gray", "cyan", "magenta", "silver", "gold", "beige", "transparent",
];

const ARTICLES: &[&str] = &["the", "a", "an", "this", "that", "my", "your", "some"];
const POLITE: &[&str] = &["please", "kindly", "pls", "now"];
const MODALS: &[&str] = &["could", "can", "would", "will"];
const PREPOSITIONS: &[&str] = &["with", "using", "by", "in"];

/// Why a sentence could not be parsed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ParseError {
    /// Nothing but spaces, punctuation or politeness.
    #[error("the command is empty; say what to grasp, e.g. \"grasp the green bottle\"")]
    Empty,
    /// The sentence starts with a verb the parser does not know.
    #[error("unknown verb {verb:?}; known verbs: {}", KNOWN_VERBS.join(", "))]
    UnknownVerb {
        /// The first word of the sentence.
        verb: String,
    },
    /// A verb without an object.
    #[error("{verb:?} needs an object, e.g. \"{verb} the green bottle\"")]
    NoTarget {
        /// The verb given.
        verb: String,
    },
}

/// The words that name the target.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TargetPhrase {
    /// The last word, as written: an object's label or id.
    pub noun: String,
    /// Colour words before it (lower case).
    pub colours: Vec<String>,
    /// Other words before it (lower case): attribute values or words of a label.
    pub modifiers: Vec<String>,
}

/// A parsed sentence.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParsedCommand {
    /// What to do.
    pub task: Task,
    /// Which object.
    pub target: TargetPhrase,
    /// The hand the sentence asks for, if it names one ("both hands" names both).
    pub arms: Option<Vec<ArmName>>,
}

fn tokenize(text: &str) -> Vec<String> {
    text.split(|c: char| c.is_whitespace() || c == ',' || c == ';')
        .map(|t| t.trim_matches(|c: char| !(c.is_alphanumeric() || c == '_' || c == '-')))
        .filter(|t| !t.is_empty())
        .map(str::to_owned)
        .collect()
}

fn arm_of(word: &str) -> Option<ArmName> {
    match word {
        "right" => Some(ArmName::Right),
        "left" => Some(ArmName::Left),
        _ => None,
    }
}

fn is_limb(word: &str) -> bool {
    matches!(word, "hand" | "arm" | "hands" | "arms")
}

/// Removes the hand phrase ("with the left hand", "using your right arm", "with both hands")
/// from `tokens` and returns the arms it names.
fn take_hand_phrase(tokens: &mut Vec<String>) -> Option<Vec<ArmName>> {
    let lower: Vec<String> = tokens.iter().map(|t| t.to_lowercase()).collect();
    for i in 0..lower.len() {
        let limb_follows = lower.get(i + 1).is_some_and(|w| is_limb(w));
        let arms = match lower[i].as_str() {
            w if arm_of(w).is_some() => {
                let after_preposition = i > 0
                    && (PREPOSITIONS.contains(&lower[i - 1].as_str())
                        || (i > 1 && ARTICLES.contains(&lower[i - 1].as_str()) && PREPOSITIONS.contains(&lower[i - 2].as_str())));
                if !(limb_follows || after_preposition) {
                    continue;
                }
                vec![arm_of(w)?]
            }
            "both" | "either" | "any" if limb_follows => vec![ArmName::Right, ArmName::Left],
            _ => continue,
        };
        let end = if limb_follows { i + 2 } else { i + 1 };
        let mut start = i;
        if start > 0 && ARTICLES.contains(&lower[start - 1].as_str()) {
            start -= 1;
        }
        if start > 0 && PREPOSITIONS.contains(&lower[start - 1].as_str()) {
            start -= 1;
        }
        tokens.drain(start..end);
        return Some(arms);
    }
    None
}

/// Parses one sentence; case-insensitive, punctuation and politeness ignored.
pub fn parse_command(text: &str) -> Result<ParsedCommand, ParseError> {
    let mut tokens = tokenize(text);
    let is = |t: &String, set: &[&str]| set.contains(&t.to_lowercase().as_str());
    // Politeness anywhere; "could you" / "can you" at the front; "for me" at the end.
    tokens.retain(|t| !is(t, POLITE));
    if tokens.len() >= 2 && is(&tokens[0], MODALS) && tokens[1].eq_ignore_ascii_case("you") {
        tokens.drain(0..2);
    }
    if tokens.len() >= 2
        && tokens[tokens.len() - 2].eq_ignore_ascii_case("for")
        && tokens[tokens.len() - 1].eq_ignore_ascii_case("me")
    {
        tokens.truncate(tokens.len() - 2);
    }
    if tokens.is_empty() {
        return Err(ParseError::Empty);
    }
    let arms = take_hand_phrase(&mut tokens);
    let first = tokens.first().map(|t| t.to_lowercase()).unwrap_or_default();
    let second = tokens.get(1).map(|t| t.to_lowercase()).unwrap_or_default();
    let two = format!("{first} {second}");
    let (verb, used) = if KNOWN_VERBS.contains(&two.as_str()) {
        (two, 2)
    } else if KNOWN_VERBS.contains(&first.as_str()) {
        (first, 1)
    } else if first.is_empty() {
        return Err(ParseError::Empty);
    } else {
        return Err(ParseError::UnknownVerb { verb: first });
    };
    tokens.drain(0..used);
    // "get me the cup", "pick the cup up".
    if tokens.first().is_some_and(|t| t.eq_ignore_ascii_case("me") || t.eq_ignore_ascii_case("us")) {
        tokens.remove(0);
    }
    if verb == "pick" && tokens.last().is_some_and(|t| t.eq_ignore_ascii_case("up")) {
        tokens.pop();
    }
    tokens.retain(|t| !is(t, ARTICLES));
    let Some(noun) = tokens.pop() else {
        return Err(ParseError::NoTarget { verb });
    };
    let (colours, modifiers): (Vec<String>, Vec<String>) =
        tokens.into_iter().map(|t| t.to_lowercase()).partition(|t| COLOURS.contains(&t.as_str()));
    Ok(ParsedCommand { task: Task::Grasp, target: TargetPhrase { noun, colours, modifiers }, arms })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn target(text: &str) -> TargetPhrase {
        parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}")).target
    }

    fn phrase(noun: &str, colours: &[&str], modifiers: &[&str]) -> TargetPhrase {
        TargetPhrase {
            noun: noun.into(),
            colours: colours.iter().map(|s| s.to_string()).collect(),
            modifiers: modifiers.iter().map(|s| s.to_string()).collect(),
        }
    }

    #[test]
    fn every_known_verb_parses() {
        for verb in KNOWN_VERBS {
            let parsed = parse_command(&format!("{verb} the cup")).unwrap();
            assert_eq!(parsed.task, Task::Grasp);
            assert_eq!(parsed.target, phrase("cup", &[], &[]), "{verb}");
            assert_eq!(parsed.arms, None);
        }
        assert_eq!(target("pick the cup up"), phrase("cup", &[], &[]));
        assert_eq!(target("get me the cup"), phrase("cup", &[], &[]));
    }

    #[test]
    fn articles_are_dropped() {
        for text in ["grasp the cup", "grasp a cup", "grasp an cup", "grasp that cup", "grasp cup", "grasp this cup"] {
            assert_eq!(target(text), phrase("cup", &[], &[]), "{text}");
        }
    }

    #[test]
    fn colours_and_other_attributes() {
        assert_eq!(target("grasp the green bottle"), phrase("bottle", &["green"], &[]));
        assert_eq!(target("take the small red glass"), phrase("glass", &["red"], &["small"]));
        assert_eq!(target("fetch the Blue plastic Cup"), phrase("Cup", &["blue"], &["plastic"]));
        assert_eq!(target("grasp the red object"), phrase("object", &["red"], &[]));
    }

    #[test]
    fn object_ids_keep_their_case() {
        assert_eq!(target("grasp T"), phrase("T", &[], &[]));
        assert_eq!(target("pick up cup_3"), phrase("cup_3", &[], &[]));
        assert_eq!(target("grab object 1"), phrase("1", &[], &["object"]));
        assert_eq!(target("grasp box-7."), phrase("box-7", &[], &[]));
    }

    #[test]
    fn hand_phrases_pick_the_arm() {
        let cases = [
            ("grasp the green bottle with the right hand", Some(vec![ArmName::Right])),
            ("grasp the green bottle with the left arm", Some(vec![ArmName::Left])),
            ("grasp the bottle using your left hand", Some(vec![ArmName::Left])),
            ("with the right hand, grasp the bottle", Some(vec![ArmName::Right])),
            ("grasp the bottle with right", Some(vec![ArmName::Right])),
            ("grasp the bottle left hand", Some(vec![ArmName::Left])),
            ("grasp the bottle with both hands", Some(vec![ArmName::Right, ArmName::Left])),
            ("grasp the bottle with either arm", Some(vec![ArmName::Right, ArmName::Left])),
            ("grasp the bottle", None),
        ];
        for (text, arms) in cases {
            let parsed = parse_command(text).unwrap();
            assert_eq!(parsed.arms, arms, "{text}");
            assert_eq!(parsed.target, phrase("bottle", if text.contains("green") { &["green"] } else { &[] }, &[]), "{text}");
        }
        // "left" as an attribute of the object, not a hand.
        assert_eq!(target("grasp the left cup"), phrase("cup", &[], &["left"]));
    }

    #[test]
    fn please_punctuation_and_case_are_ignored() {
        let expected = parse_command("grasp the green bottle with the right hand").unwrap();
        for text in [
            "Please grasp the green bottle with the right hand.",
            "GRASP THE GREEN BOTTLE WITH THE RIGHT HAND!",
            "could you grasp the green bottle with the right hand, please?",
            "  grasp   the green bottle, with the right hand ... ",
            "Can you grasp the green bottle with the right hand for me?",
            "kindly grasp the \"green\" bottle with the right hand!!",
        ] {
            let parsed = parse_command(text).unwrap();
            assert_eq!(parsed.arms, expected.arms, "{text}");
            assert_eq!(parsed.target.colours, expected.target.colours, "{text}");
            assert_eq!(parsed.target.noun.to_lowercase(), "bottle", "{text}");
        }
    }

    #[test]
    fn unknown_verbs_list_the_known_ones() {
        let err = parse_command("throw the cup").unwrap_err();
        assert_eq!(err, ParseError::UnknownVerb { verb: "throw".into() });
        let message = err.to_string();
        for verb in KNOWN_VERBS {
            assert!(message.contains(verb), "{message}");
        }
        assert_eq!(parse_command("Please DANCE").unwrap_err(), ParseError::UnknownVerb { verb: "dance".into() });
    }

    #[test]
    fn empty_and_objectless_commands_are_errors() {
        for text in ["", "   ", "?!.", "please", "please."] {
            assert_eq!(parse_command(text).unwrap_err(), ParseError::Empty, "{text:?}");
        }
        assert_eq!(parse_command("grasp").unwrap_err(), ParseError::NoTarget { verb: "grasp".into() });
        assert_eq!(parse_command("pick up the").unwrap_err(), ParseError::NoTarget { verb: "pick up".into() });
        assert_eq!(parse_command("with the left hand").unwrap_err(), ParseError::Empty);
    }
}
