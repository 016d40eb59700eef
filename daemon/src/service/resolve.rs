//! Which object a command means: matching a target description against the world, and
//! choosing the most accessible one when several match.

use std::collections::BTreeMap;
use std::fmt;

use clearway_proto::{ErrorCode, ErrorMsg, ObjectMsg, PlaceSpec, TableMsg, TargetSpec, WorldMsg};

use super::categories::{Kind, Kinds, SharedKinds};
use super::parser::{quoted_list, ParsedCommand, TargetPhrase, ARTICLES, COLOURS};
use super::place_words::{
    at_extreme, at_rank, held_by, in_between, in_between_half, in_half, in_relation, in_relation_half, nearest_to_both, ranked_words, ExtremeMeasure,
    Place, Relation,
    split_place, split_two_adjectives, RelationTest, SecondPlace,
};

/// Nouns that name no label: "the red object" matches every red object.
const GENERIC_NOUNS: &[&str] = &["object", "objects", "thing", "things", "item", "items", "one", "ones", "something", "anything", "whatever"];

/// Words for the speaker, whom the daemon cannot place: "the jar next to me".
const THE_SPEAKER: &[&str] = &["me", "us"];

/// Parts of an object a person may ask to hold it by ("the mug by the handle"); a grasp's
/// pose is the planner's (method.md's grasp pose).
const OBJECT_PARTS: &[&str] = &["handle", "neck", "lid", "cap", "rim", "base", "bottom", "body", "stem", "spout", "top"];

/// Words for a part of the table's rim, which a relation's other object cannot be ("the cup
/// closest to the edge"): the rim is said by its sides.
const TABLE_EDGES: &[&str] = &["edge", "corner", "rim", "border"];

/// A target description, from a sentence or from a structured command.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct TargetQuery {
    /// Exact id (structured commands).
    pub id: Option<String>,
    /// Exact label, case-insensitive (structured commands).
    pub label: Option<String>,
    /// A kind of object the label's head noun must be of (structured commands; a sentence
    /// says it as its noun): its last word, or the word before its complement.
    pub kind: Option<Kind>,
    /// Attributes that must match, values case-insensitive.
    pub attributes: BTreeMap<String, String>,
    /// A word that is the object's id or label (case-insensitive; sentences).
    pub noun: Option<String>,
    /// The words before the noun, in the order said (sentences): attribute values or words
    /// of one, then the label's words before the noun, said in order and together ("salt
    /// and pepper" of "salt and pepper shaker"). Colour words may stand anywhere among them.
    pub modifiers: Vec<String>,
    /// The same words read as an object and where it stands (sentences), for when they fit
    /// no object as they stand: "the cup on the left" is the leftmost cup unless an object's
    /// label or attributes have all these words.
    pub place: Option<Box<PlaceQuery>>,
    /// Objects not meant (sentences): "the cup but not the orange one" leaves out what
    /// "orange one" fits, before any place picks ("the leftmost cup except the orange ones").
    pub except: Vec<TargetQuery>,
    /// The kinds of object its words are read with (see [`Kinds`]).
    pub kinds: SharedKinds,
}

/// A target by where it stands: the object's description and its place.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlaceQuery {
    /// What the object is ("cup" of "the cup on the left").
    pub object: TargetQuery,
    /// Where it stands; a relation's other object by its own description.
    pub place: Place<TargetQuery>,
    /// A second place said with it, which picks first, as a half: `place` picks among the
    /// objects in the half this one points to (see [`split_second_place`]).
    ///
    /// [`split_second_place`]: super::place_words::split_second_place
    pub within: Option<SecondPlace<TargetQuery>>,
    /// Whether the place always applies (a structured command's), rather than only when the
    /// words as they stand fit nothing (a sentence's).
    pub always: bool,
}

impl PlaceQuery {
    /// Of `all`, those that the object's words with the second place unread fit, which come
    /// before the half ("big box" labels): none without a second place, and none for a
    /// structured place, which always applies.
    fn as_said_among<'a>(&self, all: &[&'a ObjectMsg]) -> Vec<&'a ObjectMsg> {
        match &self.within {
            Some(within) if !self.always => described_among(all.iter().copied(), &within.as_said),
            _ => Vec::new(),
        }
    }

    /// What the object's words and the second place say, as the words of `place` see them:
    /// "cup on the right" of "the tallest cup on the right", "small cup" of "the small cup
    /// behind the box".
    fn object_said(&self) -> String {
        match &self.within {
            Some(within) if within.before_noun => within.as_said.to_string(),
            Some(within) => place_said(self.object.to_string(), &within.place),
            None => self.object.to_string(),
        }
    }
}

impl fmt::Display for PlaceQuery {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.within {
            // "jar behind box and left of mug", as said.
            Some(within) if within.jointly => {
                write!(f, "{} and {}", place_said(self.object.to_string(), &self.place), place_said(String::new(), &within.place).trim_start())
            }
            _ => write!(f, "{}", place_said(self.object_said(), &self.place)),
        }
    }
}

/// An object said with a place: "largest cup", "cup on the left", "second cup from the
/// left", "cup next to jar".
fn place_said(object: String, place: &Place<TargetQuery>) -> String {
    match place {
        Place::Extreme(extreme) if extreme.is_size() => format!("{} {object}", extreme.words()),
        Place::Extreme(extreme) => format!("{object} {}", extreme.words()),
        Place::Ranked(extreme, rank) => ranked_words(*extreme, *rank, &object),
        Place::Relative(relation, other) => format!("{object} {} {other}", relation.words()),
        Place::Between(first, second) => format!("{object} between {first} and {second}"),
    }
}

impl TargetQuery {
    /// The target of a parsed sentence with the objects it says are not meant, its words read
    /// with `kinds`.
    pub fn from_command(parsed: &ParsedCommand, kinds: &std::sync::Arc<Kinds>) -> Self {
        let read = |phrase| Self::from_phrase_with(phrase, kinds);
        read(&parsed.target).excluding(parsed.except.iter().map(read).collect())
    }

    /// From a parsed sentence, with the built-in kinds of object.
    pub fn from_phrase(phrase: &TargetPhrase) -> Self {
        Self::from_phrase_with(phrase, &Kinds::built_in())
    }

    /// From a parsed sentence, its words read with `kinds`: colours become the `color`
    /// attribute, and a quoted id is an exact id, as in a structured command.
    pub fn from_phrase_with(phrase: &TargetPhrase, kinds: &std::sync::Arc<Kinds>) -> Self {
        let kinds_used = || SharedKinds(kinds.clone());
        if phrase.exact_id {
            return TargetQuery { id: Some(phrase.noun.clone()), kinds: kinds_used(), ..Self::default() };
        }
        let read = |p: &TargetPhrase| Self::from_phrase_with(p, kinds);
        let place = phrase
            .place
            .as_ref()
            .map(|p| {
                Box::new(PlaceQuery {
                    object: read(&p.object),
                    place: p.place.map(read),
                    within: p.within.as_ref().map(|w| SecondPlace { place: w.place.map(read), as_said: read(&w.as_said), before_noun: w.before_noun, jointly: w.jointly }),
                    always: false,
                })
            });
        let mut query =
            TargetQuery { noun: Some(phrase.noun.clone()), modifiers: phrase.modifiers.clone(), place, kinds: kinds_used(), ..Self::default() };
        if let [only] = phrase.colours.as_slice() {
            query.attributes.insert("color".into(), only.clone());
        } else {
            query.modifiers.extend(phrase.colours.iter().cloned());
        }
        query.modifiers.retain(|m| !GENERIC_NOUNS.contains(&m.as_str()));
        query
    }

    /// The query with `except` as the objects not meant, its place's object and second place
    /// too (a place picks among the objects meant).
    pub fn excluding(mut self, except: Vec<TargetQuery>) -> Self {
        if let Some(place) = &mut self.place {
            place.object.except.clone_from(&except);
            if let Some(within) = &mut place.within {
                within.as_said.except.clone_from(&except);
            }
        }
        self.except = except;
        self
    }

    /// From a structured command's target; its place, if it has one, always applies. Errors
    /// on a place that is neither an extreme nor a relation with its other object.
    pub fn from_spec(spec: &TargetSpec) -> Result<Self, ErrorMsg> {
        Self::from_spec_with(spec, &Kinds::built_in())
    }

    /// [`TargetQuery::from_spec`] with `kinds` for its `kind` fields.
    pub fn from_spec_with(spec: &TargetSpec, kinds: &std::sync::Arc<Kinds>) -> Result<Self, ErrorMsg> {
        // Composed, as world names are (see `validate`).
        let composed = |s: &String| -> String { unicode_normalization::UnicodeNormalization::nfc(s.as_str()).collect() };
        let kind = match spec.kind.as_deref().map(|k| folded(k.trim())) {
            None => None,
            Some(k) => Some(kind_of(kinds, &k).cloned().ok_or_else(|| {
                let known = kinds.iter().map(|c| format!("{:?}", c.name())).collect::<Vec<_>>().join(", ");
                ErrorMsg { code: ErrorCode::InvalidValue, message: format!("the target's \"kind\": no kind of object is called {k:?}; the kinds are {known}") }
            })?),
        };
        let except = spec.except.iter().map(|e| Self::from_spec_with(e, kinds)).collect::<Result<Vec<_>, _>>()?;
        let base = TargetQuery {
            id: spec.id.as_ref().map(composed),
            label: spec.label.as_ref().map(composed),
            kind,
            attributes: spec.attributes.iter().map(|(k, v)| (composed(k), composed(v))).collect(),
            kinds: SharedKinds(kinds.clone()),
            ..Self::default()
        }
        .excluding(except);
        let Some(place) = &spec.place else { return Ok(base) };
        let wrong = |message: &str| Err(place_error("the target's \"place\"", message));
        let relational = |p: &Place<TargetQuery>| matches!(p, Place::Relative(..) | Place::Between(..));
        let first = Self::place_of_spec(place, "the target's \"place\"", kinds)?;
        // A structured place always applies: the words as they stand (`as_said`) are never
        // tried first.
        let within = match (place.within.as_deref(), place.also.as_deref()) {
            (None, None) => None,
            (Some(_), Some(_)) => return wrong("a place has a \"within\" or an \"also\", not both"),
            (Some(w), None) if w.within.is_some() || w.also.is_some() => return wrong("a \"within\" has no \"within\" of its own, nor an \"also\""),
            (None, Some(a)) if a.within.is_some() || a.also.is_some() => return wrong("an \"also\" has no \"within\" or \"also\" of its own"),
            (Some(w), None) => Some(SecondPlace { place: Self::place_of_spec(w, "the target's \"place\" \"within\"", kinds)?, as_said: base.clone(), before_noun: false, jointly: false }),
            (None, Some(a)) => {
                let also = Self::place_of_spec(a, "the target's \"place\" \"also\"", kinds)?;
                if !(relational(&first) && relational(&also)) {
                    return wrong("an \"also\" joins two relations: give the place and its \"also\" each a \"relation\" (an extreme goes in \"within\")");
                }
                Some(SecondPlace { place: also, as_said: base.clone(), before_noun: false, jointly: true })
            }
        };
        let place = first;
        Ok(TargetQuery { place: Some(Box::new(PlaceQuery { object: base.clone(), place, within, always: true })), ..base })
    }

    /// A structured place read (`what` names it in errors): an extreme (with its rank) or a
    /// relation with its other object; what it lacks otherwise.
    fn place_of_spec(place: &PlaceSpec, what: &str, kinds: &std::sync::Arc<Kinds>) -> Result<Place<TargetQuery>, ErrorMsg> {
        let wrong = |message: &str| Err(place_error(what, message));
        let read = |spec: &TargetSpec| Self::from_spec_with(spec, kinds);
        let between = Some(Relation::Between);
        Ok(match (place.extreme, place.rank, place.relation, &place.of, &place.and) {
            (None, None, Some(Relation::Between), Some(first), Some(second)) => Place::Between(read(first)?, read(second)?),
            (None, None, Some(Relation::Between), _, _) => return wrong("\"between\" names its two other objects in \"of\" and \"and\""),
            (_, _, relation, _, Some(_)) if relation != between => return wrong("\"and\" goes with the relation \"between\" only"),
            (Some(_), Some(0), None, None, _) => return wrong("\"rank\" counts from 1 (the extreme itself)"),
            (Some(extreme), None | Some(1), None, None, _) => Place::Extreme(extreme),
            (Some(extreme), Some(rank), None, None, _) => Place::Ranked(extreme, rank as usize),
            (None, None, Some(relation), Some(other), _) => Place::Relative(relation, read(other)?),
            (Some(_), _, Some(_), _, _) => return wrong("give an \"extreme\" or a \"relation\", not both"),
            (None, _, Some(_), None, _) => return wrong("a \"relation\" names its other object in \"of\""),
            (None, Some(_), Some(_), Some(_), _) => return wrong("\"rank\" goes with an \"extreme\", not a \"relation\""),
            (Some(_), _, None, Some(_), _) => return wrong("\"of\" goes with a \"relation\", not an \"extreme\""),
            (None, _, None, _, _) => return wrong("give an \"extreme\" (left, right, front, back, nearest, farthest, largest, smallest, tallest, shortest, middle, table_middle) or a \"relation\" (next_to, behind, in_front_of, left_of, right_of, far_from) with \"of\", or \"between\" with \"of\" and \"and\""),
        })
    }

    /// Whether the query is a generic noun alone ("the object", "that one", "the thing"),
    /// which fits every object.
    pub fn names_nothing_particular(&self) -> bool {
        self.noun_alone().is_some_and(|n| GENERIC_NOUNS.contains(&n.as_str()))
    }

    /// The noun, lower case, when the query is a noun and nothing else ("object", "it").
    fn noun_alone(&self) -> Option<String> {
        let alone = self.place.is_none()
            && self.id.is_none()
            && self.label.is_none()
            && self.kind.is_none()
            && self.attributes.is_empty()
            && self.modifiers.is_empty()
            && self.except.is_empty();
        self.noun.as_deref().filter(|_| alone).map(str::to_lowercase)
    }

    /// The query without the shade words said right before a colour ("dark" of "dark blue
    /// mug"), none when it has none.
    fn without_shades(&self) -> Option<TargetQuery> {
        let colour_at = |i: usize| {
            self.modifiers.get(i).is_some_and(|m| COLOURS.contains(&m.as_str()))
                || (i == self.modifiers.len() && (self.attributes.contains_key("color") || self.noun.as_deref().is_some_and(|n| COLOURS.contains(&n))))
        };
        let shade = |i: usize| SHADES.contains(&self.modifiers[i].as_str()) && colour_at(i + 1);
        let kept: Vec<String> = (0..self.modifiers.len()).filter(|&i| !shade(i)).map(|i| self.modifiers[i].clone()).collect();
        (kept.len() < self.modifiers.len()).then(|| TargetQuery { modifiers: kept, ..self.clone() })
    }

    /// Whether the query is an id and nothing else (`grasp "the"`, `{"id": "the"}`).
    pub fn names_an_id_alone(&self) -> bool {
        self.id.is_some() && self.label.is_none() && self.kind.is_none() && self.attributes.is_empty() && self.noun.is_none() && self.modifiers.is_empty()
    }

    /// Whether the query says anything at all (a place alone does: "the leftmost", and so do
    /// the objects not meant alone: `{"except": [...]}`).
    pub fn is_empty(&self) -> bool {
        self.place.is_none()
            && self.id.is_none()
            && self.label.is_none()
            && self.kind.is_none()
            && self.except.is_empty()
            && self.attributes.is_empty()
            && self.noun.is_none()
            && self.modifiers.is_empty()
    }

    /// Whether `object`'s attribute `key` is `value`. A sentence's colour (a query with a
    /// noun) is also a word of the object's colour: "blue" of "dark blue", which "the dark
    /// blue cup" then says with "dark"; a structured command's attribute is the whole value.
    fn attribute_matches(&self, object: &ObjectMsg, key: &str, value: &str) -> bool {
        let sentence_colour = self.noun.is_some() && matches!(key, "color" | "colour");
        let said = sentence_colour.then(|| folded(value));
        let fits = |v: &String| same_text(v, value) || said.as_ref().is_some_and(|said| name_words(v).iter().any(|w| w == said));
        let get = |k: &str| object.attributes.get(k).is_some_and(fits);
        get(key) || (key == "color" && get("colour")) || (key == "colour" && get("color"))
    }

    /// Whether `object` fits the description, the noun read as `reading` says.
    fn matches(&self, object: &ObjectMsg, reading: NounReading) -> bool {
        if self.id.as_ref().is_some_and(|id| *id != object.id) {
            return false;
        }
        if self.label.as_ref().is_some_and(|l| !same_text(l, &object.label)) {
            return false;
        }
        let label_words = name_words(&object.label);
        if self.kind.as_ref().is_some_and(|kind| !is_of_kind(kind, &label_words)) {
            return false;
        }
        if !self.attributes.iter().all(|(k, v)| self.attribute_matches(object, k, v)) {
            return false;
        }
        let Some(noun) = &self.noun else {
            return self.modifiers_fit(object, &label_words, NounPlace::Elsewhere);
        };
        let lower = folded(noun);
        // Whether the noun is this label word, as written or (loosely) its plural.
        let names_word = |word: &String| match reading {
            NounReading::AsWritten => *word == lower,
            NounReading::Singular => *word == lower || singular_forms(&lower).contains(word),
            NounReading::ExactId | NounReading::Category => false,
        };
        let ends_label = match reading {
            NounReading::ExactId => false,
            NounReading::AsWritten | NounReading::Singular => label_words.last().is_some_and(names_word) || same_text(&object.label, noun),
            // The category stands for the label's head noun: "coffee drink" fits "coffee mug".
            NounReading::Category => kind_of(&self.kinds.0, &lower).is_some_and(|kind| is_of_kind(kind, &label_words)),
        };
        // A label with a complement is also named by its head noun: "the bottle", "the water
        // bottle" for "bottle of water".
        let head = complement_head(&label_words).filter(|&at| names_word(&label_words[at]));
        // A colour alone names what has it: "grasp the green" is "the green one".
        let names_otherwise = match reading {
            NounReading::ExactId => *noun == object.id,
            NounReading::Category => false,
            NounReading::AsWritten | NounReading::Singular => {
                GENERIC_NOUNS.contains(&lower.as_str())
                    || same_text(&object.id, noun)
                    || (COLOURS.contains(&lower.as_str()) && has_colour(object, &label_words, &lower))
            }
        };
        (ends_label && self.modifiers_fit(object, &label_words, NounPlace::LabelEnd))
            || head.is_some_and(|at| self.modifiers_fit(object, &label_words, NounPlace::Head(at)))
            || (names_otherwise && self.modifiers_fit(object, &label_words, NounPlace::Elsewhere))
            || (reading != NounReading::ExactId && self.says_id_aloud(object, &label_words))
    }

    /// Whether the noun and the word before it say `object`'s id as speech gives it: "bottle
    /// 1" for `bottle_1`, "cup 3" for `cup-3` or `cup3` (a number as the noun, the id's other
    /// part before it, any case), and the other words fit the object.
    fn says_id_aloud(&self, object: &ObjectMsg, label_words: &[String]) -> bool {
        let Some(number) = self.noun.as_deref().and_then(number_said) else { return false };
        // "cup number 3", "cup no 3".
        let words = match self.modifiers.as_slice() {
            [rest @ .., marker] if matches!(marker.to_lowercase().as_str(), "number" | "no" | "nr" | "num") => rest,
            all => all,
        };
        let Some((head, others)) = words.split_last() else { return false };
        let spoken = ["_", "-", ""].iter().any(|joint| same_text(&object.id, &format!("{head}{joint}{number}")));
        spoken && words_fit(others, object, label_words, NounPlace::Elsewhere)
    }

    /// Whether the modifiers fit `object`, whose lower-case label is `label_words`: each
    /// colour word is an attribute value, a word of one, or a word of the label; the other
    /// words are attribute words followed by label words that [`label_words_fit`].
    fn modifiers_fit(&self, object: &ObjectMsg, label_words: &[String], noun: NounPlace) -> bool {
        words_fit(&self.modifiers, object, label_words, noun)
    }
}

/// The number `word` says, in digits: "3" or "three" (up to twenty, as ids are said aloud).
fn number_said(word: &str) -> Option<String> {
    const WORDS: &[&str] = &[
        "zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven", "twelve", "thirteen",
        "fourteen", "fifteen", "sixteen", "seventeen", "eighteen", "nineteen", "twenty",
    ];
    if !word.is_empty() && word.bytes().all(|b| b.is_ascii_digit()) {
        return Some(word.to_owned());
    }
    WORDS.iter().position(|w| word.eq_ignore_ascii_case(w)).map(|n| n.to_string())
}

/// [`TargetQuery::modifiers_fit`] for the words `modifiers`.
fn words_fit(modifiers: &[String], object: &ObjectMsg, label_words: &[String], noun: NounPlace) -> bool {
    let (colours, others): (Vec<&str>, Vec<&str>) = modifiers.iter().map(String::as_str).partition(|m| COLOURS.contains(m));
    if !colours.iter().all(|c| has_colour(object, label_words, c)) {
        return false;
    }
    (0..=others.len()).any(|split| others[..split].iter().all(|m| attribute_word(object, m)) && label_words_fit(&others[split..], label_words, noun))
}

/// Whether `word` (lower case) is one of `object`'s attribute values or a word of one.
fn attribute_word(object: &ObjectMsg, word: &str) -> bool {
    object.attributes.values().any(|v| same_text(v, word) || name_words(v).iter().any(|w| w == word))
}

/// Whether `object` (whose lower-case label is `label_words`) has the colour word `colour`:
/// as an attribute word or a word of its label.
fn has_colour(object: &ObjectMsg, label_words: &[String], colour: &str) -> bool {
    attribute_word(object, colour) || label_words.iter().any(|w| w == colour)
}

/// Where the noun of a sentence stands in an object's label.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum NounPlace {
    /// The noun is the label's last word ("shaker" of "salt and pepper shaker").
    LabelEnd,
    /// The noun is the head noun of a label with a complement, at this word ("bottle" of
    /// "bottle of water"; see [`complement_head`]).
    Head(usize),
    /// The noun is the object's id or a generic noun ("T", "object"): no part of the label.
    Elsewhere,
}

/// Whether `said`, the label words said before the noun, are words of `label` in its order
/// and together: right before its last word when the noun is that word ("pepper shaker" fits
/// "salt and pepper shaker", "salt shaker" does not), right before its head noun or all of its
/// complement when the noun is the head ("sparkling water bottle" fits "bottle of sparkling
/// water", "glass bottle" fits "glass bottle of water"), anywhere otherwise. Colour words are
/// left out on both sides, as colours may be said in any order, and so are the articles,
/// which a sentence's target drops ("the cup of the day" fits "cup of the day"). Word order
/// and contiguity are what tell "the salt shaker and the pepper shaker" (two objects) from
/// "the salt and pepper shaker" (one).
fn label_words_fit<'a>(said: &[&str], label: &'a [String], noun: NounPlace) -> bool {
    if said.is_empty() {
        return true;
    }
    let unsaid = |words: &'a [String]| -> Vec<&'a str> { words.iter().map(String::as_str).filter(|w| !COLOURS.contains(w) && !ARTICLES.contains(w)).collect() };
    match noun {
        NounPlace::LabelEnd => unsaid(&label[..label.len().saturating_sub(1)]).ends_with(said),
        NounPlace::Head(at) => unsaid(&label[..at]).ends_with(said) || unsaid(&label[at + 2..]) == said,
        NounPlace::Elsewhere => unsaid(label).windows(said.len()).any(|window| window == said),
    }
}

/// The words of a world name (a label or an attribute value) as a command says them: lower
/// case (see [`folded`]), split at spaces and at underscores, which perception's class names
/// use for spaces ("mustard_bottle", "003_cracker_box") and speech never says. Hyphens stay:
/// "coca-cola" is one word as it is typed.
fn name_words(name: &str) -> Vec<String> {
    folded(name).split(|c: char| c.is_whitespace() || c == '_').filter(|w| !w.is_empty()).map(str::to_owned).collect()
}

/// Whether two words are the same but for case, in any script ("Tasse À Thé", "tasse à thé"),
/// and for compatibility forms ("ｃｕｐ", "cup"; "ﬁsh", "fish"), as commands are read.
fn same_text(a: &str, b: &str) -> bool {
    a.eq_ignore_ascii_case(b) || folded(a) == folded(b)
}

/// `s` in lower case with its compatibility forms folded (NFKC), as the words of a command
/// are read: what a world name is compared in.
fn folded(s: &str) -> String {
    if s.is_ascii() {
        s.to_ascii_lowercase()
    } else {
        unicode_normalization::UnicodeNormalization::nfkc(s).collect::<String>().to_lowercase()
    }
}

/// How a sentence's noun may name an object, loosest last: the readings are tried in order
/// and the first that matches anything wins.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum NounReading {
    /// The noun is an object's id, case and all ("grasp T").
    ExactId,
    /// The noun is an id or a label as written, any case ("grasp the glasses" and a label "glasses").
    AsWritten,
    /// The noun may also be a plural of the label's last word ("grasp the glasses" and a label "glass").
    Singular,
    /// The noun may also name a kind of object that the label's last word is of ("bring me a
    /// drink" and a label "water bottle"; see [`categories`](super::categories)).
    Category,
}

/// Words that open a label's complement, after its head noun: "bottle of water", "mug with a
/// handle", "box for screws".
const COMPLEMENT_WORDS: &[&str] = &["of", "with", "for"];

/// Where the head noun of a label (its lower-case words) with a complement stands: the word
/// before the first of [`COMPLEMENT_WORDS`] when that has words on both sides ("bottle" of
/// "green bottle of water"); none otherwise ("kit for"), the head then being the last word.
fn complement_head(label_words: &[String]) -> Option<usize> {
    let at = label_words.iter().position(|w| COMPLEMENT_WORDS.contains(&w.as_str()))?;
    (at > 0 && at + 1 < label_words.len()).then(|| at - 1)
}

/// Whether a label of the words `label_words` (lower case) is of `kind`: its head noun (its
/// last word, or the word before its complement: "bottle" of "bottle of water"), or a
/// singular of it, is one of the kind's head nouns.
fn is_of_kind(kind: &Kind, label_words: &[String]) -> bool {
    let covers = |head: &String| kind.covers(head) || singular_forms(head).iter().any(|s| kind.covers(s));
    label_words.last().is_some_and(covers) || complement_head(label_words).is_some_and(|at| covers(&label_words[at]))
}

/// The kind of `kinds` that `noun` (lower case) names, itself or as a plural ("drinks",
/// "containers").
fn kind_of<'k>(kinds: &'k Kinds, noun: &str) -> Option<&'k Kind> {
    kinds.named(noun).or_else(|| singular_forms(noun).iter().find_map(|s| kinds.named(s)))
}

/// The singulars an English plural may stand for, loosely: "berries" -> "berry", "boxes" ->
/// "box", "cups" -> "cup" ("bottles" also gives "bottl", which matches no label).
fn singular_forms(plural: &str) -> Vec<String> {
    let stem = |suffix: &str| plural.strip_suffix(suffix).filter(|stem| !stem.is_empty());
    let mut forms = Vec::new();
    forms.extend(stem("ies").map(|stem| format!("{stem}y")));
    forms.extend(stem("es").map(str::to_owned));
    forms.extend(stem("s").map(str::to_owned));
    forms
}

impl fmt::Display for TargetQuery {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Words that say a place are shown read so: "white cup at the back".
        if let Some(place) = &self.place {
            return write!(f, "{place}");
        }
        let mut words: Vec<String> = self.modifiers.clone();
        words.extend(self.attributes.values().cloned());
        words.extend(self.kind.as_ref().map(|k| k.name().to_owned()));
        words.extend(self.label.iter().cloned());
        words.extend(self.noun.iter().cloned());
        if let Some(id) = &self.id {
            words.push(format!("id {id}"));
        }
        write!(f, "{}", words.join(" "))?;
        if !self.except.is_empty() {
            write!(f, " except {}", self.except.iter().map(|e| e.to_string()).collect::<Vec<_>>().join(" and "))?;
        }
        Ok(())
    }
}

/// The chosen target and the other objects that matched.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolution {
    /// The object to grasp.
    pub target: String,
    /// The other matches, most accessible first.
    pub alternatives: Vec<String>,
}

/// Ids of the table objects that fit `query`, sorted. An exact id match wins over label
/// matches ("grasp T" means object T even if another object is labelled "t"), and a label as
/// written over a plural reading ("grasp the glasses" means the glasses, not a glass, if the
/// table has both).
pub fn matching_objects(world: &WorldMsg, query: &TargetQuery) -> Vec<String> {
    matching_among(&world.objects, &world.table, query).into_iter().map(|o| o.id.clone()).collect()
}

/// Ids of the table objects that a replan may keep as the target of `query`: those that fit
/// it, and when its words say a place, every object that fits the rest of them. A place is
/// where the object stood when the command was given: the steps move objects, so the cup
/// that was the leftmost may not be the leftmost any more, and it is still the one meant.
pub fn objects_still_fitting(world: &WorldMsg, query: &TargetQuery) -> Vec<String> {
    let mut ids = matching_objects(world, query);
    if let Some(place) = &query.place {
        ids.extend(matching_objects(world, &place.object));
        ids.sort();
        ids.dedup();
    }
    ids
}

/// Why no table object stands where `query` says, when it says a place: which part of the
/// description fits nothing, or that nothing that fits stands there.
fn place_failure(world: &WorldMsg, query: &TargetQuery) -> Option<String> {
    let place = query.place.as_ref()?;
    let all: Vec<&ObjectMsg> = world.objects.iter().collect();
    let fitting = described_among(all.iter().copied(), &place.object);
    if fitting.is_empty() {
        if place.within.is_some() && says_a_place_of_its_own(&place.object) {
            return Some(format!(
                "\"{place}\" says three places, and a description is read with two at most (one before the noun or a rank, and one after it): \"{}\" still says one",
                place.object
            ));
        }
        return Some(format!("no object on the table matches \"{}\" (of \"{place}\")", place.object));
    }
    let Some(within) = &place.within else { return why_none_there(world, place, &place.object.to_string(), &fitting, &place.place) };
    let as_said = place.as_said_among(&all);
    if !as_said.is_empty() {
        return why_none_there(world, place, &within.as_said.to_string(), &as_said, &place.place);
    }
    let half = in_half_of(&all, &world.table, &fitting, within);
    if half.is_empty() {
        return why_none_there(world, place, &place.object.to_string(), &fitting, &within.place);
    }
    why_none_there(world, place, &place.object_said(), &half, &place.place)
}

/// Whether the words of a sentence's query (its modifiers and noun) still say a place: left
/// in the object's words of a description with two places, it is a third, which is not read.
fn says_a_place_of_its_own(query: &TargetQuery) -> bool {
    let words: Vec<String> = query.modifiers.iter().cloned().chain(query.noun.clone()).collect();
    split_place(&words).is_some() || split_two_adjectives(&words).is_some()
}

/// Why none of `fitting` (the objects that fit `described`) stands at `at`, a part of
/// `place`; none when the part cannot be the reason (an extreme always has an object).
fn why_none_there(world: &WorldMsg, place: &PlaceQuery, described: &str, fitting: &[&ObjectMsg], at: &Place<TargetQuery>) -> Option<String> {
    let listed = |found: &[&ObjectMsg]| found.iter().map(|o| o.id.as_str()).collect::<Vec<_>>().join(", ");
    match at {
        Place::Relative(relation, other) => {
            let others = matching_among(&world.objects, &world.table, other);
            if others.is_empty() && other.noun_alone().is_some_and(|n| THE_SPEAKER.contains(&n.as_str())) {
                return Some(format!(
                    "\"{place}\" places the target by you, but the daemon does not know where you stand: place it by the robot (\"{} you\") or by an object on the table",
                    relation.words()
                ));
            }
            if others.is_empty() {
                let noun = other.noun.as_deref().map(str::to_lowercase).unwrap_or_default();
                return Some(if *relation == Relation::NextTo && OBJECT_PARTS.contains(&noun.as_str()) {
                    format!(
                        "\"{place}\" reads \"by the {noun}\" as a part of the object to hold it by, which the planner does not choose: a grasp takes an object round its side, at mid-height, from the sector the accessibility histogram picks; send the command without it"
                    )
                } else if TABLE_EDGES.contains(&noun.as_str()) {
                    format!(
                        "\"{place}\" places the target by the table's {noun}, which is said by its side: \"on the left\", \"on the right\", \"at the front\" (the robot's side) or \"at the back\""
                    )
                } else {
                    format!("no object on the table matches \"{other}\", which the target is to be {} (\"{place}\")", relation.words())
                });
            }
            let why = match relation {
                Relation::NextTo => "an object is not next to itself",
                Relation::FarFrom => "an object is not far from itself",
                _ => "a direction from an object is the quarter of the table around it that faces that way",
            };
            Some(format!(
                "no object that fits \"{described}\" ({}) stands {} \"{other}\" ({}): {why}",
                listed(fitting),
                relation.words(),
                listed(&others)
            ))
        }
        Place::Ranked(_, rank) => Some(format!(
            "only {} object{} on the table fit \"{described}\" ({}): \"{place}\" names none",
            fitting.len(),
            if fitting.len() == 1 { "" } else { "s" },
            listed(fitting),
        ))
        .filter(|_| fitting.len() < *rank),
        Place::Between(first, second) => {
            let (firsts, seconds) = (matching_among(&world.objects, &world.table, first), matching_among(&world.objects, &world.table, second));
            if let Some(missing) = [(first, &firsts), (second, &seconds)].iter().find(|(_, found)| found.is_empty()).map(|(said, _)| said) {
                return Some(format!("no object on the table matches \"{missing}\", which the target is to be between (\"{place}\")"));
            }
            Some(format!(
                "no object that fits \"{described}\" ({}) stands between \"{first}\" ({}) and \"{second}\" ({}): between two objects is inside the square whose diagonal joins them",
                listed(fitting),
                listed(&firsts),
                listed(&seconds)
            ))
        }
        Place::Extreme(_) => None,
    }
}

/// The objects of `objects` that fit `query`: as its words stand, by the first reading of
/// the noun that fits any, else, when the words say a place, the objects that fit the rest of
/// them and stand there (see [`place_words`](super::place_words)).
fn matching_among<'a>(objects: impl IntoIterator<Item = &'a ObjectMsg> + Clone, table: &TableMsg, query: &TargetQuery) -> Vec<&'a ObjectMsg> {
    match &query.place {
        Some(place) if place.always => placed_among(objects, table, place),
        Some(place) => {
            let found = described_among(objects.clone(), query);
            if found.is_empty() { placed_among(objects, table, place) } else { found }
        }
        None => described_among(objects, query),
    }
}

/// The objects of `objects` that fit `place`'s object and stand where it says (in the half
/// its second place points to first, when it says one).
fn placed_among<'a>(objects: impl IntoIterator<Item = &'a ObjectMsg>, table: &TableMsg, place: &PlaceQuery) -> Vec<&'a ObjectMsg> {
    let all: Vec<&ObjectMsg> = objects.into_iter().collect();
    let as_said = place.as_said_among(&all);
    let fitting = match &place.within {
        Some(within) if as_said.is_empty() => {
            let fitting = in_half_of(&all, table, &described_among(all.iter().copied(), &place.object), within);
            if within.jointly {
                return nearest_to_both(&fitting, &others_found(&all, table, &place.place), &others_found(&all, table, &within.place));
            }
            fitting
        }
        Some(_) => as_said,
        None => described_among(all.iter().copied(), &place.object),
    };
    match &place.place {
        Place::Extreme(extreme) => at_extreme(&fitting, *extreme, table),
        Place::Ranked(extreme, rank) => at_rank(&fitting, *extreme, *rank, table),
        Place::Relative(relation, other) => in_relation(&fitting, *relation, &matching_among(all.iter().copied(), table, other)),
        Place::Between(first, second) => {
            in_between(&fitting, &matching_among(all.iter().copied(), table, first), &matching_among(all.iter().copied(), table, second))
        }
    }
}

/// `place` with the objects its other descriptions fit in `all`.
fn others_found<'a>(all: &[&'a ObjectMsg], table: &TableMsg, place: &Place<TargetQuery>) -> Place<Vec<&'a ObjectMsg>> {
    place.map(|other| matching_among(all.iter().copied(), table, other))
}

/// Of `fitting` (some of `all`), the half that the second place `within` points to: the
/// better half by an extreme's measure (a rank's too), the nearer half of those in a
/// relation; every object it holds for when it is said jointly with the other place.
fn in_half_of<'a>(all: &[&'a ObjectMsg], table: &TableMsg, fitting: &[&'a ObjectMsg], within: &SecondPlace<TargetQuery>) -> Vec<&'a ObjectMsg> {
    if within.jointly {
        return held_by(fitting, &others_found(all, table, &within.place));
    }
    match &within.place {
        Place::Extreme(extreme) | Place::Ranked(extreme, _) => in_half(fitting, *extreme, table),
        Place::Relative(relation, other) => in_relation_half(fitting, *relation, &matching_among(all.iter().copied(), table, other)),
        Place::Between(first, second) => {
            in_between_half(fitting, &matching_among(all.iter().copied(), table, first), &matching_among(all.iter().copied(), table, second))
        }
    }
}

/// The objects of `objects` that fit `query`'s words as they stand ([`described_as_said`])
/// and none of the objects not meant (`query.except`).
fn described_among<'a>(objects: impl IntoIterator<Item = &'a ObjectMsg> + Clone, query: &TargetQuery) -> Vec<&'a ObjectMsg> {
    let found = described_as_said(objects.clone(), query);
    if query.except.is_empty() {
        return found;
    }
    let excluded: Vec<&ObjectMsg> = query.except.iter().flat_map(|e| described_among(objects.clone(), e)).collect();
    found.into_iter().filter(|o| !excluded.iter().any(|x| std::ptr::eq(*x, *o))).collect()
}

/// The objects of `objects` that fit `query`'s words as they stand, by the first reading of
/// the noun that fits any; when none does, the same without the shades of its colours ("dark
/// blue mug" is a blue mug unless some object's attributes say "dark").
fn described_as_said<'a>(objects: impl IntoIterator<Item = &'a ObjectMsg> + Clone, query: &TargetQuery) -> Vec<&'a ObjectMsg> {
    let readings: &[NounReading] = if query.noun.is_some() {
        &[NounReading::ExactId, NounReading::AsWritten, NounReading::Singular, NounReading::Category]
    } else {
        &[NounReading::AsWritten]
    };
    for &reading in readings {
        let found: Vec<&ObjectMsg> = objects.clone().into_iter().filter(|o| query.matches(o, reading)).collect();
        if !found.is_empty() {
            return found;
        }
    }
    match query.without_shades() {
        Some(plain) => described_as_said(objects, &plain),
        None => Vec::new(),
    }
}

/// Words for the shade of a colour: "light green", "dark blue".
const SHADES: &[&str] = &["light", "dark", "pale", "bright", "deep", "pastel"];

/// Pronouns a target may be said with, which name no object in a command of their own.
const PRONOUNS: &[&str] = &["it", "them", "these", "those"];

/// What an error adds for a target that is a pronoun alone ("grasp it"): each command is read
/// by itself, so a pronoun refers to nothing; empty for other targets.
fn pronoun_hint(query: &TargetQuery) -> &'static str {
    if query.noun_alone().is_some_and(|n| PRONOUNS.contains(&n.as_str())) {
        " (each command is read on its own, so a pronoun refers to nothing: say the object, e.g. \"grasp the green bottle\")"
    } else {
        ""
    }
}

/// Words that put an object in or under another ("the cup inside the box"; "on top" too),
/// which no object of the world is: every one stands on the table.
const STACKING: &[&str] = &["atop", "inside", "into", "under", "underneath", "beneath", "within"];

/// Sides an approach comes from, after "from": "grasp the bottle from the left".
const APPROACH_SIDES: &[&str] = &["left", "right", "front", "back", "rear", "side", "behind", "above", "top", "below"];

/// Words that say when or how often, which a command does not: it is planned when it comes,
/// for one grasp.
const TIMING: &[&str] = &["later", "soon", "tomorrow", "tonight", "seconds", "minutes", "hours", "twice", "times"];

/// What an error adds for a target whose words say what no description of an object can: an
/// approach ("from the left", which the planner chooses), a stack ("on top of the box", where
/// every object stands on the table) or a time ("in 5 seconds", "twice"); empty otherwise.
fn unreadable_words_hint(query: &TargetQuery) -> &'static str {
    let words: Vec<String> = query.modifiers.iter().cloned().chain(query.noun.clone()).map(|w| w.to_lowercase()).collect();
    let has = |set: &[&str]| words.iter().any(|w| set.contains(&w.as_str()));
    if words.windows(2).any(|pair| pair[0] == "from" && APPROACH_SIDES.contains(&pair[1].as_str())) {
        " (\"from\" a side says how to approach, which the planner chooses itself: the open sector with the least obstruction that an arm can take the object from; send the command without it)"
    } else if has(STACKING) || words.windows(2).any(|pair| pair[0] == "on" && pair[1] == "top") {
        " (every object stands on the table, none on, in or under another: say where it stands, e.g. \"the cup next to the box\")"
    } else if has(TIMING) {
        " (a command is planned when it arrives, for one grasp: send it when it is meant, once for each grasp)"
    } else {
        ""
    }
}

/// What is wrong with a structured place, `what` naming it.
fn place_error(what: &str, message: &str) -> ErrorMsg {
    ErrorMsg { code: ErrorCode::InvalidValue, message: format!("{what}: {message}") }
}

/// "T (green bottle)": an object as error messages name it.
fn describe_object(o: &ObjectMsg) -> String {
    let mut words: Vec<&str> = o.attributes.values().map(String::as_str).collect();
    words.push(&o.label);
    format!("{} ({})", o.id, words.join(" "))
}

/// "; the left hand holds T (green bottle)": what the hands hold that fits `query`, for the
/// error of a target not on the table (an object a plan grasped is in a hand, not gone); empty
/// when no held object fits.
fn held_matches(world: &WorldMsg, query: &TargetQuery) -> String {
    let found = matching_among(world.held.iter().map(|h| &h.object), &world.table, query);
    world
        .held
        .iter()
        .filter(|h| found.iter().any(|o| o.id == h.object.id))
        .map(|h| format!("; the {} hand holds {}", h.arm.as_str(), describe_object(&h.object)))
        .collect()
}

/// How many of a category's members an error names.
const CATEGORY_MEMBERS_SHOWN: usize = 8;

/// What comes near a sentence's target that fits nothing, for its error: the objects its noun
/// alone fits when the other words rule them out ("grey mug": the mugs there), else what a
/// category noun covers ("fruit": apples, bananas, ...), else the labels and ids that its noun
/// may be a slip of ("botle": "bottle"); empty when none of these.
fn near_misses(world: &WorldMsg, query: &TargetQuery) -> String {
    let Some(noun) = query.noun.as_ref().filter(|_| query.id.is_none() && query.place.is_none()) else { return String::new() };
    if PRONOUNS.contains(&folded(noun).as_str()) {
        return String::new();
    }
    let noun_alone = TargetQuery { noun: Some(noun.clone()), kinds: query.kinds.clone(), ..TargetQuery::default() };
    let fitting = matching_among(&world.objects, &world.table, &noun_alone);
    if !fitting.is_empty() && !GENERIC_NOUNS.contains(&folded(noun).as_str()) {
        return format!("; \"{noun}\" alone fits {}", describe_listed(fitting.into_iter()));
    }
    // A kind of object: what it covers, as none of it is there.
    if let Some(kind) = kind_of(&query.kinds.0, &folded(noun)) {
        let members = kind.members();
        let shown = members[..members.len().min(CATEGORY_MEMBERS_SHOWN)].join(", ");
        let more = if members.len() > CATEGORY_MEMBERS_SHOWN { ", ..." } else { "" };
        return format!("; \"{noun}\" names a kind of object (labels ending in {shown}{more}), and the table has none");
    }
    // A slip is a word of a label, an id, or the word of a kind that something on the table
    // is of, within one edit (two for longer words); a word of one or two letters is too
    // short to tell a slip from another word.
    let said = folded(noun);
    let allowed = match said.chars().count() {
        0..=2 => return String::new(),
        3 | 4 => 1,
        _ => 2,
    };
    let mut words: Vec<String> = world.objects.iter().flat_map(|o| name_words(&o.label).into_iter().chain([o.id.clone()])).collect();
    let on_table = |k: &&Kind| {
        let kind = TargetQuery { noun: Some(k.name().to_owned()), kinds: query.kinds.clone(), ..TargetQuery::default() };
        !described_among(&world.objects, &kind).is_empty()
    };
    words.extend(query.kinds.0.iter().filter(on_table).flat_map(|k| k.names().iter().cloned()));
    words.sort();
    words.dedup();
    let mut slips: Vec<(usize, String)> = words
        .into_iter()
        .map(|w| (strsim::damerau_levenshtein(&said, &folded(&w)), w))
        .filter(|&(d, _)| (1..=allowed).contains(&d))
        .collect();
    slips.sort();
    if slips.is_empty() {
        return String::new();
    }
    format!("; did you mean {}?", quoted_list(slips.into_iter().take(3).map(|(_, w)| w), "or"))
}

/// Whether table object `id` may be moved (and so grasped).
pub fn is_movable(world: &WorldMsg, id: &str) -> bool {
    world.objects.iter().any(|o| o.id == id && o.movable)
}

/// `"T" is in the left hand`: where object `id` is, when a hand holds it.
pub fn in_hand(world: &WorldMsg, id: &str) -> Option<String> {
    world.held.iter().find(|h| h.object.id == id).map(|h| format!("{id:?} is in the {} hand", h.arm.as_str()))
}

/// How many objects [`describe_objects`] names before it just counts the rest.
const DESCRIBED_OBJECTS: usize = 30;

/// "T (green bottle), 0 (red can)": what is on the table, for error messages; past
/// `DESCRIBED_OBJECTS` objects, "and 9970 more", so a crowded world keeps replies short.
pub fn describe_objects(world: &WorldMsg) -> String {
    if world.objects.is_empty() {
        return "nothing (the world is empty)".to_owned();
    }
    describe_listed(world.objects.iter())
}

/// `objects` as [`describe_objects`] lists them: the first [`DESCRIBED_OBJECTS`], then how
/// many more.
fn describe_listed<'a>(objects: impl ExactSizeIterator<Item = &'a ObjectMsg>) -> String {
    let count = objects.len();
    let mut listed = objects.take(DESCRIBED_OBJECTS).map(describe_object).collect::<Vec<_>>().join(", ");
    if let Some(more) = count.checked_sub(DESCRIBED_OBJECTS).filter(|&n| n > 0) {
        listed.push_str(&format!(" and {more} more"));
    }
    listed
}

/// Picks the target for `query`: the only match, or among several the one `rank` scores
/// lowest (ties: the smaller id). `rank` gets the candidates and returns one score each.
pub fn resolve_target(
    world: &WorldMsg,
    query: &TargetQuery,
    rank: impl FnOnce(&[String]) -> Vec<f64>,
) -> Result<Resolution, ErrorMsg> {
    if query.is_empty() {
        return Err(ErrorMsg { code: ErrorCode::EmptyCommand, message: "the command names no target object".into() });
    }
    // Objects fixed in place are never targets (a grasp lifts its object): "the red object"
    // among a red post and a red can is the can, and a description that fits only fixed
    // objects is refused as such.
    let (movable, fixed): (Vec<&ObjectMsg>, Vec<&ObjectMsg>) = matching_among(&world.objects, &world.table, query).into_iter().partition(|o| o.movable);
    if movable.is_empty() && !fixed.is_empty() {
        return Err(ErrorMsg {
            code: ErrorCode::FixedTarget,
            message: format!(
                "\"{query}\" fits only objects fixed in place (movable: false), which a grasp cannot lift: {}; the table has: {}",
                describe_listed(fixed.into_iter()),
                describe_objects(world)
            ),
        });
    }
    let candidates: Vec<String> = movable.into_iter().map(|o| o.id.clone()).collect();
    match candidates.len() {
        0 if query.names_an_id_alone() => Err(ErrorMsg {
            code: ErrorCode::UnknownTarget,
            message: format!(
                "no object on the table has the id {:?} (an id is matched exactly, case and all){}; the table has: {}",
                query.id.as_deref().unwrap_or_default(),
                held_matches(world, query),
                describe_objects(world)
            ),
        }),
        0 => Err(ErrorMsg {
            code: ErrorCode::UnknownTarget,
            message: match place_failure(world, query) {
                Some(why) => format!("{why}{}; the table has: {}", held_matches(world, query), describe_objects(world)),
                None => {
                    // A target in a hand is found: nothing else comes nearer.
                    let held = held_matches(world, query);
                    let near = if held.is_empty() { near_misses(world, query) } else { String::new() };
                    format!(
                        "no object on the table matches \"{query}\"{held}{}{}{near}; the table has: {}",
                        pronoun_hint(query),
                        unreadable_words_hint(query),
                        describe_objects(world)
                    )
                }
            },
        }),
        1 => Ok(Resolution { target: candidates[0].clone(), alternatives: Vec::new() }),
        // "grasp the object", "grasp that one" among several: the arm must not move for a
        // command that picks nothing out.
        n if query.names_nothing_particular() => Err(ErrorMsg {
            code: ErrorCode::EmptyCommand,
            message: format!(
                "\"{query}\" could be any of the {n} objects on the table; say which, by a label, a colour or an id: the table has: {}",
                describe_objects(world)
            ),
        }),
        _ => {
            let scores = rank(&candidates);
            let score = |i: usize| scores.get(i).copied().filter(|s| !s.is_nan()).unwrap_or(f64::INFINITY);
            let mut order: Vec<usize> = (0..candidates.len()).collect();
            order.sort_by(|&a, &b| score(a).total_cmp(&score(b)).then(a.cmp(&b)));
            let mut ranked = order.into_iter().map(|i| candidates[i].clone());
            let target = ranked.next().unwrap_or_default();
            Ok(Resolution { target, alternatives: ranked.collect() })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::parser::{parse_command, ParseError};
    use crate::service::test_objects::cylinder_at;
    use clearway_proto::{ShapeMsg, TableMsg};

    fn obj(id: &str, label: &str, color: &str) -> ObjectMsg {
        ObjectMsg {
            id: id.into(),
            label: label.into(),
            attributes: [("color".to_owned(), color.to_owned())].into_iter().collect(),
            movable: true,
            position: [0.6, 0.0, 0.0],
            shape: ShapeMsg::Cylinder { radius: 0.03, height: 0.1 },
            stamp: None,
        }
    }

    fn world() -> WorldMsg {
        WorldMsg {
            robot: "justin".into(),
            revision: 3,
            table: TableMsg { x: [0.3, 1.1], y: [-0.8, 0.8], thickness: 0.05 },
            objects: vec![
                obj("0", "can", "red"),
                obj("T", "bottle", "green"),
                obj("cup_1", "cup", "white"),
                obj("cup_2", "cup", "blue"),
                obj("cup_3", "cup", "white"),
            ],
            held: vec![],
        }
    }

    fn query(text: &str) -> TargetQuery {
        TargetQuery::from_phrase(&parse_command(text).unwrap().target)
    }

    fn no_rank(_: &[String]) -> Vec<f64> {
        panic!("ranking is only for ambiguous targets")
    }

    #[test]
    fn unique_matches_by_label_colour_and_id() {
        let w = world();
        assert_eq!(resolve_target(&w, &query("grasp the green bottle"), no_rank).unwrap().target, "T");
        assert_eq!(resolve_target(&w, &query("grasp the bottle"), no_rank).unwrap().target, "T");
        assert_eq!(resolve_target(&w, &query("grasp T"), no_rank).unwrap().target, "T");
        assert_eq!(resolve_target(&w, &query("grasp t"), no_rank).unwrap().target, "T");
        assert_eq!(resolve_target(&w, &query("grasp object 0"), no_rank).unwrap().target, "0");
        assert_eq!(resolve_target(&w, &query("pick up cup_2"), no_rank).unwrap().target, "cup_2");
        assert_eq!(resolve_target(&w, &query("take the blue cup"), no_rank).unwrap().target, "cup_2");
        assert_eq!(resolve_target(&w, &query("take the red object"), no_rank).unwrap().target, "0");
        let spec = TargetSpec { id: None, label: Some("Cup".into()), attributes: [("color".into(), "BLUE".into())].into(), place: None, ..Default::default() };
        assert_eq!(resolve_target(&w, &TargetQuery::from_spec(&spec).unwrap(), no_rank).unwrap().target, "cup_2");
    }

    #[test]
    fn an_id_said_aloud_names_its_object() {
        let mut w = world();
        w.objects.push(obj("Mug-4", "mug", "red"));
        w.objects.push(obj("jar7", "jar", "black"));
        for (text, want) in [
            ("grasp cup 2", "cup_2"),
            ("pick up Cup 3 with the left hand", "cup_3"),
            ("grasp the blue cup 2", "cup_2"),
            ("grasp mug 4", "Mug-4"),
            ("grasp the red mug 4", "Mug-4"),
            ("grasp jar 7", "jar7"),
            ("grasp cup number 2", "cup_2"),
            ("grasp cup no 3", "cup_3"),
            ("grasp cup three", "cup_3"),
            ("grasp the blue cup number two", "cup_2"),
            // Said by a word that names it.
            ("grasp the object with id cup_2", "cup_2"),
            ("grasp the item called T", "T"),
            ("grasp the cup labelled cup_3", "cup_3"),
            ("grasp the thing whose id is 0", "0"),
        ] {
            assert_eq!(resolve_target(&w, &query(text), no_rank).map(|r| r.target), Ok(want.to_owned()), "{text}");
        }
        // The other words must fit too, and the number must be the id's.
        for text in ["grasp the white cup 2", "grasp cup 7", "grasp bottle 2", "grasp cup twenty", "grasp the bottle called cup_2"] {
            let e = resolve_target(&w, &query(text), no_rank).unwrap_err();
            assert_eq!(e.code, ErrorCode::UnknownTarget, "{text}");
        }
    }

    #[test]
    fn a_category_names_the_objects_of_its_kind() {
        let mut w = world();
        w.objects.push(obj("jar_4", "jam jar", "red"));
        w.objects.push(obj("mug_5", "coffee mug", "black"));
        w.objects.push(obj("apples", "apples", "red"));
        let found_in = |w: &WorldMsg, text: &str| matching_objects(w, &query(text));
        let found = |text: &str| found_in(&w, text);
        let ids = |list: &[&str]| list.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        // A drink is what holds one; drinkware is what one drinks from.
        assert_eq!(found("bring me a drink"), ids(&["0", "T", "cup_1", "cup_2", "cup_3", "mug_5"]));
        assert_eq!(found("grasp something to drink from"), ids(&["cup_1", "cup_2", "cup_3", "mug_5"]));
        assert_eq!(found("grasp anything to drink out of"), ids(&["cup_1", "cup_2", "cup_3", "mug_5"]));
        assert_eq!(found("grasp a container"), ids(&["0", "T", "cup_1", "cup_2", "cup_3", "jar_4", "mug_5"]));
        // With colours, other words of the label, plurals, a place and a purpose.
        assert_eq!(found("grasp the red drink"), ids(&["0"]));
        assert_eq!(found("grasp the coffee drink"), ids(&["mug_5"]));
        assert_eq!(found("grasp the jam container"), ids(&["jar_4"]));
        assert_eq!(found("grasp one of the white containers"), ids(&["cup_1", "cup_3"]));
        assert_eq!(found("get me something blue to drink"), ids(&["cup_2"]));
        assert_eq!(found("grasp something to eat"), ids(&["apples"]));
        assert_eq!(found("grasp the fruit"), ids(&["apples"]));
        // A label as written wins over a category: an object labelled "drink" is the drink.
        let mut labelled = w.clone();
        labelled.objects.push(obj("d", "drink", "green"));
        assert_eq!(found_in(&labelled, "grasp the drink"), ids(&["d"]));
        // A kind with nothing of it on the table says what it covers.
        let err = resolve_target(&world(), &query("grasp a tool"), no_rank).unwrap_err();
        assert_eq!(err.code, ErrorCode::UnknownTarget);
        assert!(err.message.starts_with("no object on the table matches \"tool\"; \"tool\" names a kind of object (labels ending in hammer, screwdriver, wrench, spanner, pliers, scissors, saw, drill, ...), and the table has none; the table has:"), "{}", err.message);
    }

    #[test]
    fn unknown_targets_list_what_is_there() {
        let err = resolve_target(&world(), &query("grasp the purple cup"), no_rank).unwrap_err();
        assert_eq!(err.code, ErrorCode::UnknownTarget);
        assert!(err.message.contains("purple cup"), "{}", err.message);
        for listed in ["T (green bottle)", "0 (red can)", "cup_2 (blue cup)"] {
            assert!(err.message.contains(listed), "{}", err.message);
        }
        let spec = TargetSpec { id: Some("T".into()), label: Some("cup".into()), attributes: Default::default(), place: None, ..Default::default() };
        assert_eq!(resolve_target(&world(), &TargetQuery::from_spec(&spec).unwrap(), no_rank).unwrap_err().code, ErrorCode::UnknownTarget);
        // What comes near: the objects the noun alone fits, or the words it may be a slip of.
        let message = |text: &str| resolve_target(&world(), &query(text), no_rank).unwrap_err().message;
        assert!(message("grasp the purple cup").starts_with("no object on the table matches \"purple cup\"; \"cup\" alone fits cup_1 (white cup), cup_2 (blue cup), cup_3 (white cup); the table has:"), "{}", message("grasp the purple cup"));
        assert!(message("grasp the botle").starts_with("no object on the table matches \"botle\"; did you mean \"bottle\"?; the table has:"), "{}", message("grasp the botle"));
        assert!(message("grasp the green bottel").contains("; did you mean \"bottle\"?"), "{}", message("grasp the green bottel"));
        assert!(message("grasp cup_7").contains("; did you mean \"cup_1\", \"cup_2\" or \"cup_3\"?"), "{}", message("grasp cup_7"));
        assert!(message("grasp the cab").contains("; did you mean \"can\"?"), "{}", message("grasp the cab"));
        // The word of a kind of object there, but not of one that nothing there is of.
        assert!(message("grasp the drnk").contains("; did you mean \"drink\"?"), "{}", message("grasp the drnk"));
        assert!(!message("grasp the frut").contains("did you mean"), "{}", message("grasp the frut"));
        for far_off in ["grasp the vase", "grasp it", "grasp the plate", "grasp X"] {
            assert!(!message(far_off).contains("did you mean"), "{}", message(far_off));
        }
        let mut empty = world();
        empty.objects.clear();
        assert!(resolve_target(&empty, &query("grasp the cup"), no_rank).unwrap_err().message.contains("empty"));
    }

    #[test]
    fn a_target_in_a_hand_is_named_with_the_hand_not_as_unknown() {
        let mut w = world();
        let bottle = w.objects.remove(1);
        w.held.push(clearway_proto::HeldMsg { arm: clearway_proto::ArmName::Left, object: bottle, hold: None });
        for text in ["grasp the green bottle", "grasp T", "grasp the bottles"] {
            let err = resolve_target(&w, &query(text), no_rank).unwrap_err();
            assert_eq!(err.code, ErrorCode::UnknownTarget, "{text}");
            assert!(err.message.contains("; the left hand holds T (green bottle); the table has: 0 (red can)"), "{text}: {}", err.message);
        }
        let spec = TargetSpec { id: Some("T".into()), label: None, attributes: Default::default(), place: None, ..Default::default() };
        let by_id = resolve_target(&w, &TargetQuery::from_spec(&spec).unwrap(), no_rank).unwrap_err();
        assert!(by_id.message.contains("case and all); the left hand holds T (green bottle); the table"), "{}", by_id.message);
        // What the hands hold and does not fit is not named.
        let other = resolve_target(&w, &query("grasp the purple cup"), no_rank).unwrap_err();
        assert!(!other.message.contains("hand"), "{}", other.message);
        assert_eq!(in_hand(&w, "T").as_deref(), Some("\"T\" is in the left hand"));
        assert_eq!(in_hand(&w, "0"), None);
    }

    #[test]
    fn objects_fixed_in_place_are_no_targets() {
        let mut w = world();
        let mut post = obj("post_1", "post", "red");
        post.movable = false;
        w.objects.push(post);
        // The red can, not the red post; and the post is no alternative.
        let r = resolve_target(&w, &query("grasp the red object"), no_rank).unwrap();
        assert_eq!((r.target.as_str(), r.alternatives.len()), ("0", 0));
        for text in ["grasp the post", "grasp post_1", "grasp the red post"] {
            let err = resolve_target(&w, &query(text), no_rank).unwrap_err();
            assert_eq!(err.code, ErrorCode::FixedTarget, "{text}");
            assert!(err.message.contains("fits only objects fixed in place (movable: false), which a grasp cannot lift: post_1 (red post); the table has: 0 (red can)"), "{text}: {}", err.message);
        }
        assert!(!is_movable(&w, "post_1") && is_movable(&w, "0") && !is_movable(&w, "nope"));
    }

    #[test]
    fn ambiguous_targets_take_the_most_accessible_and_name_the_others() {
        let w = world();
        let mut seen = Vec::new();
        let r = resolve_target(&w, &query("grasp the cup"), |c| {
            seen = c.to_vec();
            vec![0.5, 0.01, 0.2]
        })
        .unwrap();
        assert_eq!(seen, vec!["cup_1", "cup_2", "cup_3"]);
        assert_eq!(r.target, "cup_2");
        assert_eq!(r.alternatives, vec!["cup_3", "cup_1"]);
        // Ties and NaN: the smaller id first, NaN last.
        let r = resolve_target(&w, &query("grasp the white cup"), |_| vec![0.3, 0.3]).unwrap();
        assert_eq!((r.target.as_str(), r.alternatives.clone()), ("cup_1", vec!["cup_3".to_owned()]));
        let r = resolve_target(&w, &query("grasp the cups"), |_| vec![f64::NAN, 0.9, 0.8]).unwrap();
        assert_eq!(r.target, "cup_3");
        assert_eq!(r.alternatives, vec!["cup_2", "cup_1"]);
    }

    #[test]
    fn a_shade_of_a_colour_is_that_colour_unless_an_object_has_the_shade() {
        let mut w = world();
        let found = |w: &WorldMsg, text: &str| matching_objects(w, &query(text));
        assert_eq!(found(&w, "grasp the dark blue cup"), ["cup_2"]);
        assert_eq!(found(&w, "grasp the light green bottle"), ["T"]);
        // A shade alone is no colour, and an object with the shade is the one meant.
        assert!(found(&w, "grasp the dark cup").is_empty());
        w.objects.push(obj("cup_4", "cup", "light blue"));
        assert_eq!(found(&w, "grasp the light blue cup"), ["cup_4"]);
        assert_eq!(found(&w, "grasp the dark blue cup"), ["cup_2", "cup_4"]);
        assert_eq!(found(&w, "grasp the blue cups"), ["cup_2", "cup_4"]);
        w.objects.push(obj("cup_5", "cup", "dark blue"));
        assert_eq!(found(&w, "grasp the dark blue cup"), ["cup_5"]);
        // Colours said around the noun, or near enough.
        for text in [
            "grasp the greenish bottle",
            "grasp the green-ish bottle",
            "grasp the bottle coloured green",
            "grasp the bottle in green",
            "grasp the bottle with a green colour",
            "grasp the bottle painted green",
        ] {
            assert_eq!(found(&w, text), ["T"], "{text}");
        }
    }

    #[test]
    fn objects_not_meant_are_left_out_before_a_place_picks() {
        let w = world();
        let meant = |text: &str| {
            let parsed = parse_command(text).unwrap();
            let q = TargetQuery::from_command(&parsed, &Kinds::built_in());
            matching_objects(&w, &q)
        };
        assert_eq!(meant("grasp a cup that is not white"), ["cup_2"]);
        assert_eq!(meant("grasp the cup but not the blue one"), ["cup_1", "cup_3"]);
        assert_eq!(meant("grasp anything except the cups"), ["0", "T"]);
        assert_eq!(meant("grasp the non-white cup"), ["cup_2"]);
        assert!(meant("grasp a cup except the cups").is_empty());
        // A place picks among the objects meant.
        let mut row = world();
        for (o, y) in row.objects.iter_mut().zip([0.0, 0.1, 0.4, 0.3, 0.2]) {
            o.position[1] = y;
        }
        let parsed = parse_command("grasp the leftmost cup except the white ones").unwrap();
        let q = TargetQuery::from_command(&parsed, &Kinds::built_in());
        assert_eq!(matching_objects(&row, &q), ["cup_2"]);
        assert_eq!(q.to_string(), "cup except white ones on the left");
    }

    #[test]
    fn class_names_with_underscores_are_said_with_spaces() {
        let mut w = world();
        w.objects.push(obj("ycb_6", "006_mustard_bottle", "yellow"));
        w.objects.push(obj("ycb_3", "003_cracker_box", "red"));
        w.objects.push(obj("tea", "tea_cup", "dark_green"));
        let found = |text: &str| matching_objects(&w, &query(text));
        assert_eq!(found("grasp the mustard bottle"), ["ycb_6"]);
        assert_eq!(found("grasp the 006_mustard_bottle"), ["ycb_6"]);
        assert_eq!(found("grasp the red cracker box"), ["ycb_3"]);
        assert_eq!(found("grasp the dark tea cup"), ["tea"]);
        assert_eq!(found("grasp the bottles"), ["T", "ycb_6"]);
        // The head noun is the last word, for kinds too: a cracker box is a container.
        assert!(found("grasp a container").contains(&"ycb_3".to_owned()));
        // A slip is told against the words, not the class name.
        let err = resolve_target(&w, &query("grasp the mustard botle"), no_rank).unwrap_err();
        assert!(err.message.contains("; did you mean \"bottle\"?"), "{}", err.message);
    }

    #[test]
    fn plurals_match_their_singular_labels_after_the_exact_label() {
        let mut w = world();
        w.objects = vec![obj("g", "glass", "clear"), obj("b", "box", "brown"), obj("u", "bus", "yellow"), obj("y", "berry", "red")];
        for (text, id) in [
            ("grasp the glasses", "g"),
            ("grasp the glass", "g"),
            ("grasp the boxes", "b"),
            ("grasp the bus", "u"),
            ("grasp the buses", "u"),
            ("grasp the red berries", "y"),
        ] {
            assert_eq!(resolve_target(&w, &query(text), no_rank).map(|r| r.target), Ok(id.to_owned()), "{text}");
        }
        // A label as written wins over a plural reading of the noun.
        w.objects.push(obj("s", "glasses", "black"));
        assert_eq!(matching_objects(&w, &query("grasp the glasses")), vec!["s"]);
        assert_eq!(matching_objects(&w, &query("grasp the glass")), vec!["g"]);
        // A plural reading still has to fit the attributes.
        assert_eq!(matching_objects(&w, &query("grasp the clear glasses")), vec!["g"]);
    }

    #[test]
    fn labels_and_attribute_values_of_several_words_match_word_by_word() {
        let mut w = world();
        let mut shaker = obj("s", "salt and pepper shaker", "silver");
        shaker.attributes.insert("pattern".into(), "black and white".into());
        w.objects.push(shaker);
        for text in ["grasp the salt and pepper shaker", "grasp the shaker", "grasp the black and white shaker"] {
            assert_eq!(resolve_target(&w, &query(text), no_rank).map(|r| r.target), Ok("s".to_owned()), "{text}");
        }
    }

    #[test]
    fn a_label_with_a_complement_is_named_by_its_head_noun_too() {
        let mut w = world();
        w.objects = vec![
            obj("b", "bottle of water", "clear"),
            obj("g", "glass bottle of sparkling water", "green"),
            obj("m", "mug with a handle", "white"),
            obj("c", "cup of the day", "red"),
            obj("k", "kit for", "grey"),
        ];
        let found = |text: &str| matching_objects(&w, &query(text));
        // The head noun, the words before it, or the whole complement before it.
        assert_eq!(found("grasp the bottle"), ["b", "g"]);
        assert_eq!(found("grasp the bottles"), ["b", "g"]);
        assert_eq!(found("grasp the glass bottle"), ["g"]);
        assert_eq!(found("grasp the sparkling water bottle"), ["g"]);
        assert_eq!(found("grasp the green bottle"), ["g"]);
        assert_eq!(found("grasp the mug"), ["m"]);
        assert_eq!(found("grasp the cup"), ["c"]);
        // As before: the whole label, and its last word.
        assert_eq!(found("grasp the bottle of water"), ["b"]);
        assert_eq!(found("grasp the water"), ["b", "g"]);
        // Part of a complement, or words from both sides, are not the label's.
        assert!(found("grasp the sparkling bottle").is_empty());
        assert!(found("grasp the glass water bottle").is_empty());
        // The complement's articles are left out, as a sentence's target drops them.
        assert_eq!(found("grasp the handle mug"), ["m"]);
        // A label ending in a complement word has none: its head is its last word.
        assert_eq!(found("grasp the for"), ["k"]);
        assert!(found("grasp the kit").is_empty());
        // A kind reads the head noun: a bottle of water is a drink.
        assert_eq!(found("bring me a drink"), ["b", "g", "m", "c"]);
    }

    #[test]
    fn a_label_of_several_words_is_said_in_order_and_together() {
        let mut w = world();
        w.objects = vec![obj("s", "salt shaker", "white"), obj("p", "pepper shaker", "black"), obj("sp", "salt and pepper shaker", "silver")];
        let found = |w: &WorldMsg, text: &str| matching_objects(w, &query(text));
        assert_eq!(found(&w, "grasp the salt and pepper shaker"), vec!["sp"]);
        assert_eq!(found(&w, "grasp the salt shaker"), vec!["s"]);
        assert_eq!(found(&w, "grasp the pepper shaker"), vec!["p", "sp"]);
        assert_eq!(found(&w, "grasp the silver salt and pepper shaker"), vec!["sp"]);
        // Two objects whose words a bag of words would find in the third label.
        let parsed = parse_command("grasp the salt shaker and the pepper shaker").unwrap();
        assert_eq!(matching_objects(&w, &TargetQuery::from_phrase(&parsed.target)), Vec::<String>::new());
        let phrases = vec!["the salt shaker".to_owned(), "the pepper shaker".to_owned()];
        assert_eq!(parsed.several, Some(ParseError::SeveralTargets { verb: "grasp".into(), phrases }));
        for text in ["grasp the pepper and salt shaker", "grasp the salt pepper shaker", "grasp the shaker salt", "grasp the salt and shaker"] {
            assert_eq!(found(&w, text), Vec::<String>::new(), "{text}");
        }
        // Attribute words come first; colours may stand anywhere; an id takes label words before it.
        let mut glass = obj("g", "salt shaker", "clear");
        glass.attributes.insert("material".into(), "glass".into());
        w.objects.push(glass);
        assert_eq!(found(&w, "grasp the glass salt shaker"), vec!["g"]);
        assert_eq!(found(&w, "grasp the salt glass shaker"), Vec::<String>::new());
        assert_eq!(found(&w, "grasp the salt shaker g"), vec!["g"]);
        assert_eq!(found(&w, "grasp the shaker salt g"), Vec::<String>::new());
        w.objects.push(obj("bw", "black and white cup", "grey"));
        assert_eq!(found(&w, "grasp the black and white cup"), vec!["bw"]);
        assert_eq!(found(&w, "grasp the white and black cup"), vec!["bw"]);
        w.objects.push(obj("d", "cup of the day", "white"));
        assert_eq!(found(&w, "grasp the cup of the day"), vec!["d"]);
        assert_eq!(found(&w, "grasp the salt and the pepper shaker"), vec!["sp"]);
    }

    #[test]
    fn objects_called_arm_or_hand_are_named_like_any_other() {
        let mut w = world();
        let mut left = obj("la", "arm", "grey");
        left.attributes.insert("side".into(), "left".into());
        w.objects.extend([left, obj("toy", "robot arm toy", "yellow"), obj("h", "hand", "beige")]);
        for (text, id) in [
            ("grasp the arm", "la"),
            ("grasp the left arm", "la"),
            ("grasp the arm with the right hand", "la"),
            ("grasp the robot arm toy", "toy"),
            ("grasp the yellow toy with the left arm", "toy"),
            ("grasp the hand", "h"),
            ("grasp the cup with the left arm", "cup_1"),
        ] {
            let parsed = parse_command(text).unwrap_or_else(|e| panic!("{text}: {e}"));
            let r = resolve_target(&w, &TargetQuery::from_phrase(&parsed.target), |c| (0..c.len()).map(|i| i as f64).collect());
            assert_eq!(r.map(|r| r.target), Ok(id.to_owned()), "{text}");
        }
    }

    #[test]
    fn a_quoted_id_names_that_object_exactly() {
        let mut w = world();
        for id in ["the", "a", "me", "please", "it"] {
            w.objects.push(obj(id, "cup", "red"));
        }
        for (text, id) in
            [("grasp \"the\"", "the"), ("grasp 'a'", "a"), ("grasp \"me\"", "me"), ("grasp \"please\"", "please"), ("grasp \"it\"", "it"), ("grasp \"T\"", "T")]
        {
            assert_eq!(resolve_target(&w, &query(text), no_rank).map(|r| r.target), Ok(id.to_owned()), "{text}");
        }
        for text in ["grasp \"The\"", "grasp \"t\"", "grasp \"cup\"", "grasp \"bottle\""] {
            let err = resolve_target(&w, &query(text), no_rank).unwrap_err();
            assert_eq!(err.code, ErrorCode::UnknownTarget, "{text}");
            let quoted = text.split('"').nth(1).unwrap();
            for part in [format!("no object on the table has the id {quoted:?}"), "case and all".into(), "the (red cup)".into(), "T (green bottle)".into()] {
                assert!(err.message.contains(&part), "{text}: {} lacks {part}", err.message);
            }
        }
    }

    #[test]
    fn a_crowded_table_is_described_by_its_first_objects_and_a_count() {
        let mut crowded = world();
        crowded.objects = (0..100).map(|n| obj(&format!("c{n:03}"), "cup", "blue")).collect();
        let text = describe_objects(&crowded);
        assert!(text.starts_with("c000 (blue cup), c001 (blue cup)"), "{text}");
        assert!(text.ends_with("c029 (blue cup) and 70 more"), "{text}");
        crowded.objects.truncate(DESCRIBED_OBJECTS);
        assert!(describe_objects(&crowded).ends_with("c029 (blue cup)"));
    }

    #[test]
    fn a_generic_noun_alone_picks_nothing_out_of_several() {
        let w = world();
        for text in ["grasp the object", "grasp that one", "grasp the thing"] {
            let query = TargetQuery::from_phrase(&parse_command(text).unwrap().target);
            let e = resolve_target(&w, &query, |c| vec![0.0; c.len()]).unwrap_err();
            assert_eq!(e.code, ErrorCode::EmptyCommand, "{text}");
            assert!(e.message.contains("could be any of the"), "{}", e.message);
        }
        // Narrowed by a colour it picks out objects, and alone on the table it is that object.
        let red = TargetQuery::from_phrase(&parse_command("grasp the red object").unwrap().target);
        assert!(resolve_target(&w, &red, |c| vec![0.0; c.len()]).is_ok());
        let mut lone = world();
        lone.objects.truncate(1);
        let any = TargetQuery::from_phrase(&parse_command("grasp the object").unwrap().target);
        assert_eq!(resolve_target(&lone, &any, |c| vec![0.0; c.len()]).unwrap().target, lone.objects[0].id);
    }

    #[test]
    fn case_is_ignored_in_any_script() {
        let mut w = world();
        w.objects[0].id = "tasse_à_thé".into();
        w.objects[0].label = "Tasse À Thé".into();
        w.objects[0].attributes.insert("color".into(), "Écru".into());
        let by_id = TargetQuery::from_phrase(&parse_command("grasp TASSE_À_THÉ").unwrap().target);
        assert_eq!(matching_objects(&w, &by_id), vec!["tasse_à_thé".to_owned()]);
        let structured = TargetQuery { label: Some("TASSE À THÉ".into()), ..TargetQuery::default() };
        assert_eq!(matching_objects(&w, &structured), vec!["tasse_à_thé".to_owned()]);
        let colour = TargetQuery { attributes: [("color".to_owned(), "écru".to_owned())].into_iter().collect(), ..TargetQuery::default() };
        assert_eq!(matching_objects(&w, &colour), vec!["tasse_à_thé".to_owned()]);
    }

    /// World names are compared with their compatibility forms folded, as commands are read:
    /// a full-width command finds the cup, a plain "fish" the ligatured label; a quoted id is
    /// exact.
    #[test]
    fn compatibility_forms_match_their_plain_letters() {
        let mut w = world();
        w.objects[0].label = "ﬁsh".into();
        w.objects[0].id = "ﬁ_0".into();
        assert_eq!(resolve_target(&w, &query("grasp the fish"), no_rank).unwrap().target, "ﬁ_0");
        assert_eq!(resolve_target(&w, &query("grasp ﬁ_0"), no_rank).unwrap().target, "ﬁ_0");
        assert_eq!(resolve_target(&w, &query("grasp fi_0"), no_rank).unwrap().target, "ﬁ_0");
        assert_eq!(resolve_target(&w, &query("grasp \"ﬁ_0\""), no_rank).unwrap().target, "ﬁ_0");
        assert_eq!(resolve_target(&w, &query("grasp \"fi_0\""), no_rank).unwrap_err().code, ErrorCode::UnknownTarget);
        assert_eq!(resolve_target(&w, &query("ｇｒａｓｐ ｔｈｅ ｂｌｕｅ ｃｕｐ"), no_rank).unwrap().target, "cup_2");
        let spec = TargetSpec { id: None, label: Some("ＣＵＰ".into()), attributes: [("color".to_owned(), "ｂｌｕｅ".to_owned())].into_iter().collect(), place: None, ..Default::default() };
        assert_eq!(resolve_target(&w, &TargetQuery::from_spec(&spec).unwrap(), no_rank).unwrap().target, "cup_2");
    }

    #[test]
    fn a_site_s_kinds_are_read_in_sentences_and_structured_targets() {
        let mut w = world();
        w.objects.push(obj("d", "rubber duck", "yellow"));
        w.objects.push(obj("f", "flute", "clear"));
        let extra = [("toy".to_owned(), vec!["duck".to_owned()]), ("drink".to_owned(), vec!["flute".to_owned()])].into_iter().collect();
        let kinds = std::sync::Arc::new(Kinds::with_site_words(&extra).unwrap());
        let said = |text: &str| TargetQuery::from_phrase_with(&parse_command(text).unwrap().target, &kinds);
        assert_eq!(matching_objects(&w, &said("grasp the toy")), ["d"]);
        assert_eq!(matching_objects(&w, &said("grasp a toy on the left")), ["d"]);
        assert!(matching_objects(&w, &said("bring me a drink")).contains(&"f".to_owned()));
        // The built-in kinds alone know no toy.
        assert!(matching_objects(&w, &query("grasp the toy")).is_empty());
        let spec: TargetSpec = serde_json::from_value(serde_json::json!({"kind": "toys"})).unwrap();
        assert_eq!(matching_objects(&w, &TargetQuery::from_spec_with(&spec, &kinds).unwrap()), ["d"]);
        assert!(TargetQuery::from_spec(&spec).unwrap_err().message.contains("no kind of object is called \"toys\""));
        // The error of a kind with nothing of it there, and a slip of its word, use the site's kinds.
        let mut bare = world();
        bare.objects.retain(|o| o.id != "d");
        let err = resolve_target(&bare, &said("grasp a toy"), no_rank).unwrap_err();
        assert!(err.message.contains("\"toy\" names a kind of object (labels ending in duck), and the table has none"), "{}", err.message);
        let err = resolve_target(&w, &said("grasp the toi"), no_rank).unwrap_err();
        assert!(err.message.contains("did you mean \"toy\"?"), "{}", err.message);
    }

    #[test]
    fn a_structured_target_may_say_a_kind_and_objects_not_meant() {
        let mut w = world();
        w.objects.push(obj("jar_4", "jam jar", "red"));
        let spec = |json: serde_json::Value| TargetQuery::from_spec(&serde_json::from_value(json).unwrap());
        let found = |json: serde_json::Value| matching_objects(&w, &spec(json).unwrap());
        assert_eq!(found(serde_json::json!({"kind": "drinkware"})), ["cup_1", "cup_2", "cup_3"]);
        assert_eq!(found(serde_json::json!({"kind": "Containers", "attributes": {"color": "red"}})), ["0", "jar_4"]);
        assert_eq!(found(serde_json::json!({"kind": "drinkware", "except": [{"attributes": {"color": "white"}}]})), ["cup_2"]);
        assert_eq!(found(serde_json::json!({"label": "cup", "except": [{"id": "cup_1"}, {"id": "cup_2"}]})), ["cup_3"]);
        // The place picks among the objects meant; "except" alone names all the others.
        let leftmost = serde_json::json!({"label": "cup", "except": [{"id": "cup_1"}], "place": {"extreme": "left"}});
        let q = spec(leftmost).unwrap();
        assert_eq!(q.except.len(), 1);
        assert!(q.place.as_ref().is_some_and(|p| p.object.except.len() == 1));
        assert_eq!(found(serde_json::json!({"except": [{"label": "cup"}]})), ["0", "T", "jar_4"]);
        let err = spec(serde_json::json!({"kind": "beverages please"})).unwrap_err();
        assert_eq!(err.code, ErrorCode::InvalidValue);
        assert!(err.message.starts_with("the target's \"kind\": no kind of object is called \"beverages please\"; the kinds are \"drink\", \"drinkware\", \"container\""), "{}", err.message);
        assert!(spec(serde_json::json!({"label": "cup", "except": [{"kind": "toy"}]})).is_err());
    }

    /// A structured target is read composed, as world names are.
    #[test]
    fn structured_targets_are_composed() {
        let spec = TargetSpec {
            id: Some("cafe\u{301}".into()),
            label: Some("tasse".into()),
            attributes: [("colo\u{302}r".to_owned(), "gru\u{308}n".to_owned())].into_iter().collect(),
            place: None,
            ..Default::default()
        };
        let query = TargetQuery::from_spec(&spec).unwrap();
        assert_eq!(query.id.as_deref(), Some("café"));
        assert_eq!(query.attributes.get("colôr").map(String::as_str), Some("grün"));
    }

    /// `world()` with its objects spread over the table: cups at the left (cup_1), right
    /// (cup_2) and back (cup_3), the bottle T beside cup_2, the can 0 in front of cup_3.
    fn spread_world() -> WorldMsg {
        let mut w = world();
        for (o, [x, y]) in w.objects.iter_mut().zip([[0.45, 0.1], [0.8, -0.25], [0.5, 0.3], [0.7, -0.2], [0.9, 0.0]]) {
            o.position = [x, y, 0.0];
        }
        w
    }

    #[test]
    fn a_place_picks_among_the_objects_that_fit_the_rest_of_the_words() {
        let w = spread_world();
        for (text, want) in [
            ("grasp the cup on the left", "cup_1"),
            ("grasp the rightmost cup", "cup_2"),
            ("grasp the cup at the back", "cup_3"),
            ("grasp the nearest cup", "cup_1"),
            ("grasp the cup next to the green bottle", "cup_2"),
            ("grasp the white cup on the right", "cup_3"),
            ("grasp the cup behind the red can", "cup_3"),
            ("grasp the cup to the left of the can", "cup_1"),
            ("grasp the cup farthest from the green bottle", "cup_1"),
            // The cups stand around (0.7, 0.03): cup_3 at (0.9, 0.0) is nearest.
            ("grasp the middle cup", "cup_3"),
            ("grasp the cup in the centre", "cup_3"),
            ("grasp the second cup on the left", "cup_3"),
            ("grasp the last cup on the right", "cup_2"),
            ("grasp the closest cup to the green bottle", "cup_2"),
            ("grasp the cup nearest the red can", "cup_1"),
            ("grasp the nearest to the green bottle", "cup_2"),
            ("grasp the left most cup", "cup_1"),
            // On the line from the can (0.45, 0.1) to the bottle (0.8, -0.25): cup_2.
            ("grasp the cup between the red can and the green bottle", "cup_2"),
            // Towards an edge, then a second place: the same either way round.
            ("grasp the cup nearest the front on the right", "cup_2"),
            ("grasp the cup on the right nearest the front", "cup_2"),
            ("grasp the green", "T"),
            ("grasp something red", "0"),
            ("grasp the white one on the left", "cup_1"),
            ("grasp the blue", "cup_2"),
            ("grasp the object in between T and the red can", "cup_2"),
            ("grasp the object furthest away from the blue cup", "cup_1"),
            ("grasp the farthest", "cup_3"),
            ("grasp the object closest to you", "0"),
            ("grasp the second cup from the left", "cup_3"),
            ("grasp the second nearest cup", "cup_2"),
            ("grasp the third cup from the back", "cup_1"),
            // The other object said by its own place: nearest to the leftmost cup.
            ("grasp the object next to the cup on the left", "0"),
            ("grasp the bottle next to the cup on the right", "T"),
        ] {
            assert_eq!(resolve_target(&w, &query(text), no_rank).map(|r| r.target), Ok(want.to_owned()), "{text}");
        }
        // Objects within 2 cm are both there: the most accessible is taken, the other named.
        let mut tied = spread_world();
        let mut twin = tied.objects[2].clone();
        (twin.id, twin.position) = ("cup_4".into(), [0.56, 0.29, 0.0]);
        tied.objects.push(twin);
        let r = resolve_target(&tied, &query("grasp the leftmost cup"), |c| c.iter().map(|id| if id == "cup_4" { 0.1 } else { 0.5 }).collect()).unwrap();
        assert_eq!((r.target.as_str(), r.alternatives), ("cup_4", vec!["cup_1".to_owned()]));
    }

    #[test]
    fn two_relations_joined_by_and_pick_the_object_nearest_to_both() {
        // jar_1 is behind the box and left of the mug, and nearest to the two (0.18 + 0.34 m);
        // jar_4 is the nearest behind the box, jar_5 the nearest left of the mug, and jar_3
        // is in both but farther from them.
        let mut objects = vec![cylinder_at("box", "box", 0.7, 0.0), cylinder_at("mug", "mug", 0.9, -0.45)];
        for (id, x, y) in [("jar_1", 0.84, -0.12), ("jar_2", 0.72, 0.3), ("jar_3", 1.0, 0.02), ("jar_4", 0.76, 0.03), ("jar_5", 0.8, -0.3)] {
            objects.push(cylinder_at(id, "jar", x, y));
        }
        let w = WorldMsg { objects, ..world() };
        let pick = |text: &str| resolve_target(&w, &query(text), no_rank).map(|r| r.target);
        assert_eq!(pick("grasp the jar behind the box"), Ok("jar_4".into()));
        assert_eq!(pick("grasp the jar left of the mug"), Ok("jar_5".into()));
        for text in ["grasp the jar behind the box and left of the mug", "grasp the jar to the left of the mug and behind the box"] {
            assert_eq!(pick(text), Ok("jar_1".into()), "{text}");
        }
        // Nothing stands in front of the mug: the answer says which place holds for none.
        let e = pick("grasp the jar behind the box and in front of the mug").unwrap_err();
        assert_eq!(e.code, ErrorCode::UnknownTarget);
        assert!(e.message.starts_with("no object that fits \"jar\" (jar_1, jar_2, jar_3, jar_4, jar_5) stands in front of \"mug\" (mug)"), "{}", e.message);
        // Each holds for some jars, but none for both: jar_2 alone is left of the box.
        let e = pick("grasp the jar left of the box and behind the box").unwrap_err();
        assert!(e.message.starts_with("no object that fits \"jar behind box\" (jar_1, jar_3, jar_4) stands left of \"box\" (box)"), "{}", e.message);
        // A third place joined on is not read, and said so.
        let e = pick("grasp the jar behind the box and left of the mug and next to the box").unwrap_err();
        assert!(e.message.starts_with("\"jar next to box behind box and left of mug\" says three places, and a description is read with two at most"), "{}", e.message);
        // A structured place says the same with an "also".
        use clearway_proto::{PlaceExtreme, PlaceRelation, PlaceSpec, TargetSpec};
        let labelled = |label: &str| Box::new(TargetSpec { label: Some(label.into()), ..Default::default() });
        let relation = |relation: PlaceRelation, of: &str| PlaceSpec {
            extreme: None,
            rank: None,
            relation: Some(relation),
            of: Some(labelled(of)),
            and: None,
            within: None,
            also: None,
        };
        let jar = |place: PlaceSpec| TargetSpec { label: Some("jar".into()), place: Some(place), ..Default::default() };
        let behind_and_left = PlaceSpec { also: Some(Box::new(relation(PlaceRelation::LeftOf, "mug"))), ..relation(PlaceRelation::Behind, "box") };
        assert_eq!(resolve_target(&w, &TargetQuery::from_spec(&jar(behind_and_left.clone())).unwrap(), no_rank).map(|r| r.target), Ok("jar_1".into()));
        let left = PlaceSpec { extreme: Some(PlaceExtreme::Left), relation: None, of: None, ..relation(PlaceRelation::Behind, "box") };
        for (place, words) in [
            (PlaceSpec { also: Some(Box::new(left.clone())), ..relation(PlaceRelation::Behind, "box") }, "an \"also\" joins two relations"),
            (PlaceSpec { within: Some(Box::new(left)), ..behind_and_left.clone() }, "a \"within\" or an \"also\", not both"),
            (PlaceSpec { also: Some(Box::new(behind_and_left.clone())), ..relation(PlaceRelation::NextTo, "box") }, "an \"also\" has no \"within\" or \"also\" of its own"),
        ] {
            let e = TargetQuery::from_spec(&jar(place)).unwrap_err();
            assert!(e.code == ErrorCode::InvalidValue && e.message.contains(words), "{}", e.message);
        }
    }

    #[test]
    fn a_size_picks_the_largest_or_tallest_of_what_fits() {
        let mut w = spread_world();
        w.objects[4].shape = ShapeMsg::Cylinder { radius: 0.025, height: 0.2 }; // cup_3: tall, 393 cm^3
        w.objects[3].shape = ShapeMsg::Box { size: [0.1, 0.08, 0.06], yaw: 0.0 }; // cup_2: 480 cm^3, low
        for (text, want) in [
            ("grasp the tallest cup", "cup_3"),
            ("grasp the biggest cup", "cup_2"),
            ("grasp the shortest cup", "cup_2"),
            ("take the big white cup", "cup_3"),
            ("grasp the tallest", "cup_3"),
        ] {
            assert_eq!(resolve_target(&w, &query(text), no_rank).map(|r| r.target), Ok(want.to_owned()), "{text}");
        }
        let e = resolve_target(&w, &query("grasp the largest mug"), no_rank).unwrap_err();
        assert!(e.message.starts_with("no object on the table matches \"mug\" (of \"largest mug\")"), "{}", e.message);
    }

    #[test]
    fn a_pronoun_alone_is_told_to_name_the_object() {
        let e = resolve_target(&world(), &query("grasp it"), no_rank).unwrap_err();
        assert_eq!(e.code, ErrorCode::UnknownTarget);
        assert!(e.message.starts_with("no object on the table matches \"it\" (each command is read on its own, so a pronoun refers to nothing"), "{}", e.message);
        let e = resolve_target(&world(), &query("grasp the vase"), no_rank).unwrap_err();
        assert!(!e.message.contains("pronoun"), "{}", e.message);
    }

    #[test]
    fn a_size_and_a_place_together_pick_in_the_half_then_at_the_extreme() {
        let mut w = spread_world();
        // cup_1 small at the left (y 0.3), cup_3 tall (y 0.2), cup_2 wide at the right
        // (y -0.2); the bottle T at (0.8, -0.25), the can 0 at (0.45, 0.1).
        w.objects[2].shape = ShapeMsg::Cylinder { radius: 0.02, height: 0.08 }; // 101 cm^3
        w.objects[4].shape = ShapeMsg::Cylinder { radius: 0.03, height: 0.2 }; // 565 cm^3
        w.objects[4].position = [0.9, 0.2, 0.0];
        w.objects[3].shape = ShapeMsg::Cylinder { radius: 0.05, height: 0.1 }; // 785 cm^3
        for (text, want) in [
            // The left half of the cups (y >= 0.05) is cup_1 and cup_3.
            ("grasp the tallest cup on the left", "cup_3"),
            ("grasp the smallest cup on the left", "cup_1"),
            ("grasp the second largest cup on the left", "cup_1"),
            // The bigger half (at least 443 cm^3) is cup_2 and cup_3: of those, the leftmost.
            ("grasp the big cup on the left", "cup_3"),
            ("grasp the big cup on the right", "cup_2"),
            ("grasp the left cup at the back", "cup_3"),
            // Behind the can, only cup_3 stands.
            ("grasp the tallest cup behind the red can", "cup_3"),
            // Two adjectives before the noun, the farther or the superlative picking last.
            // The left half is cup_1 and cup_3, the right half (y <= 0.05) cup_2, the bigger
            // half cup_2 and cup_3, the smaller cup_1, the back half (x >= 0.7) cup_2 and cup_3.
            ("grasp the big left cup", "cup_3"),
            ("grasp the left big cup", "cup_3"),
            ("grasp the far left big cup", "cup_3"),
            ("grasp the big leftmost cup", "cup_3"),
            ("grasp the tallest right cup", "cup_2"),
            ("grasp the small back cup", "cup_3"),
            ("grasp the back small cup", "cup_1"),
        ] {
            assert_eq!(resolve_target(&w, &query(text), no_rank).map(|r| r.target), Ok(want.to_owned()), "{text}");
        }
        // The words as they stand come first: an object labelled "big cup" is what "the big
        // cup" says, and the place picks among such objects.
        let mut labelled = w.clone();
        labelled.objects[2].label = "big cup".into();
        assert_eq!(resolve_target(&labelled, &query("grasp the big cup on the right"), no_rank).unwrap().target, "cup_1");
        // A half, or the place after it, that holds nothing says so.
        let fails_with = |text: &str, start: &str| {
            let message = resolve_target(&w, &query(text), no_rank).unwrap_err().message;
            assert!(message.starts_with(start), "{text}: {message}");
        };
        fails_with("grasp the tallest bottle left of the red can", "no object that fits \"bottle\" (T) stands left of \"red can\" (0)");
        fails_with("grasp the small cup behind the green bottle", "no object that fits \"small cup\" (cup_1) stands behind \"green bottle\" (T)");
        // A third place is not read, and said so.
        fails_with(
            "grasp the tallest cup on the left next to the red can",
            "\"tallest cup on left next to red can\" says three places, and a description is read with two at most",
        );
        // The daemon cannot place the speaker.
        fails_with("grasp the cup next to me", "\"cup next to me\" places the target by you, but the daemon does not know where you stand: place it by the robot (\"next to you\")");
        // Between: nothing there, or an end that is nowhere.
        fails_with("grasp the bottle between the red can and the blue cup", "no object that fits \"bottle\" (T) stands between \"red can\" (0) and \"blue cup\" (cup_2): between two objects is inside the square");
        fails_with("grasp the cup between the purple vase and the can", "no object on the table matches \"purple vase\", which the target is to be between (\"cup between purple vase and can\")");
        // Two ends of one measure say no place: the words are taken as they stand.
        fails_with("grasp the left right cup", "no object on the table matches \"left right cup\"");
    }

    #[test]
    fn a_structured_place_always_applies_and_says_what_is_wrong_with_it() {
        use clearway_proto::{PlaceExtreme, PlaceRelation, PlaceSpec};
        let w = spread_world();
        let spec = |label: Option<&str>, place: PlaceSpec| TargetSpec {
            id: None,
            label: label.map(str::to_owned),
            attributes: Default::default(),
            place: Some(place),
            ..Default::default()
        };
        let extreme = |e: PlaceExtreme, rank: Option<u32>| PlaceSpec { extreme: Some(e), rank, relation: None, of: None, and: None, within: None, also: None };
        // Unlike a sentence's, the place applies although the fields alone fit objects: the
        // three cups would be ranked (`no_rank` panics) without it.
        let pick = |s: &TargetSpec| resolve_target(&w, &TargetQuery::from_spec(s).unwrap(), no_rank).map(|r| r.target);
        assert_eq!(pick(&spec(Some("cup"), extreme(PlaceExtreme::Left, None))), Ok("cup_1".into()));
        assert_eq!(pick(&spec(Some("cup"), extreme(PlaceExtreme::Left, Some(2)))), Ok("cup_3".into()));
        assert_eq!(pick(&spec(None, extreme(PlaceExtreme::Nearest, None))), Ok("0".into()), "a place alone: any object");
        let bottle = TargetSpec { id: None, label: Some("bottle".into()), attributes: Default::default(), place: None, ..Default::default() };
        let next_to = PlaceSpec { extreme: None, rank: None, relation: Some(PlaceRelation::NextTo), of: Some(Box::new(bottle.clone())), and: None, within: None, also: None };
        assert_eq!(pick(&spec(Some("cup"), next_to.clone())), Ok("cup_2".into()));
        let can = TargetSpec { id: None, label: Some("can".into()), attributes: Default::default(), place: None, ..Default::default() };
        let between = |first: Option<&TargetSpec>, second: Option<&TargetSpec>| PlaceSpec {
            relation: Some(PlaceRelation::Between),
            of: first.cloned().map(Box::new),
            and: second.cloned().map(Box::new),
            ..extreme(PlaceExtreme::Left, None)
        };
        let both = PlaceSpec { extreme: None, ..between(Some(&can), Some(&bottle)) };
        assert_eq!(pick(&spec(Some("cup"), both)), Ok("cup_2".into()));
        for (place, words) in [
            (PlaceSpec { extreme: None, ..between(Some(&can), None) }, "\"between\" names its two other objects in \"of\" and \"and\""),
            (PlaceSpec { and: Some(Box::new(can.clone())), ..next_to }, "\"and\" goes with the relation \"between\" only"),
            (between(Some(&can), Some(&bottle)), "not both"),
            (extreme(PlaceExtreme::Left, Some(0)), "counts from 1"),
            (PlaceSpec { extreme: Some(PlaceExtreme::Left), rank: None, relation: Some(PlaceRelation::Behind), of: None, and: None, within: None, also: None }, "not both"),
            (PlaceSpec { extreme: None, rank: None, relation: Some(PlaceRelation::Behind), of: None, and: None, within: None, also: None }, "names its other object in \"of\""),
            (PlaceSpec { extreme: None, rank: None, relation: None, of: None, and: None, within: None, also: None }, "give an \"extreme\""),
        ] {
            let e = TargetQuery::from_spec(&spec(Some("cup"), place)).unwrap_err();
            assert!(e.code == ErrorCode::InvalidValue && e.message.contains(words), "{}", e.message);
        }
        // A second place picks the half first, as in a sentence: cup_3 (x 0.9) is in the back
        // half of the cups and cup_1 (x 0.5) is not, so the leftmost there is cup_3.
        let within = |place: PlaceSpec, first: PlaceSpec| PlaceSpec { within: Some(Box::new(first)), ..place };
        assert_eq!(pick(&spec(Some("cup"), within(extreme(PlaceExtreme::Left, None), extreme(PlaceExtreme::Back, None)))), Ok("cup_3".into()));
        assert_eq!(pick(&spec(Some("cup"), extreme(PlaceExtreme::Left, None))), Ok("cup_1".into()), "without it, the leftmost of all");
        let nested = within(extreme(PlaceExtreme::Left, None), within(extreme(PlaceExtreme::Back, None), extreme(PlaceExtreme::Right, None)));
        let e = TargetQuery::from_spec(&spec(Some("cup"), nested)).unwrap_err();
        assert!(e.message.contains("a \"within\" has no \"within\" of its own"), "{}", e.message);
        let e = TargetQuery::from_spec(&spec(Some("cup"), within(extreme(PlaceExtreme::Left, None), extreme(PlaceExtreme::Back, Some(0))))).unwrap_err();
        assert!(e.message.starts_with("the target's \"place\" \"within\": \"rank\" counts from 1"), "{}", e.message);
    }

    #[test]
    fn the_words_as_they_stand_come_before_a_place() {
        let mut w = spread_world();
        // A cup whose attributes say "left" is the left cup, wherever it stands.
        let mut marked = w.objects[3].clone();
        marked.id = "cup_9".into();
        marked.attributes.insert("side".into(), "left".into());
        marked.position = [0.6, -0.5, 0.0];
        w.objects.push(marked);
        assert_eq!(resolve_target(&w, &query("grasp the left cup"), no_rank).unwrap().target, "cup_9");
        assert_eq!(resolve_target(&w, &query("grasp the cup on the left"), no_rank).unwrap().target, "cup_1");
    }

    #[test]
    fn a_place_that_fits_nothing_says_which_part() {
        let w = spread_world();
        let message = |text: &str| {
            let e = resolve_target(&w, &query(text), no_rank).unwrap_err();
            assert_eq!(e.code, ErrorCode::UnknownTarget, "{text}");
            e.message
        };
        assert!(message("grasp the cup next to the purple vase").starts_with("no object on the table matches \"purple vase\", which the target is to be next to"));
        // What a description of an object cannot say: how to hold it, how to approach it,
        // that it stands on another, when to grasp it.
        assert!(message("grasp the red can by the handle").starts_with("\"red can next to handle\" reads \"by the handle\" as a part of the object to hold it by, which the planner does not choose"), "{}", message("grasp the red can by the handle"));
        let approach = message("grasp the green bottle from the left");
        assert!(approach.contains("(\"from\" a side says how to approach, which the planner chooses itself"), "{approach}");
        assert!(message("grasp the cup on top of the can").contains("(every object stands on the table, none on, in or under another"));
        assert!(message("grasp the green bottle in 5 seconds").contains("(a command is planned when it arrives, for one grasp"));
        assert!(message("grasp the green bottle twice").contains("(a command is planned when it arrives, for one grasp"));
        // The table's rim is said by its sides.
        assert!(message("grasp the cup closest to the edge").starts_with("\"cup next to edge\" places the target by the table's edge, which is said by its side: \"on the left\""));
        assert!(message("grasp the mug on the left").starts_with("no object on the table matches \"mug\" (of \"mug on the left\")"));
        let behind = message("grasp the cup behind the white cup at the back");
        assert!(behind.starts_with("no object that fits \"cup\" (cup_1, cup_2, cup_3) stands behind \"white cup at the back\" (cup_3)"), "{behind}");
        assert!(message("grasp the fourth cup from the left").starts_with("only 3 objects on the table fit \"cup\" (cup_1, cup_2, cup_3): \"fourth cup from the left\" names none"));
        assert!(message("grasp the bottle next to the bottle").ends_with("stands next to \"bottle\" (T): an object is not next to itself; the table has: 0 (red can), T (green bottle), cup_1 (white cup), cup_2 (blue cup), cup_3 (white cup)"));
        let none = message("grasp the bottle left of the red can");
        assert!(none.starts_with("no object that fits \"bottle\" (T) stands left of \"red can\" (0)"), "{none}");
    }

    #[test]
    fn a_replan_keeps_a_target_said_by_its_place_where_it_stands_now() {
        let mut w = spread_world();
        let q = query("grasp the cup on the left");
        assert_eq!(matching_objects(&w, &q), ["cup_1"]);
        // A removal put cup_2 farther left: cup_1 is still the cup meant.
        w.objects[3].position = [0.6, 0.5, 0.0];
        assert_eq!(matching_objects(&w, &q), ["cup_2"]);
        assert!(objects_still_fitting(&w, &q).contains(&"cup_1".to_owned()));
        assert!(!objects_still_fitting(&w, &q).contains(&"T".to_owned()));
    }

    /// Words a place is said with, and others of a sentence's target: the place splitting
    /// cuts a description at many points, and reorders it for "the closest cup to ..." (which
    /// once turned "the nearest closest to the box" round until the stack overflowed).
    const PLACE_VOCABULARY: &[&str] = &[
        "cup", "can", "bottle", "jar", "red", "green", "white", "on", "at", "to", "of", "in", "from", "the",
        "left", "right", "front", "back", "rear", "middle", "centre", "table", "edge", "side", "nearest",
        "closest", "farthest", "furthest", "away", "next", "behind", "between", "and", "you", "me", "robot",
        "tallest", "big", "small", "leftmost", "second", "last", "first", "far", "one", "except", "not", "that",
        "is", "which", "with", "for", "water", "called", "id", "3", "but", "ones", "any", "all", "it", "or",
        "I", "mean", "third", "2nd", "largest", "smallest", "rightmost", "box", "mug", "please", "hand", "arm",
        "left-most", "towards", "beside", "by", "near", "close", "colored", "blue", "ish", "something", "drink",
        "eat", "then", "sorry", "no",
    ];

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(3000))]
        /// Any run of those words is answered: a table object, or an error that says why.
        #[test]
        fn any_run_of_place_words_resolves_to_an_object_or_says_why(words in proptest::collection::vec(proptest::sample::select(PLACE_VOCABULARY), 1..14)) {
            let world = spread_world();
            let text = format!("grasp the {}", words.join(" "));
            if let Ok(parsed) = parse_command(&text) {
                match resolve_target(&world, &TargetQuery::from_phrase(&parsed.target), |ids| vec![0.0; ids.len()]) {
                    Ok(resolution) => proptest::prop_assert!(world.objects.iter().any(|o| o.id == resolution.target), "{text}: {}", resolution.target),
                    Err(e) => proptest::prop_assert!(e.message.len() > 20, "{text}: {}", e.message),
                }
            }
        }
    }
}
