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
//!
//! The candidates of a layer (a parent and an object it has not removed) are evaluated
//! before the layer is walked, on up to `threads` threads: helper threads that live for the
//! whole search, each given a clone of the evaluator per round, whose caches the search
//! takes back after (the sector IK they share as it is made). The walk then makes the nodes
//! in the order a one-thread search would, from the same answers: every answer is a pure
//! function of its inputs, so the tree does not depend on the thread count. Only the
//! candidates a one-thread search evaluates are evaluated: those of a removed-set no earlier
//! candidate has claimed. A layer that may reach `max_nodes` is evaluated by the walk itself, a
//! batch at a time in its order, so that little past the budget is evaluated (past the stop,
//! at most the rest of a batch, its answers unused); its candidates are made as the walk
//! comes to them, since in a large world a layer has millions.

use std::cmp::Ordering;
use std::sync::{mpsc, Arc, Mutex, PoisonError};

use super::accessibility::compare_p;
use super::arm::Arm;
use super::feasibility::{Choice, Evaluator, HashMap, HashSet, Spot, State, Whereabouts};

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

/// Builds the removal tree for `target` with the allowed `arms`, on one thread.
pub fn search(ev: &mut Evaluator<'_>, target: usize, arms: &[Arm]) -> SearchResult {
    search_with_threads(ev, target, arms, 1)
}

/// A layer's candidate: the parent node, the object it would remove, and the removed-set the
/// child would have (by its index among the layer's sets).
struct Candidate {
    parent: usize,
    object: usize,
    set: usize,
}

/// What evaluating a candidate found, when the object can be taken and put down: how it is
/// taken, where it goes, the child's state, and how the target is taken there (the child is
/// a leaf then).
#[derive(Debug, Clone)]
struct Expansion {
    choice: Choice,
    spot: Spot,
    state: State,
    target: Option<Choice>,
}

/// Evaluates removing object `k` in `state`.
fn expand(ev: &mut Evaluator<'_>, state: &State, target: usize, k: usize, arms: &[Arm]) -> Option<Expansion> {
    let choice = ev.object_choice(state, k, arms)?;
    let spot = ev.find_spot(state, target, k, choice.arm, choice.sector)?;
    let mut child = state.clone();
    child.set(k, Whereabouts::Placed(spot));
    let target_choice = ev.object_choice(&child, target, arms);
    Some(Expansion { choice, spot, state: child, target: target_choice })
}

/// One round of candidate evaluations shared by the threads of a search: the jobs (a
/// parent's state and the object to remove) lined up by object, and the part of the line not
/// taken yet, `[front, back)`. The threads take jobs one at a time, half of them from the
/// front and half from the back: the IK and collision checks of an object are then mostly
/// made on one thread, and the load evens out however unequal the jobs are.
struct Round {
    line: Vec<(State, usize)>,
    untaken: Mutex<(usize, usize)>,
}

impl Round {
    fn take(&self, from_back: bool) -> Option<usize> {
        let mut range = self.untaken.lock().unwrap_or_else(PoisonError::into_inner);
        if range.0 == range.1 {
            None
        } else if from_back {
            range.1 -= 1;
            Some(range.1)
        } else {
            range.0 += 1;
            Some(range.0 - 1)
        }
    }

    /// Evaluates jobs until none is left: (position in the line, what it found).
    fn work(&self, ev: &mut Evaluator<'_>, target: usize, arms: &[Arm], from_back: bool) -> Vec<(usize, Option<Expansion>)> {
        let mut out = Vec::new();
        while let Some(at) = self.take(from_back) {
            let (state, object) = &self.line[at];
            // Once stopped, the jobs left are taken unanswered; the search gives up after.
            let expansion = if ev.stopped() { None } else { expand(ev, state, target, *object, arms) };
            out.push((at, expansion));
        }
        out
    }
}

/// The jobs of a round per thread that works on it, at least (see [`Helpers::expand_all`]).
const JOBS_PER_THREAD: usize = 4;

/// A fork of the evaluator and the round it is to work on, from the front or from the back.
type Assignment<'a> = (Evaluator<'a>, Arc<Round>, bool);

/// A helper's fork back, with its answers: (position in the round's line, what it found).
type Answers<'a> = (Evaluator<'a>, Vec<(usize, Option<Expansion>)>);

/// The threads that help one search, alive for the whole of it (starting a thread per round
/// cost more than some rounds). Each gets a fork of the evaluator per round and sends it back
/// with its answers.
struct Helpers<'a> {
    assign: Vec<mpsc::Sender<Assignment<'a>>>,
    done: mpsc::Receiver<Answers<'a>>,
}

impl<'a> Helpers<'a> {
    /// Starts `count` helpers in `scope`; they stop when the value is dropped.
    fn start<'scope>(scope: &'scope std::thread::Scope<'scope, '_>, count: usize, target: usize, arms: &'scope [Arm]) -> Self
    where
        'a: 'scope,
    {
        let (done_tx, done) = mpsc::channel();
        let assign = (0..count)
            .map(|_| {
                let (tx, rx) = mpsc::channel::<Assignment<'a>>();
                let done_tx = done_tx.clone();
                scope.spawn(move || {
                    for (mut fork, round, from_back) in rx {
                        let out = round.work(&mut fork, target, arms, from_back);
                        if done_tx.send((fork, out)).is_err() {
                            break;
                        }
                    }
                });
                tx
            })
            .collect();
        Self { assign, done }
    }

    /// Evaluates `line` on this thread and the helpers; the forks' caches go back into `ev`.
    /// A helper joins only for every [`JOBS_PER_THREAD`] jobs: forking and taking a fork's
    /// caches back cost about as much as a few jobs, so small rounds stay on this thread.
    fn expand_all(&self, ev: &mut Evaluator<'a>, line: Vec<(State, usize)>, target: usize, arms: &[Arm]) -> Vec<Option<Expansion>> {
        let helpers = self.assign.len().min(line.len() / JOBS_PER_THREAD);
        let len = line.len();
        let round = Arc::new(Round { line, untaken: Mutex::new((0, len)) });
        let mut sent = 0;
        for (i, tx) in self.assign.iter().take(helpers).enumerate() {
            if tx.send((ev.clone(), Arc::clone(&round), i % 2 == 0)).is_ok() {
                sent += 1;
            }
        }
        let mut found = vec![None; len];
        let mut answers = round.work(ev, target, arms, false);
        for _ in 0..sent {
            // A helper that panicked sends nothing, and the scope passes its panic on.
            let (fork, out) = self.done.recv().expect("a search helper stopped");
            ev.absorb(fork);
            answers.extend(out);
        }
        for (at, expansion) in answers {
            found[at] = Some(expansion);
        }
        found.into_iter().map(|expansion| expansion.expect("every job of a round is taken")).collect()
    }
}

/// [`search`] with the candidates of each layer evaluated on up to `threads` threads. The
/// result is the same for every thread count.
pub fn search_with_threads(ev: &mut Evaluator<'_>, target: usize, arms: &[Arm], threads: usize) -> SearchResult {
    if threads <= 1 {
        return search_layers(ev, target, arms, None);
    }
    std::thread::scope(|scope| {
        let helpers = Helpers::start(scope, threads - 1, target, arms);
        search_layers(ev, target, arms, Some(&helpers))
    })
}

/// The search, its candidates evaluated with `helpers` when there are some.
fn search_layers<'a>(ev: &mut Evaluator<'a>, target: usize, arms: &[Arm], helpers: Option<&Helpers<'a>>) -> SearchResult {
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
        clear.set(k, Whereabouts::Absent);
    }
    if !movable.is_empty() && ev.object_choice(&clear, target, arms).is_none() {
        return SearchResult { nodes, leaves: Vec::new(), chosen: None, budget_spent: false };
    }
    let max_depth = ev.params.max_depth;
    let mut expander = Expander { ev, helpers, target, arms };
    let mut layer = vec![0usize];
    for _depth in 1..=max_depth {
        // A layer with more removed-sets than nodes left may reach `max_nodes`; its walk makes
        // its candidates as it goes (in a large world they are millions, and the walk stops
        // at the budget long before their end).
        let remaining = expander.ev.params.max_nodes.saturating_sub(nodes.len());
        let walked = match layer_candidates(&nodes, &layer, &movable, remaining) {
            Some((candidates, by_set)) => walk_layer(&mut expander, &mut nodes, &candidates, &by_set),
            None => walk_to_budget(&mut expander, &mut nodes, &layer, &movable),
        };
        // Stopped: the answers since the stop are not answers, and no layer is made of them.
        let Some((next, budget_spent)) = walked else {
            return SearchResult { nodes, leaves: Vec::new(), chosen: None, budget_spent: true };
        };
        let leaves: Vec<usize> = next.iter().copied().filter(|&i| nodes[i].target.is_some()).collect();
        if !leaves.is_empty() {
            let chosen = choose_leaf(expander.ev, &nodes, &leaves);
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

/// The removed-set a child of a node that removed `removed` would have, removing `k`.
fn removed_set(removed: &[usize], k: usize) -> Vec<usize> {
    let mut set = Vec::with_capacity(removed.len() + 1);
    set.extend_from_slice(removed);
    set.push(k);
    set.sort_unstable();
    set
}

/// The candidates of the layer of nodes `layer`, in the order the walk meets them (each
/// parent's in object order), and per removed-set its candidates in that order; none when
/// the layer has more removed-sets than `remaining` (it may reach `max_nodes`), found as soon
/// as it has.
fn layer_candidates(nodes: &[SearchNode], layer: &[usize], movable: &[usize], remaining: usize) -> Option<(Vec<Candidate>, Vec<Vec<usize>>)> {
    let mut candidates = Vec::new();
    let mut by_set: Vec<Vec<usize>> = Vec::new();
    let mut group_of: HashMap<Vec<usize>, usize> = HashMap::default();
    for &parent in layer {
        let removed = &nodes[parent].removed;
        for &k in movable.iter().filter(|k| !removed.contains(k)) {
            let group = *group_of.entry(removed_set(removed, k)).or_insert_with(|| {
                by_set.push(Vec::new());
                by_set.len() - 1
            });
            if by_set.len() > remaining {
                return None;
            }
            by_set[group].push(candidates.len());
            candidates.push(Candidate { parent, object: k, set: group });
        }
    }
    Some((candidates, by_set))
}

/// The nodes of one layer, made from `candidates` (grouped by removed-set in `by_set`), and
/// whether the budget was spent (never: the layer has no more sets than nodes left); none
/// when the search was stopped. The walk makes a node of a candidate when no earlier one of
/// its set was made: its candidates are evaluated round after round first, each set's first
/// candidate not known to fail.
fn walk_layer(expander: &mut Expander<'_, '_>, nodes: &mut Vec<SearchNode>, candidates: &[Candidate], by_set: &[Vec<usize>]) -> Option<(Vec<usize>, bool)> {
    let mut found: Vec<Option<Option<Expansion>>> = vec![None; candidates.len()];
    loop {
        let mut jobs: Vec<(usize, usize, usize)> = by_set
            .iter()
            .filter_map(|group| {
                for &c in group {
                    match found[c] {
                        None => return Some((candidates[c].parent, candidates[c].object, c)),
                        Some(Some(_)) => return None,
                        Some(None) => {}
                    }
                }
                None
            })
            .collect();
        if jobs.is_empty() {
            break;
        }
        for (c, expansion) in expander.expand_jobs(nodes, &mut jobs) {
            found[c] = Some(expansion);
        }
        if expander.ev.stopped() {
            return None;
        }
    }
    let mut made = vec![false; by_set.len()];
    let mut next = Vec::new();
    for (c, candidate) in candidates.iter().enumerate() {
        if made[candidate.set] {
            continue;
        }
        let Some(expansion) = found[c].take().expect("the rounds evaluate every candidate the walk reaches") else { continue };
        made[candidate.set] = true;
        next.push(make_node(nodes, candidate.parent, candidate.object, expansion));
    }
    // With no more sets than nodes left, the layer cannot reach the budget.
    Some((next, false))
}

/// A candidate of a layer walked to the budget, made when the walk comes near it, and what
/// evaluating it found once evaluated.
struct Pending {
    parent: usize,
    object: usize,
    set: Vec<usize>,
    found: Option<Option<Expansion>>,
}

/// [`walk_layer`] for a layer that may reach `max_nodes`: the walk makes the candidates as it
/// goes and evaluates them in its order, a batch at a time, and stops at the budget. It makes
/// the same nodes from the same answers as the rounds would; the candidates past the budget
/// are never made nor evaluated, and besides the nodes it holds only the sets made and the
/// candidates from the walk's position to the end of its last batch.
fn walk_to_budget(expander: &mut Expander<'_, '_>, nodes: &mut Vec<SearchNode>, layer: &[usize], movable: &[usize]) -> Option<(Vec<usize>, bool)> {
    // The parents' removed objects, copied: the walk makes candidates from them while the
    // nodes it makes are added.
    let parents: Vec<(usize, Vec<usize>)> = layer.iter().map(|&p| (p, nodes[p].removed.clone())).collect();
    let mut walk = parents.iter().flat_map(|(parent, removed)| {
        movable.iter().filter(move |k| !removed.contains(k)).map(move |&k| Pending { parent: *parent, object: k, set: removed_set(removed, k), found: None })
    });
    // The candidates made and not walked yet, in walk order.
    let mut ahead: std::collections::VecDeque<Pending> = std::collections::VecDeque::new();
    let mut made: HashSet<Vec<usize>> = HashSet::default();
    let mut next = Vec::new();
    loop {
        if ahead.is_empty() {
            match walk.next() {
                Some(candidate) => ahead.push_back(candidate),
                None => return Some((next, false)),
            }
        }
        if made.contains(&ahead[0].set) {
            ahead.pop_front();
            continue;
        }
        if ahead[0].found.is_none() {
            // This candidate and the next ones the walk may reach: not evaluated, and of a
            // set not made yet.
            let mut jobs = Vec::with_capacity(BUDGET_WALK_BATCH);
            let mut at = 0;
            while jobs.len() < BUDGET_WALK_BATCH {
                if at == ahead.len() {
                    match walk.next() {
                        Some(candidate) => ahead.push_back(candidate),
                        None => break,
                    }
                }
                let candidate = &ahead[at];
                if candidate.found.is_none() && !made.contains(&candidate.set) {
                    jobs.push((candidate.parent, candidate.object, at));
                }
                at += 1;
            }
            for (at, expansion) in expander.expand_jobs(nodes, &mut jobs) {
                ahead[at].found = Some(expansion);
            }
            if expander.ev.stopped() {
                return None;
            }
        }
        let candidate = ahead.pop_front().expect("the walk is at a candidate");
        let Some(expansion) = candidate.found.expect("the candidate the walk is at is evaluated") else { continue };
        if nodes.len() >= expander.ev.params.max_nodes {
            return Some((next, true));
        }
        next.push(make_node(nodes, candidate.parent, candidate.object, expansion));
        made.insert(candidate.set);
    }
}

/// Adds the node that removing `object` from node `parent` made, as `expansion` found it;
/// returns its index.
fn make_node(nodes: &mut Vec<SearchNode>, parent: usize, object: usize, expansion: Expansion) -> usize {
    let mut removed = Vec::with_capacity(nodes[parent].removed.len() + 1);
    removed.extend_from_slice(&nodes[parent].removed);
    removed.push(object);
    nodes.push(SearchNode { parent: Some(parent), removed, removal: Some((object, expansion.choice, expansion.spot)), state: expansion.state, target: expansion.target });
    nodes.len() - 1
}

/// The candidates the walk of a layer that may reach `max_nodes` evaluates at a time: enough
/// to keep a search's threads busy, few enough that little past the budget is evaluated.
const BUDGET_WALK_BATCH: usize = 64;

/// What evaluates a search's candidates: the evaluator, the helper threads when there are
/// some, and the question (the target, the allowed arms).
struct Expander<'e, 'a> {
    ev: &'e mut Evaluator<'a>,
    helpers: Option<&'e Helpers<'a>>,
    target: usize,
    arms: &'e [Arm],
}

impl Expander<'_, '_> {
    /// Evaluates the jobs (parent node, object to remove, the caller's tag; reordered): on
    /// this thread, or with the helpers, the jobs lined up by object. Returns each job's tag
    /// with what it found.
    fn expand_jobs(&mut self, nodes: &[SearchNode], jobs: &mut [(usize, usize, usize)]) -> Vec<(usize, Option<Expansion>)> {
        let (target, arms) = (self.target, self.arms);
        let expansions: Vec<Option<Expansion>> = match self.helpers {
            None => jobs
                .iter()
                .map(|&(parent, object, _)| if self.ev.stopped() { None } else { expand(self.ev, &nodes[parent].state, target, object, arms) })
                .collect(),
            Some(helpers) => {
                jobs.sort_by_key(|&(_, object, _)| object);
                let line = jobs.iter().map(|&(parent, object, _)| (nodes[parent].state.clone(), object)).collect();
                helpers.expand_all(self.ev, line, target, arms)
            }
        };
        jobs.iter().map(|&(_, _, tag)| tag).zip(expansions).collect()
    }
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
