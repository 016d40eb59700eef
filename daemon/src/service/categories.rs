//! Words for kinds of object rather than labels: "bring me a drink", "grasp a container",
//! "something to eat". Perception labels an object by what it is ("water bottle", "mug");
//! people ask by what it is for.
//!
//! A category covers the labels whose head noun (their last word, or the word before a
//! complement: "bottle" of "bottle of water"; or its singular) is one of its members. The
//! members are the usual tabletop labels; a label outside them is simply not covered, and it
//! can still be named by its label.
//!
//! The choices, as a robot at a table would read the words:
//! - a drink is whatever holds one: bottles, cans and cartons, and the cups, glasses and mugs
//!   it is drunk from (the robot cannot see whether a cup is full). Only the head noun is
//!   read, so a "mustard bottle" counts too; "the water bottle" names the drink exactly;
//! - drinkware ("something to drink from") is the cups, glasses and mugs alone;
//! - a container is anything with room inside: boxes, jars, bowls, baskets, and every drink
//!   container;
//! - food ("something to eat") is the fruit and the usual snacks.
//!
//! A category is the loosest reading of a noun (see `resolve`): a label as written wins, so
//! an object labelled "drink" is "the drink".

/// A kind of object: the words that name it and the label head nouns it covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Category {
    /// The category's words ("drink", "beverage"); the first stands for it where one is
    /// needed.
    pub names: &'static [&'static str],
    /// The head nouns of the labels it covers, singular, in lists that categories share.
    members: &'static [&'static [&'static str]],
}

impl Category {
    /// The head nouns it covers: "bottle, can, ...".
    pub fn members(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.members.iter().flat_map(|list| list.iter().copied())
    }
}

const DRINK_CONTAINERS: &[&str] = &["bottle", "can", "carton", "flask", "thermos", "jug", "pitcher", "canteen"];
const DRINKWARE: &[&str] = &["cup", "glass", "mug", "tumbler", "goblet", "teacup", "beaker", "chalice"];
const DRINKS: &[&str] = &["juice", "soda", "water", "coffee", "tea", "milk", "beer", "wine", "cola", "coke", "lemonade", "smoothie"];
const OTHER_CONTAINERS: &[&str] = &[
    "box", "jar", "bowl", "basket", "bucket", "tub", "pot", "tin", "crate", "canister", "bin", "case", "vase", "container",
];
const FRUIT: &[&str] = &[
    "apple", "banana", "orange", "pear", "lemon", "lime", "peach", "plum", "apricot", "grape", "kiwi", "mango", "strawberry",
    "cherry", "melon", "pineapple", "tangerine", "mandarin", "clementine", "nectarine", "avocado", "fruit",
];
const SNACKS: &[&str] = &[
    "sandwich", "bread", "biscuit", "cookie", "cracker", "cake", "muffin", "donut", "doughnut", "chocolate", "candy", "snack",
    "cheese", "yogurt", "yoghurt", "egg", "carrot", "tomato", "cucumber",
];
const UTENSILS: &[&str] = &["fork", "knife", "spoon", "teaspoon", "tablespoon", "spatula", "ladle", "whisk", "tongs", "chopsticks"];
const TOOLS: &[&str] = &["hammer", "screwdriver", "wrench", "spanner", "pliers", "scissors", "saw", "drill", "chisel", "mallet"];
const DISHES: &[&str] = &["plate", "bowl", "saucer", "dish", "platter", "cup", "mug"];

/// Every category the command service reads.
pub const CATEGORIES: &[Category] = &[
    Category { names: &["drink", "beverage", "refreshment"], members: &[DRINK_CONTAINERS, DRINKWARE, DRINKS] },
    Category { names: &["drinkware"], members: &[DRINKWARE] },
    Category { names: &["container", "receptacle", "vessel"], members: &[OTHER_CONTAINERS, DRINK_CONTAINERS, DRINKWARE] },
    Category { names: &["fruit"], members: &[FRUIT] },
    Category { names: &["food", "snack"], members: &[FRUIT, SNACKS] },
    Category { names: &["utensil", "cutlery", "silverware", "flatware"], members: &[UTENSILS] },
    Category { names: &["tool"], members: &[TOOLS] },
    Category { names: &["dish", "tableware", "crockery", "dishware"], members: &[DISHES] },
];

/// A kind of object as a daemon reads it: a built-in [`Category`] with the head nouns a site
/// added to it, or a kind the site named itself.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Kind {
    names: Vec<String>,
    members: Vec<String>,
}

impl Kind {
    /// The word that stands for it ("drink").
    pub fn name(&self) -> &str {
        &self.names[0]
    }

    /// The words that name it ("drink", "beverage", "refreshment").
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Whether a label whose head noun is `head` (lower case) is of this kind.
    pub fn covers(&self, head: &str) -> bool {
        self.members.iter().any(|m| m == head)
    }

    /// The head nouns it covers, built-in ones first.
    pub fn members(&self) -> &[String] {
        &self.members
    }
}

/// The kinds a query was read with, shared by all of its parts: the built-in ones unless the
/// command service gives a site's.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SharedKinds(pub std::sync::Arc<Kinds>);

impl Default for SharedKinds {
    fn default() -> Self {
        SharedKinds(Kinds::built_in())
    }
}

/// The kinds of object a daemon reads: the built-in ones ([`CATEGORIES`]) with the words of
/// the config's `commands.kinds`, which add head nouns to a kind (by any of its names) or
/// name a new kind. Perception's labels differ from site to site, so the lists are the site's
/// to extend.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Kinds {
    kinds: Vec<Kind>,
}

impl Kinds {
    /// The built-in kinds alone, shared.
    pub fn built_in() -> std::sync::Arc<Kinds> {
        static BUILT_IN: std::sync::LazyLock<std::sync::Arc<Kinds>> = std::sync::LazyLock::new(|| {
            let kinds = CATEGORIES
                .iter()
                .map(|c| Kind { names: c.names.iter().map(|n| n.to_string()).collect(), members: c.members().map(str::to_owned).collect() })
                .collect();
            std::sync::Arc::new(Kinds { kinds })
        });
        BUILT_IN.clone()
    }

    /// The built-in kinds with a site's words: `extra` maps a kind's name to head nouns. Names
    /// and nouns are single words, compared in lower case; errors name the one that is not.
    pub fn with_site_words(extra: &std::collections::BTreeMap<String, Vec<String>>) -> Result<Kinds, String> {
        let mut kinds = Kinds::built_in().as_ref().clone();
        let word = |w: &str, what: &str| -> Result<String, String> {
            let lower = w.trim().to_lowercase();
            if lower.is_empty() || lower.chars().any(|c| c.is_whitespace() || c == '_') {
                Err(format!("{what} {w:?} is not one word (a head noun is a label's last word, as a command says it)"))
            } else {
                Ok(lower)
            }
        };
        for (name, members) in extra {
            let name = word(name, "the kind")?;
            if members.is_empty() {
                return Err(format!("the kind {name:?} lists no head nouns"));
            }
            let members = members.iter().map(|m| word(m, "the head noun")).collect::<Result<Vec<_>, _>>()?;
            let at = match kinds.kinds.iter().position(|k| k.names.contains(&name)) {
                Some(at) => at,
                None => {
                    kinds.kinds.push(Kind { names: vec![name], members: Vec::new() });
                    kinds.kinds.len() - 1
                }
            };
            let kind = &mut kinds.kinds[at];
            for m in members {
                if !kind.members.contains(&m) {
                    kind.members.push(m);
                }
            }
        }
        Ok(kinds)
    }

    /// The kind `word` (lower case, singular) names, if any.
    pub fn named(&self, word: &str) -> Option<&Kind> {
        self.kinds.iter().find(|k| k.names.iter().any(|n| n == word))
    }

    /// Every kind, built-in ones first.
    pub fn iter(&self) -> impl Iterator<Item = &Kind> {
        self.kinds.iter()
    }
}

/// What something is for, said after a pronoun, as the category word it stands for:
/// "something to drink" (a drink), "something to drink from" or "out of" (drinkware),
/// "something to eat" (food). Each is (the words after "to", the category word); longer
/// ones first.
pub const PURPOSES: &[(&[&str], &str)] =
    &[(&["drink", "out", "of"], "drinkware"), (&["drink", "from"], "drinkware"), (&["drink"], "drink"), (&["eat"], "food")];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_category_covers_its_members_and_nothing_else() {
        let built_in = Kinds::built_in();
        let drink = built_in.named("drink").unwrap();
        assert!(["bottle", "can", "cup", "glass", "mug", "juice"].iter().all(|h| drink.covers(h)));
        assert!(!drink.covers("box") && !drink.covers("bottles"));
        let drinkware = built_in.named("drinkware").unwrap();
        assert!(drinkware.covers("mug") && !drinkware.covers("bottle"));
        assert_eq!(built_in.named("beverage"), Some(drink));
        assert!(built_in.named("container").unwrap().covers("jar"));
        assert!(built_in.named("food").unwrap().covers("apple") && built_in.named("fruit").unwrap().covers("orange"));
        assert_eq!(built_in.named("bottle"), None);
    }

    #[test]
    fn a_site_adds_words_to_a_kind_or_names_its_own() {
        let extra = [("Beverage".to_owned(), vec!["smoothie_cup".to_owned()])].into_iter().collect();
        assert!(Kinds::with_site_words(&extra).unwrap_err().contains("\"smoothie_cup\" is not one word"));
        let extra = [("beverage".to_owned(), vec!["Flute".to_owned(), "can".to_owned()]), ("toy".to_owned(), vec!["duck".to_owned(), "ball".to_owned()])]
            .into_iter()
            .collect();
        let kinds = Kinds::with_site_words(&extra).unwrap();
        // Added to the kind by another of its names, once; and a new kind.
        let drink = kinds.named("drink").unwrap();
        assert!(drink.covers("flute") && drink.covers("bottle"));
        assert_eq!(drink.members().iter().filter(|m| *m == "can").count(), 1);
        assert_eq!(kinds.named("toy").unwrap().members(), ["duck", "ball"]);
        assert!(Kinds::built_in().named("toy").is_none());
        let empty = [("toy".to_owned(), Vec::new())].into_iter().collect();
        assert_eq!(Kinds::with_site_words(&empty).unwrap_err(), "the kind \"toy\" lists no head nouns");
    }

    #[test]
    fn no_word_names_two_categories() {
        let mut names: Vec<&str> = CATEGORIES.iter().flat_map(|c| c.names.iter().copied()).collect();
        let count = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), count);
        // Every purpose stands for a category.
        let built_in = Kinds::built_in();
        assert!(PURPOSES.iter().all(|(_, word)| built_in.named(word).is_some()));
    }
}
