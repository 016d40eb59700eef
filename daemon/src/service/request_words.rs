//! The words around a request that are neither its verb, its object nor its hand, read away
//! before the object is: the frame a request comes in ("would you mind grabbing ...", "can I
//! have ...", "give ... to me"), a correction ("the bottle, I mean the mug"), the objects not
//! meant ("but not the orange one"), the words that introduce a name ("the item called T"),
//! and words that single nothing out ("the easiest cup to reach", "that bottle over there").
//!
//! Each function takes the words of one sentence (any case; the parser calls them in the order
//! `parse_tokens` gives) and leaves the words that name the object.

use super::parser::{clause_opener, says_a_place, starts_a_verb, TargetPhrase, ARTICLES, COLOURS, PREPOSITIONS};

/// The length of the first of `runs` that the lower-case `words` have at `i`.
pub(super) fn run_at(words: &[String], i: usize, runs: &[&[&str]]) -> Option<usize> {
    runs.iter().find(|run| run.len() <= words.len().saturating_sub(i) && run.iter().zip(&words[i..]).all(|(r, w)| r == w)).map(|run| run.len())
}

/// The words in lower case, with the typographic apostrophe as the typed one ("Don’t" is
/// "don't"), for the word lists to read.
pub(super) fn spoken_lower(tokens: &[String]) -> Vec<String> {
    tokens.iter().map(|t| t.to_lowercase().replace('\u{2019}', "'")).collect()
}

/// The first of `runs` that the lower-case `words` end with, with at least one word before
/// it, by its length.
pub(super) fn run_at_the_end(words: &[String], runs: &[&[&str]]) -> Option<usize> {
    runs.iter().find(|run| run.len() < words.len() && run.iter().zip(&words[words.len() - run.len()..]).all(|(r, w)| r == w)).map(|run| run.len())
}

/// Words that say how easy the object is to take, dropped: an ambiguous target is the most
/// accessible one already ("the easiest cup to reach", "the most accessible cup", "whichever
/// cup is easiest"). Each is a run of words, after an optional "is" or relative clause opener.
const EASE: &[&[&str]] = &[&["easiest"], &["simplest"], &["most", "accessible"], &["most", "reachable"]];

/// What an [`EASE`] word may say it is easy for, after it or after the noun ("the easiest
/// cup to reach"), dropped with it.
const EASE_FOR: &[&[&str]] = &[&["to", "reach"], &["to", "grasp"], &["to", "get"], &["to", "take"], &["to", "pick", "up"]];

/// Words that point without saying where, or only stress what follows, dropped: "that bottle
/// over there", "the cup here", "the jar at the very back", "the cup all the way on the left".
const POINTING: &[&[&str]] = &[&["over", "there"], &["over", "here"], &["there"], &["here"], &["very"], &["really"], &["all", "the", "way"]];

/// The words a request is framed in around its verb, read away: "would you mind grabbing
/// the cup" and "how about picking up the cup" (the gerund is the verb), "can I have the cup",
/// "could I get the cup" and "may I have the cup" ("get the cup"), "let's grasp the cup", "go
/// and get the cup", "go get the cup", "try to grasp the cup"; and "give the cup to me" is
/// "give me the cup" (so "hand", "pass" and "bring").
pub(super) fn without_request_frame(tokens: &mut Vec<String>) {
    let lower = |tokens: &[String], n: usize| spoken_lower(&tokens[..n.min(tokens.len())]);
    let w = lower(tokens, 3);
    let w: Vec<&str> = w.iter().map(String::as_str).collect();
    match w.as_slice() {
        // "would you" is gone by now, as "could you" is.
        ["would" | "do", "you", "mind", ..] => {
            tokens.drain(..3);
            verb_of_gerund(tokens);
        }
        ["mind", gerund, ..] if gerund.ends_with("ing") => {
            tokens.remove(0);
            verb_of_gerund(tokens);
        }
        ["how", "about", ..] => {
            tokens.drain(..2);
            verb_of_gerund(tokens);
        }
        ["can" | "could" | "may", "i" | "we", "have" | "get", ..] => {
            tokens.drain(..2);
            tokens[0] = "get".to_owned();
        }
        ["let's" | "lets", ..] => {
            tokens.remove(0);
        }
        ["let", "us", ..] => {
            tokens.drain(..2);
        }
        _ => {}
    }
    // "go and get", "go get", "try to grasp", "try and grasp": the verb after them is the command's.
    loop {
        let w = lower(tokens, 3);
        let w: Vec<&str> = w.iter().map(String::as_str).collect();
        let len = match w.as_slice() {
            ["go" | "come" | "try", "and" | "to", next, ..] if starts_a_verb(next) => 2,
            ["go" | "come", next, ..] if starts_a_verb(next) => 1,
            _ => break,
        };
        tokens.drain(..len);
    }
    // "give the cup to me (with the left hand)": the one it is for said after the object,
    // last or before a hand phrase ("next to me" is a place, and stays).
    let w: Vec<String> = tokens.iter().map(|t| t.to_lowercase()).collect();
    if !matches!(w.first().map(String::as_str), Some("give" | "hand" | "pass" | "bring")) {
        return;
    }
    let said_last = |at: usize| w.get(at + 2).is_none_or(|next| PREPOSITIONS.contains(&next.as_str()) || next == "w/");
    let for_the_speaker = |at: usize| w[at] == "to" && matches!(w[at + 1].as_str(), "me" | "us") && said_last(at) && !says_a_place(&tokens[at - 1..]);
    if let Some(at) = (2..w.len().saturating_sub(1)).find(|&at| for_the_speaker(at)) {
        tokens.drain(at..at + 2);
        // The verbs are "give me", "hand me", "pass me" (and "bring me").
        tokens.insert(1, "me".to_owned());
    }
}

/// The first of `tokens` as its verb when it is a known verb's gerund: "grabbing" is
/// "grab", "taking" is "take", "getting" is "get", "handing" is "hand" (of "hand me").
fn verb_of_gerund(tokens: &mut [String]) {
    let Some(first) = tokens.first().map(|t| t.to_lowercase()) else { return };
    let Some(stem) = first.strip_suffix("ing").filter(|stem| !stem.is_empty()) else { return };
    // "grasp"+"ing", "take" without its "e", "grab" with its last letter doubled.
    let mut last = stem.chars().rev();
    let undoubled = match (last.next(), last.next()) {
        (Some(a), Some(b)) if a == b => Some(stem[..stem.len() - a.len_utf8()].to_owned()),
        _ => None,
    };
    let candidates = [Some(stem.to_owned()), Some(format!("{stem}e")), undoubled];
    if let Some(verb) = candidates.into_iter().flatten().find(|v| starts_a_verb(v)) {
        tokens[0] = verb;
    }
}

/// Words that take back the object said before them: "the green bottle, I mean the red mug",
/// "the cup, sorry, the jar", "the box, or rather the can".
const CORRECTIONS: &[&[&str]] =
    &[&["i", "mean"], &["i", "meant"], &["sorry"], &["or", "rather"], &["rather"], &["actually"], &["make", "that"], &["correction"], &["no", "wait"], &["wait"]];

/// Courtesies that close a request, dropped at its end: "grasp the cup if you can", "... if
/// possible", "... when you get a chance". They leave the command as it is.
const CLOSING_COURTESIES: &[&[&str]] = &[
    &["if", "you", "can"],
    &["if", "you", "could"],
    &["if", "possible"],
    &["if", "you", "don't", "mind"],
    &["if", "you", "would"],
    &["when", "you", "can"],
    &["when", "you", "get", "a", "chance"],
    &["as", "soon", "as", "possible"],
    &["asap"],
    &["right", "away"],
    &["right", "now"],
    &["at", "once"],
    &["immediately"],
];

/// `tokens` without the courtesies that close them ([`CLOSING_COURTESIES`]), as many as
/// there are ("... right away if you can"); a command of a courtesy alone keeps it.
pub(super) fn without_closing_courtesy(tokens: &mut Vec<String>) {
    loop {
        let lower = spoken_lower(tokens);
        match run_at_the_end(&lower, CLOSING_COURTESIES) {
            Some(len) => tokens.truncate(tokens.len() - len),
            None => return,
        }
    }
}

/// Words that negate the verb after them: "don't grasp", "never take", "do not pick up".
const NEGATIONS: &[&[&str]] = &[&["don't"], &["dont"], &["do", "not"], &["never"], &["not"], &["mustn't"], &["shouldn't"], &["no", "need", "to"]];

/// The negation said before the command's verb, if any, as written: "don't" of "please
/// don't grasp the cup", "never" of "Justin, never take the mug".
pub(super) fn negation_before_the_verb(tokens: &[String]) -> Option<String> {
    let lower = spoken_lower(tokens);
    // The verb, or what a wish says instead ("I don't want the cup").
    let verb = lower.iter().position(|w| starts_a_verb(w) || ["want", "need", "like"].contains(&w.as_str()))?;
    // One before a hand phrase negates the hand ("not with the left hand, grasp the cup", "don't
    // use the left hand to grasp the cup"; see `find_hand_phrase`).
    let before_a_hand = |at: usize| lower.get(at).is_some_and(|w| PREPOSITIONS.contains(&w.as_str()) || w == "without");
    (0..verb).find_map(|i| run_at(&lower, i, NEGATIONS).filter(|&len| !before_a_hand(i + len)).map(|len| tokens[i..i + len].join(" ")))
}

/// Words that take back what was said before them, at the end of a command: "grasp the cup,
/// never mind", "... actually don't", "... scratch that".
const RETRACTIONS: &[&[&str]] = &[
    &["never", "mind"],
    &["nevermind"],
    &["cancel", "that"],
    &["cancel", "it"],
    &["forget", "it"],
    &["forget", "that"],
    &["scratch", "that"],
    &["just", "kidding"],
    &["don't"],
    &["dont"],
    &["do", "not"],
    &["no", "stop"],
];

/// The retraction the command ends with, if any, as written ([`RETRACTIONS`]); the command
/// must say something before it.
pub(super) fn retraction_at_the_end(tokens: &[String]) -> Option<String> {
    let lower = spoken_lower(tokens);
    run_at_the_end(&lower, RETRACTIONS).map(|len| tokens[tokens.len() - len..].join(" "))
}

/// Keeps the target's words after the last correction ([`CORRECTIONS`]) that has object
/// words on both sides of it.
pub(super) fn take_correction(tokens: &mut Vec<String>) {
    let lower: Vec<String> = tokens.iter().map(|t| t.to_lowercase()).collect();
    let names_something = |words: &[String]| words.iter().any(|w| !ARTICLES.contains(&w.as_str()));
    let at = |i: usize| run_at(&lower, i, CORRECTIONS);
    let last = (1..lower.len()).rev().find_map(|i| at(i).filter(|&len| names_something(&lower[..i]) && names_something(&lower[i + len..])).map(|len| i + len));
    if let Some(keep_from) = last {
        tokens.drain(..keep_from);
    }
}

/// Words that start the objects not meant, said after the target: "but not", "except
/// (for)", "other than", "apart from", "not", "that is not", "that isn't".
const EXCEPTIONS: &[&[&str]] = &[
    &["but", "not"],
    &["except", "for"],
    &["except"],
    &["excluding"],
    &["other", "than"],
    &["apart", "from"],
    &["that", "is", "not"],
    &["which", "is", "not"],
    &["that", "are", "not"],
    &["which", "are", "not"],
    &["that", "isn't"],
    &["that", "aren't"],
    &["that's", "not"],
    &["which", "isn't"],
    &["which", "aren't"],
    &["not"],
];

/// Takes the objects not meant out of the target's words: those after the first
/// [`EXCEPTIONS`] run that follows an object word, one per "and" or "or" ("except the
/// orange and the yellow ones"); and "non-orange" (also "not-orange") before the noun says
/// "not orange", for a colour ("non-stick" is a word of a label).
pub(super) fn take_exceptions(tokens: &mut Vec<String>) -> Vec<TargetPhrase> {
    let mut except = Vec::new();
    // "non-orange cup".
    tokens.retain(|t| {
        let lower = t.to_lowercase();
        match ["non-", "not-"].iter().find_map(|p| lower.strip_prefix(p)).filter(|rest| COLOURS.contains(rest)) {
            Some(rest) => {
                except.extend(TargetPhrase::of_words(vec![rest.to_owned()]));
                false
            }
            None => true,
        }
    });
    let lower = spoken_lower(tokens);
    let object_before = |i: usize| lower[..i].iter().any(|w| !ARTICLES.contains(&w.as_str()));
    let Some((at, len)) = (1..lower.len()).find_map(|i| run_at(&lower, i, EXCEPTIONS).filter(|&len| object_before(i) && i + len < lower.len()).map(|len| (i, len))) else {
        return except;
    };
    let said: Vec<String> = tokens.drain(at..).skip(len).collect();
    for part in said.split(|t| t.eq_ignore_ascii_case("and") || t.eq_ignore_ascii_case("or")) {
        let words: Vec<String> = part.iter().filter(|t| !ARTICLES.contains(&t.to_lowercase().as_str())).cloned().collect();
        except.extend(TargetPhrase::with_place(words, true));
    }
    except
}

/// Words that introduce an object's id or label said last, dropped: "the item called
/// bottle_1", "the object with id T", "the jar labelled jar_3".
const NAMING: &[&[&str]] = &[
    &["with", "the", "id"],
    &["with", "id"],
    &["with", "the", "name"],
    &["with", "name"],
    &["whose", "id", "is"],
    &["called"],
    &["named"],
    &["labelled"],
    &["labeled"],
    &["tagged"],
];

/// The target's words without a [`NAMING`] run before its last word.
pub(super) fn without_naming(mut tokens: Vec<String>) -> Vec<String> {
    let lower: Vec<String> = tokens.iter().map(|t| t.to_lowercase()).collect();
    let n = lower.len();
    if let Some(run) = NAMING.iter().find(|run| run.len() + 1 < n && run_at(&lower, n - 1 - run.len(), &[run]).is_some()) {
        tokens.drain(n - 1 - run.len()..n - 1);
    }
    tokens
}

/// The target's words without those that say how easy it is to take ([`EASE`]) or point
/// without saying where ([`POINTING`]), with the "is" or clause opener before them.
pub(super) fn without_ease_or_pointing(tokens: Vec<String>) -> Vec<String> {
    let lower: Vec<String> = tokens.iter().map(|t| t.to_lowercase()).collect();
    let mut kept = Vec::with_capacity(tokens.len());
    let mut i = 0;
    let mut eased = false;
    while i < tokens.len() {
        let ease = run_at(&lower, i, EASE);
        if let Some(len) = run_at(&lower, i, EASE_FOR).filter(|_| eased) {
            i += len;
        } else if let Some(len) = ease.or_else(|| run_at(&lower, i, POINTING)) {
            eased |= ease.is_some();
            // "that is" or "is" said before it goes too ("whichever cup is easiest").
            let before: Vec<String> = kept.iter().rev().take(2).rev().map(|t: &String| t.to_lowercase()).collect();
            let opener = match before.as_slice() {
                [a, b] if clause_opener(a, Some(b)) == Some(2) => 2,
                [.., b] if clause_opener(b, None) == Some(1) || b == "is" => 1,
                _ => 0,
            };
            kept.truncate(kept.len() - opener);
            i += len;
        } else {
            kept.push(tokens[i].clone());
            i += 1;
        }
    }
    kept
}

