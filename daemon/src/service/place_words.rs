//! Where a target stands (or how big it is), in a sentence's words: "the cup on the left",
//! "the nearest jar", "the mug next to the green bottle", "the can behind the box", "the
//! tallest bottle". A place picks among the objects that the rest of the description fits.
//!
//! Directions are the robot's, in method.md's world frame: x forward (away from the robot,
//! across the table), y to the robot's left; "near" and "far" are the distance from the torso's
//! yaw axis in the table plane. An object is where its centre is (its position's x and y).
//!
//! The words are read in these forms (articles dropped, any case):
//! - an extreme, after the object's words: "on / at / to the left (hand) (side) (of the table)", the
//!   same with "right", "in / at the front", "in / at the back" or "rear", "nearest / closest
//!   (to you)", "farthest / furthest (away) (from you)", "in the middle / centre (of the
//!   table)"; or as one adjective before the noun: "the left cup", "the rightmost jar", "the
//!   far left can", "the nearest mug", "the front glass", "the middle cup"; or a superlative
//!   alone, "the leftmost", meaning any object. The middle is that of where the objects that fit the rest
//!   of the words stand (the mean of their positions): the middle cup of a row of cups; the
//!   middle of the table is the middle of the table top (the one nearest to it);
//! - a relation to another object, after the object's words: "next to", "near", "beside",
//!   "by", "close to", "nearest to", "behind", "in front of", "(to / on the) left of", "(to /
//!   on the) right of", "farthest / furthest (away) from", "far from", then that object's
//!   description; or "(in) between", then two objects' descriptions joined by "and". "you",
//!   "yourself" and "the robot" as the other object are the robot: "next to you" is the
//!   nearest, "left of you" the leftmost. Without the object's words ("the nearest to the
//!   box", "the farthest from the cup") it is any object.
//!   The other object may be said by its own place, one level deep: "the cup next to the jar
//!   on the left" is next to the leftmost jar.
//!
//! A relation in a direction holds in the quarter of the table plane around the other object
//! that faces that way: "behind the box" is farther from the robot than the box by more than
//! it is off to a side. Of the objects in the relation, the one nearest to the other object is
//! meant (to the nearest one, when the other description fits several objects: "the cup next
//! to a jar"); for "farthest from", the one farthest from it (from the nearest of them).
//! Between two objects is inside the square whose diagonal joins their centres (both angles
//! at the ends under 45 degrees), and the one nearest to that diagonal is meant.
//!
//! A rank counts from an edge: "the second cup from the left" (also "from the right", "from
//! the front", "from the back", "from the middle (of the table)"), "the third largest jar",
//! "the second nearest mug" (an ordinal, "second" to "tenth" or "2nd" to "10th", first;
//! "first" is the edge itself); "the second cup on the left" counts from the left too.
//!
//! Sizes pick the same way, as one adjective before the noun: "the largest / biggest /
//! smallest / tallest / shortest cup" (also "big", "large", "small", "little", "tall", "short",
//! "highest", "lowest", "tiniest"), or a superlative alone, "the tallest". Largest and smallest
//! are by the volume of the object's shape, tallest and shortest by its height.
//!
//! A size or a side before the noun may go with a place after it ([`split_second_place`]):
//! one picks the half of the objects it points to ([`in_half`], [`in_relation_half`]), the
//! other the extreme among those. "The tallest cup on the right" is the tallest of the cups in
//! the right half; "the big box on the left" the leftmost of the bigger half of the boxes.
//! Two adjectives before the noun combine so too ([`split_two_adjectives`]): "the big left
//! cup" is the largest of the cups in the left half, "the leftmost tall bottle" the leftmost
//! of the taller half of the bottles.
//!
//! Two places after the noun combine so when the first is towards an edge or the robot: "the
//! jar nearest the front on the left" is read as "the jar on the left nearest the front". A
//! third place is not read, and the resolver says so.
//!
//! A structured command's target says the same with a `place` (`clearway_proto::PlaceSpec`).
//!
//! Objects within [`PLACE_TIE_M`] of the best one by the place's measure (within
//! [`SIZE_TIE`] of it for a size) are all picked, and then, as for any ambiguous target, the
//! most accessible one is taken and the others named.

use clearway_proto::{ObjectMsg, ShapeMsg, TableMsg};

/// How close (metres) two objects' measures may be and both count as the place said: two
/// cups 1 cm apart in y are both "the left cup" as far as a camera can tell.
pub const PLACE_TIE_M: f64 = 0.02;

/// How close two objects' sizes may be, as a fraction of the larger, and both count as the
/// size said: perception's sizes are good to a few per cent.
pub const SIZE_TIE: f64 = 0.05;

/// An edge of the table or a size: the wire type of a structured command's place, which
/// words are read into too.
pub use clearway_proto::PlaceExtreme as Extreme;

/// A relation to another object: the wire type, as [`Extreme`] is.
pub use clearway_proto::PlaceRelation as Relation;

/// What the service knows of an [`Extreme`]: its words, and the measure it picks by.
pub trait ExtremeMeasure {
    /// The words it is said in, for messages.
    fn words(self) -> &'static str;
    /// Whether it is a size, said before the noun ("the largest cup"), rather than a place.
    fn is_size(&self) -> bool;
    /// The least measure that still counts as the best, `best`.
    fn tie(self, best: f64) -> f64;
    /// The measure the place maximises among `objects` on `table` (the middle is theirs, the
    /// middle of the table the table top's).
    fn measure_among(self, objects: &[&ObjectMsg], table: &TableMsg) -> impl Fn(&ObjectMsg) -> f64;
    /// The extreme at the other end of the same measure: "left" of "right".
    fn opposite(self) -> Extreme;
}

impl ExtremeMeasure for Extreme {
    fn words(self) -> &'static str {
        match self {
            Extreme::Left => "on the left",
            Extreme::Right => "on the right",
            Extreme::Front => "in front",
            Extreme::Back => "at the back",
            Extreme::Nearest => "nearest the robot",
            Extreme::Farthest => "farthest from the robot",
            Extreme::Largest => "largest",
            Extreme::Smallest => "smallest",
            Extreme::Tallest => "tallest",
            Extreme::Shortest => "shortest",
            Extreme::Middle => "in the middle",
            Extreme::TableMiddle => "in the middle of the table",
        }
    }

    fn is_size(&self) -> bool {
        matches!(self, Extreme::Largest | Extreme::Smallest | Extreme::Tallest | Extreme::Shortest)
    }

    fn tie(self, best: f64) -> f64 {
        if self.is_size() {
            best - SIZE_TIE * best.abs()
        } else {
            best - PLACE_TIE_M
        }
    }

    fn measure_among(self, objects: &[&ObjectMsg], table: &TableMsg) -> impl Fn(&ObjectMsg) -> f64 {
        let middle = match self {
            Extreme::Middle => {
                let n = objects.len().max(1) as f64;
                let sum = objects.iter().fold([0.0, 0.0], |[sx, sy], o| [sx + o.position[0], sy + o.position[1]]);
                Some([sum[0] / n, sum[1] / n])
            }
            Extreme::TableMiddle => Some([0.5 * (table.x[0] + table.x[1]), 0.5 * (table.y[0] + table.y[1])]),
            _ => None,
        };
        move |o| measure(self, o, middle)
    }

    fn opposite(self) -> Extreme {
        match self {
            Extreme::Left => Extreme::Right,
            Extreme::Right => Extreme::Left,
            Extreme::Front => Extreme::Back,
            Extreme::Back => Extreme::Front,
            Extreme::Nearest => Extreme::Farthest,
            Extreme::Farthest => Extreme::Nearest,
            Extreme::Largest => Extreme::Smallest,
            Extreme::Smallest => Extreme::Largest,
            Extreme::Tallest => Extreme::Shortest,
            Extreme::Shortest => Extreme::Tallest,
            // No end is the other of the middle.
            Extreme::Middle => Extreme::Middle,
            Extreme::TableMiddle => Extreme::TableMiddle,
        }
    }
}

/// `o`'s measure for `extreme`; `middle` is where the objects stand on average, for
/// [`Extreme::Middle`], and the middle of the table top for [`Extreme::TableMiddle`].
fn measure(extreme: Extreme, o: &ObjectMsg, middle: Option<[f64; 2]>) -> f64 {
    let [x, y, _] = o.position;
    match extreme {
        Extreme::Left => y,
        Extreme::Right => -y,
        Extreme::Front => -x,
        Extreme::Back => x,
        Extreme::Nearest => -x.hypot(y),
        Extreme::Farthest => x.hypot(y),
        Extreme::Largest => volume(&o.shape),
        Extreme::Smallest => -volume(&o.shape),
        Extreme::Tallest => height(&o.shape),
        Extreme::Shortest => -height(&o.shape),
        Extreme::Middle | Extreme::TableMiddle => {
            let [mx, my] = middle.expect("the middle is measured among objects or on the table");
            -(x - mx).hypot(y - my)
        }
    }
}

/// The volume of a shape, cubic metres.
fn volume(shape: &ShapeMsg) -> f64 {
    match *shape {
        ShapeMsg::Cylinder { radius, height } => std::f64::consts::PI * radius * radius * height,
        ShapeMsg::Box { size, .. } => size[0] * size[1] * size[2],
    }
}

/// The height of a shape, metres.
fn height(shape: &ShapeMsg) -> f64 {
    match *shape {
        ShapeMsg::Cylinder { height, .. } => height,
        ShapeMsg::Box { size, .. } => size[2],
    }
}

/// What the service knows of a [`Relation`]: its words, where it holds, and the same place
/// with the robot as the other object.
pub trait RelationTest {
    /// The words it is said in, for messages.
    fn words(self) -> &'static str;
    /// Whether an object `d` (x, y) away from the other one is in this relation to it.
    fn holds(self, d: [f64; 2]) -> bool;
    /// The same place with the robot as the other object ("next to you" is the nearest).
    fn to_the_robot(self) -> Option<Extreme>;
}

impl RelationTest for Relation {
    fn words(self) -> &'static str {
        match self {
            Relation::NextTo => "next to",
            Relation::Behind => "behind",
            Relation::InFrontOf => "in front of",
            Relation::LeftOf => "left of",
            Relation::RightOf => "right of",
            Relation::FarFrom => "farthest from",
            Relation::Between => "between",
        }
    }

    fn holds(self, d: [f64; 2]) -> bool {
        let [dx, dy] = d;
        match self {
            // Between holds of two objects, in `in_between`.
            Relation::NextTo | Relation::FarFrom | Relation::Between => true,
            Relation::Behind => dx > dy.abs(),
            Relation::InFrontOf => -dx > dy.abs(),
            Relation::LeftOf => dy > dx.abs(),
            Relation::RightOf => -dy > dx.abs(),
        }
    }

    fn to_the_robot(self) -> Option<Extreme> {
        match self {
            Relation::NextTo => Some(Extreme::Nearest),
            Relation::InFrontOf => Some(Extreme::Front),
            Relation::LeftOf => Some(Extreme::Left),
            Relation::RightOf => Some(Extreme::Right),
            Relation::FarFrom => Some(Extreme::Farthest),
            // Behind the robot is off the table, and between needs two objects.
            Relation::Behind | Relation::Between => None,
        }
    }
}

/// A place, with the other object's description of type `R` (words, or a query).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Place<R> {
    /// At an edge.
    Extreme(Extreme),
    /// The n-th (2 or more) counted from an edge: "the second cup from the left", "the third
    /// largest jar".
    Ranked(Extreme, usize),
    /// Beside the object that `R` describes.
    Relative(Relation, R),
    /// Between the two objects the `R`s describe: "the mug between the jar and the box".
    Between(R, R),
}

impl<R> Place<R> {
    /// The same place with the other object's description turned by `f`.
    pub fn map<S>(&self, mut f: impl FnMut(&R) -> S) -> Place<S> {
        match self {
            Place::Extreme(e) => Place::Extreme(*e),
            Place::Ranked(e, n) => Place::Ranked(*e, *n),
            Place::Relative(r, other) => Place::Relative(*r, f(other)),
            Place::Between(a, b) => Place::Between(f(a), f(b)),
        }
    }

    /// [`Self::map`] by a turn that may fail, taking the description: none when `f` gives none.
    pub fn try_map<S>(self, mut f: impl FnMut(R) -> Option<S>) -> Option<Place<S>> {
        Some(match self {
            Place::Extreme(e) => Place::Extreme(e),
            Place::Ranked(e, n) => Place::Ranked(e, n),
            Place::Relative(r, other) => Place::Relative(r, f(other)?),
            Place::Between(a, b) => Place::Between(f(a)?, f(b)?),
        })
    }
}

/// A second place said with a target's first ([`split_second_place`]), which picks first, as
/// the half of the objects it points to, and the object's words with it as they stand, which
/// come first: with an object labelled "big box", "the big box on the left" is the leftmost
/// such object.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SecondPlace<R> {
    /// The place.
    pub place: Place<R>,
    /// The object's words with the place's unread ("big box").
    pub as_said: R,
    /// Whether the place was said before the noun ("big" of "the big box on the left"), so
    /// that messages say it in the words said.
    pub before_noun: bool,
    /// Whether both places are relations (or betweens) joined by "and" ("the jar behind the
    /// box and left of the mug"): then this one keeps every object it holds for, not a half,
    /// and the one meant is the nearest to both (see [`nearest_to_both`]), so that the
    /// order they are said in does not matter.
    pub jointly: bool,
}

/// The ordinals read, from "second" on.
const ORDINALS: &[&str] = &["second", "third", "fourth", "fifth", "sixth", "seventh", "eighth", "ninth", "tenth"];

/// The rank an ordinal says: "second" and "2nd" are 2, "first" and "1st" are 1 (the
/// extreme itself).
fn ordinal(word: &str) -> Option<usize> {
    if word == "first" || word == "1st" {
        return Some(1);
    }
    if let Some(at) = ORDINALS.iter().position(|o| *o == word) {
        return Some(at + 2);
    }
    let digits = word.strip_suffix("nd").or_else(|| word.strip_suffix("rd")).or_else(|| word.strip_suffix("th"))?;
    digits.parse::<usize>().ok().filter(|n| (2..=ORDINALS.len() + 1).contains(n))
}

/// A rank said around `object`: "second cup from the left", "third largest jar".
pub fn ranked_words(extreme: Extreme, n: usize, object: &str) -> String {
    let nth = ORDINALS.get(n.wrapping_sub(2)).map_or_else(|| format!("{n}th"), |w| (*w).to_owned());
    match extreme {
        Extreme::Left => format!("{nth} {object} from the left"),
        Extreme::Right => format!("{nth} {object} from the right"),
        Extreme::Front => format!("{nth} {object} from the front"),
        Extreme::Back => format!("{nth} {object} from the back"),
        Extreme::Nearest => format!("{nth} nearest {object}"),
        Extreme::Farthest => format!("{nth} farthest {object}"),
        Extreme::Middle => format!("{nth} {object} from the middle"),
        Extreme::TableMiddle => format!("{nth} {object} from the middle of the table"),
        size => format!("{nth} {} {object}", size.words()),
    }
}

/// Words that are the robot when a relation names it as the other object.
const THE_ROBOT: &[&[&str]] = &[&["you"], &["yourself"], &["robot"]];

/// Words that are the table as the other object: "on the left of the table" is "on the left".
const THE_TABLE: &[&[&str]] = &[&["table"], &["of", "table"]];

/// One adjective before the noun that says a place: "the left cup".
fn adjective(word: &str) -> Option<Extreme> {
    Some(match word {
        "left" | "leftmost" | "left-most" => Extreme::Left,
        "right" | "rightmost" | "right-most" => Extreme::Right,
        "front" | "frontmost" | "front-most" => Extreme::Front,
        "back" | "rear" | "backmost" | "rearmost" | "hindmost" => Extreme::Back,
        "nearest" | "closest" | "near" => Extreme::Nearest,
        "farthest" | "furthest" | "far" => Extreme::Farthest,
        "largest" | "biggest" | "big" | "large" | "bigger" | "larger" => Extreme::Largest,
        "smallest" | "tiniest" | "small" | "little" | "smaller" => Extreme::Smallest,
        "tallest" | "highest" | "tall" | "taller" => Extreme::Tallest,
        "shortest" | "lowest" | "short" | "shorter" => Extreme::Shortest,
        "middle" | "central" | "centre" | "center" => Extreme::Middle,
        _ => return None,
    })
}

/// Superlatives that may stand alone for "the object that is ...": "grasp the leftmost";
/// "middle" picks one as they do.
fn superlative(word: &str) -> bool {
    matches!(
        word,
        "leftmost" | "left-most" | "rightmost" | "right-most" | "frontmost" | "front-most" | "backmost" | "rearmost" | "nearest"
            | "closest" | "farthest" | "furthest" | "largest" | "biggest" | "smallest" | "tiniest" | "tallest" | "highest"
            | "shortest" | "lowest" | "middle" | "central" | "centre" | "center"
    )
}

/// Whether `word` (lower case) may stand before "of the ..." to pick one of them: a
/// superlative ("the biggest of the mugs") or an ordinal ("the second of the cups from the
/// left").
pub fn picks_one_of(word: &str) -> bool {
    superlative(word) || ordinal(word).is_some()
}

/// A side that starts `w` ("left", "left-hand", "left hand"), and how many words it takes.
fn side(w: &[&str]) -> Option<(Extreme, usize)> {
    let extreme = match *w.first()? {
        "left" | "left-hand" => Extreme::Left,
        "right" | "right-hand" => Extreme::Right,
        _ => return None,
    };
    Some((extreme, if w.get(1) == Some(&"hand") { 2 } else { 1 }))
}

/// Words that put a place after the object's words ("on", "of"): an object said with them
/// takes no place adjective ("the cup on the left hand side" is no "left ... side").
const PLACE_PREPOSITIONS: &[&str] = &["on", "in", "at", "to", "towards", "of", "from"];

/// Words that only stress a relation after them: "directly behind", "just left of", "right
/// next to".
const INTENSIFIERS: &[&str] = &["directly", "just", "immediately", "right", "straight", "exactly"];

/// A relation that starts `w` (lower case), and how many words it takes; an intensifier
/// before it is taken with it ("right next to"), unless the words say a relation without it
/// ("right of").
fn relation_at(w: &[&str]) -> Option<(Relation, usize)> {
    plain_relation_at(w).or_else(|| match w {
        [first, rest @ ..] if INTENSIFIERS.contains(first) => plain_relation_at(rest).map(|(relation, len)| (relation, len + 1)),
        _ => None,
    })
}

/// [`relation_at`] without an intensifier.
fn plain_relation_at(w: &[&str]) -> Option<(Relation, usize)> {
    match w {
        ["next" | "close" | "closest" | "nearest" | "near", "to", ..] => Some((Relation::NextTo, 2)),
        ["near" | "beside" | "by" | "alongside", ..] => Some((Relation::NextTo, 1)),
        ["between", ..] => Some((Relation::Between, 1)),
        ["in", "between", ..] => Some((Relation::Between, 2)),
        // "the cup nearest the bottle"; "the cup nearest" alone is an extreme.
        ["nearest" | "closest", next, ..] if *next != "to" => Some((Relation::NextTo, 1)),
        ["farthest" | "furthest", "away", "from", ..] => Some((Relation::FarFrom, 3)),
        ["farthest" | "furthest" | "far", "from", ..] => Some((Relation::FarFrom, 2)),
        ["behind", ..] => Some((Relation::Behind, 1)),
        ["in", "front", "of", ..] => Some((Relation::InFrontOf, 3)),
        _ => {
            // "left of", "to the left of", "on the left side of", "on the right-hand side of".
            let mut k = usize::from(matches!(w.first(), Some(&("to" | "on" | "at"))));
            let (extreme, len) = side(&w[k.min(w.len())..])?;
            let relation = if extreme == Extreme::Left { Relation::LeftOf } else { Relation::RightOf };
            k += len;
            if w.get(k) == Some(&"side") {
                k += 1;
            }
            (w.get(k) == Some(&"of")).then_some((relation, k + 1))
        }
    }
}

/// An edge of the table that `w` (lower case) says from its start to its end: "left (hand)
/// (side) (of the table)", the same with "right", "front (of the table)", "back" or "rear (of
/// the table)".
fn edge(w: &[&str]) -> Option<Extreme> {
    let (extreme, tail) = match side(w) {
        Some((extreme, len)) => (extreme, &w[len..]),
        None => match w {
            ["front", tail @ ..] => (Extreme::Front, tail),
            ["back" | "rear", tail @ ..] => (Extreme::Back, tail),
            _ => return None,
        },
    };
    // "the left side", "the front edge", "the back end" (of the table).
    let tail = match tail {
        ["side" | "edge" | "end", rest @ ..] => rest,
        _ => tail,
    };
    (tail.is_empty() || THE_TABLE.contains(&tail)).then_some(extreme)
}

/// The edge of the table `w` (lower case) names, with or without a preposition: "back", "to
/// the left". ("Forward" is left unread: the robot's forward is the speaker's back when they
/// face it across the table.)
fn towards_an_edge(w: &[&str]) -> Option<Extreme> {
    let is_edge = |e: &Extreme| matches!(e, Extreme::Left | Extreme::Right | Extreme::Front | Extreme::Back);
    edge(w).or_else(|| extreme_phrase(w).filter(is_edge))
}

/// The middle that `w` (lower case, articles dropped) names: "middle" (of where the objects
/// stand) or "middle of table", also "centre" and "center".
fn middle_of(w: &[&str]) -> Option<Extreme> {
    match w {
        ["middle" | "centre" | "center"] => Some(Extreme::Middle),
        ["middle" | "centre" | "center", "of", "table"] => Some(Extreme::TableMiddle),
        _ => None,
    }
}

/// An extreme that `w` (lower case) says from its start to its end: "on left", "at back of
/// table", "nearest to you", "furthest away".
fn extreme_phrase(w: &[&str]) -> Option<Extreme> {
    let robot_after = |rest: &[&str], prepositions: &[&str]| match rest {
        [] => true,
        [p, who @ ..] => prepositions.contains(p) && THE_ROBOT.contains(&who),
    };
    let k = usize::from(matches!(w.first(), Some(&("on" | "at" | "to" | "towards" | "in"))));
    let rest = &w[k.min(w.len())..];
    // "on the far left", "at the far back": an edge is as far as it goes.
    let rest = match rest {
        ["far", tail @ ..] if k > 0 && (side(tail).is_some() || matches!(tail.first(), Some(&("back" | "rear")))) => tail,
        _ => rest,
    };
    // A side may go without a preposition ("the cup left"), the front and the back not.
    if side(rest).is_some() || k > 0 {
        if let Some(extreme) = edge(rest) {
            return Some(extreme);
        }
    }
    match rest {
        // "in the middle", "at the centre": of where the objects that fit stand; "in the
        // middle of the table": of the table top.
        _ if k > 0 && middle_of(rest).is_some() => middle_of(rest),
        ["nearest" | "closest", tail @ ..] if k == 0 && robot_after(tail, &["to"]) => Some(Extreme::Nearest),
        // "furthest back", "farthest to the left": as far as it goes that way.
        ["farthest" | "furthest", tail @ ..] if k == 0 && towards_an_edge(tail).is_some() => towards_an_edge(tail),
        ["farthest" | "furthest", tail @ ..] if k == 0 => {
            let tail = tail.strip_prefix(&["away"]).unwrap_or(tail);
            robot_after(tail, &["from"]).then_some(Extreme::Farthest)
        }
        _ => None,
    }
}

/// The extreme that `relation` to `other` (lower case, articles dropped) means when `other` is
/// no object: "closest to the front", "nearest the left edge" that edge, "farthest from the
/// back" the other one, "closest to the middle (of the table)" that middle; "next to you" the
/// nearest, "to the left of the table" the leftmost. Behind the robot and next to the table
/// (all is on it) are no place.
fn towards(relation: Relation, other: &[&str]) -> Option<Extreme> {
    let edgewise = match relation {
        Relation::NextTo => edge(other).or_else(|| middle_of(other)),
        Relation::FarFrom => edge(other).map(|e| e.opposite()),
        _ => None,
    };
    if edgewise.is_some() {
        return edgewise;
    }
    if THE_ROBOT.contains(&other) || other == ["table"] {
        return relation.to_the_robot().filter(|_| other != ["table"] || relation != Relation::NextTo);
    }
    None
}

/// The preposition a superlative of distance takes before its object: "nearest" / "closest"
/// "to", "farthest" / "furthest" "from".
fn preposition_of(word: &str) -> Option<&'static str> {
    match word {
        "nearest" | "closest" => Some("to"),
        "farthest" | "furthest" => Some("from"),
        _ => None,
    }
}

/// Splits a target's words (articles dropped) into the object's words and the place they
/// say, if they say one: `["cup", "on", "left"]` is `(["cup"], Left)`, `["mug", "next",
/// "to", "green", "bottle"]` is `(["mug"], NextTo ["green", "bottle"])`. The words keep their
/// case. A superlative alone ("leftmost") is any object there, `["object"]`.
pub fn split_place(tokens: &[String]) -> Option<(Vec<String>, Place<Vec<String>>)> {
    let lower: Vec<String> = tokens.iter().map(|t| t.to_lowercase()).collect();
    let w: Vec<&str> = lower.iter().map(String::as_str).collect();
    let n = w.len();
    // "the closest cup to the bottle" is "the cup closest to the bottle", and so for
    // "farthest ... from".
    let preposition = w.first().and_then(|first| preposition_of(first));
    // "the nearest to the box", "the farthest from the cup": any object so placed.
    if n > 2 && preposition == Some(w[1]) {
        let any: Vec<String> = std::iter::once("object".to_owned()).chain(tokens.iter().cloned()).collect();
        return split_place(&any);
    }
    // The word moved to the front must not move again: "the nearest closest to the box"
    // would turn round and round.
    let moves_again = w.get(1).and_then(|second| preposition_of(second)).is_some();
    let preposition = preposition.filter(|_| !moves_again);
    if let Some(at) = preposition.and_then(|p| w.iter().skip(2).position(|word| *word == p)).map(|at| at + 2) {
        let moved: Vec<String> = tokens[1..at].iter().chain(&tokens[..1]).chain(&tokens[at..]).cloned().collect();
        return split_place(&moved);
    }
    if let Some(rank) = w.first().and_then(|first| ordinal(first)) {
        return split_rank(tokens, &w, rank);
    }
    if w.first() == Some(&"last") {
        return split_last(tokens, &w);
    }
    // After the object's words: a relation to another object, or an extreme.
    for i in 1..n {
        // The object's words end in no preposition: "cup of left side" says no place.
        if PLACE_PREPOSITIONS.contains(&w[i - 1]) {
            continue;
        }
        if let Some((relation, len)) = relation_at(&w[i..]) {
            let other = &w[i + len..];
            if relation == Relation::Between {
                // "between the jar and the box": two objects, neither the robot nor the table.
                let and = other.iter().position(|word| *word == "and").filter(|&at| at > 0 && at + 1 < other.len());
                let Some(and) = and else { continue };
                let (a, b) = (&other[..and], &other[and + 1..]);
                if [a, b].iter().any(|o| THE_ROBOT.contains(o) || *o == ["table"]) {
                    continue;
                }
                let at = i + len;
                return Some((tokens[..i].to_vec(), Place::Between(tokens[at..at + and].to_vec(), tokens[at + and + 1..].to_vec())));
            }
            if let Some(extreme) = towards(relation, other) {
                return Some((tokens[..i].to_vec(), Place::Extreme(extreme)));
            }
            // "nearest the front on the left", "closest to you on the right": that extreme,
            // with a place of the object's own after it, read as said the other way round ("the
            // jar on the left nearest the front"), where the object's words keep it.
            let then_a_place = (1..other.len()).find_map(|k| towards(relation, &other[..k]).filter(|_| extreme_phrase(&other[k..]).is_some()).map(|e| (e, k)));
            if let Some((extreme, k)) = then_a_place {
                let object = tokens[..i].iter().chain(&tokens[i + len + k..]).cloned().collect();
                return Some((object, Place::Extreme(extreme)));
            }
            if !other.is_empty() && !THE_ROBOT.contains(&other) && other != ["table"] {
                return Some((tokens[..i].to_vec(), Place::Relative(relation, tokens[i + len..].to_vec())));
            }
        }
        if let Some(extreme) = extreme_phrase(&w[i..]) {
            return Some((tokens[..i].to_vec(), Place::Extreme(extreme)));
        }
    }
    // One adjective before the noun ("the far left can": "far" goes with the side).
    if let [one] = adjectives_before_noun(&w)?.as_slice() {
        return Some((without(tokens, one), Place::Extreme(one.extreme)));
    }
    match w.as_slice() {
        [only] if superlative(only) => Some((vec!["object".to_owned()], Place::Extreme(adjective(only)?))),
        _ => None,
    }
}

/// A place adjective said before the noun: where its words are, and what it says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct AdjectiveAt {
    /// Its first word's position.
    at: usize,
    /// Its words: two for "far left", else one.
    len: usize,
    extreme: Extreme,
}

/// The place adjectives before the noun (the last word) of `w` (lower case): "far" with a
/// side after it is part of that side ("the far left can"). None when a word puts a place
/// after the object's words ("on", "of", ...), where adjectives say no place ("the cup on the
/// left hand side").
fn adjectives_before_noun(w: &[&str]) -> Option<Vec<AdjectiveAt>> {
    if w.iter().any(|word| PLACE_PREPOSITIONS.contains(word)) {
        return None;
    }
    let mut found = Vec::new();
    let mut i = 0;
    while i + 1 < w.len() {
        if w[i] == "far" && side(&w[i + 1..]).is_some() {
            // The side is never the noun: "the far left" says no place.
            if let Some(extreme) = adjective(w[i + 1]).filter(|_| i + 2 < w.len()) {
                found.push(AdjectiveAt { at: i, len: 2, extreme });
            }
            i += 2;
            continue;
        }
        if let Some(extreme) = adjective(w[i]) {
            found.push(AdjectiveAt { at: i, len: 1, extreme });
        }
        i += 1;
    }
    Some(found)
}

/// `tokens` without the words of `adjective`.
fn without(tokens: &[String], adjective: &AdjectiveAt) -> Vec<String> {
    let words = adjective.at..adjective.at + adjective.len;
    tokens.iter().enumerate().filter(|(i, _)| !words.contains(i)).map(|(_, t)| t.clone()).collect()
}

/// Two places said as adjectives before the noun, read by [`split_two_adjectives`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TwoAdjectives {
    /// The object's words without either ("cup" of "the big left cup").
    pub object: Vec<String>,
    /// The place that picks last, among the objects in the half the other points to.
    pub last: Extreme,
    /// The place that picks the half.
    pub half: Extreme,
    /// The object's words with the half's adjective ("left cup"), which come first as a
    /// second place's words do (see [`SecondPlace::as_said`]).
    pub as_said: Vec<String>,
}

/// Two places said as adjectives before the noun: "the big left cup", "the leftmost tall
/// bottle", "the far left small jar". A superlative picks last; of two superlatives or two
/// plain adjectives, the one farther from the noun picks last, as English reads it ("the big
/// left cup" is the big one of the cups on the left). So "the big left cup" is the largest
/// of the cups in the left half, and "the big leftmost cup" the leftmost of the bigger half.
/// Two ends of one measure ("the left right cup", "the big small box") say no place, nor do
/// more than two adjectives, nor an ordinal first (a rank is read by [`split_place`]).
pub fn split_two_adjectives(tokens: &[String]) -> Option<TwoAdjectives> {
    let lower: Vec<String> = tokens.iter().map(|t| t.to_lowercase()).collect();
    let w: Vec<&str> = lower.iter().map(String::as_str).collect();
    if w.first().is_some_and(|first| ordinal(first).is_some()) {
        return None;
    }
    let [far, near] = adjectives_before_noun(&w)?[..] else { return None };
    if far.extreme.opposite() == near.extreme {
        return None;
    }
    let is_superlative = |a: &AdjectiveAt| superlative(w[a.at + a.len - 1]);
    let near_picks_last = is_superlative(&near) && !is_superlative(&far);
    let (last, half) = if near_picks_last { (near, far) } else { (far, near) };
    let object = without(&without(tokens, &near), &far);
    Some(TwoAdjectives { object, last: last.extreme, half: half.extreme, as_said: without(tokens, &last) })
}

/// A second place, said before the noun of an object whose place was said after it: "the
/// tallest cup on the right", "the big box on the left", "the second largest jar next to the
/// bottle". Returns the object's words without it, the place, and whether it picks last: a
/// superlative or a rank picks among the objects in the half that the other place points to
/// ("the tallest of the cups on the right"), a plain adjective picks the half the other place
/// then picks in ("of the big boxes, the one on the left"). A relation is never said before
/// the noun.
pub fn split_second_place(tokens: &[String]) -> Option<(Vec<String>, Place<Vec<String>>, bool)> {
    let (object, place) = split_place(tokens).filter(|(_, place)| !matches!(place, Place::Relative(..) | Place::Between(..)))?;
    let last = picks_last(tokens, &object, &place);
    Some((object, place, last))
}

/// Whether `place`, read from `tokens` with `object` the words it left for the object, picks
/// last when said with another place: a rank, or an extreme said as a superlative
/// ("tallest", "leftmost"); a plain adjective ("big", "left") and a relation pick a half
/// first. Only the place's own words tell, those of `tokens` beyond `object`: in "tallest cup
/// on the left" (of "... next to the box"), "on the left" is a side whatever stands before it.
pub fn picks_last<R>(tokens: &[String], object: &[String], place: &Place<R>) -> bool {
    let superlatives = |words: &[String]| words.iter().filter(|t| superlative(&t.to_lowercase())).count();
    match place {
        Place::Ranked(..) => true,
        Place::Extreme(_) => superlatives(tokens) > superlatives(object),
        Place::Relative(..) | Place::Between(..) => false,
    }
}

/// [`split_place`] of words that start with an ordinal, `rank`: "second cup from the left"
/// (also "from the right", "front", "back"), "third largest jar", "second nearest" (any
/// object); "first" is the extreme itself. Other words after an ordinal say no place.
fn split_rank(tokens: &[String], w: &[&str], rank: usize) -> Option<(Vec<String>, Place<Vec<String>>)> {
    let place = |extreme: Extreme| if rank == 1 { Place::Extreme(extreme) } else { Place::Ranked(extreme, rank) };
    // "from the left", "from the left side of the table", "from the back".
    if let Some(from) = w.iter().position(|word| *word == "from") {
        return edge(&w[from + 1..]).or_else(|| middle_of(&w[from + 1..])).map(|extreme| (object_or_any(&tokens[1..from]), place(extreme)));
    }
    // "third largest jar", "second nearest cup", "second leftmost".
    if let Some(extreme) = w.get(1).filter(|word| superlative(word)).and_then(|word| adjective(word)) {
        return Some((object_or_any(&tokens[2..]), place(extreme)));
    }
    // "the second cup on the left" counts from the left, "the first cup on the left" is the
    // leftmost.
    extreme_after_noun(&tokens[1..]).map(|(object, extreme)| (object, place(extreme)))
}

/// The object's words of `tokens` and the extreme said after them, when it is no size: "cup"
/// and the left of "cup on the left" (after an ordinal, or "last").
fn extreme_after_noun(tokens: &[String]) -> Option<(Vec<String>, Extreme)> {
    match split_place(tokens)? {
        (object, Place::Extreme(extreme)) if !extreme.is_size() => Some((object, extreme)),
        _ => None,
    }
}

/// The object's words of a rank, or any object when there are none ("the second from the
/// left").
fn object_or_any(words: &[String]) -> Vec<String> {
    if words.is_empty() {
        vec!["object".to_owned()]
    } else {
        words.to_vec()
    }
}

/// [`split_place`] of words that start with "last": "the last cup on the right" is the
/// rightmost, "the last cup from the left" the rightmost too (the last counted from the
/// left). "The last cup" alone says no place.
fn split_last(tokens: &[String], w: &[&str]) -> Option<(Vec<String>, Place<Vec<String>>)> {
    if let Some(from) = w.iter().position(|word| *word == "from") {
        return edge(&w[from + 1..]).map(|extreme| (object_or_any(&tokens[1..from]), Place::Extreme(extreme.opposite())));
    }
    extreme_after_noun(&tokens[1..]).filter(|&(_, extreme)| !matches!(extreme, Extreme::Middle | Extreme::TableMiddle)).map(|(object, extreme)| (object, Place::Extreme(extreme)))
}

/// Of `objects`, the `rank`-th at `extreme` by its measure (ties in id order), and those
/// after it that the measure cannot tell from it (as [`at_extreme`]); none when fewer than
/// `rank` objects are given.
pub fn at_rank<'a>(objects: &[&'a ObjectMsg], extreme: Extreme, rank: usize, table: &TableMsg) -> Vec<&'a ObjectMsg> {
    let measure = extreme.measure_among(objects, table);
    let mut order = objects.to_vec();
    order.sort_by(|a, b| measure(b).total_cmp(&measure(a)).then_with(|| a.id.cmp(&b.id)));
    let Some(nth) = order.get(rank.saturating_sub(1)) else { return Vec::new() };
    let least = extreme.tie(measure(nth));
    order[rank - 1..].iter().copied().filter(|o| measure(o) >= least).collect()
}

/// Of `objects`, those at `extreme`: the best by its measure and those within [`PLACE_TIE_M`]
/// of it ([`SIZE_TIE`] for a size).
pub fn at_extreme<'a>(objects: &[&'a ObjectMsg], extreme: Extreme, table: &TableMsg) -> Vec<&'a ObjectMsg> {
    let measure = extreme.measure_among(objects, table);
    let best = objects.iter().map(|o| measure(o)).fold(f64::NEG_INFINITY, f64::max);
    objects.iter().copied().filter(|o| measure(o) >= extreme.tie(best)).collect()
}

/// Of `objects`, the half that `extreme` points to: those whose measure is at least midway
/// between the least and the best, and at least those at the extreme itself ([`at_extreme`]).
/// A place said together with another picks this way first (see [`split_second_place`]):
/// "the tallest cup on the right" is the tallest of the cups in the right half of where cups
/// stand.
pub fn in_half<'a>(objects: &[&'a ObjectMsg], extreme: Extreme, table: &TableMsg) -> Vec<&'a ObjectMsg> {
    let measure = extreme.measure_among(objects, table);
    let measures = objects.iter().map(|o| measure(o));
    let best = measures.clone().fold(f64::NEG_INFINITY, f64::max);
    let least = measures.fold(f64::INFINITY, f64::min);
    let bound = (0.5 * (least + best)).min(extreme.tie(best));
    objects.iter().copied().filter(|o| measure(o) >= bound).collect()
}

/// Of `objects`, those between one of `firsts` and one of `seconds` (another object),
/// each with its distance from the line that joins them (from the nearest such line). An
/// object is between two when it stands inside the square whose diagonal joins their
/// centres: both angles at the ends under 45 degrees. The others themselves are not
/// candidates.
fn between_gaps<'a>(objects: &[&'a ObjectMsg], firsts: &[&ObjectMsg], seconds: &[&ObjectMsg]) -> Vec<(&'a ObjectMsg, f64)> {
    let xy = |o: &ObjectMsg| nalgebra::Vector2::new(o.position[0], o.position[1]);
    let gap = |o: &ObjectMsg| -> Option<f64> {
        let p = xy(o);
        let mut best: Option<f64> = None;
        for a in firsts.iter().filter(|a| a.id != o.id) {
            for b in seconds.iter().filter(|b| b.id != o.id && b.id != a.id) {
                let (a, b) = (xy(a), xy(b));
                let along = b - a;
                let length = along.norm();
                if length == 0.0 {
                    continue;
                }
                let t = (p - a).dot(&along) / length;
                let off = ((p - a) - along * (t / length)).norm();
                if off < t.min(length - t) {
                    best = Some(best.map_or(off, |g| g.min(off)));
                }
            }
        }
        best
    };
    objects.iter().filter_map(|&o| gap(o).map(|g| (o, g))).collect()
}

/// Of `objects`, those between one of `firsts` and one of `seconds` and nearest to the line
/// joining them (within [`PLACE_TIE_M`] of the nearest).
pub fn in_between<'a>(objects: &[&'a ObjectMsg], firsts: &[&ObjectMsg], seconds: &[&ObjectMsg]) -> Vec<&'a ObjectMsg> {
    nearest(between_gaps(objects, firsts, seconds))
}

/// Of `objects`, those that `place` holds for, each with its gap: a relation's or a
/// between's, its other objects found; none for an edge or a size, which have no gap.
fn gaps_of<'a>(objects: &[&'a ObjectMsg], place: &Place<Vec<&ObjectMsg>>) -> Vec<(&'a ObjectMsg, f64)> {
    match place {
        Place::Relative(relation, others) => relation_gaps(objects, *relation, others),
        Place::Between(firsts, seconds) => between_gaps(objects, firsts, seconds),
        Place::Extreme(_) | Place::Ranked(..) => Vec::new(),
    }
}

/// Of `objects`, every one that `place` (a relation or a between, its other objects found)
/// holds for: what a place said jointly with another keeps ([`SecondPlace::jointly`]).
pub fn held_by<'a>(objects: &[&'a ObjectMsg], place: &Place<Vec<&ObjectMsg>>) -> Vec<&'a ObjectMsg> {
    gaps_of(objects, place).into_iter().map(|(o, _)| o).collect()
}

/// Of `objects`, those that both `first` and `second` hold for (relations or betweens, their
/// other objects found), with the least sum of the two gaps (within [`PLACE_TIE_M`] of it):
/// "the jar behind the box and left of the mug" is, of the jars both behind the box and left
/// of the mug, the one nearest to the two. For "far from", whose gap is the distance negated,
/// farther counts as nearer.
pub fn nearest_to_both<'a>(objects: &[&'a ObjectMsg], first: &Place<Vec<&ObjectMsg>>, second: &Place<Vec<&ObjectMsg>>) -> Vec<&'a ObjectMsg> {
    let seconds = gaps_of(objects, second);
    let sums = gaps_of(objects, first)
        .into_iter()
        .filter_map(|(o, g)| seconds.iter().find(|(s, _)| std::ptr::eq(*s, o)).map(|&(_, h)| (o, g + h)))
        .collect();
    nearest(sums)
}

/// Of objects with their gaps, those within [`PLACE_TIE_M`] of the least gap.
fn nearest(gaps: Vec<(&ObjectMsg, f64)>) -> Vec<&ObjectMsg> {
    let best = gaps.iter().map(|&(_, g)| g).fold(f64::INFINITY, f64::min);
    gaps.into_iter().filter(|&(_, g)| g <= best + PLACE_TIE_M).map(|(o, _)| o).collect()
}

/// Of `objects`, the nearer half of those between one of `firsts` and one of `seconds` (as
/// [`in_relation_half`] for a relation).
pub fn in_between_half<'a>(objects: &[&'a ObjectMsg], firsts: &[&ObjectMsg], seconds: &[&ObjectMsg]) -> Vec<&'a ObjectMsg> {
    nearer_half(between_gaps(objects, firsts, seconds))
}

/// Of objects with their gaps, those whose gap is at most midway between the least and the
/// largest, and at least those within [`PLACE_TIE_M`] of the least.
fn nearer_half(gaps: Vec<(&ObjectMsg, f64)>) -> Vec<&ObjectMsg> {
    let best = gaps.iter().map(|&(_, g)| g).fold(f64::INFINITY, f64::min);
    let worst = gaps.iter().map(|&(_, g)| g).fold(f64::NEG_INFINITY, f64::max);
    let bound = (0.5 * (best + worst)).max(best + PLACE_TIE_M);
    gaps.into_iter().filter(|&(_, g)| g <= bound).map(|(o, _)| o).collect()
}

/// Of `objects`, the nearer half of those in `relation` to one of `others`: their gap to
/// it at most midway between the least and the largest gap, and at least those
/// [`in_relation`] picks. The half a relation said with another place points to.
pub fn in_relation_half<'a>(objects: &[&'a ObjectMsg], relation: Relation, others: &[&ObjectMsg]) -> Vec<&'a ObjectMsg> {
    nearer_half(relation_gaps(objects, relation, others))
}

/// Of `objects`, those in `relation` to one of `others`, each with its gap to the nearest
/// such other, the least gap the best; the others themselves are not candidates. For
/// [`Relation::FarFrom`] the gap is that distance negated, so that the farthest is the best.
fn relation_gaps<'a>(objects: &[&'a ObjectMsg], relation: Relation, others: &[&ObjectMsg]) -> Vec<(&'a ObjectMsg, f64)> {
    let sign = if relation == Relation::FarFrom { -1.0 } else { 1.0 };
    let gap = |o: &ObjectMsg| -> Option<f64> {
        others
            .iter()
            .filter(|r| r.id != o.id)
            .map(|r| [o.position[0] - r.position[0], o.position[1] - r.position[1]])
            .filter(|&d| relation.holds(d))
            .map(|[dx, dy]| dx.hypot(dy))
            .reduce(f64::min)
    };
    objects.iter().filter_map(|&o| gap(o).map(|g| (o, sign * g))).collect()
}

/// Of `objects`, those in `relation` to one of `others` and nearest to it (within
/// [`PLACE_TIE_M`] of the nearest); the others themselves are not candidates.
pub fn in_relation<'a>(objects: &[&'a ObjectMsg], relation: Relation, others: &[&ObjectMsg]) -> Vec<&'a ObjectMsg> {
    nearest(relation_gaps(objects, relation, others))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::test_objects::cylinder_at;

    fn words(text: &str) -> Vec<String> {
        text.split_whitespace().map(str::to_owned).collect()
    }

    fn split(text: &str) -> Option<(String, Place<String>)> {
        split_place(&words(text)).map(|(object, place)| (object.join(" "), place.map(|other| other.join(" "))))
    }

    fn extreme(object: &str, e: Extreme) -> Option<(String, Place<String>)> {
        Some((object.to_owned(), Place::Extreme(e)))
    }

    fn relative(object: &str, r: Relation, other: &str) -> Option<(String, Place<String>)> {
        Some((object.to_owned(), Place::Relative(r, other.to_owned())))
    }

    fn between(object: &str, first: &str, second: &str) -> Option<(String, Place<String>)> {
        Some((object.to_owned(), Place::Between(first.to_owned(), second.to_owned())))
    }

    #[test]
    fn extremes_after_the_object_and_as_adjectives() {
        use Extreme::*;
        for (text, want) in [
            ("cup on left", extreme("cup", Left)),
            ("cup to right", extreme("cup", Right)),
            ("red cup on left side", extreme("red cup", Left)),
            ("cup on left of table", extreme("cup", Left)),
            ("cup on left-hand side of table", extreme("cup", Left)),
            ("cup on left hand side", extreme("cup", Left)),
            ("cup to right hand side of table", extreme("cup", Right)),
            ("cup at back", extreme("cup", Back)),
            ("cup in front", extreme("cup", Front)),
            ("cup at rear of table", extreme("cup", Back)),
            ("cup nearest to you", extreme("cup", Nearest)),
            ("cup closest", extreme("cup", Nearest)),
            ("cup furthest away", extreme("cup", Farthest)),
            ("cup farthest from robot", extreme("cup", Farthest)),
            ("left cup", extreme("cup", Left)),
            ("Rightmost Cup", extreme("Cup", Right)),
            ("far left can", extreme("can", Left)),
            ("nearest green mug", extreme("green mug", Nearest)),
            ("front glass", extreme("glass", Front)),
            ("leftmost", extreme("object", Left)),
            ("cup next to you", extreme("cup", Nearest)),
            ("cup left of you", extreme("cup", Left)),
            ("cup to left of table", extreme("cup", Left)),
            ("object on far right", extreme("object", Right)),
            ("cup at far left side of table", extreme("cup", Left)),
            ("jar at far back", extreme("jar", Back)),
            ("biggest red cup", extreme("red cup", Largest)),
            ("tall bottle", extreme("bottle", Tallest)),
            ("smallest", extreme("object", Smallest)),
            ("shortest one", extreme("one", Shortest)),
            ("middle cup", extreme("cup", Middle)),
            ("central red jar", extreme("red jar", Middle)),
            ("cup in middle", extreme("cup", Middle)),
            ("cup at centre", extreme("cup", Middle)),
            ("cup in middle of table", extreme("cup", TableMiddle)),
            ("jar at center of table", extreme("jar", TableMiddle)),
            ("middle", extreme("object", Middle)),
            // Towards an edge, as far as it goes, by its edge or end.
            ("jar closest to front", extreme("jar", Front)),
            ("jar nearest left edge of table", extreme("jar", Left)),
            ("jar farthest from back", extreme("jar", Front)),
            ("cup closest to middle of table", extreme("cup", TableMiddle)),
            ("jar furthest back", extreme("jar", Back)),
            // A superlative with its preposition and no noun: any object.
            ("nearest to box", relative("object", Relation::NextTo, "box")),
            ("farthest from green bottle", relative("object", Relation::FarFrom, "green bottle")),
            ("closest to front", extreme("object", Front)),
            ("nearest to you", extreme("object", Nearest)),
            // Two superlatives before "to": read once, not turned round for ever.
            ("nearest closest to box", relative("nearest", Relation::NextTo, "box")),
            ("farthest furthest from cup", relative("farthest", Relation::FarFrom, "cup")),
            ("cup farthest to left", extreme("cup", Left)),
            ("cup at back end of table", extreme("cup", Back)),
            // Towards an edge or the robot, then a place of the object's own: the latter stays
            // with the object's words, as when said first ("jar on left nearest front").
            ("jar nearest front on left", extreme("jar on left", Front)),
            ("jar on left nearest front", extreme("jar on left", Front)),
            ("jar closest to front of table at back", extreme("jar at back", Front)),
            ("cup farthest from back on right", extreme("cup on right", Front)),
            ("cup closest to you on right", extreme("cup on right", Nearest)),
            ("cup closest to middle of table on left", extreme("cup on left", TableMiddle)),
            // A relation's other object may say its own place.
            ("cup next to box on left", relative("cup", Relation::NextTo, "box on left")),
            ("cup nearest front door", relative("cup", Relation::NextTo, "front door")),
        ] {
            assert_eq!(split(text), want, "{text}");
        }
    }

    #[test]
    fn ranks_from_an_edge_or_by_a_superlative() {
        let ranked = |object: &str, e: Extreme, n: usize| Some((object.to_owned(), Place::Ranked(e, n)));
        use Extreme::*;
        for (text, want) in [
            ("second cup from left", ranked("cup", Left, 2)),
            ("3rd red jar from right side of table", ranked("red jar", Right, 3)),
            ("second from back", ranked("object", Back, 2)),
            ("fourth glass from front", ranked("glass", Front, 4)),
            ("third largest jar", ranked("jar", Largest, 3)),
            ("second nearest", ranked("object", Nearest, 2)),
            ("second leftmost cup", ranked("cup", Left, 2)),
            ("second cup from middle", ranked("cup", Middle, 2)),
            ("third jar from centre of table", ranked("jar", TableMiddle, 3)),
            ("second cup on left", ranked("cup", Left, 2)),
            ("third red jar at back", ranked("red jar", Back, 3)),
            ("first cup on left", extreme("cup", Left)),
            ("last cup on right", extreme("cup", Right)),
            ("last jar from left", extreme("jar", Right)),
            ("last cup", None),
            ("last cup in middle", None),
            ("second cup next to bottle", None),
            ("second cup", None),
            ("second cup from shelf", None),
            ("second big cup", None),
            ("first cup from left", extreme("cup", Left)),
            ("1st largest jar", extreme("jar", Largest)),
        ] {
            assert_eq!(split(text), want, "{text}");
        }
        assert_eq!(ranked_words(Left, 2, "cup"), "second cup from the left");
        assert_eq!(ranked_words(Largest, 3, "jar"), "third largest jar");
        assert_eq!(ranked_words(Nearest, 12, "mug"), "12th nearest mug");
    }

    #[test]
    fn relations_to_another_object() {
        use Relation::*;
        for (text, want) in [
            ("mug next to green bottle", relative("mug", NextTo, "green bottle")),
            ("mug near T", relative("mug", NextTo, "T")),
            ("mug beside bottle", relative("mug", NextTo, "bottle")),
            ("can behind box", relative("can", Behind, "box")),
            ("can in front of box", relative("can", InFrontOf, "box")),
            ("can left of box", relative("can", LeftOf, "box")),
            ("can to right of box", relative("can", RightOf, "box")),
            ("can on right side of white box", relative("can", RightOf, "white box")),
            ("can on left hand side of T", relative("can", LeftOf, "T")),
            ("jar closest to red mug", relative("jar", NextTo, "red mug")),
            ("glass furthest from bottle", relative("glass", FarFrom, "bottle")),
            ("glass farthest away from white box", relative("glass", FarFrom, "white box")),
            ("cup far from T", relative("cup", FarFrom, "T")),
            ("cup nearest bottle", relative("cup", NextTo, "bottle")),
            ("closest cup to green bottle", relative("cup", NextTo, "green bottle")),
            ("furthest glass from white box", relative("glass", FarFrom, "white box")),
            ("closest cup to you", extreme("cup", Extreme::Nearest)),
            ("mug between jar and box", between("mug", "jar", "box")),
            ("red mug in between black jar and white box", between("red mug", "black jar", "white box")),
            ("jar directly behind bottle", relative("jar", Behind, "bottle")),
            ("jar just left of bottle", relative("jar", LeftOf, "bottle")),
            ("jar right next to bottle", relative("jar", NextTo, "bottle")),
            ("jar right behind bottle", relative("jar", Behind, "bottle")),
            ("jar immediately in front of box", relative("jar", InFrontOf, "box")),
            ("jar directly to right of box", relative("jar", RightOf, "box")),
            ("jar right of box", relative("jar", RightOf, "box")),
            ("cup farthest from you", extreme("cup", Extreme::Farthest)),
        ] {
            assert_eq!(split(text), want, "{text}");
        }
    }

    #[test]
    fn words_that_say_no_place() {
        for text in ["mug between jar", "mug between and box", "mug between you and box", "mug between jar and table", "cup middle of table", "cup middle", "cup far", "cup on far", "cup on far front", "cup", "red cup", "left", "cup next to", "cup behind", "cup on", "cup on shelf", "salt and pepper shaker", "left right cup", "cup behind you", "cup next to table", "cup of left side"] {
            assert_eq!(split(text), None, "{text}");
        }
    }

    fn at(id: &str, x: f64, y: f64) -> ObjectMsg {
        cylinder_at(id, "cup", x, y)
    }

    /// The table the places are measured on: 0.3 to 1.1 m ahead, 0.8 m to either side.
    const TABLE: TableMsg = TableMsg { x: [0.3, 1.1], y: [-0.8, 0.8], thickness: 0.05 };

    fn ids(objects: Vec<&ObjectMsg>) -> Vec<&str> {
        objects.into_iter().map(|o| o.id.as_str()).collect()
    }

    #[test]
    fn extremes_pick_the_best_and_its_ties() {
        let objects = [at("a", 0.5, 0.3), at("b", 0.9, -0.2), at("c", 0.6, 0.29), at("d", 0.4, 0.0)];
        let all: Vec<&ObjectMsg> = objects.iter().collect();
        assert_eq!(ids(at_extreme(&all, Extreme::Left, &TABLE)), ["a", "c"], "1 cm apart: both");
        assert_eq!(ids(at_extreme(&all, Extreme::Right, &TABLE)), ["b"]);
        assert_eq!(ids(at_extreme(&all, Extreme::Back, &TABLE)), ["b"]);
        assert_eq!(ids(at_extreme(&all, Extreme::Front, &TABLE)), ["d"]);
        assert_eq!(ids(at_extreme(&all, Extreme::Nearest, &TABLE)), ["d"]);
        assert_eq!(ids(at_extreme(&all, Extreme::Farthest, &TABLE)), ["b"]);
    }

    #[test]
    fn the_middle_is_that_of_where_the_objects_stand() {
        // A row across the table: the middle one, whatever the row's place on the table.
        let row = [at("a", 0.5, 0.6), at("b", 0.52, 0.45), at("c", 0.55, 0.3)];
        let all: Vec<&ObjectMsg> = row.iter().collect();
        assert_eq!(ids(at_extreme(&all, Extreme::Middle, &TABLE)), ["b"]);
        // Four in a row: the two inner ones are equally near.
        let four = [at("a", 0.6, 0.3), at("b", 0.6, 0.1), at("c", 0.6, -0.1), at("d", 0.6, -0.3)];
        let all: Vec<&ObjectMsg> = four.iter().collect();
        assert_eq!(ids(at_extreme(&all, Extreme::Middle, &TABLE)), ["b", "c"]);
        assert_eq!(ids(at_rank(&all, Extreme::Middle, 3, &TABLE)), ["a", "d"]);
        assert_eq!(ranked_words(Extreme::Middle, 2, "cup"), "second cup from the middle");
    }

    #[test]
    fn the_middle_of_the_table_is_that_of_the_table_top() {
        // The same row, off to the left: its middle is b, the table's middle (0.7, 0) nearest c.
        let row = [at("a", 0.5, 0.6), at("b", 0.52, 0.45), at("c", 0.55, 0.3)];
        let all: Vec<&ObjectMsg> = row.iter().collect();
        assert_eq!(ids(at_extreme(&all, Extreme::TableMiddle, &TABLE)), ["c"]);
        assert_eq!(ids(at_rank(&all, Extreme::TableMiddle, 2, &TABLE)), ["b"]);
        let moved = TableMsg { y: [0.0, 1.2], ..TABLE };
        assert_eq!(ids(at_extreme(&all, Extreme::TableMiddle, &moved)), ["a"]);
        assert_eq!(ids(in_half(&all, Extreme::TableMiddle, &moved)), ["a", "b"]);
        assert_eq!(ranked_words(Extreme::TableMiddle, 2, "cup"), "second cup from the middle of the table");
    }

    #[test]
    fn a_rank_counts_from_the_edge_and_keeps_its_ties() {
        let objects = [at("a", 0.5, 0.3), at("b", 0.9, -0.2), at("c", 0.6, 0.29), at("d", 0.4, 0.0), at("e", 0.7, -0.19)];
        let all: Vec<&ObjectMsg> = objects.iter().collect();
        // From the left: a (0.30), c (0.29), d (0.00), e (-0.19), b (-0.20).
        assert_eq!(ids(at_rank(&all, Extreme::Left, 2, &TABLE)), ["c"]);
        assert_eq!(ids(at_rank(&all, Extreme::Left, 3, &TABLE)), ["d"]);
        assert_eq!(ids(at_rank(&all, Extreme::Left, 4, &TABLE)), ["e", "b"], "1 cm apart: both");
        assert!(at_rank(&all, Extreme::Left, 6, &TABLE).is_empty());
        assert_eq!(ids(at_rank(&all, Extreme::Back, 2, &TABLE)), ["e"]);
    }

    #[test]
    fn sizes_pick_by_volume_and_height_within_a_few_per_cent() {
        let shaped = |id: &str, shape: ShapeMsg| ObjectMsg { shape, ..cylinder_at(id, "cup", 0.6, 0.0) };
        let objects = [
            shaped("wide", ShapeMsg::Cylinder { radius: 0.05, height: 0.08 }),   // 628 cm^3, 8 cm
            shaped("tall", ShapeMsg::Cylinder { radius: 0.02, height: 0.3 }),    // 377 cm^3, 30 cm
            shaped("box", ShapeMsg::Box { size: [0.085, 0.085, 0.085], yaw: 0.3 }), // 614 cm^3
            shaped("low", ShapeMsg::Cylinder { radius: 0.03, height: 0.04 }),    // 113 cm^3, 4 cm
        ];
        let all: Vec<&ObjectMsg> = objects.iter().collect();
        assert_eq!(ids(at_extreme(&all, Extreme::Largest, &TABLE)), ["wide", "box"], "2% apart: both");
        assert_eq!(ids(at_extreme(&all, Extreme::Smallest, &TABLE)), ["low"]);
        assert_eq!(ids(at_extreme(&all, Extreme::Tallest, &TABLE)), ["tall"]);
        assert_eq!(ids(at_extreme(&all, Extreme::Shortest, &TABLE)), ["low"]);
    }

    #[test]
    fn a_second_place_before_the_noun_says_whether_it_picks_last() {
        let second = |text: &str| split_second_place(&words(text)).map(|(object, place, last)| (object.join(" "), place.map(|o| o.join(" ")), last));
        assert_eq!(second("tallest cup"), Some(("cup".into(), Place::Extreme(Extreme::Tallest), true)));
        assert_eq!(second("big white box"), Some(("white box".into(), Place::Extreme(Extreme::Largest), false)));
        assert_eq!(second("left cup"), Some(("cup".into(), Place::Extreme(Extreme::Left), false)));
        assert_eq!(second("leftmost cup"), Some(("cup".into(), Place::Extreme(Extreme::Left), true)));
        assert_eq!(second("second largest jar"), Some(("jar".into(), Place::Ranked(Extreme::Largest, 2), true)));
        assert_eq!(second("red cup"), None);
        assert_eq!(second("big left cup"), None, "two adjectives are read by split_two_adjectives");
        // Only the place's own words tell: a superlative before the noun is another place.
        assert_eq!(second("tallest cup on left"), Some(("tallest cup".into(), Place::Extreme(Extreme::Left), false)));
        assert_eq!(second("cup on left nearest front"), Some(("cup on left".into(), Place::Extreme(Extreme::Front), true)));
    }

    #[test]
    fn two_adjectives_before_the_noun_pick_a_half_then_the_extreme() {
        use Extreme::*;
        let two = |text: &str| {
            split_two_adjectives(&words(text)).map(|t| (t.object.join(" "), t.last, t.half, t.as_said.join(" ")))
        };
        let read = |object: &str, last: Extreme, half: Extreme, as_said: &str| Some((object.to_owned(), last, half, as_said.to_owned()));
        for (text, want) in [
            // Two plain adjectives, or two superlatives: the one farther from the noun picks last.
            ("big left cup", read("cup", Largest, Left, "left cup")),
            ("left big cup", read("cup", Left, Largest, "big cup")),
            ("leftmost tallest jar", read("jar", Left, Tallest, "tallest jar")),
            // A superlative picks last, wherever it stands.
            ("tallest left cup", read("cup", Tallest, Left, "left cup")),
            ("big leftmost cup", read("cup", Left, Largest, "big cup")),
            // Other words stay with the noun; "far" goes with a side.
            ("small red back cup", read("red cup", Smallest, Back, "red back cup")),
            ("far left small Jar", read("Jar", Left, Smallest, "small Jar")),
            ("small far right jar", read("jar", Smallest, Right, "far right jar")),
            ("Nearest Tall Bottle", read("Bottle", Nearest, Tallest, "Tall Bottle")),
        ] {
            assert_eq!(two(text), want, "{text}");
        }
        // Two ends of one measure, one or three adjectives, an ordinal first, a place after
        // the noun, or the noun itself an adjective: no two places.
        for text in ["left right cup", "big small box", "tall short jar", "far near cup", "left cup", "big left tall cup", "second big left cup", "big left cup on right", "big left", "far left", "cup"] {
            assert_eq!(two(text), None, "{text}");
        }
    }

    #[test]
    fn a_half_is_the_better_half_and_at_least_the_extreme() {
        let objects = [at("a", 0.5, 0.3), at("b", 0.9, -0.2), at("c", 0.6, 0.29), at("d", 0.4, 0.06), at("e", 0.7, 0.04)];
        let all: Vec<&ObjectMsg> = objects.iter().collect();
        // y from -0.20 to 0.30: the left half is y >= 0.05.
        assert_eq!(ids(in_half(&all, Extreme::Left, &TABLE)), ["a", "c", "d"]);
        assert_eq!(ids(in_half(&all, Extreme::Right, &TABLE)), ["b", "e"]);
        // Two objects: the better one, and one within the tie of it.
        assert_eq!(ids(in_half(&all[..2], Extreme::Left, &TABLE)), ["a"]);
        assert_eq!(ids(in_half(&[&objects[0], &objects[2]], Extreme::Left, &TABLE)), ["a", "c"], "1 cm apart: both");
        let box_ = at("box", 0.6, 0.0);
        let near = [at("n1", 0.6, 0.08), at("n2", 0.6, -0.1), at("n3", 0.45, 0.0), at("far", 0.6, 0.5), at("back", 0.9, 0.0)];
        let near: Vec<&ObjectMsg> = near.iter().collect();
        // Gaps 0.08, 0.10, 0.15, 0.50, 0.30: the nearer half is within 0.29.
        assert_eq!(ids(in_relation_half(&near, Relation::NextTo, &[&box_])), ["n1", "n2", "n3"]);
        // In a direction, only the quarter counts: n1 and far are to the box's left.
        assert_eq!(ids(in_relation_half(&near, Relation::LeftOf, &[&box_])), ["n1"]);
        assert!(in_relation_half(&near[..1], Relation::Behind, &[&box_]).is_empty());
    }

    #[test]
    fn relations_hold_in_the_quarter_facing_their_way() {
        let box_ = at("box", 0.6, 0.0);
        let objects = [at("behind", 0.75, 0.05), at("front", 0.52, -0.01), at("left", 0.62, 0.2), at("right", 0.58, -0.3), box_.clone()];
        let all: Vec<&ObjectMsg> = objects.iter().collect();
        let others = [&box_];
        assert_eq!(ids(in_relation(&all, Relation::Behind, &others)), ["behind"]);
        assert_eq!(ids(in_relation(&all, Relation::InFrontOf, &others)), ["front"]);
        assert_eq!(ids(in_relation(&all, Relation::LeftOf, &others)), ["left"]);
        assert_eq!(ids(in_relation(&all, Relation::RightOf, &others)), ["right"]);
        // Nearest on any side, never the other object itself.
        assert_eq!(ids(in_relation(&all, Relation::NextTo, &others)), ["front"]);
        // None to its left beyond "left" itself: nothing is left of "left".
        let left = &objects[2];
        assert!(in_relation(&all, Relation::LeftOf, &[left]).is_empty());
    }

    #[test]
    fn next_to_one_of_several_means_nearest_to_any() {
        let jars = [at("jar_1", 0.5, 0.5), at("jar_2", 0.8, -0.4)];
        let cups = [at("cup_1", 0.5, 0.2), at("cup_2", 0.75, -0.42)];
        let cups: Vec<&ObjectMsg> = cups.iter().collect();
        let jars: Vec<&ObjectMsg> = jars.iter().collect();
        assert_eq!(ids(in_relation(&cups, Relation::NextTo, &jars)), ["cup_2"]);
    }

    #[test]
    fn between_is_inside_the_square_on_the_line_that_joins_two_objects() {
        let (a, b) = (at("a", 0.5, 0.0), at("b", 0.9, 0.0));
        let objects = [
            at("on", 0.7, 0.05),
            at("also", 0.72, -0.06),
            at("wide", 0.7, 0.25),
            at("near_a", 0.55, 0.1),
            at("past_b", 1.0, 0.0),
            at("half", 0.62, 0.11),
        ];
        let all: Vec<&ObjectMsg> = objects.iter().collect();
        // Off the line by 0.05 and 0.06 (1 cm apart: both); 0.25 off is outside the square,
        // and so are 0.1 off at 0.05 along and anything past b.
        assert_eq!(ids(in_between(&all, &[&a], &[&b])), ["on", "also"]);
        assert_eq!(ids(in_between(&all, &[&b], &[&a])), ["on", "also"], "either way round");
        // The nearer half: at most midway between 0.05 and 0.11 off.
        assert_eq!(ids(in_between_half(&all, &[&a], &[&b])), ["on", "also"]);
        // Between an object and itself is nowhere; the ends themselves are not between.
        assert!(in_between(&all, &[&a], &[&a]).is_empty());
        assert!(in_between(&[&a, &b], &[&a], &[&b]).is_empty());
    }

    #[test]
    fn far_from_picks_the_object_farthest_from_the_nearest_other() {
        let box_ = at("box", 0.6, 0.0);
        let objects = [at("a", 0.6, 0.1), at("b", 0.9, 0.3), at("c", 0.4, -0.4), at("d", 0.4, -0.39), at("e", 0.8, 0.0)];
        let all: Vec<&ObjectMsg> = objects.iter().collect();
        // Distances from the box: a 0.10, b 0.42, c 0.447, d 0.438 (1 cm from c: both), e 0.20.
        assert_eq!(ids(in_relation(&all, Relation::FarFrom, &[&box_])), ["c", "d"]);
        // The farther half: at least midway between 0.10 and 0.447.
        assert_eq!(ids(in_relation_half(&all, Relation::FarFrom, &[&box_])), ["b", "c", "d"]);
        // From two boxes, an object is as far as it is from the nearer one: c and d stand
        // next to the second box, so b is the farthest.
        let second = at("box_2", 0.4, -0.45);
        assert_eq!(ids(in_relation(&all, Relation::FarFrom, &[&box_, &second])), ["b"]);
    }
}
