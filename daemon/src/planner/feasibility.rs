//! Sector and object accessibility in one state of the removal search, with the caches that
//! make the search cheap.
//!
//! What does not depend on the other objects is computed once per plan and reused in every
//! tree node:
//! - each object's histogram terms from every other object at its perceived position, made as
//!   far as a histogram needs them (one that closes every sector early stops there);
//! - the IK of an (object, arm, sector): pre-grasp from the rest posture, grasp from
//!   pre-grasp, lift from grasp, and the joint-space approach samples in between;
//! - the contacts of those configurations with the *perceived* scene, summarised as "blocked
//!   whatever happens" (table, self-collision, the grasped object itself where not allowed) and
//!   the set of objects that block while they stand where they were perceived;
//! - whether an object put down at a lattice spot blocks those configurations;
//! - what the hand alone proves at a sector's pre-grasp, grasp and lift poses before any IK
//!   (its pose follows from the TCP pose): a sector whose hand stands in a neighbour is
//!   blocked while that neighbour stays, and is then not solved at all.
//!
//! A state then only decides which blockers are still in place and which moved objects block
//! at their new spots, which is exactly what a fresh collision check of the state's scene
//! would answer (contacts are pairwise between a robot link and one obstacle).

use std::collections::BTreeSet;
use std::hash::BuildHasherDefault;
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use super::accessibility::{compare_p, is_open, obstacle_terms, preference_term, write_obstacle_terms, Footprint};
use super::arm::Arm;
use super::grasp_frame::ObjectFrame;
use super::grasp_poses::{grasp_height, grasp_poses, GraspPoses};
use super::params::PlannerParams;
use super::plan::Checks;
use super::robot_oracle::{Contact, ContactIndices, Obstacle, ObstacleScene, PreparedConfig, PreparedScene, RobotOracle};
use super::stop_flag::StopFlag;
use super::world::{Object, World};

/// The poses a hand is checked at before IK, in order: pre-grasp, grasp and lift for a
/// sector; place-above, place and retreat for a placement spot.
const HAND_POSES: usize = 3;

/// The caches' map: ahash with fixed keys is several times cheaper than SipHash on these
/// small integer keys, and seeds nothing from the process, so runs are identical.
pub(crate) type HashMap<K, V> = std::collections::HashMap<K, V, BuildHasherDefault<ahash::AHasher>>;
/// The set of the same hasher.
pub(crate) type HashSet<K> = std::collections::HashSet<K, BuildHasherDefault<ahash::AHasher>>;

/// A point of the placement lattice: footprint centre (grid * a, grid * b).
pub type Spot = (i64, i64);

/// A spot of an object's placement scan: the spot, its footprint centre, and rule 2
/// (sparing the target) once decided.
pub(crate) type SpotCandidate = (Spot, nalgebra::Vector2<f64>, Option<bool>);

/// Where an object is in a state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Whereabouts {
    /// Where perception saw it.
    Perceived,
    /// Put down at a lattice spot by an earlier removal.
    Placed(Spot),
    /// Taken off the table (only in the "every movable object gone" analysis).
    Absent,
}

/// One state of the world: where every object is, by index in [`World::objects`].
///
/// Held as what differs from the scene as perceived, sorted by index: a node of the removal
/// tree has moved a few objects, and a search keeps up to `max_nodes` states of worlds of up
/// to a thousand objects (a dense state took 24 kB per node).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct State {
    objects: usize,
    /// The objects not where they were perceived, by index, ascending; never `Perceived`.
    changes: Vec<(usize, Whereabouts)>,
}

impl State {
    /// The scene as perceived.
    pub fn perceived(objects: usize) -> Self {
        Self { objects, changes: Vec::new() }
    }

    /// How many objects the world has.
    pub fn len(&self) -> usize {
        self.objects
    }

    /// Whether the world has no object.
    pub fn is_empty(&self) -> bool {
        self.objects == 0
    }

    /// Where object `j` is.
    pub fn get(&self, j: usize) -> Whereabouts {
        debug_assert!(j < self.objects, "object {j} of a world of {}", self.objects);
        // A node's few changes are read one after the other; only the state with every
        // movable object gone has many.
        if self.changes.len() <= 8 {
            for &(i, w) in &self.changes {
                if i >= j {
                    return if i == j { w } else { Whereabouts::Perceived };
                }
            }
            return Whereabouts::Perceived;
        }
        match self.changes.binary_search_by_key(&j, |&(i, _)| i) {
            Ok(at) => self.changes[at].1,
            Err(_) => Whereabouts::Perceived,
        }
    }

    /// Whether object `j` is where it was perceived.
    pub fn is_perceived(&self, j: usize) -> bool {
        self.get(j) == Whereabouts::Perceived
    }

    /// Puts object `j` at `whereabouts`.
    pub fn set(&mut self, j: usize, whereabouts: Whereabouts) {
        assert!(j < self.objects, "object {j} of a world of {}", self.objects);
        match (self.changes.binary_search_by_key(&j, |&(i, _)| i), whereabouts) {
            (Ok(at), Whereabouts::Perceived) => {
                self.changes.remove(at);
            }
            (Ok(at), w) => self.changes[at].1 = w,
            (Err(_), Whereabouts::Perceived) => {}
            (Err(at), w) => self.changes.insert(at, (j, w)),
        }
    }

    /// The objects not where they were perceived, with where they are, by index.
    pub fn changes(&self) -> impl Iterator<Item = (usize, Whereabouts)> + '_ {
        self.changes.iter().copied()
    }

    /// Every object's whereabouts, by index.
    pub fn iter(&self) -> impl Iterator<Item = Whereabouts> + '_ {
        let mut changes = self.changes.iter().peekable();
        (0..self.objects).map(move |j| match changes.peek() {
            Some(&&(i, w)) if i == j => {
                changes.next();
                w
            }
            _ => Whereabouts::Perceived,
        })
    }
}

/// The chosen way to take an object: arm, sector and p.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// The arm.
    pub arm: Arm,
    /// The sector of that arm's region G.
    pub sector: usize,
    /// p(sector).
    pub p: f64,
}

/// One arm's view of an object in a state: its histogram and what was checked.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmAccess {
    /// The arm.
    pub arm: Arm,
    /// p(i), sector 0 first.
    pub p: Vec<f64>,
    /// Per sector: IK found for pre-grasp, grasp and lift (none where not evaluated).
    pub ik: Vec<Option<bool>>,
    /// Per sector: those configurations collision-free (none where not evaluated).
    pub collision_free: Vec<Option<bool>>,
    /// The chosen (feasible, smallest p) sector, if any.
    pub chosen: Option<usize>,
}

/// The configurations of a sector's grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspConfigs {
    /// At pre-grasp.
    pub pregrasp: Vec<f64>,
    /// At grasp.
    pub grasp: Vec<f64>,
    /// At lift.
    pub lift: Vec<f64>,
}

/// Solves the grasp of `object` by `arm` from outward direction `u` as a sector's check
/// does: pre-grasp from `rest`, grasp from pre-grasp and lift from grasp, each within the
/// joint limits; none when one of them has no solution. Also what the service estimates a
/// hold from when neither the plan nor the executor gave the arm's joints.
pub fn solve_grasp(robot: &dyn RobotOracle, params: &PlannerParams, rest: &[f64], object: &Object, arm: Arm, u: &nalgebra::Vector2<f64>) -> Option<GraspConfigs> {
    let poses: GraspPoses = grasp_poses(params, object, u);
    let solve = |pose, seed: &[f64]| robot.solve_ik(arm, pose, seed).filter(|q| robot.within_limits(q));
    let pregrasp = solve(&poses.pregrasp, rest)?;
    let grasp = solve(&poses.grasp, &pregrasp)?;
    let lift = solve(&poses.lift, &grasp)?;
    Some(GraspConfigs { pregrasp, grasp, lift })
}

/// A configuration to check (prepared: it is checked against the perceived scene and again
/// against each object moved near it) and whether the hand may touch the grasped object in it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CheckedConfig {
    pub config: PreparedConfig,
    pub hand_may_touch: bool,
}

impl CheckedConfig {
    pub(crate) fn new(q: Vec<f64>, hand_may_touch: bool) -> Self {
        Self { config: PreparedConfig::plain(q), hand_may_touch }
    }
}

/// The scene-independent part of a collision verdict for a set of configurations.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ContactSummary {
    /// Blocked whatever the other objects do.
    pub always_blocked: bool,
    /// Objects (by index) that block while at their perceived position.
    pub blockers: Vec<usize>,
}

impl ContactSummary {
    /// Whether the summarised configurations are blocked in `state`: always, or by a blocker
    /// still where it was perceived. (Objects moved to a new spot are checked apart.)
    pub(crate) fn blocks_in(&self, state: &State) -> bool {
        self.always_blocked || self.blockers.iter().any(|&j| state.is_perceived(j))
    }
}

/// Folds contacts into a [`ContactSummary`] under method.md's rules.
#[derive(Default)]
struct SummaryBuilder {
    always_blocked: bool,
    blockers: BTreeSet<usize>,
}

impl SummaryBuilder {
    /// Adds one configuration's contacts with grasped object `k`, the allowed hand touch
    /// already left out by the query; the scene's objects are the world's, in index order.
    /// False once the summary is "always blocked": nothing more can change it.
    fn add(&mut self, world: &World, contacts: &ContactIndices, k: usize) -> bool {
        if contacts.table_or_robot {
            self.always_blocked = true;
            return false;
        }
        for &j in &contacts.objects {
            if j == k || j >= world.objects().len() {
                self.always_blocked = true;
                return false;
            }
            self.blockers.insert(j);
        }
        true
    }

    fn finish(self) -> ContactSummary {
        ContactSummary { always_blocked: self.always_blocked, blockers: self.blockers.into_iter().collect() }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SectorCheck {
    pub configs: Option<GraspConfigs>,
    pub checked: Vec<CheckedConfig>,
    pub summary: ContactSummary,
}

/// A sector check that has been made, from the shared cache.
struct SolvedSector(Arc<OnceLock<SectorCheck>>);

impl std::ops::Deref for SolvedSector {
    type Target = SectorCheck;

    fn deref(&self) -> &SectorCheck {
        self.0.get().expect("solved before it is handed out")
    }
}

/// The sector checks of an evaluator and its clones, each made once (see [`Evaluator`]).
type SectorCache = Arc<Mutex<HashMap<(usize, Arm, usize), Arc<OnceLock<SectorCheck>>>>>;

/// The evaluator of one planning problem: the world as perceived, the robot, the parameters,
/// and every cache. A pure value: its answers depend on its inputs only, never on what its
/// caches hold. So a clone can answer questions on another thread, and `Evaluator::absorb`
/// takes its caches back (the search of a layer runs on several threads that way). The
/// sector checks are one cache for an evaluator and its clones, and the other large cached
/// values are shared, so a clone costs the maps, not the IK and collision results in them.
#[derive(Clone)]
pub struct Evaluator<'a> {
    pub(crate) world: &'a World,
    pub(crate) params: &'a PlannerParams,
    pub(crate) robot: &'a dyn RobotOracle,
    pub(crate) checks: Checks,
    pub(crate) footprints: Vec<Footprint>,
    pub(crate) frames: Vec<Option<ObjectFrame>>,
    pub(crate) rest: Vec<f64>,
    /// The perceived scene prepared for the robot's collision queries.
    perceived: Arc<PreparedScene>,
    /// The preference term of every sector (equation 3's first part).
    preference: Vec<f64>,
    /// Per (object, arm), by [`Evaluator::row_slot`]: the other objects' histogram terms at
    /// their perceived positions, one block of `sector_count` values per object in index
    /// order (the object's own block zero and unused), filled as far as a histogram has
    /// needed. Contiguous, because adding a row is several times cheaper than looking each
    /// object's terms up; filled lazily, because a histogram that closes every sector early
    /// stops there (see [`Evaluator::open_histogram`]).
    perceived_rows: Vec<Option<Arc<Vec<f64>>>>,
    /// Per (object, arm), by [`Evaluator::row_slot`]: its nearest neighbours and their terms
    /// (see [`Evaluator::closed_by_neighbours`]).
    nearest: Vec<Option<Arc<NearestTerms>>>,
    placed_terms: HashMap<(usize, usize, Spot, Arm), Vec<f64>>,
    /// Per (object, arm, sector): its IK and contact summary, shared with the evaluator's
    /// clones, so that threads of one search never solve a sector twice: the first to ask
    /// solves it, and one that asks meanwhile waits for that answer.
    sectors: SectorCache,
    /// Per (object, arm, sector): what the hand alone proves before IK, pose by pose, as far
    /// as it was asked.
    hand_checks: HashMap<(usize, Arm, usize), Arc<Vec<ContactSummary>>>,
    moved_blocks_sector: HashMap<(usize, Arm, usize, usize, Spot), bool>,
    pub(crate) place_checks: HashMap<(usize, Arm, usize, Spot), Arc<super::placement::PlaceCheck>>,
    /// Per (object, arm, sector, spot): what the hand alone proves at the place-above, place
    /// and retreat poses before any IK, pose by pose, as far as it was asked.
    pub(crate) place_hand_checks: HashMap<(usize, Arm, usize, Spot), Arc<Vec<ContactSummary>>>,
    pub(crate) moved_blocks_place: HashMap<(usize, Arm, usize, Spot, usize, Spot), bool>,
    /// Per (target, object): the table's spots nearest first.
    pub(crate) spot_orders: HashMap<(usize, usize), Arc<Vec<SpotCandidate>>>,
    /// Set when the search this evaluator serves is to stop.
    stop: Option<&'a StopFlag>,
}

/// `f64::round` (half away from zero), bit for bit, for |x| < 2^62, without its library
/// call (spot centres and the placement scan's order ask for it hundreds of times per
/// object): the truncation by a cast and the fraction it leaves are exact.
pub(crate) fn round_half_away(x: f64) -> f64 {
    // Out of line, or the optimiser makes the library call anyway.
    #[cold]
    #[inline(never)]
    fn library_round(x: f64) -> f64 {
        x.round()
    }
    if x.is_nan() || x.abs() >= 4.6e18 {
        return library_round(x);
    }
    let t = x as i64 as f64;
    if (x - t).abs() >= 0.5 {
        t + x.signum()
    } else {
        // The cast loses the sign of a zero.
        t.copysign(x)
    }
}

/// An object's nearest neighbours at their perceived positions (by the gap between the
/// footprints, ties to the smaller index) and their histogram terms, one block of
/// `sector_count` values per neighbour.
#[derive(Debug, Clone, PartialEq)]
struct NearestTerms {
    objects: Vec<usize>,
    terms: Vec<f64>,
}

/// How many nearest neighbours [`Evaluator::closed_by_neighbours`] sums: in clutter these
/// alone close most objects all round.
const PROOF_NEIGHBOURS: usize = 8;

/// The relative margin by which a partial sum must pass the threshold to prove a sector
/// closed whatever the order of the full sum: a float sum of n non-negative terms is within
/// n * 1.2e-16 of the exact one, relatively, far inside this for any world size.
const CLOSURE_MARGIN: f64 = 1e-9;

/// The footprint centre of lattice spot `spot` (see [`Evaluator::spot_centre`]).
fn spot_centre(params: &PlannerParams, spot: Spot) -> nalgebra::Vector2<f64> {
    nalgebra::Vector2::new(lattice_coordinate(params, spot.0), lattice_coordinate(params, spot.1))
}

/// The coordinate of lattice line `index` (x or y alike): `index` times the grid, rounded to
/// the nanometre so that 7 * 0.05 reads 0.35.
pub(crate) fn lattice_coordinate(params: &PlannerParams, index: i64) -> f64 {
    round_half_away(index as f64 * params.placement_grid * 1e9) / 1e9
}

/// The robot as a plan finds it: at rest, except that an arm holding an object stands where
/// its grasp left it (the held object's configuration at the arm's variables). Every
/// configuration of the plan starts from this one, so the holding arm is an obstacle of the
/// arm that works, and the plan's waypoints show it where it stands.
pub(crate) fn start_posture(world: &World, robot: &dyn RobotOracle) -> Vec<f64> {
    let mut q = robot.rest_configuration();
    for held in world.held() {
        for v in robot.arm_variables(held.arm) {
            if let (Some(slot), Some(&value)) = (q.get_mut(v), held.configuration.get(v)) {
                *slot = value;
            }
        }
    }
    q
}

fn arm_slot(arm: Arm) -> usize {
    match arm {
        Arm::Right => 0,
        Arm::Left => 1,
    }
}

impl<'a> Evaluator<'a> {
    /// An evaluator for `world` as perceived.
    pub fn new(world: &'a World, params: &'a PlannerParams, robot: &'a dyn RobotOracle, checks: Checks) -> Self {
        let footprints: Vec<Footprint> =
            world.objects().iter().map(|o| Footprint { centre: o.centre(), radius: o.footprint_radius() }).collect();
        let frames = footprints.iter().map(|f| ObjectFrame::at(f.centre)).collect();
        let n = world.objects().len();
        let rest = if checks == Checks::Full { start_posture(world, robot) } else { Vec::new() };
        let mut perceived_scene = ObstacleScene::new(Some(*world.table()), world.objects().to_vec());
        perceived_scene.held = world.held().iter().map(|h| (h.arm, h.object.clone())).collect();
        let perceived = Arc::new(robot.prepare(&perceived_scene));
        Self {
            world,
            params,
            robot,
            checks,
            footprints,
            frames,
            rest,
            perceived,
            preference: (0..params.sector_count()).map(|i| preference_term(params, params.phi(i))).collect(),
            perceived_rows: vec![None; n * 2],
            nearest: vec![None; n * 2],
            placed_terms: HashMap::default(),
            sectors: Arc::default(),
            hand_checks: HashMap::default(),
            moved_blocks_sector: HashMap::default(),
            place_checks: HashMap::default(),
            place_hand_checks: HashMap::default(),
            moved_blocks_place: HashMap::default(),
            spot_orders: HashMap::default(),
            stop: None,
        }
    }

    /// This evaluator for a search that stops when `flag` is set.
    pub fn watching(self, flag: &'a StopFlag) -> Self {
        Self { stop: Some(flag), ..self }
    }

    /// Whether the search this evaluator serves was asked to stop.
    pub(crate) fn stopped(&self) -> bool {
        self.stop.is_some_and(StopFlag::is_set)
    }

    /// The robot's contacts with the perceived world at its rest posture (none in heuristic
    /// mode). The torso and head do not move for a grasp, so a table or an object that
    /// reaches into them collides with every configuration: this names why.
    pub(crate) fn contacts_at_rest(&self) -> Vec<Contact> {
        if self.rest.is_empty() {
            return Vec::new();
        }
        self.robot.collisions_in(&self.rest, &self.perceived, self.params.collision_margin, None)
    }

    /// The perceived scene, prepared.
    pub(crate) fn perceived(&self) -> &PreparedScene {
        &self.perceived
    }

    /// Takes over what `fork` (a clone of this evaluator) has cached and this one has not
    /// (the sector checks they share already). Both computed every entry from the same
    /// inputs, so where both hold one they agree; of the staged hand checks, the longer walk
    /// is kept.
    pub(crate) fn absorb(&mut self, fork: Evaluator<'a>) {
        fn missing<K: std::hash::Hash + Eq, V>(into: &mut HashMap<K, V>, from: HashMap<K, V>) {
            for (key, value) in from {
                into.entry(key).or_insert(value);
            }
        }
        fn longer<K: std::hash::Hash + Eq>(into: &mut HashMap<K, Arc<Vec<ContactSummary>>>, from: HashMap<K, Arc<Vec<ContactSummary>>>) {
            for (key, value) in from {
                match into.entry(key) {
                    std::collections::hash_map::Entry::Occupied(mut held) => {
                        if held.get().len() < value.len() {
                            held.insert(value);
                        }
                    }
                    std::collections::hash_map::Entry::Vacant(free) => {
                        free.insert(value);
                    }
                }
            }
        }
        for (held, found) in self.nearest.iter_mut().zip(fork.nearest) {
            if held.is_none() {
                *held = found;
            }
        }
        for (held, found) in self.perceived_rows.iter_mut().zip(fork.perceived_rows) {
            if found.as_ref().map_or(0, |row| row.len()) > held.as_ref().map_or(0, |row| row.len()) {
                *held = found;
            }
        }
        missing(&mut self.placed_terms, fork.placed_terms);
        missing(&mut self.moved_blocks_sector, fork.moved_blocks_sector);
        missing(&mut self.place_checks, fork.place_checks);
        missing(&mut self.moved_blocks_place, fork.moved_blocks_place);
        longer(&mut self.hand_checks, fork.hand_checks);
        longer(&mut self.place_hand_checks, fork.place_hand_checks);
        for (key, order) in fork.spot_orders {
            match self.spot_orders.get_mut(&key) {
                None => {
                    self.spot_orders.insert(key, order);
                }
                // Unchanged in the fork.
                Some(held) if Arc::ptr_eq(held, &order) => {}
                // The same spots in the same order; rule 2 decided by either side is kept.
                Some(held) => {
                    for (mine, theirs) in Arc::make_mut(held).iter_mut().zip(order.iter()) {
                        if mine.2.is_none() {
                            mine.2 = theirs.2;
                        }
                    }
                }
            }
        }
    }

    /// The lattice spot's footprint centre.
    pub fn spot_centre(&self, spot: Spot) -> nalgebra::Vector2<f64> {
        spot_centre(self.params, spot)
    }

    /// Object `j`'s footprint in `state`, none when absent.
    pub fn footprint_in(&self, state: &State, j: usize) -> Option<Footprint> {
        self.footprint_at(state.get(j), j)
    }

    /// Object `j`'s footprint at `whereabouts`, none when absent.
    #[inline]
    pub(crate) fn footprint_at(&self, whereabouts: Whereabouts, j: usize) -> Option<Footprint> {
        match whereabouts {
            Whereabouts::Perceived => Some(self.footprints[j]),
            Whereabouts::Placed(spot) => Some(Footprint { centre: self.spot_centre(spot), radius: self.footprints[j].radius }),
            Whereabouts::Absent => None,
        }
    }

    fn row_slot(k: usize, arm: Arm) -> usize {
        k * 2 + arm_slot(arm)
    }

    /// Fills object `k`'s row of perceived terms for `arm` (see `perceived_rows`) for the
    /// objects before index `upto` at least.
    fn fill_perceived_row(&mut self, k: usize, arm: Arm, upto: usize) {
        let sectors = self.preference.len();
        let row = self.perceived_rows[Self::row_slot(k, arm)].get_or_insert_with(Default::default);
        let filled = row.len() / sectors;
        if filled < upto {
            let frame = self.frames[k].expect("frames of evaluated objects exist");
            let radius = self.footprints[k].radius;
            // A copy only when a fork of the layer search shares the row.
            let terms = Arc::make_mut(row);
            terms.resize(upto * sectors, 0.0);
            for (j, block) in terms.chunks_exact_mut(sectors).enumerate().skip(filled) {
                if j != k {
                    write_obstacle_terms(self.params, &frame, arm, radius, &self.footprints[j], block);
                }
            }
        }
    }

    /// Equation 3 for object `k` (at its perceived position) and `arm` in `state`: the
    /// preference plus every other present object's term, in index order.
    pub fn histogram(&mut self, state: &State, k: usize, arm: Arm) -> Vec<f64> {
        self.histogram_summed(state, k, arm, false).expect("a histogram summed to its end")
    }

    /// Makes object `k`'s nearest neighbours and their terms for `arm` (see
    /// [`NearestTerms`]) on first use.
    fn fill_nearest(&mut self, k: usize, arm: Arm) {
        let slot = Self::row_slot(k, arm);
        if self.nearest[slot].is_some() {
            return;
        }
        let sectors = self.preference.len();
        let me = self.footprints[k];
        let mut by_gap: Vec<(f64, usize)> = (0..self.footprints.len())
            .filter(|&j| j != k)
            .map(|j| ((self.footprints[j].centre - me.centre).norm() - self.footprints[j].radius, j))
            .collect();
        let order = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        if by_gap.len() > PROOF_NEIGHBOURS {
            by_gap.select_nth_unstable_by(PROOF_NEIGHBOURS, order);
            by_gap.truncate(PROOF_NEIGHBOURS);
        }
        by_gap.sort_unstable_by(order);
        let objects: Vec<usize> = by_gap.into_iter().map(|(_, j)| j).collect();
        let frame = self.frames[k].expect("frames of evaluated objects exist");
        let mut terms = vec![0.0; objects.len() * sectors];
        for (&j, block) in objects.iter().zip(terms.chunks_exact_mut(sectors)) {
            write_obstacle_terms(self.params, &frame, arm, me.radius, &self.footprints[j], block);
        }
        self.nearest[slot] = Some(Arc::new(NearestTerms { objects, terms }));
    }

    /// Whether object `k`'s nearest neighbours still where they were perceived in `state`
    /// close every sector for `arm` by themselves, with [`CLOSURE_MARGIN`] to spare. The full
    /// histogram adds the same terms and others, none negative, in another order, so it
    /// closes every sector too: a proof that needs a few terms where the sum in index order
    /// may need most of a large world's before it closes the last sector.
    fn closed_by_neighbours(&mut self, state: &State, k: usize, arm: Arm) -> bool {
        self.fill_nearest(k, arm);
        let near = self.nearest[Self::row_slot(k, arm)].as_deref().expect("just made");
        let sectors = self.preference.len();
        let mut q = self.preference.clone();
        for (&j, block) in near.objects.iter().zip(near.terms.chunks_exact(sectors)) {
            if state.is_perceived(j) {
                for (qi, t) in q.iter_mut().zip(block) {
                    *qi += t;
                }
            }
        }
        let t = self.params.threshold;
        let bound = t + t.abs() * CLOSURE_MARGIN;
        q.iter().all(|&v| v >= bound)
    }

    /// [`Evaluator::histogram`] when some sector may be open; none once the sum so far closes
    /// every sector, or the nearest neighbours alone do (`Evaluator::closed_by_neighbours`).
    /// Terms are never negative, and adding one that is not negative never makes a float sum
    /// smaller, so the rest could not open a sector: the answer is the full histogram's,
    /// found without the terms of the remaining objects. In clutter most objects are closed
    /// all round, and most of a large scene's terms are then never made.
    pub fn open_histogram(&mut self, state: &State, k: usize, arm: Arm) -> Option<Vec<f64>> {
        self.histogram_summed(state, k, arm, true)
    }

    /// The objects summed between two looks at whether every sector is closed.
    const SUM_CHUNK: usize = 8;

    fn histogram_summed(&mut self, state: &State, k: usize, arm: Arm, stop_when_closed: bool) -> Option<Vec<f64>> {
        if stop_when_closed && self.closed_by_neighbours(state, k, arm) {
            return None;
        }
        let params = self.params;
        let n = self.footprints.len();
        let sectors = self.preference.len();
        let mut p = self.preference.clone();
        // The objects are summed in index order: runs of objects where they were perceived
        // from the row, each object the state moved or took away where the run stops.
        let mut changes = state.changes.iter().peekable();
        let mut start = 0;
        while start < n {
            let end = (start + Self::SUM_CHUNK).min(n);
            self.fill_perceived_row(k, arm, end);
            let row = self.perceived_rows[Self::row_slot(k, arm)].as_deref().expect("just filled");
            let mut j = start;
            while j < end {
                let change = changes.next_if(|&&(i, _)| i < end).copied();
                let run_end = change.map_or(end, |(i, _)| i);
                for perceived in (j..run_end).filter(|&i| i != k) {
                    for (pi, t) in p.iter_mut().zip(&row[perceived * sectors..(perceived + 1) * sectors]) {
                        *pi += t;
                    }
                }
                j = run_end;
                let Some((moved, whereabouts)) = change else { continue };
                j += 1;
                if let (Whereabouts::Placed(spot), false) = (whereabouts, moved == k) {
                    let terms = match self.placed_terms.entry((k, moved, spot, arm)) {
                        std::collections::hash_map::Entry::Occupied(held) => held.into_mut(),
                        std::collections::hash_map::Entry::Vacant(free) => {
                            let frame = self.frames[k].expect("frames of evaluated objects exist");
                            let f = Footprint { centre: spot_centre(params, spot), radius: self.footprints[moved].radius };
                            free.insert(obstacle_terms(params, &frame, arm, self.footprints[k].radius, &f))
                        }
                    };
                    for (pi, t) in p.iter_mut().zip(terms.iter()) {
                        *pi += t;
                    }
                }
            }
            start = end;
            if stop_when_closed && start < n && !p.iter().any(|&v| is_open(params, v)) {
                return None;
            }
        }
        Some(p)
    }

    /// The approach direction of `arm`'s sector `i` for object `k`.
    pub fn approach(&self, k: usize, arm: Arm, sector: usize) -> nalgebra::Vector2<f64> {
        self.frames[k].expect("frames of evaluated objects exist").approach_direction(arm, self.params.phi(sector))
    }

    /// Object `k`'s width between the fingers when `arm` grasps it from sector `sector`
    /// ([`super::world::Shape::width_across`]).
    pub fn width_across(&self, k: usize, arm: Arm, sector: usize) -> f64 {
        self.world.objects()[k].shape.width_across(&self.approach(k, arm, sector))
    }

    /// Whether the hand opens wide enough for object `k` grasped from sector `sector`
    /// (`max_grasp_width`; a nanometre of slack so that a width equal to it passes).
    pub fn hand_spans(&self, k: usize, arm: Arm, sector: usize) -> bool {
        let width = match self.world.objects()[k].shape {
            // The same from every side: no approach direction needed (this runs per sector tried).
            super::world::Shape::Cylinder { radius, .. } => 2.0 * radius,
            super::world::Shape::Box { .. } => self.width_across(k, arm, sector),
        };
        width <= self.params.max_grasp_width + 1e-9
    }

    /// Whether object `k` is tall enough for a side grasp: method.md's grasp height
    /// min(fraction h, h - clearance) is above its base. A coaster 5 mm thick would be grasped
    /// 15 mm below its base, inside the table; method.md is silent on such objects, and no
    /// hand closes on them from the side.
    pub fn stands_tall_enough(&self, k: usize) -> bool {
        grasp_height(self.params, &self.world.objects()[k]) > 0.0
    }

    /// Solves pre-grasp (from rest), grasp and lift IK for object `k` approached along `u`,
    /// and the configurations the collision rules check (pre-grasp, the approach samples,
    /// grasp, lift).
    pub(crate) fn grasp_ik(&self, object: &Object, arm: Arm, u: &nalgebra::Vector2<f64>) -> (Option<GraspConfigs>, Vec<CheckedConfig>) {
        let Some(GraspConfigs { pregrasp, grasp, lift }) = solve_grasp(self.robot, self.params, &self.rest, object, arm, u) else {
            return (None, Vec::new());
        };
        let mut checked = vec![CheckedConfig::new(pregrasp.clone(), false)];
        let samples = self.params.approach_samples;
        for s in 1..samples - 1 {
            let t = s as f64 / (samples - 1) as f64;
            let q: Vec<f64> = pregrasp.iter().zip(&grasp).map(|(a, b)| a + (b - a) * t).collect();
            checked.push(CheckedConfig::new(q, true));
        }
        checked.push(CheckedConfig::new(grasp.clone(), true));
        checked.push(CheckedConfig::new(lift.clone(), true));
        (Some(GraspConfigs { pregrasp, grasp, lift }), checked)
    }

    /// Summarises the contacts of `checked` (acting `arm`, grasped object `k`) with `scene`,
    /// whose object list is the world's, in index order, with object `k` possibly moved.
    pub(crate) fn summarise_contacts(&self, checked: &[CheckedConfig], arm: Arm, k: usize, scene: &PreparedScene) -> ContactSummary {
        let mut summary = SummaryBuilder::default();
        let mut known = Vec::new();
        for c in checked {
            let allow = c.hand_may_touch.then_some((arm, k));
            // Blockers found at an earlier configuration stay in the summary: their pairs
            // need no second look.
            known.clear();
            known.extend(summary.blockers.iter().copied());
            let contacts = self.robot.contact_indices_prepared_except(&c.config, scene, self.params.collision_margin, allow, &known);
            if !summary.add(self.world, &contacts, k) {
                break;
            }
        }
        summary.finish()
    }

    /// Whether sector `sector` of object `k` has been solved (or is being solved) for `arm`.
    fn sector_known(&self, k: usize, arm: Arm, sector: usize) -> bool {
        self.sectors.lock().unwrap_or_else(PoisonError::into_inner).contains_key(&(k, arm, sector))
    }

    fn sector_check(&self, k: usize, arm: Arm, sector: usize) -> SolvedSector {
        let cell = Arc::clone(self.sectors.lock().unwrap_or_else(PoisonError::into_inner).entry((k, arm, sector)).or_default());
        cell.get_or_init(|| {
            let u = self.approach(k, arm, sector);
            let object = &self.world.objects()[k];
            let (configs, checked) = self.grasp_ik(object, arm, &u);
            let summary = if configs.is_some() {
                self.summarise_contacts(&checked, arm, k, self.perceived())
            } else {
                ContactSummary { always_blocked: true, blockers: Vec::new() }
            };
            SectorCheck { configs, checked, summary }
        });
        SolvedSector(cell)
    }

    /// Whether the hand alone proves sector `sector` of object `k` blocked for `arm` in
    /// `state`, before any IK: its contacts at the sector's pre-grasp, grasp and lift poses
    /// ([`RobotOracle::hand_contacts_at`], the perceived scene), under the rules the
    /// configurations are checked by (the hand may touch object `k` at grasp and lift only).
    /// Every configuration IK could return for those poses has these contacts, so a sector
    /// blocked here is blocked in every state that keeps the blockers where they were
    /// perceived. The poses are checked in that order, each once per plan and only when
    /// the ones before it left the question open. False when the robot cannot tell.
    fn hand_blocks(&mut self, state: &State, k: usize, arm: Arm, sector: usize) -> bool {
        self.staged_hand_blocks(|ev| &mut ev.hand_checks, (k, arm, sector), state, |ev, stage| ev.hand_stage(k, arm, sector, stage))
    }

    /// The walk of a hand check through its [`HAND_POSES`] poses: whether the summary of some
    /// pose blocks in `state`. `cache` holds each key's summaries computed so far, pose by
    /// pose; `summary_at` computes the summary of a pose the first time a walk needs it, so
    /// each pose is checked once per plan and only when the ones before it left the question
    /// open.
    #[inline]
    pub(crate) fn staged_hand_blocks<K: std::hash::Hash + Eq + Copy>(
        &mut self,
        cache: impl Fn(&mut Self) -> &mut HashMap<K, Arc<Vec<ContactSummary>>>,
        key: K,
        state: &State,
        summary_at: impl Fn(&Self, usize) -> ContactSummary,
    ) -> bool {
        // Each walk goes through the poses in order: the ones summarised already, then the
        // next ones, until one blocks.
        let mut stage = 0;
        if let Some(done) = cache(self).get(&key) {
            if done.iter().any(|summary| summary.blocks_in(state)) {
                return true;
            }
            stage = done.len();
        }
        while stage < HAND_POSES {
            let summary = summary_at(self, stage);
            let blocks = summary.blocks_in(state);
            // A copy only when a fork of the layer search shares the entry.
            Arc::make_mut(cache(self).entry(key).or_default()).push(summary);
            if blocks {
                return true;
            }
            stage += 1;
        }
        false
    }

    /// The hand's contacts at pose `stage` (pre-grasp, grasp, lift) of a sector, summarised
    /// as [`Evaluator::summarise_contacts`] does for configurations; when the robot cannot
    /// tell, the summary of no contacts, which proves nothing.
    fn hand_stage(&self, k: usize, arm: Arm, sector: usize, stage: usize) -> ContactSummary {
        let object = &self.world.objects()[k];
        let poses = grasp_poses(self.params, object, &self.approach(k, arm, sector));
        let (pose, hand_may_touch) = [(&poses.pregrasp, false), (&poses.grasp, true), (&poses.lift, true)][stage];
        self.hand_summary(arm, pose, k, hand_may_touch)
    }

    /// The hand's contacts with the perceived scene when `arm`'s TCP is at `tcp`
    /// ([`RobotOracle::hand_contacts_at`]), summarised for grasped object `k` as
    /// [`Evaluator::summarise_contacts`] does for configurations; `skip_object` leaves out
    /// the contacts with object `k` at its perceived position. When the robot cannot tell,
    /// the summary of no contacts, which proves nothing.
    pub(crate) fn hand_summary(&self, arm: Arm, tcp: &nalgebra::Isometry3<f64>, k: usize, skip_object: bool) -> ContactSummary {
        let contacts = self.robot.hand_contact_indices_at(arm, tcp, self.perceived(), self.params.collision_margin, skip_object.then_some(k));
        let mut summary = SummaryBuilder::default();
        summary.add(self.world, &contacts.unwrap_or_default(), k);
        summary.finish()
    }

    /// The grasp configurations of a sector, when its IK succeeded (full checks only).
    pub fn grasp_configs(&mut self, k: usize, arm: Arm, sector: usize) -> Option<GraspConfigs> {
        if self.checks == Checks::Heuristic {
            return None;
        }
        self.sector_check(k, arm, sector).configs.clone()
    }

    /// Whether the arm touches the table at some configuration of sector `sector` of object
    /// `k` (pre-grasp to lift; false when IK found none). The grasp height of method.md is
    /// fixed by the object's height, so a low object brings a side grasp's forearm or hand
    /// down onto the table.
    pub fn arm_touches_table_in_sector(&self, k: usize, arm: Arm, sector: usize) -> bool {
        if self.checks == Checks::Heuristic {
            return false;
        }
        let check = self.sector_check(k, arm, sector);
        let id = self.world.objects()[k].id.as_str();
        check.checked.iter().any(|c| {
            let allow = c.hand_may_touch.then_some((arm, id));
            let contacts = self.robot.collisions_prepared_except(&c.config, &self.perceived, self.params.collision_margin, allow, &[]);
            contacts.iter().any(|contact| contact.obstacle == Obstacle::Table)
        })
    }

    /// Whether the configurations of `checked` are blocked by object `j` standing at `spot`.
    pub(crate) fn blocked_by_object_at(&self, checked: &[CheckedConfig], j: usize, spot: Spot) -> bool {
        let c = self.spot_centre(spot);
        // Self-collision and the table were checked with the perceived scene already.
        let scene = self.robot.prepare(&ObstacleScene::new(None, vec![self.world.objects()[j].moved_to(c.x, c.y)]));
        checked.iter().any(|c| self.robot.touches_scene_prepared(&c.config, &scene, self.params.collision_margin))
    }

    /// IK and collision verdict of a sector of object `k` in `state`: (IK found, collision
    /// free when IK was found).
    pub fn sector_verdict(&mut self, state: &State, k: usize, arm: Arm, sector: usize) -> (bool, Option<bool>) {
        let check = self.sector_check(k, arm, sector);
        if check.configs.is_none() {
            return (false, None);
        }
        if check.summary.blocks_in(state) {
            return (true, Some(false));
        }
        for (j, whereabouts) in state.changes() {
            if let Whereabouts::Placed(spot) = whereabouts {
                let key = (k, arm, sector, j, spot);
                let blocked = match self.moved_blocks_sector.get(&key) {
                    Some(&b) => b,
                    None => {
                        let b = self.blocked_by_object_at(&check.checked, j, spot);
                        self.moved_blocks_sector.insert(key, b);
                        b
                    }
                };
                if blocked {
                    return (true, Some(false));
                }
            }
        }
        (true, Some(true))
    }

    /// The open sectors of histogram `p` in the order they are tried: by p, ties to the
    /// smaller index.
    fn trial_order(&self, p: &[f64]) -> Vec<usize> {
        let params = self.params;
        let mut open: Vec<usize> = (0..p.len()).filter(|&i| is_open(params, p[i])).collect();
        open.sort_by(|&a, &b| compare_p(params, p[a], p[b]).then(a.cmp(&b)));
        open
    }

    /// Whether sector `i` of object `k` is feasible for `arm` in `state`, with its IK and
    /// collision verdicts (none in heuristic mode, where open means feasible).
    /// Full checks also need the hand to close on the object there ([`Evaluator::hand_spans`]);
    /// a sector where it cannot is not feasible and not solved (its IK and collision verdicts
    /// stay none). An object too flat for a side grasp ([`Evaluator::stands_tall_enough`]) has
    /// no feasible sector in either mode: its grasp pose would be in the table.
    fn feasible(&mut self, state: &State, k: usize, arm: Arm, i: usize) -> (bool, Option<bool>, Option<bool>) {
        if !self.hand_can_take(k, arm, i) {
            return (false, None, None);
        }
        self.checked(state, k, arm, i)
    }

    /// Whether the hand can take object `k` from sector `i` at all, whatever the scene: the
    /// object stands tall enough, and (full checks) the hand spans it there.
    fn hand_can_take(&self, k: usize, arm: Arm, i: usize) -> bool {
        self.stands_tall_enough(k) && (self.checks == Checks::Heuristic || self.hand_spans(k, arm, i))
    }

    /// [`Evaluator::feasible`] for a sector the hand can take.
    fn checked(&mut self, state: &State, k: usize, arm: Arm, i: usize) -> (bool, Option<bool>, Option<bool>) {
        match self.checks {
            Checks::Heuristic => (true, None, None),
            Checks::Full => {
                let (found, free) = self.sector_verdict(state, k, arm, i);
                (found && free == Some(true), Some(found), free)
            }
        }
    }

    /// [`Evaluator::feasible`]'s answer, without IK for a sector not checked yet whose hand
    /// alone proves it blocked in `state` (see [`Evaluator::hand_blocks`]).
    fn feasible_in(&mut self, state: &State, k: usize, arm: Arm, i: usize) -> bool {
        if !self.hand_can_take(k, arm, i) {
            return false;
        }
        if self.checks == Checks::Full && !self.sector_known(k, arm, i) && self.hand_blocks(state, k, arm, i) {
            return false;
        }
        self.checked(state, k, arm, i).0
    }

    /// Object `k`'s histogram and chosen sector for `arm` in `state`. Open sectors are tried
    /// in order of p (ties to the smaller index); with `exhaustive` every open sector is
    /// checked (for diagnostics), otherwise the search stops at the first feasible one.
    pub fn arm_access(&mut self, state: &State, k: usize, arm: Arm, exhaustive: bool) -> ArmAccess {
        let p = self.histogram(state, k, arm);
        let n = p.len();
        let mut ik = vec![None; n];
        let mut collision_free = vec![None; n];
        let mut chosen = None;
        for i in self.trial_order(&p) {
            let (feasible, found, free) = self.feasible(state, k, arm, i);
            ik[i] = found;
            collision_free[i] = free;
            if feasible && chosen.is_none() {
                chosen = Some(i);
                if !exhaustive {
                    break;
                }
            }
        }
        ArmAccess { arm, p, ik, collision_free, chosen }
    }

    /// Whether object `k` is accessible in `state` by one of `arms`, and how: the arm with
    /// the smaller chosen p, the right arm on a tie.
    ///
    /// The answer is that of [`Evaluator::arm_access`] run for each arm, but sectors that
    /// cannot change it are not checked: the arm whose best open p is smaller goes first,
    /// and once one arm has a chosen sector, another arm's trial stops where no sector left
    /// in its order (by the smallest p remaining) could beat it; and a sector the hand alone
    /// proves blocked in `state` is not solved. Checks are pure, so skipping some never
    /// changes another's verdict.
    pub fn object_choice(&mut self, state: &State, k: usize, arms: &[Arm]) -> Option<Choice> {
        let params = self.params;
        // Per allowed arm, in `Arm::BOTH` order: its histogram and open sectors in trial order.
        let mut trials: Vec<(usize, Arm, Vec<f64>, Vec<usize>)> = Vec::with_capacity(2);
        for (rank, arm) in Arm::BOTH.into_iter().enumerate().filter(|(_, a)| arms.contains(a)) {
            // An arm with no open sector is not tried.
            let Some(p) = self.open_histogram(state, k, arm) else { continue };
            let order = self.trial_order(&p);
            if !order.is_empty() {
                trials.push((rank, arm, p, order));
            }
        }
        trials.sort_by(|a, b| compare_p(params, a.2[a.3[0]], b.2[b.3[0]]).then(a.0.cmp(&b.0)));
        // A chosen sector of p `pc` on the arm of rank `rc` beats `best` (the choice so far,
        // with its arm's rank) by a smaller p, or by an equal p on the arm first in
        // `Arm::BOTH` (the right arm on a tie). A smaller p beats whatever a larger one beats,
        // so the smallest p left in an order decides whether any sector after it could win.
        let beats = |pc: f64, rc: usize, best: &(usize, Choice)| match compare_p(params, pc, best.1.p) {
            std::cmp::Ordering::Less => true,
            std::cmp::Ordering::Equal => rc < best.0,
            std::cmp::Ordering::Greater => false,
        };
        let mut best: Option<(usize, Choice)> = None;
        for (rank, arm, p, order) in trials {
            // The smallest p from each position of the order to its end.
            let mut rest_min = vec![f64::INFINITY; order.len() + 1];
            for (at, &i) in order.iter().enumerate().rev() {
                rest_min[at] = rest_min[at + 1].min(p[i]);
            }
            for (at, &i) in order.iter().enumerate() {
                if best.as_ref().is_some_and(|b| !beats(rest_min[at], rank, b)) {
                    break;
                }
                if self.feasible_in(state, k, arm, i) {
                    let candidate = Choice { arm, sector: i, p: p[i] };
                    if best.as_ref().is_none_or(|b| beats(p[i], rank, b)) {
                        best = Some((rank, candidate));
                    }
                    break;
                }
            }
        }
        best.map(|(_, choice)| choice)
    }
}

impl Evaluator<'_> {
    /// Whether sector `sector` of object `k` reaches IK and, in the world as perceived, is
    /// blocked by objects only (not by the table or the robot itself).
    pub fn sector_blocked_by_objects_only(&mut self, k: usize, arm: Arm, sector: usize) -> bool {
        let check = self.sector_check(k, arm, sector);
        check.configs.is_some() && !check.summary.always_blocked && !check.summary.blockers.is_empty()
    }

    /// Whether object `j` standing at `spot` blocks `arm` taking `k` from `sector` (which
    /// reaches IK): what an answer says of an obstacle whose removal leaves `k` blocked.
    pub fn sector_blocked_by_object_at(&mut self, k: usize, arm: Arm, sector: usize, j: usize, spot: Spot) -> bool {
        let check = self.sector_check(k, arm, sector);
        check.configs.is_some() && self.blocked_by_object_at(&check.checked, j, spot)
    }

    /// The objects (by index) whose perceived position blocks `arm` taking `k` from `sector`:
    /// what an answer names when those objects cannot be moved.
    pub fn sector_blockers(&mut self, k: usize, arm: Arm, sector: usize) -> Vec<usize> {
        self.sector_check(k, arm, sector).summary.blockers.clone()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::convert::world_from_scene;
    use crate::planner::accessibility::histogram as histogram_among;
    use crate::planner::reach_sphere_robot::ReachSphereRobot;
    use crate::planner::world::Table;

    /// The clutter-20 fixture's world, for the planner's unit tests.
    pub(crate) fn clutter_20() -> World {
        let fixture: serde_json::Value = serde_json::from_str(include_str!("../../../tests/fixtures/scenes/clutter-20.json")).unwrap();
        let scene: clearway_proto::SceneMsg = serde_json::from_value(fixture["scene"].clone()).unwrap();
        world_from_scene(&scene, &Table::default()).unwrap()
    }

    /// The evaluator's histograms are equation 3 summed in index order, bit for bit as the
    /// free function sums them; and the early stop of `open_histogram` never changes an
    /// answer. On clutter-20, for every object and arm, in the perceived state and in states
    /// with objects gone or moved: none exactly when the full histogram has no open sector,
    /// the full histogram bit for bit otherwise; and some of the closed ones are found
    /// before their whole row of terms is made, some by their nearest neighbours alone,
    /// which never close a histogram that has an open sector.
    #[test]
    fn open_histograms_are_the_full_ones_or_closed_all_round() {
        let world = clutter_20();
        let params = PlannerParams::default();
        let robot = ReachSphereRobot::default();
        let n = world.objects().len();
        let sectors = params.sector_count();
        let mut states = vec![State::perceived(n)];
        let (mut gone, mut moved) = (State::perceived(n), State::perceived(n));
        for j in 0..n {
            if j % 3 == 0 {
                gone.set(j, Whereabouts::Absent);
            }
            if j % 4 == 1 {
                let c = world.objects()[j].centre();
                let g = params.placement_grid;
                moved.set(j, Whereabouts::Placed(((c.x / g).round() as i64 + 2, (c.y / g).round() as i64 - 1)));
            }
        }
        states.extend([gone, moved]);
        let bits = |p: &[f64]| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let mut full = Evaluator::new(&world, &params, &robot, Checks::Heuristic);
        let (mut open, mut closed, mut closed_early, mut by_neighbours) = (0, 0, 0, 0);
        for (s, state) in states.iter().enumerate() {
            for k in 0..n {
                for arm in Arm::BOTH {
                    let p = full.histogram(state, k, arm);
                    if s == 0 {
                        let others: Vec<Footprint> = (0..n).filter(|&j| j != k).map(|j| full.footprints[j]).collect();
                        let reference = histogram_among(&params, arm, &full.footprints[k], &others).unwrap();
                        assert_eq!(bits(&p), bits(&reference), "object {k}, {arm:?}");
                    }
                    if full.closed_by_neighbours(state, k, arm) {
                        assert!(!p.iter().any(|&v| is_open(&params, v)), "state {s}, object {k}, {arm:?}: its neighbours closed an open sector");
                        by_neighbours += 1;
                    }
                    // A fresh evaluator, so that its row shows how far the sum went.
                    let mut lazy = Evaluator::new(&world, &params, &robot, Checks::Heuristic);
                    match lazy.open_histogram(state, k, arm) {
                        Some(q) => {
                            assert_eq!(bits(&q), bits(&p), "state {s}, object {k}, {arm:?}");
                            open += 1;
                        }
                        None => {
                            assert!(!p.iter().any(|&v| is_open(&params, v)), "state {s}, object {k}, {arm:?} has an open sector");
                            closed += 1;
                            let made = lazy.perceived_rows[Evaluator::row_slot(k, arm)].as_ref().map_or(0, |row| row.len());
                            closed_early += usize::from(made < n * sectors);
                        }
                    }
                }
            }
        }
        assert!(open > 0 && closed > 0, "{open} open, {closed} closed");
        assert!(closed_early > 0, "none of {closed} closed histograms stopped early");
        assert!(by_neighbours > 0 && by_neighbours <= closed, "{by_neighbours} closed by their neighbours of {closed} closed");
        assert_eq!(open + closed, states.len() * n * 2);
    }

    /// A state reads as the dense list of whereabouts it stands for, whatever the order its
    /// objects were moved in, and moving an object back where it was perceived leaves the
    /// state the perceived one again (states are compared and hashed).
    #[test]
    fn a_state_holds_its_changes_only() {
        let n = 30;
        let mut dense = vec![Whereabouts::Perceived; n];
        let mut state = State::perceived(n);
        let moves = [(7, Whereabouts::Placed((3, -2))), (2, Whereabouts::Absent), (29, Whereabouts::Placed((0, 0))), (7, Whereabouts::Absent), (0, Whereabouts::Placed((-1, 5)))];
        for (j, w) in moves {
            state.set(j, w);
            dense[j] = w;
            assert_eq!(state.iter().collect::<Vec<_>>(), dense);
            assert!((0..n).all(|i| state.get(i) == dense[i] && state.is_perceived(i) == (dense[i] == Whereabouts::Perceived)));
            let changed: Vec<(usize, Whereabouts)> = (0..n).filter(|&i| dense[i] != Whereabouts::Perceived).map(|i| (i, dense[i])).collect();
            assert_eq!(state.changes().collect::<Vec<_>>(), changed);
        }
        let mut reordered = State::perceived(n);
        for (j, w) in moves.iter().rev().filter(|m| m.0 != 7) {
            reordered.set(*j, *w);
        }
        reordered.set(7, Whereabouts::Absent);
        assert_eq!(reordered, state);
        // Past eight changes, reads take the other path.
        let mut many = state.clone();
        for j in (10..28).step_by(2) {
            many.set(j, Whereabouts::Absent);
            dense[j] = Whereabouts::Absent;
        }
        assert!(many.changes().count() > 8);
        assert!((0..n).all(|i| many.get(i) == dense[i]));
        for (j, _) in moves {
            state.set(j, Whereabouts::Perceived);
        }
        assert_eq!(state, State::perceived(n));
        assert_eq!(state.changes().count(), 0);
    }

    #[test]
    fn round_half_away_is_f64_round() {
        let mut x = -3.0e6;
        for v in [0.5, -0.5, 1.5, -2.5, 0.49999999999999994, -0.49999999999999994, 4.5e15 + 0.5, 0.0, -0.0, 1e300, f64::NAN] {
            assert_eq!(round_half_away(v).to_bits(), v.round().to_bits(), "{v}");
        }
        while x < 3.0e6 {
            assert_eq!(round_half_away(x).to_bits(), x.round().to_bits(), "{x}");
            x += 0.123_456_789;
        }
    }
}
