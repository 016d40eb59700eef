//! What a command asks after the grasp: "grasp the jar and lift it", "grasp the jar, then put
//! it on the shelf". A planned grasp ends with the object lifted (its waypoints are pre-grasp,
//! grasp, lift), so "and lift it" adds nothing and is dropped; any other action on "it" is
//! something this daemon does not plan, and the parser refuses the command rather than plan
//! half of it.

use super::parser::ARTICLES;

/// Words that start an action after the grasp: "and lift it", "then lift it", "and then ...".
const SEQUENCE_WORDS: &[&str] = &["and", "then"];
/// The words that stand for the grasped object in such an action.
const PRONOUNS: &[&str] = &["it", "them"];
/// Actions that the grasp itself does: it ends with the object lifted.
const LIFT_VERBS: &[&str] = &["lift", "raise"];
/// Words besides the articles that cannot be an action: "and the mug" is a second object.
const NOT_ACTIONS: &[&str] = &["and", "or", "then", "it", "them"];

/// An action on the grasped object that a command asks for after the grasp.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FollowUp {
    /// The action's verb as written ("put").
    pub action: String,
    /// The action as written, from its verb to the end of the command ("put it on the shelf").
    pub clause: String,
}

/// Removes every "and lift it" ("then lift it up", "and then pick it up") from `tokens`, and
/// the first other action on "it" with everything after it ("and put it on the shelf"),
/// which is returned: the grasp cannot do it.
pub fn take_follow_up(tokens: &mut Vec<String>) -> Option<FollowUp> {
    let word = |tokens: &[String], i: usize| tokens.get(i).map(|t| t.to_lowercase()).unwrap_or_default();
    let mut i = 1;
    while i < tokens.len() {
        let first = word(tokens, i);
        if !SEQUENCE_WORDS.contains(&first.as_str()) {
            i += 1;
            continue;
        }
        let verb_at = if first == "and" && word(tokens, i + 1) == "then" { i + 2 } else { i + 1 };
        let (verb, object) = (word(tokens, verb_at), word(tokens, verb_at + 1));
        let is_word = !verb.is_empty() && verb.chars().all(char::is_alphabetic);
        let not_an_action = NOT_ACTIONS.contains(&verb.as_str()) || ARTICLES.contains(&verb.as_str());
        if !is_word || not_an_action || !PRONOUNS.contains(&object.as_str()) {
            i += 1;
            continue;
        }
        let up = word(tokens, verb_at + 2) == "up";
        let lift_end = if LIFT_VERBS.contains(&verb.as_str()) {
            Some(verb_at + 2 + usize::from(up))
        } else if verb == "pick" && up {
            Some(verb_at + 3)
        } else {
            None
        };
        match lift_end {
            Some(end) => {
                tokens.drain(i..end);
            }
            None => {
                let clause = tokens[verb_at..].join(" ");
                let action = tokens[verb_at].clone();
                tokens.truncate(i);
                return Some(FollowUp { action, clause });
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(text: &str) -> Vec<String> {
        text.split(' ').map(str::to_owned).collect()
    }

    fn after(text: &str) -> (String, Option<FollowUp>) {
        let mut tokens = words(text);
        let follow_up = take_follow_up(&mut tokens);
        (tokens.join(" "), follow_up)
    }

    #[test]
    fn lifting_it_is_part_of_the_grasp() {
        for text in [
            "grasp the jar and lift it",
            "grasp the jar and lift it up",
            "grasp the jar then lift it",
            "grasp the jar and then lift it",
            "grasp the jar and pick it up",
            "grasp the jar and Raise it",
        ] {
            assert_eq!(after(text), ("grasp the jar".to_owned(), None), "{text}");
        }
        assert_eq!(after("grasp the jar and lift it with the left hand"), ("grasp the jar with the left hand".to_owned(), None));
    }

    #[test]
    fn other_actions_are_told_with_what_follows_them() {
        for (text, action, clause) in [
            ("grasp the jar and put it on the shelf", "put", "put it on the shelf"),
            ("grasp the jar and hand it to me", "hand", "hand it to me"),
            ("grasp the jar then place it down", "place", "place it down"),
            ("grasp the jar and lift it and Drop it", "Drop", "Drop it"),
        ] {
            let (rest, follow_up) = after(text);
            assert_eq!(rest, "grasp the jar", "{text}");
            assert_eq!(follow_up, Some(FollowUp { action: action.into(), clause: clause.into() }), "{text}");
        }
    }

    #[test]
    fn second_objects_and_labels_are_no_actions() {
        for text in ["grasp the jar and the mug", "grasp the salt and pepper shaker", "grasp the jar and it", "grasp the jar and then the mug"] {
            assert_eq!(after(text), (text.to_owned(), None), "{text}");
        }
    }
}
