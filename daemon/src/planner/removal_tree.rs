//! The removal tree of paper section III as method.md defines it: breadth first, layer by
//! layer, stopping after the first layer that holds a leaf.
//!
//! Decisions method.md leaves open, fixed here:
//! - an object is removed at most once on a path (a placed object is never picked up again);
//! - `max_nodes` counts every node made, the root included; making one more is "budget spent";
//! - `max_depth` is the deepest layer made; a non-empty last layer without a leaf is "budget
//!   spent";
//! - the removed-set check happens before a child is evaluated, and a set counts as made only
//!   once its node exists (a child that turned out inaccessible does not claim its set);
//! - a child's arm and sector are chosen by accessibility first; its placement is then
//!   searched for that arm and sector (an object with no admissible spot is not a child);
//! - the search is not started when the target is inaccessible with every movable object
//!   gone: no removal can help then, and the answer names the true reason at once.

use std::cmp::Ordering;
use std::collections::HashSet;

use super::accessibility::compare_p;
use super::arm::Arm;
use super::feasibility::{Choice, Evaluator, Spot, State, Whereabouts};

/// One node of the search, with its state.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchNode {
    /// Parent index; none for the root.
    pub parent: Option<usize>,
    /// Objects removed so far, by index, in removal order.
    pub removed: Vec<usize>,
    /// The removal that made this node: the object, how it was taken, where it went.
    pub removal: Option<(usize, Choice, Spot)>,
    /// Where every object is.
    pub state: State,
    /// How the target is taken here, when it is accessible (a leaf).
    pub target: Option<Choice>,
}

/// The result of a search.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// Every node made, root first.
    pub nodes: Vec<SearchNode>,
    /// Leaf indices of the last layer (or the root).
    pub leaves: Vec<usize>,
    /// The chosen leaf.
    pub chosen: Option<usize>,
    /// Whether a limit stopped the search.
    pub budget_spent: bool,
}

impl SearchResult {
    /// The nodes from the root to `leaf`, root first.
    pub fn path_to(&self, leaf: usize) -> Vec<usize> {
        let mut path = vec![leaf];
        let mut at = leaf;
        while let Some(parent) = self.nodes[at].parent {
            path.push(parent);
            at = parent;
        }
        path.reverse();
        path
    }
}

/// Builds the removal tree for `target` with the allowed `arms`.
pub fn search(ev: &mut Evaluator<'_>, target: usize, arms: &[Arm]) -> SearchResult {
    let n = ev.world.objects().len();
    let root_state = State::perceived(n);
    let root_target = ev.object_choice(&root_state, target, arms);
    let mut nodes = vec![SearchNode { parent: None, removed: Vec::new(), removal: None, state: root_state, target: root_target }];
    if root_target.is_some() {
        return SearchResult { nodes, leaves: vec![0], chosen: Some(0), budget_spent: false };
    }
    let movable: Vec<usize> = (0..n).filter(|&k| k != target && ev.world.objects()[k].movable).collect();
    // Every state holds at least the unmovable objects, and histogram terms and contacts only
    // add up: a target that is inaccessible with every movable object gone stays so whatever
    // is removed, and the search would only spend its budget.
    let mut clear = State::perceived(n);
    for &k in &movable {
        clear.whereabouts[k] = Whereabouts::Absent;
    }
    if !movable.is_empty() && ev.object_choice(&clear, target, arms).is_none() {
        return SearchResult { nodes, leaves: Vec::new(), chosen: None, budget_spent: false };
    }
    let mut layer = vec![0usize];
    let mut budget_spent = false;
    for _depth in 1..=ev.params.max_depth {
        let mut made: HashSet<Vec<usize>> = HashSet::new();
        let mut next = Vec::new();
        'layer: for &parent in &layer {
            let parent_state = nodes[parent].state.clone();
            for &k in &movable {
                if nodes[parent].removed.contains(&k) {
                    continue;
                }
                let mut set = nodes[parent].removed.clone();
                set.push(k);
                set.sort_unstable();
                if made.contains(&set) {
                    continue;
                }
                let Some(choice) = ev.object_choice(&parent_state, k, arms) else { continue };
                let Some(spot) = ev.find_spot(&parent_state, target, k, choice.arm, choice.sector) else { continue };
                if nodes.len() >= ev.params.max_nodes {
                    budget_spent = true;
                    break 'layer;
                }
                made.insert(set);
                let mut child_state = parent_state.clone();
                child_state.whereabouts[k] = Whereabouts::Placed(spot);
                let target_choice = ev.object_choice(&child_state, target, arms);
                let mut removed = nodes[parent].removed.clone();
                removed.push(k);
                nodes.push(SearchNode {
                    parent: Some(parent),
                    removed,
                    removal: Some((k, choice, spot)),
                    state: child_state,
                    target: target_choice,
                });
                next.push(nodes.len() - 1);
            }
        }
        let leaves: Vec<usize> = next.iter().copied().filter(|&i| nodes[i].target.is_some()).collect();
        if !leaves.is_empty() {
            let chosen = choose_leaf(ev, &nodes, &leaves);
            return SearchResult { nodes, leaves, chosen: Some(chosen), budget_spent: false };
        }
        if budget_spent || next.is_empty() {
            return SearchResult { nodes, leaves, chosen: None, budget_spent };
        }
        layer = next;
    }
    // The deepest allowed layer holds nodes but no leaf: a deeper search might succeed.
    SearchResult { nodes, leaves: Vec::new(), chosen: None, budget_spent: true }
}

/// method.md's leaf choice: the smallest target p, then the smaller sum of the removed
/// objects' p, then the lexicographically smaller sequence of ids.
fn choose_leaf(ev: &Evaluator<'_>, nodes: &[SearchNode], leaves: &[usize]) -> usize {
    let params = ev.params;
    let sum_p = |leaf: usize| -> f64 {
        let mut sum = 0.0;
        let mut at = leaf;
        while let Some((_, choice, _)) = nodes[at].removal {
            sum += choice.p;
            at = nodes[at].parent.expect("non-root nodes have parents");
        }
        sum
    };
    let ids = |leaf: usize| -> Vec<&str> { nodes[leaf].removed.iter().map(|&k| ev.world.objects()[k].id.as_str()).collect() };
    let mut best = leaves[0];
    for &leaf in &leaves[1..] {
        let a = nodes[leaf].target.expect("leaves have a target choice").p;
        let b = nodes[best].target.expect("leaves have a target choice").p;
        let order = compare_p(params, a, b)
            .then_with(|| compare_p(params, sum_p(leaf), sum_p(best)))
            .then_with(|| ids(leaf).cmp(&ids(best)));
        if order == Ordering::Less {
            best = leaf;
        }
    }
    best
}
