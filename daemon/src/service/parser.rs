//! The natural-style command parser: "please grasp the green bottle with the right hand!" ->
//! task, target phrase, arms. Pure and small by design: a verb list, articles, politeness,
//! a hand phrase, and the rest is the target (its last word names the object by label or id,
//! the words before it are colours and other attributes). No grammar library covers this
//! closed, tiny command language better than a few lines of token matching.
//!
//! Around the command, a wish is read as one ("I want the cup" is "get the cup", "I'd like
//! you to grasp the cup" is "grasp the cup"), and thanks and manner words ("quickly",
//! "carefully") are dropped; so is "from the table" after the object, where every object
//! stands. A partitive picks one of the objects it says ("one of the cups", "the biggest of
//! the mugs"), and an id said aloud ("cup 3") is matched by the resolver.
//!
//! A hand phrase is a preposition and a hand ("with the left arm", "using both hands"); a
//! side and a limb without one ("grasp the bottle left hand") is a hand only where it stands
//! apart from the object, so "grasp the left arm" and "grasp the one arm bandit" name objects.
//! "and lift it" (or "then lift it up") after the object is part of the grasp, which ends with
//! the object lifted; any other action after it ("and put it on the shelf") is refused
//! (see [`follow_up`](super::follow_up)).
//!
//! A target given in quotes (`grasp "the"`, `grasp 'cup 3' with the left hand`) is an object
//! id, matched exactly, case and all: the way to name an object whose id is a word the parser
//! drops or reads otherwise (`the`, `a`, `me`, `please`, `it`). Quotes around some words of a
//! longer target (`grasp the "green" bottle`) are ignored.

use clearway_proto::{ArmName, ErrorCode, Task};

use super::categories::PURPOSES;
use super::follow_up::{take_follow_up, FollowUp};
use super::request_words::{
    negation_before_the_verb, retraction_at_the_end, run_at, spoken_lower, take_correction, take_exceptions, without_closing_courtesy,
    without_ease_or_pointing, without_naming, without_request_frame,
};
use super::place_words::{picks_last, picks_one_of, split_place, split_second_place, split_two_adjectives, ExtremeMeasure, Place, SecondPlace};
use super::validate::is_invisible;
use thiserror::Error;

/// The verbs (and verb phrases) the parser knows; all mean "grasp".
pub const KNOWN_VERBS: &[&str] = &[
    "grasp", "grab", "pick up", "pick", "take", "get", "fetch", "bring me", "bring", "hand me", "give me", "pass me", "lift", "hold",
    "seize", "retrieve", "collect",
];

/// Colour words, read as the `color` attribute.
pub const COLOURS: &[&str] = &[
    "red", "green", "blue", "yellow", "orange", "purple", "violet", "pink", "brown", "black", "white", "grey",
    "gray", "cyan", "magenta", "silver", "gold", "beige", "transparent",
];

/// Words before a noun that name nothing, dropped from the target. "The only cup", "a random
/// cup" and "whichever cup" pick as "the cup" does: the most accessible one when several fit
/// (the others named), the same one every time for the same world.
pub(crate) const ARTICLES: &[&str] =
    &["the", "a", "an", "this", "that", "my", "your", "some", "any", "only", "single", "lone", "sole", "random", "arbitrary", "whichever"];

/// Politeness and thanks, dropped wherever they stand ("thank you" too, see `parse_tokens`).
const POLITE: &[&str] = &["please", "kindly", "pls", "now", "thanks", "thx", "cheers"];
/// How to move, which the plan does not take: dropped wherever they stand. The executor
/// decides speeds; a grasp is planned the one way.
const MANNER: &[&str] = &["quickly", "carefully", "gently", "slowly", "safely", "gingerly", "again"];
const MODALS: &[&str] = &["could", "can", "would", "will"];
/// Sounds of hesitation, dropped anywhere: "grasp the, uh, green bottle".
const HESITATIONS: &[&str] = &["um", "uh", "uhm", "umm", "er", "erm", "hmm", "ehm"];
/// Words that open what is said before the command, dropped at the start: "okay, now grasp
/// the cup", "so grasp the cup", "actually, grasp the jar".
const OPENERS: &[&str] = &["ok", "okay", "alright", "so", "well", "hey", "oh", "actually", "and"];
/// Words before a hand phrase: "with the left hand", "use the right arm (to grasp ...)".
pub(crate) const PREPOSITIONS: &[&str] = &["with", "using", "use", "by", "in"];
/// Words that may stand before a hand besides the articles: "with its left arm".
const POSSESSIVES: &[&str] = &["its", "his", "her", "their", "our"];
/// Words that name both arms as allowed when a limb follows: "with both hands", "with one arm".
const ANY_ARM: &[&str] = &["both", "either", "any", "one", "two"];
/// Words that name a limb the robot has.
const LIMBS: &[&str] = &["hand", "hands", "arm", "arms", "gripper", "grippers"];
/// Words that name a limb the robot lacks: a hand phrase with one is refused, not guessed.
const UNKNOWN_LIMBS: &[&str] = &["foot", "feet", "leg", "legs", "toe", "toes", "paw", "paws"];
/// Words before a limb that leave the hand to the planner: "with a free hand" (whichever is
/// free, which the daemon knows), "with the nearest arm", "with the best hand" (the planner
/// takes the arm that reaches the object best, as for "either hand").
const FREE_WORDS: &[&str] = &["free", "spare", "empty", "available", "nearest", "closest", "nearer", "closer", "best", "better", "suitable"];
/// Words that join two hands of one hand phrase: "with the left and the right hand".
const HAND_CONJUNCTIONS: &[&str] = &["and", "or"];
/// What a hand phrase may say, for error messages.
const HAND_EXAMPLES: &str = "\"with the right hand\", \"with the left arm\" or \"with both hands\"";

/// Why a sentence could not be parsed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ParseError {
    /// Nothing but spaces, punctuation or politeness.
    #[error("the command is empty; say what to grasp, e.g. \"grasp the green bottle\"")]
    Empty,
    /// The sentence starts with a verb the parser does not know.
    #[error("unknown verb {verb:?}{}; known verbs: {}", verb_slip(.verb), KNOWN_VERBS.join(", "))]
    UnknownVerb {
        /// The first word of the sentence.
        verb: String,
    },
    /// An object without a verb ("the green bottle", "bottle_1 please"): what to do with it is
    /// not said, and a robot does not guess it.
    #[error("the command names an object, {object:?}, but no verb; say what to do with it, e.g. \"grasp {object}\"; known verbs: {}", KNOWN_VERBS.join(", "))]
    NoVerb {
        /// The words as said, the object's.
        object: String,
    },
    /// "don't grasp the cup", "never take the mug": a command not to act. Nothing is planned,
    /// and the answer says how to stop what runs.
    #[error("the command says not to act ({said:?}), so there is nothing to plan; to stop a plan that waits or runs, cancel it (a put or get on plans/{{plan_id}}/cancel)")]
    Negated {
        /// The negation as written.
        said: String,
    },
    /// "grasp the cup, never mind": a command that takes itself back. Nothing is planned.
    #[error("the command takes itself back ({said:?}), so nothing is planned; send the command that is meant")]
    Retracted {
        /// The retraction as written.
        said: String,
    },
    /// A verb without an object.
    #[error("{verb:?} needs an object, e.g. \"{verb} the green bottle\"")]
    NoTarget {
        /// The verb given.
        verb: String,
    },
    /// A hand phrase that names no arm the robot has ("with the middle hand", "with the left
    /// foot"): refused rather than read as part of the target or guessed.
    #[error("the hand phrase {phrase:?} names no hand the robot has; it has a right and a left arm, so say {HAND_EXAMPLES}")]
    UnknownHand {
        /// The hand phrase as written.
        phrase: String,
    },
    /// "with the left hand ... with the right arm": two hand phrases that name different
    /// arms. Hands joined by "and" or "or" in one phrase allow both; separate phrases that
    /// disagree are a contradiction, refused rather than read as "either hand".
    #[error("the command names two different hands, {first:?} and {second:?}; say one hand, or \"with either hand\"")]
    ConflictingHands {
        /// The first hand phrase as written.
        first: String,
        /// The first phrase after it that names other arms.
        second: String,
    },
    /// "grasp the red can and the green bottle": one command plans one grasp.
    #[error(
        "a command grasps one object, but this one names {} objects: {}; send one command for each: {}",
        .phrases.len(), quoted_list(.phrases.iter().cloned(), "and"), quoted_list(.phrases.iter().map(|p| format!("{verb} {p}")), "and")
    )]
    SeveralTargets {
        /// The verb given, for the suggested commands.
        verb: String,
        /// The object phrases as written, in order.
        phrases: Vec<String>,
    },
    /// "grasp all the cups", "grasp two cups", "grasp every jar": a count or "all" of a kind
    /// of object; one command plans one grasp.
    #[error(
        "a command grasps one object, but {phrase:?} asks for more than one; say which one (\"{verb} the {} on the left\"), or \"{verb} {}\" to let the robot choose",
        singular_said(.phrase), with_article(&singular_said(.phrase))
    )]
    SeveralOfAKind {
        /// The verb given, for the suggested commands.
        verb: String,
        /// The object phrase as written ("all the cups").
        phrase: String,
    },
    /// "grasp the jar or", "grasp and the mug": a conjunction with no object on one side, as
    /// a speech transcript cut off mid-sentence leaves it. What was cut off may have changed
    /// the command, so it is refused rather than planned for the words that came through.
    #[error("the command has {conjunction:?} with no object {side} it: it looks cut off; send the whole command")]
    DanglingConjunction {
        /// The conjunction as written.
        conjunction: String,
        /// "after" or "before".
        side: &'static str,
    },
    /// "grasp the jar or the mug": a choice the command leaves to the robot. Which of the two
    /// a person would rather have is not the robot's to guess (the most accessible one may be
    /// the one they did not want), so the choice is handed back.
    #[error(
        "a command grasps one object, but this one offers a choice of {}: {}; say which one: {}",
        .phrases.len(), quoted_list(.phrases.iter().cloned(), "or"), quoted_list(.phrases.iter().map(|p| format!("{verb} {p}")), "or")
    )]
    AlternativeTargets {
        /// The verb given, for the suggested commands.
        verb: String,
        /// The object phrases as written, in order.
        phrases: Vec<String>,
    },
    /// A text longer than any command: [`MAX_COMMAND_WORDS`] words or [`MAX_COMMAND_CHARS`]
    /// characters. It is refused before it is read, so that a pasted document or a runaway
    /// transcript costs nothing, and the message says how long it was.
    #[error(
        "the command has {words} words and {chars} characters; a command has at most {MAX_COMMAND_WORDS} words and \
         {MAX_COMMAND_CHARS} characters: say the verb, the object and the hand, e.g. \"grasp the green bottle with the left hand\""
    )]
    TooLong {
        /// Its words, as the parser splits them.
        words: usize,
        /// Its characters.
        chars: usize,
    },
    /// "grasp the jar and put it on the shelf": an action after the grasp that this daemon
    /// does not plan. Planning the grasp alone would leave the person waiting for the rest,
    /// so the command is refused; "and lift it" is accepted, as every grasp ends lifted.
    #[error(
        "the command goes on to {clause:?} after the grasp, but this daemon plans grasps only, and {action:?} is not one \
         (a grasp ends with the object lifted, so \"and lift it\" may follow it); send {grasp:?} or \"{grasp} and lift it\""
    )]
    UnsupportedAction {
        /// The action's verb as written.
        action: String,
        /// The action as written, to the end of the command.
        clause: String,
        /// The command without the action, as the suggestion to send.
        grasp: String,
    },
}

impl ParseError {
    /// The wire error code this error is answered with.
    pub fn code(&self) -> ErrorCode {
        match self {
            ParseError::Empty | ParseError::NoTarget { .. } => ErrorCode::EmptyCommand,
            ParseError::UnknownVerb { .. } | ParseError::NoVerb { .. } | ParseError::UnsupportedAction { .. } => ErrorCode::UnknownVerb,
            ParseError::UnknownHand { .. }
            | ParseError::ConflictingHands { .. }
            | ParseError::SeveralTargets { .. }
            | ParseError::SeveralOfAKind { .. }
            | ParseError::AlternativeTargets { .. }
            | ParseError::Negated { .. }
            | ParseError::Retracted { .. }
            | ParseError::DanglingConjunction { .. } => {
                ErrorCode::InvalidValue
            }
            ParseError::TooLong { .. } => ErrorCode::PayloadTooLarge,
        }
    }
}

/// Words that ask for more than one object of a kind: "all the cups", "both jars", "two
/// mugs", "every glass".
const MANY: &[&str] = &["all", "every", "each", "both", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "several", "many"];

/// "a cup", "an apple".
fn with_article(noun: &str) -> String {
    let article = if noun.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" };
    format!("{article} {noun}")
}

/// The last word of an object phrase asking for several, as one: "cup" of "all the cups".
fn singular_said(phrase: &str) -> String {
    let last = phrase.split_whitespace().last().unwrap_or("object").to_lowercase();
    match last.strip_suffix("es").filter(|stem| stem.ends_with('x') || stem.ends_with("ss") || stem.ends_with("sh") || stem.ends_with("ch")) {
        Some(stem) => stem.to_owned(),
        None => last.strip_suffix('s').filter(|stem| !stem.is_empty() && !stem.ends_with('s')).unwrap_or(&last).to_owned(),
    }
}

/// " (did you mean \"grasp\"?)" for an unknown verb within one edit of known ones ("garsp",
/// "fecth"; "grap" is near "grasp" and "grab"), or nothing: a word of three letters or fewer
/// is left alone.
fn verb_slip(verb: &str) -> String {
    if verb.chars().count() <= 3 {
        return String::new();
    }
    let near: Vec<String> =
        KNOWN_VERBS.iter().filter(|known| !known.contains(' ') && strsim::damerau_levenshtein(verb, known) == 1).map(|known| (*known).to_owned()).collect();
    if near.is_empty() {
        String::new()
    } else {
        format!(" (did you mean {}?)", quoted_list(near.into_iter(), "or"))
    }
}

/// `"a", "b" and "c"`, for error messages.
pub(crate) fn quoted_list(items: impl Iterator<Item = String>, conjunction: &str) -> String {
    let quoted: Vec<String> = items.map(|item| format!("{item:?}")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} {conjunction} {last}", rest.join(", ")),
        _ => quoted.concat(),
    }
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
    /// Whether the noun was quoted as the whole target (`grasp "the"`): then it is an object
    /// id, to be matched exactly, and no label or attribute.
    pub exact_id: bool,
    /// The same words read as an object and where it stands ("the cup on the left", "the mug
    /// next to the bottle"; see [`place_words`](super::place_words)), for when they name no
    /// object as they stand.
    pub place: Option<Box<PlacePhrase>>,
}

/// A target said with its place.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlacePhrase {
    /// The words that name the object ("cup" of "the cup on the left").
    pub object: TargetPhrase,
    /// Where it stands, and the words that name the other object of a relation.
    pub place: Place<TargetPhrase>,
    /// A second place said with it, which picks first, as the half of the objects it points
    /// to; `place` then picks among those ("the tallest cup on the right": the tallest of the
    /// cups on the right; see [`split_second_place`]).
    pub within: Option<SecondPlace<TargetPhrase>>,
}

impl TargetPhrase {
    /// The phrase of `words` (articles dropped): the last is the noun, colour words before it
    /// are colours and the others modifiers. `None` for no words.
    pub(crate) fn of_words(mut words: Vec<String>) -> Option<Self> {
        let noun = words.pop()?;
        let (colours, modifiers) = words.into_iter().map(|t| t.to_lowercase()).partition(|t| COLOURS.contains(&t.as_str()));
        Some(TargetPhrase { noun, colours, modifiers, exact_id: false, place: None })
    }

    /// [`Self::of_words`] with the place the words may say; with `nested`, the other object
    /// of a relation may say its own ("the cup next to the jar on the left"), one level deep.
    ///
    /// A place said after the noun may come with a second one before it, a size or a side:
    /// "the tallest cup on the right", "the big box on the left" (see [`split_second_place`]);
    /// a rank said first may come with a place after the noun, the half it counts in ("the
    /// second largest jar on the left"). Two places that both pick last ("the second largest
    /// cup from the left") are not read. Two adjectives before the noun combine the same way
    /// ("the big left cup", see [`split_two_adjectives`]).
    pub(crate) fn with_place(words: Vec<String>, nested: bool) -> Option<Self> {
        if let Some(joined) = joined_places(&words, nested) {
            return Some(TargetPhrase { place: Some(joined), ..TargetPhrase::of_words(words)? });
        }
        let other = |other: Vec<String>| if nested { TargetPhrase::with_place(other, false) } else { TargetPhrase::of_words(other) };
        let place = split_place(&words).and_then(|(object, place)| {
            let place = place.try_map(other)?;
            let second = match place {
                // A rank said first ("the second largest jar ..."): a place after the noun
                // ("... on the left", "... next to the bottle") is the half it counts in.
                // A superlative before the noun would pick last too, and is not read.
                Place::Ranked(..) => split_place(&object).filter(|(rest, p)| !picks_last(&object, rest, p)).map(|(rest, p)| (rest, p, false, false)),
                _ => split_second_place(&object).map(|(rest, p, picks_last)| (rest, p, picks_last, !picks_last)),
            };
            let Some((rest, second, picks_last, before_noun)) = second else {
                return Some(Box::new(PlacePhrase { object: TargetPhrase::of_words(object)?, place, within: None }));
            };
            let as_said = TargetPhrase::of_words(object)?;
            let second = second.try_map(other)?;
            let (place, within) = if picks_last { (second, place) } else { (place, second) };
            let within = SecondPlace { place: within, as_said, before_noun, jointly: false };
            Some(Box::new(PlacePhrase { object: TargetPhrase::of_words(rest)?, place, within: Some(within) }))
        });
        // Or two adjectives before the noun ("the big left cup").
        let place = place.or_else(|| {
            let two = split_two_adjectives(&words)?;
            let within = SecondPlace { place: Place::Extreme(two.half), as_said: TargetPhrase::of_words(two.as_said)?, before_noun: true, jointly: false };
            Some(Box::new(PlacePhrase { object: TargetPhrase::of_words(two.object)?, place: Place::Extreme(two.last), within: Some(within) }))
        });
        Some(TargetPhrase { place, ..TargetPhrase::of_words(words)? })
    }
}

/// Two places after the noun joined by "and": "the jar behind the box and in front of the
/// mug", "the cup on the left and near the bottle". Two relations (or betweens) hold
/// jointly: the object meant is in both, the nearest to the two ([`SecondPlace::jointly`]).
/// Otherwise, as for two places said without "and", one picks the half of the objects it
/// points to and the other picks among those: a rank or a superlative picks last; else a
/// relation picks last over a side or an end of the table (a relation points at one object,
/// a side at a region); else the place said first picks last.
/// A third place, before the noun ("the tallest cup on the left and near the box") or joined
/// on by another "and", stays in the object's words, where the resolver finds it and says
/// that it is not read.
/// `words` are a target's, articles dropped, as [`TargetPhrase::with_place`] takes them.
fn joined_places(words: &[String], nested: bool) -> Option<Box<PlacePhrase>> {
    let other = |other: Vec<String>| if nested { TargetPhrase::with_place(other, false) } else { TargetPhrase::of_words(other) };
    (1..words.len()).filter(|&k| words[k].eq_ignore_ascii_case("and")).find_map(|k| {
        if !says_a_place(&words[k + 1..]) {
            return None;
        }
        // A third place joined on ("... and right of the mug and behind the can") stays with
        // the object's words, for the resolver to say that it is not read.
        let third = (k + 2..words.len()).find(|&j| words[j].eq_ignore_ascii_case("and") && says_a_place(&words[j + 1..]));
        let said_second = &words[k + 1..third.unwrap_or(words.len())];
        let (object, first) = split_place(&words[..k])?;
        let second_words: Vec<String> = object.iter().chain(said_second).cloned().collect();
        let (second_object, second) = split_place(&second_words).filter(|(o, _)| *o == object)?;
        // "the cup on the left and the right": two ends of one measure are no place, but two
        // objects.
        if let (Place::Extreme(a), Place::Extreme(b)) = (&first, &second) {
            if a.opposite() == *b && a != b {
                return None;
            }
        }
        let first_picks_last = match (picks_last(&words[..k], &object, &first), picks_last(&second_words, &second_object, &second)) {
            (first_last, second_last) if first_last != second_last => first_last,
            _ => !(matches!(first, Place::Extreme(_)) && matches!(second, Place::Relative(..) | Place::Between(..))),
        };
        let relational = |p: &Place<Vec<String>>| matches!(p, Place::Relative(..) | Place::Between(..));
        let jointly = relational(&first) && relational(&second);
        let (first, second) = (first.try_map(other)?, second.try_map(other)?);
        let (place, within) = if first_picks_last || jointly { (first, second) } else { (second, first) };
        let within = SecondPlace { place: within, as_said: TargetPhrase::of_words(second_words)?, before_noun: false, jointly };
        let object = match third {
            Some(j) => object.into_iter().chain(words[j + 1..].iter().cloned()).collect(),
            None => object,
        };
        Some(Box::new(PlacePhrase { object: TargetPhrase::of_words(object)?, place, within: Some(within) }))
    })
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
    /// When the target words join phrases with "and" or "or" ("the red can and the green
    /// bottle", "the jar or the mug"): the error to answer with unless the whole phrase,
    /// conjunctions included, names one object ("the salt and pepper shaker": a label with
    /// these words in this order), which only the world can tell.
    pub several: Option<ParseError>,
    /// Objects said not to be meant: "the cup but not the orange one", "any jar except the
    /// black ones", "the non-orange cup" (see `request_words::take_exceptions`).
    pub except: Vec<TargetPhrase>,
}

/// Words that go with a conjunction and name nothing ("either the jar or ...", "and then").
const CONJUNCTION_FILLERS: &[&str] = &["either", "both", "then", "also"];

/// The soft hyphen only marks where a word may break, so it is dropped: "bot\u{ad}tle" is "bottle".
const SOFT_HYPHEN: char = '\u{AD}';

fn tokenize(text: &str) -> Vec<String> {
    // Compatibility forms folded (NFKC): "ｇｒａｓｐ ｔｈｅ ｃｕｐ" typed in an input method's
    // full-width mode is "grasp the cup", as are ligatures ("ﬁsh") and full-width
    // punctuation. Quoted ids are not tokenized here and keep their exact spelling.
    let folded: std::borrow::Cow<str> = if unicode_normalization::is_nfkc_quick(text.chars()) == unicode_normalization::IsNormalized::Yes {
        text.into()
    } else {
        unicode_normalization::UnicodeNormalization::nfkc(text).collect::<String>().into()
    };
    let text: String = folded.chars().filter(|&c| c != SOFT_HYPHEN).collect();
    text.split(|c: char| c.is_whitespace() || is_invisible(c) || c == ',' || c == ';')
        // A lone "&" or "+" joins objects as "and" does ("the cup & the can"); "w/" is "with".
        .map(|t| match t {
            "&" | "+" => "and",
            "w/" | "W/" => "with",
            t => t,
        })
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

/// The arms a side or quantifier word names ("left", "both"), if it is one.
fn arms_of(word: &str) -> Option<Vec<ArmName>> {
    arm_of(word).map(|arm| vec![arm]).or_else(|| ANY_ARM.contains(&word).then(|| vec![ArmName::Right, ArmName::Left]))
}

fn is_limb(word: &str) -> bool {
    LIMBS.contains(&word)
}

fn is_any_limb(word: &str) -> bool {
    is_limb(word) || UNKNOWN_LIMBS.contains(&word)
}

/// How many of a command's first two lower-case words its verb takes: 2 for "pick up", 1
/// for "grasp", 0 when they start no known verb.
fn verb_length(first: &str, second: &str) -> usize {
    if KNOWN_VERBS.contains(&format!("{first} {second}").as_str()) {
        2
    } else {
        usize::from(KNOWN_VERBS.contains(&first))
    }
}

/// Whether `word` (lower case) is the first word of a known verb ("pick" of "pick up").
pub(crate) fn starts_a_verb(word: &str) -> bool {
    KNOWN_VERBS.iter().any(|verb| verb.split(' ').next() == Some(word))
}

/// One hand of a hand phrase ("the left hand", "both arms", "right", "your third arm").
struct HandGroup {
    /// The arms it names; `None` when it names none the robot has.
    arms: Option<Vec<ArmName>>,
    /// The index after its last word.
    end: usize,
}

/// Reads one hand at `start` of the lower-case `words`, after a preposition or a conjunction.
/// A bare side without a limb ("with right") ends a hand only where `bare_side_ends` says so.
fn read_hand_group(words: &[String], start: usize, bare_side_ends: impl Fn(usize) -> bool) -> Option<HandGroup> {
    let word = |i: usize| words.get(i).map(String::as_str).unwrap_or("");
    let mut k = start;
    while ARTICLES.contains(&word(k)) || POSSESSIVES.contains(&word(k)) {
        k += 1;
    }
    let group = |arms, end| Some(HandGroup { arms, end });
    match arms_of(word(k)) {
        Some(_) if UNKNOWN_LIMBS.contains(&word(k + 1)) => group(None, k + 2),
        Some(arms) if is_limb(word(k + 1)) => group(Some(arms), k + 2),
        Some(arms) if arm_of(word(k)).is_some() && bare_side_ends(k + 1) => group(Some(arms), k + 1),
        Some(_) => None,
        // "the arm on the left", "the hand to your right": the side said after the limb.
        None if is_limb(word(k)) => {
            let mut side = k + 1;
            if matches!(word(side), "on" | "to") {
                side += 1;
                while ARTICLES.contains(&word(side)) || POSSESSIVES.contains(&word(side)) {
                    side += 1;
                }
                if let Some(arm) = arm_of(word(side)) {
                    return group(Some(vec![arm]), side + 1);
                }
            }
            group(Some(vec![ArmName::Right, ArmName::Left]), k + 1)
        }
        None if UNKNOWN_LIMBS.contains(&word(k)) => group(None, k + 1),
        // "with the middle hand", "with your third arm": a word that is no side, then a limb.
        None if !word(k).is_empty() && is_any_limb(word(k + 1)) => group(None, k + 2),
        None => None,
    }
}

/// A hand phrase found in a sentence: where it stands and the arms it names (`None`: it names
/// one the robot lacks).
struct HandPhrase {
    start: usize,
    end: usize,
    arms: Option<Vec<ArmName>>,
}

/// Whether the lower-case `words` before `end` name an object besides the verb: "grasp the"
/// does not, "grasp the bottle" does, and so do no words at all (a hand phrase before the
/// verb: "left hand, grasp the bottle").
fn names_an_object_before(words: &[String], end: usize) -> bool {
    let word = |i: usize| words.get(i).map(String::as_str).unwrap_or("");
    if end == 0 {
        return true;
    }
    let mut k = verb_length(word(0), word(1));
    if word(k) == "me" || word(k) == "us" {
        k += 1;
    }
    words.get(k..end).is_some_and(|before| before.iter().any(|w| !ARTICLES.contains(&w.as_str())))
}

/// Finds the first hand phrase in the lower-case `words` ([`spoken_lower`]): a preposition
/// and a hand ("with the left hand", "using your right arm", "with right", "with the middle
/// hand"), or a side or quantifier and a limb that stand apart from the object ("grasp the bottle left hand",
/// "both hands, grasp the bottle", but not "grasp the left arm" or "the one arm bandit",
/// which are objects); then more hands joined by "and", "or" or another preposition ("with
/// the left hand and the right hand").
fn find_hand_phrase(words: &[String]) -> Option<HandPhrase> {
    let word = |i: usize| words.get(i).map(String::as_str).unwrap_or("");
    // A bare side in a later hand must end the phrase: "and the left cup" is a second object.
    let ends_a_phrase =
        |i: usize| i >= words.len() || HAND_CONJUNCTIONS.contains(&word(i)) || PREPOSITIONS.contains(&word(i)) || starts_a_verb(word(i));
    for i in 0..words.len() {
        let (start, first) = if PREPOSITIONS.contains(&word(i)) || word(i) == "without" {
            match read_hand_group(words, i + 1, |_| true) {
                Some(group) => (i, group),
                None => continue,
            }
        } else if is_limb(word(i + 1)) {
            let Some(arms) = arms_of(word(i)) else { continue };
            // "the bottle the left hand": the article and a preposition before belong to it.
            let mut start = i;
            if start > 0 && (ARTICLES.contains(&word(start - 1)) || POSSESSIVES.contains(&word(start - 1))) {
                start -= 1;
            }
            if start > 0 && PREPOSITIONS.contains(&word(start - 1)) {
                start -= 1;
            }
            // Without a preposition, a side and a limb are a hand only apart from the object:
            // after it, with nothing of it following ("the one arm bandit"), or before the verb.
            let bare = start == i || (start + 1 == i && !PREPOSITIONS.contains(&word(start)));
            if bare && !(ends_a_phrase(i + 2) && names_an_object_before(words, start)) {
                continue;
            }
            (start, HandGroup { arms: Some(arms), end: i + 2 })
        } else {
            continue;
        };
        let (mut end, mut arms) = (first.end, first.arms);
        // "and" or "or" joins another hand, with or without its own preposition ("or with the
        // right hand"); a preposition alone starts another hand phrase.
        while HAND_CONJUNCTIONS.contains(&word(end)) {
            let after = if PREPOSITIONS.contains(&word(end + 1)) { end + 2 } else { end + 1 };
            let Some(next) = read_hand_group(words, after, ends_a_phrase) else { break };
            end = next.end;
            arms = arms.zip(next.arms).map(|(mut a, b)| {
                a.extend(b);
                a
            });
        }
        // "without (using) the left hand", "(but) not with the left hand", "don't use the left
        // hand": the other arms.
        let mut start = start;
        let mut negated = word(start) == "without";
        if start > 0 && word(start - 1) == "without" {
            (start, negated) = (start - 1, true);
        } else if start > 0 && ["not", "don't", "dont"].contains(&word(start - 1)) {
            (start, negated) = (start - 1, true);
            if start > 0 && ["but", "do"].contains(&word(start - 1)) {
                start -= 1;
            }
        }
        if negated {
            arms = arms.map(|named| [ArmName::Right, ArmName::Left].into_iter().filter(|a| !named.contains(a)).collect()).filter(|rest: &Vec<ArmName>| !rest.is_empty());
        }
        return Some(HandPhrase { start, end, arms });
    }
    None
}

/// Removes every hand phrase from `tokens` and returns the arms they name; an error (after
/// all are removed) when one names a hand the robot lacks, or when two name different arms.
fn take_hand_phrases(tokens: &mut Vec<String>) -> Result<Option<Vec<ArmName>>, ParseError> {
    // "with a free hand", "with any spare arm": whichever hand is free, which the daemon
    // knows; the word says nothing more than the limb. Without a preposition (or a
    // conjunction joining hands) before it, it is a word of the object: "the spare arm".
    let mut i = 0;
    while i + 1 < tokens.len() {
        let word = |k: usize| tokens[k].to_lowercase();
        let mut before = i;
        while before > 0 && [ARTICLES, POSSESSIVES, ANY_ARM].iter().any(|set| set.contains(&word(before - 1).as_str())) {
            before -= 1;
        }
        let in_a_hand_phrase =
            before > 0 && (PREPOSITIONS.contains(&word(before - 1).as_str()) || HAND_CONJUNCTIONS.contains(&word(before - 1).as_str()));
        if FREE_WORDS.contains(&word(i).as_str()) && is_limb(&word(i + 1)) && in_a_hand_phrase {
            tokens.remove(i);
        } else {
            i += 1;
        }
    }
    // Canonical order, no duplicates: "the left hand and the right hand" is "both hands".
    let canonical = |named: Vec<ArmName>| -> Vec<ArmName> { [ArmName::Right, ArmName::Left].into_iter().filter(|a| named.contains(a)).collect() };
    let mut named: Option<(String, Vec<ArmName>)> = None;
    let mut error: Option<ParseError> = None;
    while let Some(phrase) = find_hand_phrase(&spoken_lower(tokens)) {
        let written = tokens.drain(phrase.start..phrase.end).collect::<Vec<_>>().join(" ");
        match (phrase.arms.map(canonical), &named) {
            (None, _) => {
                if !matches!(error, Some(ParseError::UnknownHand { .. })) {
                    error = Some(ParseError::UnknownHand { phrase: written });
                }
            }
            (Some(arms), None) => named = Some((written, arms)),
            (Some(arms), Some((first, earlier))) if arms != *earlier => {
                error.get_or_insert(ParseError::ConflictingHands { first: first.clone(), second: written });
            }
            (Some(_), Some(_)) => {}
        }
    }
    match error {
        Some(error) => Err(error),
        None => Ok(named.map(|(_, arms)| arms)),
    }
}

/// The most words a command may have. The longest commands people say ("could you please
/// pick up the small red salt and pepper shaker with your left hand for me") have about 15;
/// the parser's hand-phrase and quote passes grow with the square of the length, which stays
/// far below a millisecond here.
pub const MAX_COMMAND_WORDS: usize = 100;

/// The most characters a command may have: 100 words of ten letters, or a few object ids of
/// the most characters an id may have.
pub const MAX_COMMAND_CHARS: usize = 1000;

/// The quotes a target id may be given in, opening and closing: `"the"`, `'a'`, `“the”`, `‘a’`.
const QUOTES: &[(char, char)] = &[('"', '"'), ('\'', '\''), ('\u{201C}', '\u{201D}'), ('\u{2018}', '\u{2019}')];

/// The tokens of `text` with each quoted span as one token in straight single quotes
/// (`'cup 3'`), which [`tokenize`] never makes and no word list holds; `None` when nothing
/// is quoted. A quote opens at the start of a word and closes at the end of one, so the
/// apostrophes of "the kids' cup" and "Anna's mug" quote nothing.
fn tokenize_quoted(text: &str) -> Option<Vec<String>> {
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    let starts_a_word = |k: usize| k == 0 || chars[k - 1].1.is_whitespace() || is_invisible(chars[k - 1].1) || matches!(chars[k - 1].1, ',' | ';' | '(');
    let ends_a_word = |k: usize| chars.get(k + 1).is_none_or(|&(_, next)| !next.is_alphanumeric());
    let mut tokens = Vec::new();
    let (mut unread, mut k, mut quoted) = (0, 0, false);
    while k < chars.len() {
        let (at, c) = chars[k];
        let close = QUOTES.iter().find(|(open, _)| *open == c).map(|&(_, close)| close).filter(|_| starts_a_word(k));
        let end = close.and_then(|close| (k + 1..chars.len()).find(|&m| chars[m].1 == close && ends_a_word(m)));
        let inner = end.map(|m| text[at + c.len_utf8()..chars[m].0].trim()).filter(|inner| !inner.is_empty());
        match (end, inner) {
            (Some(m), Some(inner)) => {
                tokens.extend(tokenize(&text[unread..at]));
                tokens.push(format!("'{inner}'"));
                unread = chars.get(m + 1).map_or(text.len(), |&(b, _)| b);
                quoted = true;
                k = m + 1;
            }
            _ => k += 1,
        }
    }
    tokens.extend(tokenize(&text[unread..]));
    quoted.then_some(tokens)
}

/// Whether `word` (lower case), said first, opens the description of an object rather than
/// being a verb: an article or a demonstrative ("the", "that"), a colour, or an id (a word
/// with a digit or an underscore, "cup_3").
fn opens_an_object(word: &str) -> bool {
    ARTICLES.contains(&word)
        || ["these", "those"].contains(&word)
        || COLOURS.contains(&word)
        || word.chars().any(|c| c.is_ascii_digit() || c == '_')
}

/// Words of an address at most: "Justin", "hey robot", "OK Justin".
const MAX_ADDRESS_WORDS: usize = 3;

/// `text` without the address it may open with: a name and a comma before the command
/// itself ("Justin, grasp the cup", "Hey robot, could you take the mug?"). What comes before
/// the first comma is an address when it is at most [`MAX_ADDRESS_WORDS`] words, none of
/// them the first word of a verb, and what follows starts with a verb, a modal ("could you")
/// or a polite word. Whatever the robot is called, it is addressed so.
fn without_address(text: &str) -> &str {
    let Some((head, rest)) = text.split_once(',') else { return text };
    let head_words = tokenize(head);
    let starts = |word: &String| {
        let word = word.to_lowercase();
        starts_a_verb(&word) || MODALS.contains(&word.as_str()) || POLITE.contains(&word.as_str())
    };
    // "left arm, grasp the cup" opens with a hand, not an address.
    let names_no_verb_nor_hand = |w: &String| {
        let w = w.to_lowercase();
        !starts_a_verb(&w) && arms_of(&w).is_none() && !LIMBS.contains(&w.as_str())
    };
    let is_address = (1..=MAX_ADDRESS_WORDS).contains(&head_words.len()) && head_words.iter().all(names_no_verb_nor_hand);
    // What follows has a verb, or is an object said without one ("Justin, the jar"): in "the
    // red mug, please" the mug is no address.
    let rest_words = tokenize(rest);
    let has_a_verb = rest_words.iter().any(|w| starts_a_verb(&w.to_lowercase()));
    let opens = rest_words.first().is_some_and(|w| (has_a_verb && starts(w)) || opens_an_object(&w.to_lowercase()));
    if is_address && opens {
        rest
    } else {
        text
    }
}

/// Whether `word` (lower case) may be the robot addressed before the verb without a comma:
/// one plain word that is no verb, side, limb, article, pronoun or request word ("justin",
/// "robot"; not "left" of "left grasp ...", nor "go" of "go get").
fn names_the_robot(word: &str) -> bool {
    const NOT_A_NAME: &[&str] = &["i", "we", "you", "me", "us", "it", "go", "come", "try", "let", "let's", "lets", "and", "or", "then", "to", "not"];
    word.chars().all(char::is_alphabetic)
        && !starts_a_verb(word)
        && arms_of(word).is_none()
        && !is_any_limb(word)
        && ![ARTICLES, POLITE, MODALS, MANNER, OPENERS, PREPOSITIONS, POSSESSIVES, NOT_A_NAME].iter().any(|set| set.contains(&word))
}

/// Parses one sentence; case-insensitive, punctuation and politeness ignored. A target that
/// is one quoted span is an object id ([`TargetPhrase::exact_id`]); other quotes are ignored.
/// An address before the command ("Justin, ...") is dropped (see `without_address`).
pub fn parse_command(text: &str) -> Result<ParsedCommand, ParseError> {
    let text = without_address(text);
    // Composed, as world names are (see `validate`): "café" typed with a combining accent is
    // the café on the table.
    let composed: String;
    let text = if unicode_normalization::is_nfc_quick(text.chars()) == unicode_normalization::IsNormalized::Yes {
        text
    } else {
        composed = unicode_normalization::UnicodeNormalization::nfc(text).collect();
        &composed
    };
    let tokens = tokenize(text);
    let chars = text.chars().count();
    if tokens.len() > MAX_COMMAND_WORDS || chars > MAX_COMMAND_CHARS {
        return Err(ParseError::TooLong { words: tokens.len(), chars });
    }
    let Some(Ok(mut quoted)) = tokenize_quoted(text).map(parse_tokens) else {
        return parse_tokens(tokens);
    };
    let target = &quoted.target;
    let id = target.noun.strip_prefix('\'').and_then(|n| n.strip_suffix('\''));
    if let (Some(id), true) = (id, target.colours.is_empty() && target.modifiers.is_empty() && quoted.several.is_none()) {
        quoted.target = TargetPhrase { noun: id.to_owned(), colours: Vec::new(), modifiers: Vec::new(), exact_id: true, place: None };
        return Ok(quoted);
    }
    // Read without its quotes, `grasp "the" and "a"` would look cut off: it names two objects.
    match parse_tokens(tokens) {
        Err(_) if quoted.several.is_some() => Ok(quoted),
        unquoted => unquoted,
    }
}

/// Word forms said in two parts, joined: "left most" is "leftmost" (so "right", "front",
/// "back" and "rear"); "orange-coloured", "orange coloured", "orange in colour", "orangeish"
/// and "orange-ish" are "orange", and so are "coloured orange", "painted orange", "in orange"
/// and "with an orange colour"; "left-handed" after the object is "with the left hand".
fn joined_word_forms(tokens: &mut Vec<String>) {
    let mut i = 0;
    while i < tokens.len() {
        let lower = tokens[i].to_lowercase();
        let next = tokens.get(i + 1).map(|t| t.to_lowercase());
        if matches!(lower.as_str(), "left" | "right" | "front" | "back" | "rear") && next.as_deref() == Some("most") {
            tokens[i] = format!("{lower}most");
            tokens.remove(i + 1);
        } else if let Some(colour) = ["-coloured", "-colored"].iter().find_map(|s| lower.strip_suffix(s)).filter(|c| COLOURS.contains(c)) {
            tokens[i] = colour.to_owned();
        } else if let Some(side) = lower.strip_suffix("-handed").or_else(|| (next.as_deref() == Some("handed")).then_some(lower.as_str())) {
            // "left-handed", "right handed", "one-handed", "two-handed" after the object: a
            // hand phrase ("the left-handed scissors" are an object).
            let said = if lower.ends_with("-handed") { 1 } else { 2 };
            let after = tokens.get(i + said).map(|t| t.to_lowercase());
            let ends_the_object = after.as_deref().is_none_or(|w| PREPOSITIONS.contains(&w) || matches!(w, "and" | "or" | "for" | "then"));
            let hand: &[&str] = match side {
                "left" | "right" | "one" if ends_the_object => &["with", side, "hand"],
                "two" | "both" if ends_the_object => &["with", "both", "hands"],
                _ => {
                    i += 1;
                    continue;
                }
            };
            tokens.splice(i..i + said, hand.iter().map(|w| w.to_string()));
            i += hand.len() - 1;
        } else if COLOURS.contains(&lower.as_str()) && matches!(next.as_deref(), Some("coloured" | "colored")) {
            tokens.remove(i + 1);
        } else if COLOURS.contains(&lower.as_str())
            && next.as_deref() == Some("in")
            && tokens.get(i + 2).is_some_and(|t| matches!(t.to_lowercase().as_str(), "colour" | "color"))
        {
            // "green in colour".
            tokens.drain(i + 1..i + 3);
        } else if let Some(colour) = ["-ish", "ish"].iter().find_map(|s| lower.strip_suffix(s)).filter(|c| COLOURS.contains(c)) {
            // "greenish", "green-ish": near enough, as colours are told by a camera.
            tokens[i] = colour.to_owned();
        } else if matches!(lower.as_str(), "coloured" | "colored" | "painted" | "in") && next.as_deref().is_some_and(|n| COLOURS.contains(&n)) {
            // "the bottle coloured green", "the mug in blue": the colour alone.
            tokens.remove(i);
            continue;
        } else if lower == "with" {
            // "the bottle with the green colour": the colour alone (no hand phrase).
            let rest: Vec<String> = tokens[i + 1..].iter().take(3).map(|t| t.to_lowercase()).collect();
            let article = usize::from(rest.first().is_some_and(|w| ARTICLES.contains(&w.as_str())));
            if let [colour, word] = &rest[article..(article + 2).min(rest.len())] {
                if COLOURS.contains(&colour.as_str()) && matches!(word.as_str(), "colour" | "color") {
                    let colour = tokens[i + 1 + article].clone();
                    tokens.splice(i..i + 3 + article, [colour]);
                }
            }
        }
        i += 1;
    }
}

/// "something red", "anything on the left", "whatever is green": the pronoun is the noun,
/// after the words that describe it and before a place ("red something", "something on the
/// left"); a verb "is" after "whatever" goes. What it is for names a category in its stead:
/// "something cold to drink" is "cold drink", "anything to drink from" is "drinkware" (see
/// [`PURPOSES`]).
fn something_last(tokens: &mut Vec<String>) {
    let Some(first) = tokens.first().map(|t| t.to_lowercase()) else { return };
    if !matches!(first.as_str(), "something" | "anything" | "whatever") {
        return;
    }
    let mut noun = tokens.remove(0);
    if tokens.first().is_some_and(|t| t.eq_ignore_ascii_case("is")) {
        tokens.remove(0);
    }
    if let Some((at, len, category)) = purpose_at(tokens) {
        tokens.drain(at..at + len);
        noun = category.to_owned();
    }
    let place_at = (0..tokens.len()).find(|&j| says_a_place(&tokens[j..])).unwrap_or(tokens.len());
    tokens.insert(place_at, noun);
}

/// Where `tokens` say what something is for ("to drink from"), how many words that takes,
/// and the category word it stands for.
fn purpose_at(tokens: &[String]) -> Option<(usize, usize, &'static str)> {
    let lower: Vec<String> = tokens.iter().map(|t| t.to_lowercase()).collect();
    (0..lower.len()).filter(|&j| lower[j] == "to").find_map(|j| {
        PURPOSES.iter().find(|(words, _)| run_at(&lower, j + 1, &[words]).is_some()).map(|(words, category)| (j, 1 + words.len(), *category))
    })
}

/// Whether `words` (articles aside) say a place and nothing else: "on the left", "next to
/// the bottle".
pub(crate) fn says_a_place(words: &[String]) -> bool {
    let mut probe = vec!["object".to_owned()];
    probe.extend(words.iter().filter(|t| !ARTICLES.contains(&t.to_lowercase().as_str())).cloned());
    split_place(&probe).is_some_and(|(object, _)| object == ["object"])
}

/// Opening words that say what the speaker wants, dropped: "I want", "I need", "I'd like",
/// "I would like", "we need". When a verb follows, with "you to" ("I'd like you to grasp
/// the cup"), it is the command's; otherwise the wish is for the object ("I want the green
/// bottle"), which is "get the green bottle".
fn without_wish(tokens: &mut Vec<String>) {
    let lower = spoken_lower(&tokens[..tokens.len().min(3)]);
    let w: Vec<&str> = lower.iter().map(String::as_str).collect();
    let len = match w.as_slice() {
        ["i" | "we", "want" | "need", ..] | ["i'd" | "we'd", "like" | "love", ..] => 2,
        ["i" | "we", "would", "like" | "love"] => 3,
        _ => return,
    };
    tokens.drain(..len);
    if tokens.len() >= 2 && tokens[0].eq_ignore_ascii_case("you") && tokens[1].eq_ignore_ascii_case("to") {
        tokens.drain(..2);
    }
    if tokens.first().is_none_or(|t| !starts_a_verb(&t.to_lowercase())) {
        tokens.insert(0, "get".to_owned());
    }
}

/// The target's words without a partitive: "one of the cups" is "cups" (any cup), "the
/// biggest of the mugs" is "the biggest mugs", "the second of the jars from the left" is
/// "the second jars from the left"; a plural noun fits its singular labels. The words before
/// "of" must be a quantifier ("one", "any", "either") or words that pick one (a
/// superlative, an ordinal, see [`picks_one_of`]) with articles.
fn without_partitive(tokens: Vec<String>) -> Vec<String> {
    const QUANTIFIERS: &[&str] = &["one", "any", "either"];
    let Some(of) = tokens.iter().position(|t| t.eq_ignore_ascii_case("of")) else { return tokens };
    // "any" is an article before a noun ("any cup") and a quantifier before "of".
    let head: Vec<String> =
        tokens[..of].iter().map(|t| t.to_lowercase()).filter(|t| t == "any" || !ARTICLES.contains(&t.as_str())).collect();
    let quantifier = matches!(head.as_slice(), [q] if QUANTIFIERS.contains(&q.as_str()));
    let picks = !head.is_empty() && head.iter().all(|t| picks_one_of(t));
    if !(quantifier || picks) || of + 1 == tokens.len() {
        return tokens;
    }
    let kept_head = if quantifier { &[][..] } else { &tokens[..of] };
    kept_head.iter().chain(&tokens[of + 1..]).cloned().collect()
}

/// The target's words with a relative clause read into them: "the mug that is red" is "the
/// red mug", "the cup which is on the left" is "the cup on the left", "the jar that's next to
/// the bottle" is "the jar next to the bottle". Words that say a place stay after the noun,
/// the others (attributes, sizes) go before it: "the jar that is black behind the box" is
/// "the black jar behind the box".
fn without_relative_clause(tokens: Vec<String>) -> Vec<String> {
    let lower: Vec<String> = tokens.iter().map(|t| t.to_lowercase()).collect();
    let Some((at, rest)) = relative_clause_at(&lower).filter(|&(_, rest)| rest < tokens.len()) else { return tokens };
    let (head, said) = (&tokens[..at], &tokens[rest..]);
    // What the clause says, one part per "and" ("orange" and "on the left"), but for the
    // "and" of "between".
    let mut parts: Vec<&[String]> = Vec::new();
    let (mut start, mut between) = (0, false);
    for (j, word) in said.iter().enumerate() {
        match word.to_lowercase().as_str() {
            "between" => between = true,
            "and" if between => between = false,
            "and" => {
                parts.push(&said[start..j]);
                start = j + 1;
            }
            _ => {}
        }
    }
    parts.push(&said[start..]);
    // Where a place starts in each part: "black" "next to the bottle".
    let (mut before, mut after): (Vec<String>, Vec<String>) = (Vec::new(), Vec::new());
    for part in parts {
        let place_at = (0..part.len()).find(|&j| says_a_place(&part[j..])).unwrap_or(part.len());
        before.extend_from_slice(&part[..place_at]);
        after.extend_from_slice(&part[place_at..]);
    }
    // The rest before the noun, after the head's article: "the" "red" "mug".
    let article = head.iter().take_while(|t| ARTICLES.contains(&t.to_lowercase().as_str())).count();
    head[..article].iter().chain(&before).chain(&head[article..]).chain(&after).cloned().collect()
}

/// Where a relative clause opens in `lower` (lower-case words), and where what it says
/// starts: "that is", "which are", "that's".
fn relative_clause_at(lower: &[String]) -> Option<(usize, usize)> {
    (1..lower.len()).find_map(|i| clause_opener(&lower[i], lower.get(i + 1).map(String::as_str)).map(|len| (i, i + len)))
}

/// How many words open a relative clause at `word` (lower case), `next` after it: two for
/// "that is" and "which are", one for "that's"; none when no clause opens there.
pub(crate) fn clause_opener(word: &str, next: Option<&str>) -> Option<usize> {
    match (word, next) {
        ("that" | "which", Some("is" | "are")) => Some(2),
        ("that's" | "which's" | "that\u{2019}s" | "thats", _) => Some(1),
        _ => None,
    }
}

/// Parses the tokens of one sentence.
fn parse_tokens(mut tokens: Vec<String>) -> Result<ParsedCommand, ParseError> {
    let is = |t: &String, set: &[&str]| set.contains(&t.to_lowercase().as_str());
    // Politeness and manner anywhere; "could you" / "can you" and a wish ("I'd like") at the
    // front; "for me" at the end. First, the "and" of "... please and thank you" goes with
    // the closing courtesies.
    let mut end = tokens.len();
    while end > 0 && (is(&tokens[end - 1], POLITE) || (end >= 2 && is(&tokens[end - 2], &["thank"]) && is(&tokens[end - 1], &["you"]))) {
        end -= if is(&tokens[end - 1], POLITE) { 1 } else { 2 };
    }
    if end < tokens.len() && end > 0 && is(&tokens[end - 1], &["and"]) {
        tokens.remove(end - 1);
    }
    tokens.retain(|t| !is(t, POLITE) && !is(t, MANNER) && !is(t, HESITATIONS));
    while tokens.len() > 1 && is(&tokens[0], OPENERS) {
        tokens.remove(0);
    }
    // Before any word is read away as the robot's name ("never grasp the cup").
    if let Some(said) = negation_before_the_verb(&tokens) {
        return Err(ParseError::Negated { said });
    }
    if let Some(said) = retraction_at_the_end(&tokens) {
        return Err(ParseError::Retracted { said });
    }
    without_closing_courtesy(&mut tokens);
    // "justin pick up the cup", "robot grasp the jar": an address without its comma, as
    // speech transcripts leave it (see `without_address`).
    if tokens.len() > 2 && names_the_robot(&tokens[0].to_lowercase()) && starts_a_verb(&tokens[1].to_lowercase()) {
        tokens.remove(0);
    }
    while let Some(at) = (1..tokens.len()).find(|&i| tokens[i - 1].eq_ignore_ascii_case("thank") && tokens[i].eq_ignore_ascii_case("you")) {
        tokens.drain(at - 1..=at);
    }
    if tokens.len() >= 2 && is(&tokens[0], MODALS) && tokens[1].eq_ignore_ascii_case("you") {
        tokens.drain(0..2);
    }
    without_request_frame(&mut tokens);
    without_wish(&mut tokens);
    joined_word_forms(&mut tokens);
    if tokens.len() >= 2
        && tokens[tokens.len() - 2].eq_ignore_ascii_case("for")
        && tokens[tokens.len() - 1].eq_ignore_ascii_case("me")
    {
        tokens.truncate(tokens.len() - 2);
    }
    // "and lift it" is dropped, "and put it on the shelf" refused once the verb is known.
    let follow_up = take_follow_up(&mut tokens);
    if tokens.is_empty() {
        return Err(ParseError::Empty);
    }
    // An unknown verb is the first thing to report, so a bad hand waits for the verb.
    let arms = take_hand_phrases(&mut tokens);
    // "use the left hand to grasp the cup": the hand phrase is gone, and "to" goes with it.
    if tokens.len() >= 2 && tokens[0].eq_ignore_ascii_case("to") && starts_a_verb(&tokens[1].to_lowercase()) {
        tokens.remove(0);
    }
    let first = tokens.first().map(|t| t.to_lowercase()).unwrap_or_default();
    let second = tokens.get(1).map(|t| t.to_lowercase()).unwrap_or_default();
    let used = verb_length(&first, &second);
    let verb = match used {
        2 => format!("{first} {second}"),
        1 => first,
        _ if first.is_empty() => return Err(ParseError::Empty),
        _ if opens_an_object(&first) && !tokens.iter().any(|t| starts_a_verb(&t.to_lowercase())) => return Err(ParseError::NoVerb { object: tokens.join(" ") }),
        _ => return Err(ParseError::UnknownVerb { verb: first }),
    };
    if let Some(FollowUp { action, clause }) = follow_up {
        // Without an object, "grasp and put it down" is told that it needs one.
        if tokens[used..].iter().any(|t| !is(t, ARTICLES)) {
            let grasp = format!("{verb} {}", tokens[used..].join(" "));
            return Err(ParseError::UnsupportedAction { action, clause, grasp });
        }
    }
    let arms = arms?;
    tokens.drain(0..used);
    // "get me the cup".
    if tokens.first().is_some_and(|t| t.eq_ignore_ascii_case("me") || t.eq_ignore_ascii_case("us")) {
        tokens.remove(0);
    }
    // "the green bottle, I mean the red mug": the last word is the one meant.
    take_correction(&mut tokens);
    // "the cup but not the orange one": the objects not meant, apart.
    let except = take_exceptions(&mut tokens);
    // "all the cups", "two mugs": more than one of a kind.
    let head: Vec<String> = tokens.iter().map(|t| t.to_lowercase()).skip_while(|t| ARTICLES.contains(&t.as_str())).take(2).collect();
    let many = match head.as_slice() {
        [count, next, ..] => MANY.contains(&count.as_str()) || (count.parse::<u32>().is_ok_and(|n| n >= 2) && next.ends_with('s')),
        _ => false,
    };
    // Told when no object has all these words (a "seven up can" may).
    let several_of_a_kind = many.then(|| ParseError::SeveralOfAKind { verb: verb.clone(), phrase: tokens.join(" ") });
    // "grasp the cup then": a closing "then" is a filler.
    while tokens.len() > 1 && tokens.last().is_some_and(|t| t.eq_ignore_ascii_case("then")) {
        tokens.pop();
    }
    // One object per command: "the red can and the green bottle" names two (so does "the cup,
    // then the bottle"), "the jar or the mug" offers a choice (unless the world has a "red
    // can and green bottle" or a "this or that"); a stray "and" or "or" is dropped.
    let is_conjunction = |t: &String| ["and", "or", "then"].iter().any(|c| t.eq_ignore_ascii_case(c));
    let mut phrases: Vec<Vec<String>> = Vec::new();
    let mut joiners: Vec<String> = Vec::new();
    let mut current = Vec::new();
    // The "and" of "between the jar and the box" joins the two sides of one place, and one
    // in a relative clause before a word that starts no object ("the cup that is orange and
    // on the left") joins what the clause says.
    let mut between = false;
    let mut in_clause = false;
    let starts_an_object = |t: Option<&String>| t.is_none_or(|t| is(t, ARTICLES) || starts_a_verb(&t.to_lowercase()));
    // "the jar behind the box and in front of the mug": an "and" before a second place of one
    // object (what is said up to the next conjunction).
    let joins_a_place = |tokens: &std::iter::Peekable<std::vec::IntoIter<String>>, current: &Vec<String>| {
        let said = tokens.clone().take_while(|t| !is_conjunction(t));
        let words: Vec<String> = current.iter().cloned().chain(["and".to_owned()]).chain(said).filter(|t| !is(t, ARTICLES)).collect();
        !current.is_empty() && joined_places(&words, false).is_some()
    };
    let mut tokens = tokens.into_iter().peekable();
    while let Some(token) = tokens.next() {
        let and = token.eq_ignore_ascii_case("and");
        if and && (between || (in_clause && !starts_an_object(tokens.peek())) || joins_a_place(&tokens, &current)) {
            between = false;
            current.push(token);
        } else if is_conjunction(&token) {
            phrases.push(std::mem::take(&mut current));
            joiners.push(token);
            (between, in_clause) = (false, false);
        } else {
            between |= token.eq_ignore_ascii_case("between");
            // A clause opens with this word ("that's") or the one before and this ("that is").
            let lower = token.to_lowercase();
            let previous = current.last().map(|t: &String| t.to_lowercase());
            in_clause |= clause_opener(&lower, None) == Some(1) || previous.is_some_and(|p| clause_opener(&p, Some(&lower)) == Some(2));
            current.push(token);
        }
    }
    phrases.push(current);
    for phrase in &mut phrases {
        // "pick the cup up", "pick up the cup up"; but "pick up up" names an object "up".
        let words = phrase.iter().filter(|t| !is(t, ARTICLES)).count();
        if (verb == "pick" || verb == "pick up") && words > 1 && phrase.last().is_some_and(|t| t.eq_ignore_ascii_case("up")) {
            phrase.pop();
        }
    }
    // "and then" at the end is cut off too: fillers name no object.
    let empty = |phrase: &[String]| phrase.iter().all(|t| is(t, ARTICLES) || is(t, CONJUNCTION_FILLERS));
    if let (Some(first), Some(last)) = (joiners.first(), joiners.last()) {
        if empty(&phrases[0]) {
            return Err(ParseError::DanglingConjunction { conjunction: first.clone(), side: "before" });
        }
        if phrases.last().is_some_and(|p| empty(p)) {
            return Err(ParseError::DanglingConjunction { conjunction: last.clone(), side: "after" });
        }
    }
    // Phrases of articles alone (between two conjunctions) are dropped; every other phrase
    // after the first keeps the conjunction written before it.
    let mut kept: Vec<(Vec<String>, Option<String>)> = Vec::new();
    for (at, phrase) in phrases.into_iter().enumerate() {
        if phrase.iter().any(|t| !is(t, ARTICLES)) {
            kept.push((phrase, if at == 0 { None } else { joiners.get(at - 1).cloned() }));
        }
    }
    // As the suggested commands quote them: without a leading "either", "then" or "also".
    let written: Vec<String> = kept
        .iter()
        .map(|(p, _)| {
            let skip = p.iter().take_while(|t| is(t, CONJUNCTION_FILLERS)).count();
            p[skip..].join(" ")
        })
        .collect();
    let either = kept.iter().skip(1).any(|(_, joiner)| joiner.as_deref().is_some_and(|j| j.eq_ignore_ascii_case("or")));
    let several = (kept.len() > 1)
        .then(|| {
            if either {
                ParseError::AlternativeTargets { verb: verb.clone(), phrases: written }
            } else {
                ParseError::SeveralTargets { verb: verb.clone(), phrases: written }
            }
        })
        .or(several_of_a_kind);
    let mut tokens: Vec<String> = Vec::new();
    for (at, (phrase, joiner)) in kept.into_iter().enumerate() {
        if at > 0 {
            tokens.push(joiner.unwrap_or_else(|| "and".to_owned()));
        }
        tokens.extend(phrase);
    }
    let mut tokens = without_relative_clause(without_partitive(without_ease_or_pointing(without_naming(tokens))));
    tokens.retain(|t| !is(t, ARTICLES));
    something_last(&mut tokens);
    // "pick up the cup from the table": every object stands on it.
    if let [.., on, table] = tokens.as_slice() {
        if is(on, &["on", "from", "off", "at"]) && table.eq_ignore_ascii_case("table") && tokens.len() > 2 {
            tokens.truncate(tokens.len() - 2);
        }
    }
    let Some(target) = TargetPhrase::with_place(tokens, true) else {
        return Err(ParseError::NoTarget { verb });
    };
    Ok(ParsedCommand { task: Task::Grasp, target, arms, several, except })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The target as the words stand (without the reading of a place in them).
    fn target(text: &str) -> TargetPhrase {
        TargetPhrase { place: None, ..parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}")).target }
    }

    fn phrase(noun: &str, colours: &[&str], modifiers: &[&str]) -> TargetPhrase {
        TargetPhrase {
            noun: noun.into(),
            colours: colours.iter().map(|s| s.to_string()).collect(),
            modifiers: modifiers.iter().map(|s| s.to_string()).collect(),
            exact_id: false,
            place: None,
        }
    }

    #[test]
    fn words_that_single_out_nothing_are_dropped() {
        for text in ["grasp the only green bottle", "grasp that green bottle over there", "grasp the bottle that is green in colour", "grasp the green bottle here", "grasp the lone green bottle"] {
            assert_eq!(target(text), phrase("bottle", &["green"], &[]), "{text}");
        }
        // How easy it is to take: the most accessible of several is taken anyway.
        for text in [
            "grasp the easiest cup to reach",
            "grasp whichever cup is easiest",
            "grasp whichever cup is easiest to reach",
            "grasp the most accessible cup",
            "grasp a random cup",
            "grasp the cup that is easiest to pick up",
        ] {
            assert_eq!(target(text), phrase("cup", &[], &[]), "{text}");
        }
        assert_eq!(target("grasp the cup here on the left"), target("grasp the cup on the left"));
        assert_eq!(target("grasp the cup all the way on the left"), target("grasp the cup on the left"));
        assert_eq!(target("grasp the jar at the very back"), target("grasp the jar at the back"));
        // Colours said around the noun, or near enough (resolved in `resolve`'s tests).
        assert_eq!(target("grasp the greenish bottle"), phrase("bottle", &["green"], &[]));
        assert_eq!(target("grasp the bottle with a green colour"), target("grasp the bottle green"));
        assert_eq!(parse_command("grasp the bottle with a green colour with the left hand").unwrap().arms, Some(vec![ArmName::Left]));
        // "to reach" alone says nothing of ease, and stays.
        assert_eq!(target("grasp the cup to reach"), phrase("reach", &[], &["cup", "to"]));
    }

    #[test]
    fn the_frame_of_a_request_is_read_away() {
        let bottle = || phrase("bottle", &["green"], &[]);
        for text in [
            "go get the green bottle",
            "please go and get the green bottle",
            "come and fetch the green bottle",
            "try to grasp the green bottle",
            "would you mind grabbing the green bottle",
            "would you mind getting the green bottle for me",
            "do you mind picking up the green bottle",
            "how about taking the green bottle",
            "can I have the green bottle",
            "could we get the green bottle please",
            "may I have the green bottle",
            "let's grasp the green bottle",
            "let us pick the green bottle up",
            "give the green bottle to me",
            "pass the green bottle to us",
            "bring the green bottle to me",
            "get the bottle thats green",
        ] {
            let parsed = parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!((parsed.target, parsed.arms), (bottle(), None), "{text}");
        }
        let handed = parse_command("hand the green bottle to me with the left hand").unwrap();
        assert_eq!((handed.target, handed.arms), (bottle(), Some(vec![ArmName::Left])));
        // "next to me" is a place, and stays one (refused later, for want of where "me" is).
        assert_eq!(target("bring the cup next to me"), target("bring me the cup next to me"));
        assert_ne!(target("bring the cup next to me"), phrase("cup", &[], &[]));
        // A gerund of no known verb, or no gerund, is left for the verb check.
        for text in ["would you mind cooking the green bottle", "would you mind the green bottle", "go away"] {
            assert!(matches!(parse_command(text), Err(ParseError::UnknownVerb { .. })), "{text}");
        }
    }

    #[test]
    fn wishes_thanks_and_manner_are_read_around_the_command() {
        let bottle = || phrase("bottle", &["green"], &[]);
        for text in [
            "pick up the green bottle, thanks",
            "grasp the green bottle thank you",
            "thanks, grasp the green bottle",
            "I want the green bottle",
            "I need the green bottle",
            "I'd like the green bottle",
            "I\u{2019}d like the green bottle",
            "I would like you to pick up the green bottle",
            "we'd love the green bottle",
            "grasp the green bottle quickly",
            "carefully pick up the green bottle",
            "hold the green bottle",
            "retrieve the green bottle",
            "pick up the green bottle from the table",
            "grasp the green bottle on the table",
        ] {
            let parsed = parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!((parsed.target, parsed.arms), (bottle(), None), "{text}");
        }
        assert_eq!(parse_command("grasp the green bottle w/ the left hand").unwrap().arms, Some(vec![ArmName::Left]));
        // "and" before the closing courtesies goes with them; a real cut-off stays refused.
        assert_eq!(target("grasp the green bottle please and thank you"), bottle());
        assert_eq!(target("grasp the green bottle and thanks"), bottle());
        assert!(matches!(parse_command("grasp the green bottle and"), Err(ParseError::DanglingConjunction { .. })));
        // A pronoun before what describes it is the noun after it.
        assert_eq!(target("grasp something red"), phrase("something", &["red"], &[]));
        assert_eq!(target("grasp anything big"), phrase("anything", &[], &["big"]));
        assert_eq!(target("grasp whatever is green"), phrase("whatever", &["green"], &[]));
        assert_eq!(target("grasp something red on the left"), phrase("left", &["red"], &["something", "on"]));
        // What it is for names a kind of object in its stead.
        assert_eq!(target("get me something to drink"), phrase("drink", &[], &[]));
        assert_eq!(target("grasp something cold to drink from"), phrase("drinkware", &[], &["cold"]));
        assert_eq!(target("grasp anything to drink out of"), phrase("drinkware", &[], &[]));
        assert_eq!(target("grasp anything orange to eat on the left"), phrase("left", &["orange"], &["food", "on"]));
        // Word forms in two parts.
        assert_eq!(target("grasp the orange-coloured cup"), phrase("cup", &["orange"], &[]));
        assert_eq!(target("grasp the Orange colored cup"), phrase("cup", &["orange"], &[]));
        assert_eq!(target("grasp the left most cup"), phrase("cup", &[], &["leftmost"]));
        assert_eq!(target("grasp the most cup"), phrase("cup", &[], &["most"]));
        // A wish with its own verb keeps it, and the hand; "use the left hand to" is a hand.
        for text in ["I want you to grasp the green bottle with the left hand", "use the left hand to grasp the green bottle", "use your left arm to pick up the green bottle"] {
            let parsed = parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!((parsed.target, parsed.arms), (bottle(), Some(vec![ArmName::Left])), "{text}");
        }
        // Words that only look like these stay: a wish elsewhere, a table as the object.
        assert!(matches!(parse_command("you want the bottle"), Err(ParseError::UnknownVerb { verb }) if verb == "you"));
        assert_eq!(target("grasp the table"), phrase("table", &[], &[]));
        assert_eq!(target("grasp the cup next to the table"), phrase("table", &[], &["cup", "next", "to"]));
        assert!(matches!(parse_command("I want"), Err(ParseError::NoTarget { verb }) if verb == "get"));
    }

    #[test]
    fn partitives_pick_one_of_the_objects_said() {
        use crate::service::place_words::Extreme;
        for (text, want) in [
            ("grasp one of the cups", phrase("cups", &[], &[])),
            ("grasp any of the red cups", phrase("cups", &["red"], &[])),
            ("grasp either of the mugs", phrase("mugs", &[], &[])),
            ("grasp any cup", phrase("cup", &[], &[])),
        ] {
            assert_eq!(target(text), want, "{text}");
        }
        let place = |text: &str| {
            let place = parse_command(text).unwrap().target.place.unwrap();
            (place.object, place.place)
        };
        assert_eq!(place("grasp the biggest of the mugs"), (phrase("mugs", &[], &[]), Place::Extreme(Extreme::Largest)));
        assert_eq!(place("grasp the leftmost of the black jars"), (phrase("jars", &["black"], &[]), Place::Extreme(Extreme::Left)));
        assert_eq!(place("grasp the second of the cups from the left"), (phrase("cups", &[], &[]), Place::Ranked(Extreme::Left, 2)));
        assert_eq!(place("grasp the third largest of the jars"), (phrase("jars", &[], &[]), Place::Ranked(Extreme::Largest, 3)));
        // Other words before "of" are the object's: a label may hold "of".
        assert_eq!(target("grasp the cup of the day"), phrase("day", &[], &["cup", "of"]));
        assert_eq!(target("grasp each of the cups"), phrase("cups", &[], &["each", "of"]));
        assert_eq!(target("grasp the big of the cups"), phrase("cups", &[], &["big", "of"]));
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
            // The side after the limb, and "-handed".
            ("grasp the bottle using the arm on the left", Some(vec![ArmName::Left])),
            ("grasp the bottle with the hand to your right", Some(vec![ArmName::Right])),
            ("grasp the green bottle left-handed", Some(vec![ArmName::Left])),
            ("grasp the green bottle right handed", Some(vec![ArmName::Right])),
            ("grasp the bottle two-handed", Some(vec![ArmName::Right, ArmName::Left])),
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
    fn a_relative_clause_is_read_into_the_target() {
        assert_eq!(target("pick up the mug that is red"), phrase("mug", &["red"], &[]));
        assert_eq!(target("grasp the bottle which is green with the left hand"), phrase("bottle", &["green"], &[]));
        let place = |text: &str| {
            let place = parse_command(text).unwrap().target.place.unwrap();
            (place.object, place.place)
        };
        use crate::service::place_words::{Extreme, Relation};
        assert_eq!(place("grasp the cup which is on the left"), (phrase("cup", &[], &[]), Place::Extreme(Extreme::Left)));
        assert_eq!(place("grasp the jar that's next to the green bottle"), (phrase("jar", &[], &[]), Place::Relative(Relation::NextTo, phrase("bottle", &["green"], &[]))));
        assert_eq!(place("grasp the cup that is biggest"), (phrase("cup", &[], &[]), Place::Extreme(Extreme::Largest)));
        assert_eq!(place("grasp the jar that is black behind the bottle"), (phrase("jar", &["black"], &[]), Place::Relative(Relation::Behind, phrase("bottle", &[], &[]))));
        // "that" as an article, and a clause that says nothing, are left alone.
        assert_eq!(target("grasp that cup"), phrase("cup", &[], &[]));
        assert!(parse_command("grasp the cup that is").is_ok_and(|p| p.target.noun == "is"));
    }

    #[test]
    fn an_address_before_the_command_is_dropped() {
        for text in ["Justin, grasp the green bottle", "Hey robot, grasp the green bottle!", "OK Justin, could you grasp the green bottle?", "robot, please grasp the green bottle"] {
            assert_eq!(target(text), phrase("bottle", &["green"], &[]), "{text}");
        }
        // Not an address: a verb before the comma, too many words, or no command after it.
        assert_eq!(target("grasp the green bottle, please"), phrase("bottle", &["green"], &[]));
        assert!(matches!(parse_command("the big red shiny cup, grasp it"), Err(ParseError::UnknownVerb { .. })));
        // An object without a verb, with or without an address, is told that it has none.
        for text in ["Justin, the green bottle", "the green bottle", "the green bottle, please", "green bottle please", "bottle_1"] {
            let object = text.trim_start_matches("Justin, ").trim_end_matches(", please").trim_end_matches(" please");
            assert_eq!(parse_command(text), Err(ParseError::NoVerb { object: object.to_owned() }), "{text}");
        }
        let e = parse_command("the red mug, please").unwrap_err();
        assert_eq!(e.code(), ErrorCode::UnknownVerb);
        assert!(e.to_string().starts_with("the command names an object, \"the red mug\", but no verb; say what to do with it, e.g. \"grasp the red mug\"; known verbs: grasp,"), "{e}");
        assert_eq!(target("give me the green bottle"), phrase("bottle", &["green"], &[]));
        assert_eq!(target("pass me the cup"), phrase("cup", &[], &[]));
    }

    #[test]
    fn a_size_or_side_before_the_noun_goes_with_a_place_after_it() {
        use crate::service::place_words::{Extreme, Relation, SecondPlace};
        let read = |text: &str| {
            let place = parse_command(text).unwrap().target.place.unwrap();
            (place.object, place.place, place.within)
        };
        // A superlative picks last, among the half the other place points to.
        let (object, place, within) = read("grasp the tallest cup on the right");
        assert_eq!((object, place), (phrase("cup", &[], &[]), Place::Extreme(Extreme::Tallest)));
        assert_eq!(within, Some(SecondPlace { place: Place::Extreme(Extreme::Right), as_said: phrase("cup", &[], &["tallest"]), before_noun: false, jointly: false }));
        // A plain adjective picks the half first.
        let (object, place, within) = read("grasp the big white box on the left");
        assert_eq!((object, place), (phrase("box", &["white"], &[]), Place::Extreme(Extreme::Left)));
        assert_eq!(within.map(|w| w.place), Some(Place::Extreme(Extreme::Largest)));
        let (_, place, within) = read("grasp the second largest jar next to the green bottle");
        assert_eq!(place, Place::Ranked(Extreme::Largest, 2));
        assert_eq!(within.map(|w| w.place), Some(Place::Relative(Relation::NextTo, phrase("bottle", &["green"], &[]))));
        // Two places that both pick last: only the rank is read.
        let (object, place, within) = read("grasp the second largest cup from the left");
        assert_eq!((object, place, within), (phrase("cup", &[], &["largest"]), Place::Ranked(Extreme::Left, 2), None));
        assert_eq!(read("grasp the cup on the left").2, None);
        // Two adjectives before the noun: the farther one picks last, a superlative always.
        let (object, place, within) = read("grasp the big left cup");
        assert_eq!((object, place), (phrase("cup", &[], &[]), Place::Extreme(Extreme::Largest)));
        assert_eq!(within, Some(SecondPlace { place: Place::Extreme(Extreme::Left), as_said: phrase("cup", &[], &["left"]), before_noun: true, jointly: false }));
        let (object, place, within) = read("grasp the small rightmost red cup with the left hand");
        assert_eq!((object, place), (phrase("cup", &["red"], &[]), Place::Extreme(Extreme::Right)));
        assert_eq!(within, Some(SecondPlace { place: Place::Extreme(Extreme::Smallest), as_said: phrase("cup", &["red"], &["small"]), before_noun: true, jointly: false }));
        assert_eq!(parse_command("grasp the small rightmost red cup with the left hand").unwrap().arms, Some(vec![ArmName::Left]));
        assert_eq!(parse_command("grasp the left right cup").unwrap().target.place, None);
    }

    #[test]
    fn a_command_not_to_act_or_taken_back_plans_nothing() {
        let negated = |said: &str| ParseError::Negated { said: said.to_owned() };
        let retracted = |said: &str| ParseError::Retracted { said: said.to_owned() };
        for (text, refused) in [
            ("don't grasp the green bottle", negated("don't")),
            ("Please do not pick up the cup", negated("do not")),
            ("never take the mug", negated("never")),
            ("Justin, don\u{2019}t grasp the cup", negated("don\u{2019}t")),
            ("could you not grasp the jar", negated("not")),
            ("okay, no need to grasp the jar", negated("no need to")),
            ("I don't want the green bottle", negated("don't")),
            ("grasp the green bottle, never mind", retracted("never mind")),
            ("grasp the green bottle, actually don't", retracted("don't")),
            ("grasp the green bottle. Scratch that.", retracted("Scratch that")),
            ("grasp the green bottle, no, stop!", retracted("no stop")),
            ("pick up the cup, forget it", retracted("forget it")),
        ] {
            let e = parse_command(text).unwrap_err();
            assert_eq!((&e, e.code()), (&refused, ErrorCode::InvalidValue), "{text}");
        }
        let e = parse_command("don't grasp the cup").unwrap_err();
        assert!(e.to_string().contains("so there is nothing to plan; to stop a plan that waits or runs, cancel it"), "{e}");
        // A "not" after the verb is about the object, and words of the object are no retraction.
        assert_eq!(target("grasp the bottle that is not red"), phrase("bottle", &[], &[]));
        assert_eq!(target("grasp the stop sign"), phrase("sign", &[], &["stop"]));
        assert_eq!(target("grasp the bus stop"), phrase("stop", &[], &["bus"]));
    }

    #[test]
    fn a_hand_said_not_to_be_used_leaves_the_other() {
        for text in [
            "grasp the green bottle without the left hand",
            "grasp the green bottle without using your left arm",
            "grasp the green bottle but not with the left hand",
            "grasp the green bottle, not with the left hand",
            "grasp the green bottle with the right hand, not the left hand",
            "not with the left hand, grasp the green bottle",
            "don't use the left hand to grasp the green bottle",
            "do not use your left arm, grasp the green bottle",
        ] {
            let parsed = parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!((parsed.target, parsed.arms), (phrase("bottle", &["green"], &[]), Some(vec![ArmName::Right])), "{text}");
        }
        assert!(matches!(parse_command("grasp the cup with the left hand but not with the left hand"), Err(ParseError::ConflictingHands { .. })));
        assert!(matches!(parse_command("grasp the cup without both hands"), Err(ParseError::UnknownHand { .. })));
    }

    #[test]
    fn closing_courtesies_and_spoken_corrections_are_read() {
        for text in ["grasp the green bottle if you can", "grasp the green bottle right away if possible", "grasp the green bottle when you get a chance, thanks"] {
            assert_eq!(target(text), phrase("bottle", &["green"], &[]), "{text}");
        }
        assert_eq!(target("grasp the green bottle, no wait, the red mug"), phrase("mug", &["red"], &[]));
        assert_eq!(target("grasp the green bottle, wait, the red mug"), phrase("mug", &["red"], &[]));
    }

    #[test]
    fn two_places_joined_by_and_describe_one_object() {
        use crate::service::place_words::{Extreme, Relation};
        let read = |text: &str| {
            let parsed = parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(parsed.several, None, "{text}");
            let place = parsed.target.place.unwrap();
            let within = place.within.unwrap();
            (place.object, place.place, within.place, within.jointly)
        };
        let box_ = || phrase("box", &[], &[]);
        let mug = || phrase("mug", &["blue"], &[]);
        // Two relations hold jointly, in the order said.
        assert_eq!(
            read("grasp the black jar left of the box and right of the blue mug"),
            (phrase("jar", &["black"], &[]), Place::Relative(Relation::LeftOf, box_()), Place::Relative(Relation::RightOf, mug()), true)
        );
        assert_eq!(
            read("grasp the jar behind the box and in front of the blue mug with the left hand"),
            (phrase("jar", &[], &[]), Place::Relative(Relation::Behind, box_()), Place::Relative(Relation::InFrontOf, mug()), true)
        );
        let (_, place, within, jointly) = read("grasp the cup between the box and the blue mug and next to the box");
        assert_eq!((place, within, jointly), (Place::Between(box_(), mug()), Place::Relative(Relation::NextTo, box_()), true));
        // A side picks the half, and the relation picks among those, whichever is said first.
        for text in ["grasp the cup on the left and near the box", "grasp the cup near the box and on the left"] {
            assert_eq!(read(text), (phrase("cup", &[], &[]), Place::Relative(Relation::NextTo, box_()), Place::Extreme(Extreme::Left), false), "{text}");
        }
        // A superlative picks last.
        let (_, place, within, jointly) = read("grasp the cup at the back and nearest you");
        assert_eq!((place, within, jointly), (Place::Extreme(Extreme::Nearest), Place::Extreme(Extreme::Back), false));
        // What follows "and" names another object, or the other end of the same measure: two
        // objects, as before.
        for text in ["grasp the cup on the left and the jar", "grasp the jar behind the box and the mug next to it", "grasp the cup on the left and the right"] {
            assert!(matches!(parse_command(text).unwrap().several, Some(ParseError::SeveralTargets { .. })), "{text}");
        }
    }

    #[test]
    fn a_place_is_read_beside_the_words_as_they_stand() {
        use crate::service::place_words::{Extreme, Relation};
        let parsed = parse_command("grasp the cup on the left with the right hand").unwrap();
        assert_eq!(parsed.arms, Some(vec![ArmName::Right]));
        assert_eq!(parsed.target.noun, "left", "as the words stand");
        let place = parsed.target.place.unwrap();
        assert_eq!((place.object, place.place), (phrase("cup", &[], &[]), Place::Extreme(Extreme::Left)));
        // Sides in a place are no hand.
        for text in [
            "grasp the cup on the right",
            "grasp the cup to the left",
            "pick up the right cup",
            "take the mug left of the bottle",
            "grasp the cup at the right",
            "grasp the can on your left",
            "grasp the cup on the left hand side",
            "grasp the cup on the right-hand side of the table",
            "grasp the jar in the back",
            "grasp the mug by the bottle",
            "grasp the mug in front of the bottle",
        ] {
            let parsed = parse_command(text).unwrap();
            assert_eq!(parsed.arms, None, "{text}");
            assert!(parsed.target.place.is_some(), "{text}");
        }
        let place = parse_command("Fetch the black jar next to the green bottle, please.").unwrap().target.place.unwrap();
        assert_eq!(place.object, phrase("jar", &["black"], &[]));
        assert_eq!(place.place, Place::Relative(Relation::NextTo, phrase("bottle", &["green"], &[])));
        // The "and" of "between" joins the two sides of the place, not two targets.
        let parsed = parse_command("grasp the red mug between the black jar and the white box with the left hand").unwrap();
        assert_eq!((parsed.several, parsed.arms), (None, Some(vec![ArmName::Left])));
        let place = parsed.target.place.unwrap();
        assert_eq!(place.object, phrase("mug", &["red"], &[]));
        assert_eq!(place.place, Place::Between(phrase("jar", &["black"], &[]), phrase("box", &["white"], &[])));
        let parsed = parse_command("grasp the mug between the jar and the box and the can").unwrap();
        assert!(matches!(parsed.several, Some(ParseError::SeveralTargets { phrases, .. }) if phrases == ["the mug between the jar and the box", "the can"]));
        // A relative clause says several things joined by "and"; an "and" before an article
        // or a verb joins targets.
        for text in ["grasp the cup that is orange and on the left", "grasp the cup that is on the left and orange"] {
            let parsed = parse_command(text).unwrap();
            assert_eq!(parsed.several, None, "{text}");
            let place = parsed.target.place.unwrap();
            assert_eq!((place.object, place.place), (phrase("cup", &["orange"], &[]), Place::Extreme(Extreme::Left)), "{text}");
        }
        let parsed = parse_command("grasp the cup that is orange and the mug").unwrap();
        assert!(matches!(parsed.several, Some(ParseError::SeveralTargets { phrases, .. }) if phrases == ["the cup that is orange", "the mug"]));
        let place = parse_command("grasp the leftmost").unwrap().target.place.unwrap();
        assert_eq!((place.object, place.place), (phrase("object", &[], &[]), Place::Extreme(Extreme::Left)));
        assert_eq!(parse_command("grasp the green bottle").unwrap().target.place, None);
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
        // A slip of a known verb says which.
        for (text, meant) in [("grap the cup", "\"grasp\" or \"grab\""), ("garsp the cup", "\"grasp\""), ("fecth the cup", "\"fetch\""), ("tkae the cup", "\"take\"")] {
            let message = parse_command(text).unwrap_err().to_string();
            assert!(message.contains(&format!("(did you mean {meant}?); known verbs:")), "{message}");
        }
        for text in ["dance with the cup", "put the cup", "eat the cup"] {
            assert!(!parse_command(text).unwrap_err().to_string().contains("did you mean"), "{text}");
        }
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

    fn unknown_hand(text: &str) -> String {
        match parse_command(text) {
            Err(err @ ParseError::UnknownHand { .. }) => {
                assert_eq!(err.code(), ErrorCode::InvalidValue, "{text}");
                err.to_string()
            }
            other => panic!("{text}: expected an unknown hand, got {other:?}"),
        }
    }

    #[test]
    fn hands_the_robot_lacks_are_refused() {
        for (text, phrase) in [
            ("grasp the green bottle with the middle hand", "with the middle hand"),
            ("grasp the green bottle with the left foot", "with the left foot"),
            ("grasp the bottle with your third arm", "with your third arm"),
            ("grasp the bottle using both feet", "using both feet"),
            ("grasp the bottle with a leg", "with a leg"),
            ("with the Middle hand, grasp the bottle", "with the Middle hand"),
            ("grasp the bottle with the left hand and the middle hand", "with the left hand and the middle hand"),
        ] {
            let message = unknown_hand(text);
            assert!(message.contains(&format!("{phrase:?}")), "{message}");
            for accepted in ["\"with the right hand\"", "\"with the left arm\"", "\"with both hands\""] {
                assert!(message.contains(accepted), "{message}");
            }
        }
        assert_eq!(
            parse_command("grasp the bottle with the middle hand with the right hand").unwrap_err(),
            ParseError::UnknownHand { phrase: "with the middle hand".into() }
        );
        // The verb is judged first.
        assert_eq!(parse_command("throw the cup with the middle hand").unwrap_err(), ParseError::UnknownVerb { verb: "throw".into() });
    }

    #[test]
    fn hand_words_without_a_preposition_stay_in_the_target() {
        assert_eq!(target("grasp the hand cream"), phrase("cream", &[], &["hand"]));
        let parsed = parse_command("grasp the hand cream with the left hand").unwrap();
        assert_eq!((parsed.target, parsed.arms), (phrase("cream", &[], &["hand"]), Some(vec![ArmName::Left])));
        assert_eq!(target("grasp the left cup"), phrase("cup", &[], &["left"]));
        assert_eq!(parse_command("grasp the mug by the handle").unwrap().arms, None);
    }

    #[test]
    fn two_hands_in_one_phrase_name_both_arms() {
        let both = Some(vec![ArmName::Right, ArmName::Left]);
        for (text, arms) in [
            ("grasp the green bottle with the left hand and the right hand", both.clone()),
            ("grasp the green bottle with the left and the right hand", both.clone()),
            ("grasp the green bottle using the right arm or the left arm", both.clone()),
            ("grasp the green bottle with the left hand and right", both.clone()),
            ("grasp the green bottle with the left or with the right hand", both.clone()),
            ("with the left hand, grasp the green bottle with the left arm", Some(vec![ArmName::Left])),
            ("grasp the green bottle with the left hand and the left arm", Some(vec![ArmName::Left])),
            ("grasp the green bottle with its right gripper", Some(vec![ArmName::Right])),
            ("grasp the green bottle with one hand", both.clone()),
        ] {
            let parsed = parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(parsed.arms, arms, "{text}");
            assert_eq!(parsed.target, phrase("bottle", &["green"], &[]), "{text}");
        }
    }

    #[test]
    fn two_hand_phrases_that_disagree_are_refused() {
        for (text, first, second) in [
            ("grasp the green bottle with the left hand with the right arm", "with the left hand", "with the right arm"),
            ("with the left hand, grasp the green bottle with the right hand", "with the left hand", "with the right hand"),
            ("grasp the cup using the right arm, with both hands", "using the right arm", "with both hands"),
        ] {
            let error = parse_command(text).unwrap_err();
            assert_eq!(error, ParseError::ConflictingHands { first: first.into(), second: second.into() }, "{text}");
            assert_eq!(error.code(), ErrorCode::InvalidValue);
            assert!(error.to_string().contains("two different hands"), "{error}");
        }
        // A hand the robot lacks is the first thing to report.
        let error = parse_command("grasp the cup with the left hand with the right foot").unwrap_err();
        assert!(matches!(error, ParseError::UnknownHand { .. }), "{error:?}");
    }

    #[test]
    fn a_correction_keeps_the_object_said_last() {
        for text in ["grasp the green bottle, I mean the red mug", "grasp the green bottle, sorry, the red mug", "grasp the can or rather the red mug", "grasp the jar, actually the red mug"] {
            let parsed = parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!((parsed.target, parsed.several), (phrase("mug", &["red"], &[]), None), "{text}");
        }
        // Without an object on both sides it is no correction.
        assert_eq!(target("grasp the sorry bottle"), phrase("bottle", &[], &["sorry"]));
        assert_eq!(target("actually grasp the red mug"), phrase("mug", &["red"], &[]));
        // An address without its comma, but no hand or frame word taken for one.
        for text in ["justin pick up the red mug", "robot grasp the red mug", "hey robot, grasp the red mug", "hey robot grasp the red mug"] {
            assert_eq!(target(text), phrase("mug", &["red"], &[]), "{text}");
        }
        assert_eq!(parse_command("left grasp the red mug"), Err(ParseError::UnknownVerb { verb: "left".into() }));
        assert_eq!(parse_command("left hand grasp the red mug").unwrap().arms, Some(vec![ArmName::Left]));
        // Openers and hesitations.
        for text in ["okay now grasp the red mug", "so grasp the red mug", "um grasp the red mug", "grasp the, uh, red mug", "well, er, grasp the red mug"] {
            assert_eq!(target(text), phrase("mug", &["red"], &[]), "{text}");
        }
    }

    #[test]
    fn objects_not_meant_are_taken_apart() {
        let except = |text: &str| {
            let parsed = parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            (parsed.target, parsed.except)
        };
        let cup = || phrase("cup", &[], &[]);
        let orange = |noun: &str| phrase(noun, &["orange"], &[]);
        assert_eq!(except("grasp the cup but not the orange one"), (cup(), vec![orange("one")]));
        assert_eq!(except("grasp any cup except the orange ones"), (cup(), vec![orange("ones")]));
        assert_eq!(except("grasp a cup that is not orange"), (cup(), vec![phrase("orange", &[], &[])]));
        assert_eq!(except("grasp the cup that isn't orange"), (cup(), vec![phrase("orange", &[], &[])]));
        assert_eq!(except("grasp the non-orange cup"), (cup(), vec![phrase("orange", &[], &[])]));
        assert_eq!(except("grasp a cup other than the orange ones with the left hand").1, vec![orange("ones")]);
        let two = except("grasp a mug except the red and the blue ones");
        assert_eq!(two, (phrase("mug", &[], &[]), vec![phrase("red", &[], &[]), phrase("ones", &["blue"], &[])]));
        // "not" with nothing after it, or before any object word, excepts nothing.
        assert_eq!(except("grasp the cup not").1, vec![]);
        assert_eq!(except("grasp the knot").1, vec![]);
        assert_eq!(except("grasp the non-stick pan"), (phrase("pan", &[], &["non-stick"]), vec![]));
        assert_eq!(except("grasp the jars which aren't black").1, vec![phrase("black", &[], &[])]);
    }

    #[test]
    fn several_of_a_kind_and_objects_in_sequence_are_told_for_the_world_to_decide() {
        let several = |text: &str| parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}")).several;
        for (text, phrase) in [("grasp all the cups", "all the cups"), ("grasp two mugs", "two mugs"), ("pick up every jar", "every jar"), ("grasp 3 glasses", "3 glasses"), ("grasp both boxes", "both boxes")] {
            let err = several(text).unwrap_or_else(|| panic!("{text}"));
            assert!(matches!(&err, ParseError::SeveralOfAKind { phrase: p, .. } if p == phrase), "{text}: {err:?}");
            assert_eq!(err.code(), ErrorCode::InvalidValue);
        }
        let message = several("grasp all the apples").unwrap().to_string();
        assert!(message.contains("\"all the apples\" asks for more than one; say which one (\"grasp the apple on the left\"), or \"grasp an apple\""), "{message}");
        assert!(several("grasp every glass").unwrap().to_string().contains("\"grasp a glass\""));
        // One of a kind, an id or a number that is no count says one object.
        for text in ["grasp the cup", "grasp 3", "grasp cup 3", "grasp one cup", "grasp the 2 litre bottle"] {
            assert_eq!(several(text), None, "{text}");
        }
        // "then" joins objects in sequence; a closing "then" is a filler, and "both" of "both
        // the cup and the bottle" goes with the conjunction.
        for text in ["grasp the cup, then the bottle", "grasp the cup and then the bottle", "grasp both the cup and the bottle"] {
            let phrases = vec!["the cup".to_owned(), "the bottle".to_owned()];
            assert_eq!(several(text), Some(ParseError::SeveralTargets { verb: "grasp".into(), phrases }), "{text}");
        }
        assert_eq!(parse_command("grasp the green bottle then").unwrap().target, phrase("bottle", &["green"], &[]));
    }

    #[test]
    fn two_objects_are_told_for_the_world_to_decide() {
        let several = |text: &str| parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}")).several;
        let parsed = parse_command("grasp the red can and the green bottle").unwrap();
        // The whole phrase is the target, in case one object is called that.
        assert_eq!(parsed.target, phrase("bottle", &["red", "green"], &["can", "and"]));
        let err = parsed.several.unwrap();
        let phrases = vec!["the red can".to_owned(), "the green bottle".to_owned()];
        assert_eq!(err, ParseError::SeveralTargets { verb: "grasp".into(), phrases });
        assert_eq!(err.code(), ErrorCode::InvalidValue);
        let message = err.to_string();
        for part in
            ["one object", "2 objects", "\"the red can\" and \"the green bottle\"", "\"grasp the red can\" and \"grasp the green bottle\""]
        {
            assert!(message.contains(part), "{message}");
        }
        assert_eq!(
            several("pick up cup_3 and cup_4"),
            Some(ParseError::SeveralTargets { verb: "pick up".into(), phrases: vec!["cup_3".into(), "cup_4".into()] })
        );
        // "and" after a hand that is not a hand: a second object.
        for text in ["grasp the red can with the right hand and the green bottle", "grasp the cup with the right hand and the left cup"] {
            assert!(matches!(several(text), Some(ParseError::SeveralTargets { .. })), "{text}");
        }
        let err = several("grab the cup and the can and T").unwrap();
        assert!(err.to_string().contains("\"the cup\", \"the can\" and \"T\""), "{err}");
        // "or" offers a choice, which is handed back, not taken.
        let parsed = parse_command("grasp the jar or the mug with the left hand").unwrap();
        assert_eq!(parsed.target, phrase("mug", &[], &["jar", "or"]));
        assert_eq!(parsed.arms, Some(vec![ArmName::Left]));
        let err = parsed.several.unwrap();
        assert_eq!(err, ParseError::AlternativeTargets { verb: "grasp".into(), phrases: vec!["the jar".into(), "the mug".into()] });
        assert_eq!(err.code(), ErrorCode::InvalidValue);
        assert!(
            err.to_string().contains("offers a choice of 2: \"the jar\" or \"the mug\"; say which one: \"grasp the jar\" or \"grasp the mug\""),
            "{err}"
        );
        assert!(matches!(several("take cup_3, cup_4 or the can"), Some(ParseError::AlternativeTargets { .. })));
        let err = several("grasp either the jar or the mug").unwrap();
        assert!(err.to_string().contains("say which one: \"grasp the jar\" or \"grasp the mug\""), "{err}");
        let err = several("grasp the jar and then the mug").unwrap();
        assert!(err.to_string().contains("send one command for each: \"grasp the jar\" and \"grasp the mug\""), "{err}");
        assert!(matches!(several("take cup_3 and cup_4 or the can"), Some(ParseError::AlternativeTargets { .. })));
        // Hands joined by "or" are one hand phrase, not two objects.
        let parsed = parse_command("grasp the jar with the left or the right hand").unwrap();
        assert_eq!((parsed.several, parsed.target), (None, phrase("jar", &[], &[])));
        // A conjunction with nothing on one side is a command cut off.
        for (text, conjunction, side) in
            [("grasp the cup and", "and", "after"), ("grasp the cup or the", "or", "after"), ("grasp or the jar", "or", "before"), ("pick up and the cup", "and", "before")]
        {
            let err = parse_command(text).unwrap_err();
            assert_eq!(err, ParseError::DanglingConjunction { conjunction: conjunction.into(), side }, "{text}");
            assert!(err.to_string().contains("it looks cut off"), "{err}");
        }
        assert_eq!(target("grasp the cup and and the can"), phrase("can", &[], &["cup", "and"]));
        assert!(matches!(parse_command("grasp the cup and then"), Err(ParseError::DanglingConjunction { .. })));
        assert!(matches!(parse_command("grasp the cup &"), Err(ParseError::DanglingConjunction { .. })));
        assert!(matches!(several("grasp the cup & the can"), Some(ParseError::SeveralTargets { .. })));
        assert_eq!(target("grasp box&co"), phrase("box&co", &[], &[]), "an id with & in it stays one word");
        assert_eq!(several("grasp the green bottle"), None);
        // A label with "and" in it keeps its words.
        assert_eq!(target("grasp the salt and pepper shaker"), phrase("shaker", &[], &["salt", "and", "pepper"]));
    }

    #[test]
    fn a_free_hand_is_either_hand() {
        let both = Some(vec![ArmName::Right, ArmName::Left]);
        for text in [
            "grasp the green bottle with a free hand",
            "grasp the green bottle with any free hand",
            "grasp the green bottle using the spare arm",
            "grasp the green bottle with the nearest hand",
            "grasp the green bottle with the best arm",
        ] {
            let parsed = parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!((parsed.target, parsed.arms), (phrase("bottle", &["green"], &[]), both.clone()), "{text}");
        }
        assert_eq!(target("grasp the free sample"), phrase("sample", &[], &["free"]));
        // Not in a hand phrase, "nearest" is a place of the object.
        assert_eq!(target("grasp the nearest cup"), phrase("cup", &[], &["nearest"]));
        assert_eq!(target("grasp the red handed cup"), phrase("cup", &["red"], &["handed"]));
        assert_eq!(parse_command("grasp the left-handed scissors").unwrap().arms, None);
        assert_eq!(target("grasp the left-handed scissors"), phrase("scissors", &[], &["left-handed"]));
    }

    #[test]
    fn pick_up_keeps_an_object_called_up() {
        assert_eq!(target("pick up up"), phrase("up", &[], &[]));
        assert_eq!(target("pick up the up"), phrase("up", &[], &[]));
        assert_eq!(target("pick up the up up"), phrase("up", &[], &[]));
    }

    #[test]
    fn invisible_format_characters_separate_words() {
        let separators = [
            '\u{200B}', '\u{200C}', '\u{200D}', '\u{2060}', '\u{FEFF}', '\u{200E}', '\u{200F}', '\u{202A}', '\u{202B}',
            '\u{202C}', '\u{202D}', '\u{202E}', '\u{2066}', '\u{2067}', '\u{2068}', '\u{2069}',
        ];
        for c in separators {
            let text = format!("{c}grasp{c}the green{c}bottle with the right{c}hand{c}");
            let parsed = parse_command(&text).unwrap_or_else(|e| panic!("{text:?}: {e}"));
            assert_eq!(parsed.target, phrase("bottle", &["green"], &[]), "{text:?}");
            assert_eq!(parsed.arms, Some(vec![ArmName::Right]), "{text:?}");
        }
        // The soft hyphen marks a break inside a word.
        assert_eq!(target("grasp the gr\u{AD}een bot\u{AD}tle"), phrase("bottle", &["green"], &[]));
        assert_eq!(parse_command("\u{200B}\u{AD}\u{FEFF}").unwrap_err(), ParseError::Empty);
    }

    #[test]
    fn lifting_it_after_the_grasp_is_the_grasp() {
        for (text, plain) in [
            ("grasp the jar and lift it", "grasp the jar"),
            ("grasp the jar and lift it up", "grasp the jar"),
            ("grasp the jar, then lift it", "grasp the jar"),
            ("Grasp the red jar and then lift it up, please!", "grasp the red jar"),
            ("pick up the jar and lift it with the left hand", "pick up the jar with the left hand"),
            ("grasp the jar with the right hand and lift it", "grasp the jar with the right hand"),
            ("pick the jar up and pick it up", "pick the jar up"),
        ] {
            assert_eq!(parse_command(text), parse_command(plain), "{text}");
        }
        assert_eq!(parse_command("grasp the jar and lift it").unwrap().several, None);
    }

    #[test]
    fn other_actions_after_the_grasp_are_refused() {
        for (text, action, clause, grasp) in [
            ("grasp the jar and put it on the shelf", "put", "put it on the shelf", "grasp the jar"),
            ("grasp the jar and hand it to me", "hand", "hand it to me", "grasp the jar"),
            ("take the red jar then place it down with the left hand", "place", "place it down with the left hand", "take the red jar"),
            ("grasp the jar and lift it and drop it", "drop", "drop it", "grasp the jar"),
        ] {
            let err = parse_command(text).unwrap_err();
            let expected = ParseError::UnsupportedAction { action: action.into(), clause: clause.into(), grasp: grasp.into() };
            assert_eq!(err, expected, "{text}");
            assert_eq!(err.code(), ErrorCode::UnknownVerb);
            let message = err.to_string();
            for part in [
                format!("{clause:?}"),
                "plans grasps only".to_owned(),
                format!("{action:?} is not one"),
                "a grasp ends with the object lifted".to_owned(),
                format!("send {grasp:?} or \"{grasp} and lift it\""),
            ] {
                assert!(message.contains(&part), "{message} lacks {part}");
            }
        }
        // The verb is judged first, and an action needs an object to act on.
        assert_eq!(parse_command("throw the jar and put it down").unwrap_err(), ParseError::UnknownVerb { verb: "throw".into() });
        assert_eq!(parse_command("grasp and put it down").unwrap_err(), ParseError::NoTarget { verb: "grasp".into() });
    }

    #[test]
    fn a_side_and_a_limb_without_a_preposition_next_to_the_object_are_the_object() {
        let parsed = |text: &str| {
            let parsed = parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            (TargetPhrase { place: None, ..parsed.target }, parsed.arms)
        };
        let left = Some(vec![ArmName::Left]);
        assert_eq!(parsed("grasp the left arm"), (phrase("arm", &[], &["left"]), None));
        assert_eq!(parsed("get me the right hand"), (phrase("hand", &[], &["right"]), None));
        assert_eq!(parsed("grasp the one arm bandit"), (phrase("bandit", &[], &["one", "arm"]), None));
        assert_eq!(parsed("grasp the left hand cream with the right hand"), (phrase("cream", &[], &["left", "hand"]), Some(vec![ArmName::Right])));
        assert_eq!(parsed("grasp the left arm with the left arm"), (phrase("arm", &[], &["left"]), left.clone()));
        assert_eq!(parsed("grasp the spare arm"), (phrase("arm", &[], &["spare"]), None));
        assert_eq!(parsed("grasp the arm"), (phrase("arm", &[], &[]), None));
        assert_eq!(parsed("grasp the robot arm toy"), (phrase("toy", &[], &["robot", "arm"]), None));
        assert_eq!(parsed("grasp the arm using the left hand"), (phrase("arm", &[], &[]), left.clone()));
        // Apart from the object, they are still a hand.
        assert_eq!(parsed("grasp the cup with the left arm"), (phrase("cup", &[], &[]), left.clone()));
        assert_eq!(parsed("grasp the cup left arm"), (phrase("cup", &[], &[]), left.clone()));
        assert_eq!(parsed("left arm, grasp the cup"), (phrase("cup", &[], &[]), left.clone()));
        assert_eq!(parsed("grasp the cup both hands"), (phrase("cup", &[], &[]), Some(vec![ArmName::Right, ArmName::Left])));
        assert_eq!(parsed("grasp the cup with a spare arm"), (phrase("cup", &[], &[]), Some(vec![ArmName::Right, ArmName::Left])));
    }

    #[test]
    fn a_quoted_target_is_an_exact_id() {
        let id = |noun: &str| TargetPhrase { noun: noun.into(), colours: vec![], modifiers: vec![], exact_id: true, place: None };
        for (text, noun) in [
            ("grasp \"the\"", "the"),
            ("grasp 'a'", "a"),
            ("grasp the \u{201C}me\u{201D}", "me"),
            ("please grasp \u{2018}please\u{2019}!", "please"),
            ("pick up \"it\" up", "it"),
            ("grasp \"T\"", "T"),
            ("grasp \"cup 3\", please", "cup 3"),
            ("grasp ' the '", "the"),
        ] {
            assert_eq!(target(text), id(noun), "{text}");
        }
        let parsed = parse_command("grasp \"the\" with the left hand and lift it").unwrap();
        assert_eq!((parsed.target, parsed.arms), (id("the"), Some(vec![ArmName::Left])));
        // Quotes around some words of a target, or apostrophes, are no id.
        assert_eq!(target("grasp the 'green' bottle"), phrase("bottle", &["green"], &[]));
        assert_eq!(target("grasp the kids' cup"), phrase("cup", &[], &["kids"]));
        assert_eq!(target("grasp Anna's 'cup'"), phrase("cup", &[], &["anna's"]));
        let several = parse_command("grasp \"the\" and \"a\"").unwrap().several;
        assert_eq!(several, Some(ParseError::SeveralTargets { verb: "grasp".into(), phrases: vec!["'the'".into(), "'a'".into()] }));
        assert_eq!(parse_command("grasp \"\"").unwrap_err(), ParseError::NoTarget { verb: "grasp".into() });
    }

    #[test]
    fn pick_up_drops_a_trailing_up() {
        assert_eq!(target("pick up the green bottle up"), phrase("bottle", &["green"], &[]));
        let parsed = parse_command("pick up the bottle up with the left hand").unwrap();
        assert_eq!((parsed.target, parsed.arms), (phrase("bottle", &[], &[]), Some(vec![ArmName::Left])));
        assert_eq!(parse_command("pick up the").unwrap_err(), ParseError::NoTarget { verb: "pick up".into() });
    }

    /// A text longer than a command is refused before it is read, with its length; one at
    /// the limits is read as usual.
    #[test]
    fn texts_longer_than_a_command_are_refused_unread() {
        let articles = |n: usize| format!("grasp {}bottle", "the ".repeat(n));
        assert_eq!(parse_command(&articles(MAX_COMMAND_WORDS - 2)).unwrap().target, phrase("bottle", &[], &[]));
        let long = articles(MAX_COMMAND_WORDS - 1);
        assert_eq!(parse_command(&long).unwrap_err(), ParseError::TooLong { words: MAX_COMMAND_WORDS + 1, chars: long.len() });
        // Words joined by commas count as words; a runaway of hand phrases is refused too.
        let commas = format!("grasp {}bottle", "the,".repeat(200));
        assert!(matches!(parse_command(&commas), Err(ParseError::TooLong { words: 202, .. })));
        let hands = format!("grasp the bottle{}", " with the left hand".repeat(8000));
        let err = parse_command(&hands).unwrap_err();
        assert_eq!(err.code(), ErrorCode::PayloadTooLarge);
        assert!(err.to_string().starts_with("the command has 32003 words and 152016 characters; a command has at most 100 words"), "{err}");
        // Characters count apart from words: one 2000-letter word.
        let id = format!("grasp {}", "x".repeat(2000));
        assert_eq!(parse_command(&id).unwrap_err(), ParseError::TooLong { words: 2, chars: 2006 });
        let at_limit = format!("grasp {}", "x".repeat(MAX_COMMAND_CHARS - 6));
        assert!(parse_command(&at_limit).is_ok());
    }

    /// Text typed with combining accents reads as the composed words world names use.
    #[test]
    fn decomposed_text_is_read_composed() {
        assert_eq!(target("grasp the gru\u{308}n tasse"), phrase("tasse", &[], &["grün"]));
        assert_eq!(target("grasp \"cafe\u{301}\""), TargetPhrase { noun: "café".into(), colours: vec![], modifiers: vec![], exact_id: true, place: None });
    }

    /// Full-width text (an input method's full-width mode) and ligatures are read as their
    /// plain letters; a quoted id keeps its exact spelling.
    #[test]
    fn compatibility_forms_are_read_as_plain_letters() {
        let full_width = parse_command("ＰＬＥＡＳＥ ｇｒａｓｐ ｔｈｅ ｇｒｅｅｎ ｂｏｔｔｌｅ\u{3000}ｗｉｔｈ ｔｈｅ ｌｅｆｔ ｈａｎｄ！").unwrap();
        assert_eq!(full_width.target, phrase("bottle", &["green"], &[]));
        assert_eq!(full_width.arms, Some(vec![ArmName::Left]));
        assert_eq!(target("pick up the ﬁsh"), phrase("fish", &[], &[]));
        assert_eq!(target("grasp \"ﬁ_cup\""), TargetPhrase { noun: "ﬁ_cup".into(), colours: vec![], modifiers: vec![], exact_id: true, place: None });
    }
}
