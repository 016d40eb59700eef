//! The robot's collision model and its queries: is a configuration free, which pairs collide,
//! how far apart is every checked pair.

use nalgebra::Isometry3;
use parry3d_f64::bounding_volume::Aabb;
use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::allowed_contacts::AllowedContacts;
use super::allowed_matrix::AllowedMatrix;
use super::broad_phase::aabb_aabb_gap;
use super::check_scope::{links_moved_by, CheckScope};
use super::environment::{EnvBodyId, Environment};
use super::error::CollisionError;
use super::params::CollisionParams;
use super::robot_bodies::{PosedBodies, RobotBodies};
use super::shapes::MeshLoader;
use crate::planner::robot_model::{JointId, LinkId, RobotModel};

/// One side of a reported pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BodyRef {
    /// A robot link.
    Link(LinkId),
    /// A body of the environment (an object or the table).
    Env(EnvBodyId),
}

/// A checked pair and the distance between its bodies.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionPair {
    /// The first body: always a link (the lower link id for robot pairs).
    pub a: BodyRef,
    /// The second body: a link or an environment body.
    pub b: BodyRef,
    /// Name of `a` (the link's).
    pub a_name: String,
    /// Name of `b` (the link's, the object's id or `table`).
    pub b_name: String,
    /// Distance between the two, metres; 0 when they overlap.
    pub distance: f64,
}

/// What a pass over the pairs does.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Pass {
    /// Stop at the first pair within the margin.
    FirstHit,
    /// Every pair within the margin, with its smallest distance.
    AllHits,
    /// The exact distance of every pair, no broad phase.
    AllDistances,
}

/// Prebuilt collision shapes of a robot, its allowed-pairs matrix and the checked pairs.
///
/// Build it once per robot; every query takes the link poses of one configuration
/// (`RobotModel::link_poses`) and an [`Environment`].
#[derive(Clone)]
pub struct RobotCollisionModel {
    bodies: RobotBodies,
    link_names: Vec<String>,
    matrix: AllowedMatrix,
    full: CheckScope,
    margin: f64,
}

impl std::fmt::Debug for RobotCollisionModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotCollisionModel")
            .field("links", &self.bodies.slot_links.len())
            .field("bodies", &self.bodies.bodies.len())
            .field("self_pairs", &self.full.self_pairs.len())
            .field("margin", &self.margin)
            .finish()
    }
}

impl RobotCollisionModel {
    /// Builds the shapes of `model` (meshes refused: see [`Self::with_meshes`]) and its
    /// allowed-pairs matrix from `params.matrix_samples` configurations drawn from `rng`.
    pub fn new(model: &RobotModel, params: &CollisionParams, rng: &mut impl Rng) -> Result<Self, CollisionError> {
        Self::build(model, params, None, rng)
    }

    /// As [`Self::new`], with the RNG seeded from `params.seed` (`ChaCha8Rng`).
    pub fn from_params(model: &RobotModel, params: &CollisionParams) -> Result<Self, CollisionError> {
        Self::build(model, params, None, &mut ChaCha8Rng::seed_from_u64(params.seed))
    }

    /// As [`Self::new`], mesh elements becoming the convex hull of the vertices `meshes` gives.
    pub fn with_meshes(
        model: &RobotModel,
        params: &CollisionParams,
        meshes: &dyn MeshLoader,
        rng: &mut impl Rng,
    ) -> Result<Self, CollisionError> {
        Self::build(model, params, Some(meshes), rng)
    }

    fn build(
        model: &RobotModel,
        params: &CollisionParams,
        meshes: Option<&dyn MeshLoader>,
        rng: &mut impl Rng,
    ) -> Result<Self, CollisionError> {
        params.validate()?;
        let bodies = RobotBodies::new(model, meshes)?;
        let matrix =
            AllowedMatrix::build(model, &bodies, &params.allowed_pairs, params.matrix_samples, params.margin, rng)?;
        let self_pairs = matrix
            .checked_pairs()
            .into_iter()
            .filter_map(|(a, b)| Some((bodies.link_slots[a]?, bodies.link_slots[b]?)))
            .collect();
        let full = CheckScope { self_pairs, env_slots: (0..bodies.slot_links.len()).collect() };
        Ok(Self {
            link_names: model.links.iter().map(|l| l.name.clone()).collect(),
            bodies,
            matrix,
            full,
            margin: params.margin,
        })
    }

    /// The allowed-pairs matrix (print it with `{}`).
    pub fn matrix(&self) -> &AllowedMatrix {
        &self.matrix
    }

    /// The configured margin, metres.
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// The links that have collision geometry, in link order.
    pub fn collision_links(&self) -> &[LinkId] {
        &self.bodies.slot_links
    }

    /// The robot link pairs checked for self collision (lower link id first).
    pub fn self_pairs(&self) -> Vec<(LinkId, LinkId)> {
        self.full.self_pairs.iter().map(|&(a, b)| (self.bodies.slot_links[a], self.bodies.slot_links[b])).collect()
    }

    /// The name of link `link`.
    pub fn link_name(&self, link: LinkId) -> &str {
        &self.link_names[link]
    }

    /// Every pair: all links against the environment, all checked link pairs.
    pub fn full_scope(&self) -> &CheckScope {
        &self.full
    }

    /// Only the pairs that can change when `joints` move (an arm's joints): the links below
    /// them against the environment and against every other link (the rest of the robot is
    /// an obstacle); pairs of links that did not move are skipped.
    pub fn scope_moving(&self, model: &RobotModel, joints: &[JointId]) -> CheckScope {
        let moved = links_moved_by(model, joints);
        let slot_moved = |s: usize| moved[self.bodies.slot_links[s]];
        CheckScope {
            self_pairs: self.full.self_pairs.iter().copied().filter(|&(a, b)| slot_moved(a) || slot_moved(b)).collect(),
            env_slots: self.full.env_slots.iter().copied().filter(|&s| slot_moved(s)).collect(),
        }
    }

    /// The environment checks split by whether a link moves with `joints`: (the moving
    /// links against the environment, the other links against it), no robot pairs. With
    /// [`Self::scope_moving`]'s robot pairs they cover the full scope but for the pairs of two
    /// links that do not move.
    pub fn environment_scopes_split(&self, model: &RobotModel, joints: &[JointId]) -> (CheckScope, CheckScope) {
        let moved = links_moved_by(model, joints);
        let (moving, fixed): (Vec<usize>, Vec<usize>) =
            self.full.env_slots.iter().copied().partition(|&s| moved[self.bodies.slot_links[s]]);
        (CheckScope { self_pairs: Vec::new(), env_slots: moving }, CheckScope { self_pairs: Vec::new(), env_slots: fixed })
    }

    /// The smallest distance, at `link_poses`, over the checked robot pairs of two links that
    /// do not move with `joints` (infinite when there are none, or when every such pair is
    /// allowed): while those links keep these poses, no margin below it can make such a
    /// pair collide.
    pub fn fixed_pair_clearance(&self, model: &RobotModel, joints: &[JointId], link_poses: &[Isometry3<f64>]) -> f64 {
        let moved = links_moved_by(model, joints);
        let slot_moved = |s: usize| moved[self.bodies.slot_links[s]];
        let fixed = CheckScope {
            self_pairs: self.full.self_pairs.iter().copied().filter(|&(a, b)| !slot_moved(a) && !slot_moved(b)).collect(),
            env_slots: Vec::new(),
        };
        let mut clearance = f64::INFINITY;
        let env = Environment::empty();
        let posed = self.posed_bodies(link_poses);
        self.visit(&fixed, &posed, &env, f64::INFINITY, &AllowedContacts::none(), Pass::AllDistances, |_, _, d| {
            clearance = clearance.min(d);
        });
        clearance
    }

    /// Every link against the environment, no robot pairs: for checks of configurations
    /// whose self-collision is already known.
    pub fn environment_scope(&self) -> CheckScope {
        CheckScope { self_pairs: Vec::new(), env_slots: self.full.env_slots.clone() }
    }

    /// Whether the configuration whose link poses are `link_poses` keeps `margin` from the
    /// environment and from itself (every pair of the full scope), `allowed` aside.
    /// Stops at the first pair found within the margin.
    pub fn is_free(&self, link_poses: &[Isometry3<f64>], env: &Environment, margin: f64, allowed: &AllowedContacts) -> bool {
        self.is_free_in(&self.full, link_poses, env, margin, allowed)
    }

    /// [`Self::is_free`] over the pairs of `scope` only.
    pub fn is_free_in(
        &self,
        scope: &CheckScope,
        link_poses: &[Isometry3<f64>],
        env: &Environment,
        margin: f64,
        allowed: &AllowedContacts,
    ) -> bool {
        self.is_free_posed(scope, &self.posed_bodies(link_poses), env, margin, allowed)
    }

    /// Every pair within `margin` and its distance (diagnostics): objects and table first, in
    /// link then body order, then robot pairs in link order.
    pub fn collisions(
        &self,
        link_poses: &[Isometry3<f64>],
        env: &Environment,
        margin: f64,
        allowed: &AllowedContacts,
    ) -> Vec<CollisionPair> {
        self.collisions_in(&self.full, link_poses, env, margin, allowed)
    }

    /// [`Self::collisions`] over the pairs of `scope` only.
    pub fn collisions_in(
        &self,
        scope: &CheckScope,
        link_poses: &[Isometry3<f64>],
        env: &Environment,
        margin: f64,
        allowed: &AllowedContacts,
    ) -> Vec<CollisionPair> {
        self.collisions_posed(scope, &self.posed_bodies(link_poses), env, margin, allowed)
    }

    /// The exact distance of every pair of the full scope not in `allowed` (for cross-checks
    /// and diagnostics; no broad phase, no early exit).
    pub fn distances(&self, link_poses: &[Isometry3<f64>], env: &Environment, allowed: &AllowedContacts) -> Vec<CollisionPair> {
        let mut out = Vec::new();
        let posed = self.posed_bodies(link_poses);
        self.visit(&self.full, &posed, env, f64::INFINITY, allowed, Pass::AllDistances, |a, b, d| {
            out.push(self.pair(env, a, b, d));
        });
        out
    }

    /// The pair of link `a` and body `b` at `distance`, with their names.
    pub fn pair(&self, env: &Environment, a: LinkId, b: BodyRef, distance: f64) -> CollisionPair {
        let b_name = match b {
            BodyRef::Link(l) => self.link_names[l].clone(),
            BodyRef::Env(e) => env.bodies[e].name.to_string(),
        };
        CollisionPair { a: BodyRef::Link(a), b, a_name: self.link_names[a].clone(), b_name, distance }
    }

    /// The bodies posed by the link poses of one configuration, for the `_posed` queries.
    pub fn posed_bodies(&self, link_poses: &[Isometry3<f64>]) -> PosedBodies {
        self.check_link_poses(link_poses);
        let mut posed = PosedBodies::default();
        self.bodies.pose(link_poses, &mut posed);
        posed
    }

    /// `base` (bodies posed at some configuration) with the bodies of the links marked in
    /// `moved` posed by `link_poses`: a query that moves a few links from a known posture
    /// poses those links' bodies only. Equal to [`Self::posed_bodies`]`(link_poses)` when
    /// the unmarked links have the same poses in both.
    pub fn reposed(&self, base: &PosedBodies, link_poses: &[Isometry3<f64>], moved: &[bool]) -> PosedBodies {
        self.check_link_poses(link_poses);
        let mut posed = base.clone();
        self.bodies.repose(link_poses, moved, &mut posed);
        posed
    }

    /// The environment bodies (objects and table) that `link`, placed at `link_pose`
    /// whatever the configuration, comes within `margin` of, `skip` left out: `hit(body,
    /// distance)` for each, in body order; no hit for a link without geometry.
    pub fn link_env_hits_at(&self, link: LinkId, link_pose: &Isometry3<f64>, env: &Environment, margin: f64, skip: Option<EnvBodyId>, mut hit: impl FnMut(EnvBodyId, f64)) {
        let Some(slot) = self.bodies.link_slots.get(link).copied().flatten() else { return };
        let posed = self.bodies.slot_posed_at(slot, link_pose);
        let near_objects = env.objects_aabb().is_some_and(|b| self.bodies.posed_slot_near_box(&posed, b, margin));
        // As in `visit`: the slot's box rejects far bodies before its bodies one by one.
        let bounds = self.bodies.posed_slot_aabb(&posed);
        for e in env.bodies_to_check(link, near_objects).filter(|&e| Some(e) != skip) {
            let body = &env.bodies[e];
            if aabb_aabb_gap(&bounds, &body.aabb) >= margin {
                continue;
            }
            if let Some(d) = self.bodies.posed_slot_env_within(&posed, body, margin) {
                hit(e, d);
            }
        }
    }

    /// How far the collision bodies of `link` reach from its frame's origin (0 without geometry).
    pub fn link_extent(&self, link: LinkId) -> f64 {
        self.bodies.link_slots.get(link).copied().flatten().map_or(0.0, |slot| self.bodies.slot_extent(slot))
    }

    /// [`Self::collisions_in`] with the bodies already posed.
    pub fn collisions_posed(
        &self,
        scope: &CheckScope,
        posed: &PosedBodies,
        env: &Environment,
        margin: f64,
        allowed: &AllowedContacts,
    ) -> Vec<CollisionPair> {
        let mut out = Vec::new();
        self.hits_posed(scope, posed, env, margin, allowed, |a, b, d| out.push(self.pair(env, a, b, d)));
        out
    }

    /// [`Self::collisions_posed`] without names: `hit(link, other, distance)` for each pair
    /// within `margin`, in the same order (a name costs an allocation, and callers that
    /// only sort contacts by what they touch need none).
    pub fn hits_posed(&self, scope: &CheckScope, posed: &PosedBodies, env: &Environment, margin: f64, allowed: &AllowedContacts, hit: impl FnMut(LinkId, BodyRef, f64)) {
        self.visit(scope, posed, env, margin, allowed, Pass::AllHits, hit);
    }

    /// [`Self::collisions`] without names, as [`Self::hits_posed`].
    pub fn hits(&self, link_poses: &[Isometry3<f64>], env: &Environment, margin: f64, allowed: &AllowedContacts, hit: impl FnMut(LinkId, BodyRef, f64)) {
        self.hits_posed(&self.full, &self.posed_bodies(link_poses), env, margin, allowed, hit);
    }

    /// [`Self::is_free_in`] with the bodies already posed.
    pub fn is_free_posed(&self, scope: &CheckScope, posed: &PosedBodies, env: &Environment, margin: f64, allowed: &AllowedContacts) -> bool {
        let mut free = true;
        self.visit(scope, posed, env, margin, allowed, Pass::FirstHit, |_, _, _| {
            free = false;
        });
        free
    }

    fn check_link_poses(&self, link_poses: &[Isometry3<f64>]) {
        assert_eq!(
            link_poses.len(),
            self.link_names.len(),
            "link poses: expected one per link ({}), got {}",
            self.link_names.len(),
            link_poses.len()
        );
    }

    /// Walks the pairs of `scope` with the bodies posed as `posed`, calling
    /// `hit(link, other, distance)` for each pair within `margin` (every pair for
    /// `AllDistances`); stops after the first for `FirstHit`.
    #[allow(clippy::too_many_arguments)]
    fn visit(
        &self,
        scope: &CheckScope,
        posed: &PosedBodies,
        env: &Environment,
        margin: f64,
        allowed: &AllowedContacts,
        pass: Pass,
        mut hit: impl FnMut(LinkId, BodyRef, f64),
    ) {
        let first = pass == Pass::FirstHit;
        for &slot in &scope.env_slots {
            let link = self.bodies.slot_links[slot];
            // Links clear of the box around all objects (most of the robot, most of the time)
            // skip the objects one by one.
            let near_objects = pass == Pass::AllDistances
                || env.objects_aabb().is_some_and(|b| self.bodies.slot_near_box(posed, slot, b, margin));
            // One box around the slot's bodies rejects most environment bodies with one test
            // (the same pairs the per-body tests would reject; see `RobotBodies::slot_aabb`).
            let bounds = self.bodies.slot_aabb(posed, slot);
            for e in env.bodies_to_check(link, near_objects) {
                let body = &env.bodies[e];
                if allowed.allows_env(link, e) {
                    continue;
                }
                let d = if pass == Pass::AllDistances {
                    Some(self.bodies.slot_env_distance(posed, slot, body))
                } else if aabb_aabb_gap(&bounds, &body.aabb) >= margin {
                    None
                } else {
                    self.bodies.slot_env_within(posed, slot, body, margin, first)
                };
                if let Some(d) = d {
                    hit(link, BodyRef::Env(e), d);
                    if first {
                        return;
                    }
                }
            }
        }
        // Whether the boxes around two slots' bodies are the margin apart, which rejects
        // every pair of their bodies the per-body tests would, with one test (see
        // `RobotBodies::slot_aabb`). Each slot's box is made when a pair first needs it (a
        // slot is in several pairs).
        let mut boxes: Vec<Option<Aabb>> = if scope.self_pairs.is_empty() { Vec::new() } else { vec![None; self.bodies.slot_links.len()] };
        let mut boxes_apart = |sa: usize, sb: usize| {
            let box_a = *boxes[sa].get_or_insert_with(|| self.bodies.slot_aabb(posed, sa));
            let box_b = *boxes[sb].get_or_insert_with(|| self.bodies.slot_aabb(posed, sb));
            aabb_aabb_gap(&box_a, &box_b) >= margin
        };
        for &(sa, sb) in &scope.self_pairs {
            let (a, b) = (self.bodies.slot_links[sa], self.bodies.slot_links[sb]);
            if allowed.allows_links(a, b) {
                continue;
            }
            let d = if pass == Pass::AllDistances {
                Some(self.bodies.slot_pair_distance(posed, sa, sb))
            } else if boxes_apart(sa, sb) {
                None
            } else {
                self.bodies.slot_pair_within(posed, sa, sb, margin, first)
            };
            if let Some(d) = d {
                hit(a, BodyRef::Link(b), d);
                if first {
                    return;
                }
            }
        }
    }
}

/// Checks that a configuration has one value per variable of `model`.
pub fn check_configuration(model: &RobotModel, q: &[f64]) -> Result<(), CollisionError> {
    if q.len() == model.variables.len() {
        Ok(())
    } else {
        Err(CollisionError::WrongLength { what: "joint values", expected: model.variables.len(), got: q.len() })
    }
}
