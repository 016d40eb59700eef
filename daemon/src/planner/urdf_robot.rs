//! The URDF robot behind [`RobotOracle`]: the robot model, the arms' IK chains and the
//! collision model, put together for the planning core.
//!
//! IK is seeded: each solve draws its random restarts from a `ChaCha8Rng` seeded by a hash
//! of (arm, target pose, seed configuration), so the same question always gets the same
//! answer, whatever was asked before. The null-space pull goes to the arm's preferred
//! posture.

use nalgebra::Isometry3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

use super::arm::Arm;
use super::arm_motion::{ArmMotion, FixedLinksMemo};
use super::collision::{AllowedContacts, BodyRef, CheckScope, CollisionError, CollisionPair, CollisionParams, EnvBodyId, EnvObject, Environment, PosedBodies, RobotCollisionModel, TableBox};
use super::kinematics::{Chain, IkOutcome, IkParams, IkSolver, KinematicsError, SphericalArm};
use super::robot_model::{LinkId, RobotModel, RobotModelError};
use super::robot_oracle::{Contact, ContactIndices, Obstacle, ObstacleScene, PreparedConfig, PreparedScene, RobotOracle};
use super::robot_spec::RobotSpec;
use super::world::{Object, Table};

/// Why the URDF robot could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum UrdfRobotError {
    /// The URDF is not a usable robot model.
    #[error(transparent)]
    Model(#[from] RobotModelError),
    /// The spec's chains or postures do not fit the model.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The collision model could not be built.
    #[error(transparent)]
    Collision(#[from] CollisionError),
    /// A hand link of the spec is not in the URDF.
    #[error("{arm} hand link {link:?} is not in the URDF")]
    UnknownHandLink {
        /// The arm.
        arm: Arm,
        /// The link named.
        link: String,
    },
}

/// The robot of a URDF with its spec, ready to answer the planner.
#[derive(Debug, Clone)]
pub struct UrdfRobot {
    model: RobotModel,
    chains: [Chain; 2],
    preferred: [Vec<f64>; 2],
    hand_links: [Vec<LinkId>; 2],
    ik: IkSolver,
    collision: RobotCollisionModel,
    rest: Vec<f64>,
    /// Link poses at rest: a query that moves one arm recomputes that arm's links only.
    rest_poses: Vec<Isometry3<f64>>,
    names: Vec<String>,
    reach: [Option<ReachBound>; 2],
    environment_scope: CheckScope,
    /// Per arm: the checks of that arm moving alone from rest, split into moving and fixed links.
    motions: [ArmMotion; 2],
    /// Per arm: the S-R-S geometry of its chain with the torso at rest (none for other arms).
    spherical: [Option<SphericalArm>; 2],
    /// The collision bodies posed at rest: a query that moves one arm re-poses that arm's.
    rest_posed: PosedBodies,
    /// Per arm: its hand, when it hangs rigidly from the TCP.
    rigid_hands: [Option<RigidHand>; 2],
}

/// An arm's hand links fixed to its TCP frame: their poses follow from a TCP pose alone.
#[derive(Debug, Clone, PartialEq)]
struct RigidHand {
    /// Each hand link and its pose in the TCP frame.
    links: Vec<(LinkId, Isometry3<f64>)>,
    /// How far a point of the hand can be from where a TCP pose puts it when IK reaches
    /// that pose within its tolerances: position tolerance + orientation tolerance times
    /// the hand's reach from the TCP, and a micrometre for the distance computations.
    slack: f64,
}

/// The hand of an arm as a [`RigidHand`]: none when a hand link and the TCP are not joined
/// by fixed joints only, or the chain's base is not the world frame (the TCP poses the
/// planner asks for are world poses).
fn rigid_hand(model: &RobotModel, collision: &RobotCollisionModel, rest_poses: &[Isometry3<f64>], base: &str, tip: &str, hand: &[LinkId], ik: &IkParams) -> Option<RigidHand> {
    use super::robot_model::JointMotion;
    let base = model.link_id(base)?;
    let tcp = model.link_id(tip)?;
    if rest_poses[base] != Isometry3::identity() || hand.is_empty() {
        return None;
    }
    let fixed_path = |from: LinkId, to: LinkId| {
        model.path_down(from, to).is_some_and(|path| {
            path[1..].iter().all(|&l| model.links[l].parent_joint.is_some_and(|j| matches!(model.joints[j].motion, JointMotion::Fixed)))
        })
    };
    let mut links = Vec::with_capacity(hand.len());
    let mut reach: f64 = 0.0;
    for &link in hand {
        if !fixed_path(link, tcp) && !fixed_path(tcp, link) {
            return None;
        }
        let offset = rest_poses[tcp].inverse() * rest_poses[link];
        reach = reach.max(offset.translation.vector.norm() + collision.link_extent(link));
        links.push((link, offset));
    }
    Some(RigidHand { links, slack: ik.position_tolerance + ik.orientation_tolerance * reach + 1e-6 })
}

/// A necessary condition for IK, checked before the solver runs: the tip can be no farther
/// from the chain's first moving joint than the sum of the joint offsets after it (each joint
/// only rotates about its own origin). Unreachable targets then cost a subtraction instead of
/// every restart of the solver.
#[derive(Debug, Clone, PartialEq)]
struct ReachBound {
    /// The parent link of the chain's first moving joint.
    pivot_parent: LinkId,
    /// That joint's origin in its parent link.
    pivot_origin: Isometry3<f64>,
    /// Sum of the translation lengths of every joint after it down to the tip.
    length: f64,
}

fn reach_bound(model: &RobotModel, chain: &Chain, base: &str, tip: &str) -> Option<ReachBound> {
    use super::robot_model::{JointKind, JointMotion};
    let path = model.path_down(model.link_id(base)?, model.link_id(tip)?)?;
    let joints: Vec<usize> = path[1..].iter().filter_map(|&l| model.links[l].parent_joint).collect();
    let first = joints.iter().position(|&j| matches!(model.joints[j].motion, JointMotion::Variable(v) if chain.variables().contains(&v)))?;
    if joints[first..].iter().any(|&j| model.joints[j].kind == JointKind::Prismatic) {
        return None;
    }
    let pivot = &model.joints[joints[first]];
    let length = joints[first + 1..].iter().map(|&j| model.joints[j].origin.translation.vector.norm()).sum();
    Some(ReachBound { pivot_parent: pivot.parent, pivot_origin: pivot.origin, length })
}

fn slot(arm: Arm) -> usize {
    match arm {
        Arm::Right => 0,
        Arm::Left => 1,
    }
}

/// FNV-1a over the bits of the inputs: the IK seed of one question.
fn question_seed(arm: Arm, tcp: &Isometry3<f64>, seed: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: u64| {
        for b in v.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(slot(arm) as u64);
    let t = tcp.translation.vector;
    let r = tcp.rotation.coords;
    for v in [t.x, t.y, t.z, r.x, r.y, r.z, r.w].iter().chain(seed) {
        eat(v.to_bits());
    }
    h
}

fn env_object(o: &Object) -> EnvObject {
    EnvObject { id: o.id.clone(), shape: o.shape, position: o.position }
}

fn table_box(t: &Table) -> TableBox {
    *t
}

impl UrdfRobot {
    /// Loads `urdf`, builds both arms' chains from `spec`, the IK solver and the collision
    /// model.
    pub fn new(urdf: &str, spec: &RobotSpec, ik: IkParams, collision: &CollisionParams) -> Result<Self, UrdfRobotError> {
        let model = RobotModel::from_urdf_str(urdf)?;
        let chains = [spec.chain(&model, Arm::Right)?, spec.chain(&model, Arm::Left)?];
        let preferred = [spec.preferred_configuration(&model, Arm::Right)?, spec.preferred_configuration(&model, Arm::Left)?];
        let mut hand_links = [Vec::new(), Vec::new()];
        for arm in Arm::BOTH {
            for link in &spec.arm(arm).hand_links {
                let id = model.link_id(link).ok_or_else(|| UrdfRobotError::UnknownHandLink { arm, link: link.clone() })?;
                hand_links[slot(arm)].push(id);
            }
        }
        let collision = RobotCollisionModel::from_params(&model, collision)?;
        let rest = spec.rest_configuration(&model)?;
        let names = model.variables.iter().map(|v| v.name.clone()).collect();
        let reach = [Arm::Right, Arm::Left].map(|arm| {
            let a = spec.arm(arm);
            reach_bound(&model, &chains[slot(arm)], &a.base_link, &a.tip_link)
        });
        let rest_poses = model.link_poses(&rest);
        let environment_scope = collision.environment_scope();
        let motions = [Arm::Right, Arm::Left].map(|arm| ArmMotion::new(&model, &collision, chains[slot(arm)].variables(), &rest_poses));
        let spherical = [Arm::Right, Arm::Left].map(|arm| SphericalArm::of(&chains[slot(arm)], &rest));
        let rest_posed = collision.posed_bodies(&rest_poses);
        let rigid_hands = [Arm::Right, Arm::Left].map(|arm| {
            let a = spec.arm(arm);
            rigid_hand(&model, &collision, &rest_poses, &a.base_link, &a.tip_link, &hand_links[slot(arm)], &ik)
        });
        Ok(Self {
            model,
            chains,
            preferred,
            hand_links,
            ik: IkSolver::new(ik),
            collision,
            rest,
            rest_poses,
            names,
            reach,
            environment_scope,
            motions,
            spherical,
            rest_posed,
            rigid_hands,
        })
    }

    /// This robot with `start` as its rest posture, for a plan made while an arm holds an
    /// object and stands where its grasp left it: the answers are the same as `self`'s, and
    /// configurations that move the other arm alone from `start` keep the shortcuts of one arm
    /// moving from rest (the still links' contacts memoised, one arm re-posed). None when
    /// `start` has the wrong length or moves anything but the arms' joints (the torso's
    /// posture fixes the arms' S-R-S geometry and reach).
    pub fn resting_at(&self, start: &[f64]) -> Option<Self> {
        if start.len() != self.rest.len() {
            return None;
        }
        let in_an_arm = |v: usize| self.chains.iter().any(|c| c.variables().contains(&v));
        if (0..start.len()).any(|v| !in_an_arm(v) && start[v].to_bits() != self.rest[v].to_bits()) {
            return None;
        }
        let rest_poses = self.model.link_poses(start);
        let motions = Arm::BOTH.map(|arm| ArmMotion::new(&self.model, &self.collision, self.chains[slot(arm)].variables(), &rest_poses));
        let rest_posed = self.collision.posed_bodies(&rest_poses);
        Some(Self { rest: start.to_vec(), rest_poses, motions, rest_posed, ..self.clone() })
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// How far [`RobotOracle::hand_contacts_at`] narrows the margin for `arm`: none when the
    /// arm's hand does not hang rigidly from its TCP.
    pub fn hand_slack(&self, arm: Arm) -> Option<f64> {
        self.rigid_hands[slot(arm)].as_ref().map(|h| h.slack)
    }

    fn link_poses(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        self.model.link_poses_near(q, &self.rest, &self.rest_poses)
    }

    /// The arm whose hand `link` belongs to, if any.
    fn hand_of(&self, link: LinkId) -> Option<Arm> {
        Arm::BOTH.into_iter().find(|&a| self.hand_links[slot(a)].contains(&link))
    }

    /// The oracle's contacts of the collision model's pairs: sorted, each once.
    fn contacts_of(&self, pairs: Vec<CollisionPair>, env: &Environment) -> Vec<Contact> {
        let mut contacts: Vec<Contact> = pairs
            .into_iter()
            .filter_map(|pair| {
                let BodyRef::Link(a) = pair.a else { return None };
                let obstacle = match pair.b {
                    BodyRef::Link(_) => Obstacle::RobotLink(pair.b_name),
                    BodyRef::Env(id) if Some(id) == env.table() => Obstacle::Table,
                    BodyRef::Env(id) if env.is_held(id) => Obstacle::Held(pair.b_name),
                    BodyRef::Env(_) => Obstacle::Object(pair.b_name),
                };
                let hand = if matches!(obstacle, Obstacle::Object(_)) { self.hand_of(a) } else { None };
                Some(Contact { link: pair.a_name, hand_of: hand, obstacle })
            })
            .collect();
        contacts.sort();
        contacts.dedup();
        contacts
    }

    /// The prepared scene's bodies, built here when it has none.
    fn environment_of<'s>(&self, scene: &'s PreparedScene) -> std::borrow::Cow<'s, Environment> {
        match &scene.environment {
            Some(env) => std::borrow::Cow::Borrowed(env),
            None => std::borrow::Cow::Owned(self.environment(scene.scene())),
        }
    }

    fn environment(&self, scene: &ObstacleScene) -> Environment {
        let objects: Vec<EnvObject> = scene.objects.iter().map(env_object).collect();
        let held: Vec<(EnvObject, Vec<LinkId>)> = scene.held.iter().map(|(arm, o)| (env_object(o), self.holding_links(*arm))).collect();
        // The planner's worlds are validated, so the collision module accepts them.
        Environment::holding(scene.table.as_ref().map(table_box), &objects, &held).expect("validated worlds make valid environments")
    }

    /// The links that hold what `arm`'s hand holds: every link the arm's joints move (the
    /// arm's own and the hand's), which may touch the object they carry.
    fn holding_links(&self, arm: Arm) -> Vec<LinkId> {
        let moved = &self.motions[slot(arm)].moved_links;
        (0..moved.len()).filter(|&l| moved[l]).collect()
    }
}

impl RobotOracle for UrdfRobot {
    fn variable_names(&self) -> &[String] {
        &self.names
    }

    fn rest_configuration(&self) -> Vec<f64> {
        self.rest.clone()
    }

    fn arm_variables(&self, arm: Arm) -> Vec<usize> {
        self.chains[slot(arm)].variables().to_vec()
    }

    fn starting_at(&self, start: &[f64]) -> Option<Box<dyn RobotOracle>> {
        self.resting_at(start).map(|robot| Box::new(robot) as Box<dyn RobotOracle>)
    }

    fn solve_ik(&self, arm: Arm, tcp: &Isometry3<f64>, seed: &[f64]) -> Option<Vec<f64>> {
        if seed.len() != self.model.variables.len() {
            return None;
        }
        let chain = &self.chains[slot(arm)];
        // What is known of the robot at rest holds while every variable outside the chain is
        // at rest (bit for bit).
        let at_rest = self.motions[slot(arm)].moves_alone(seed, &self.rest);
        if let Some(bound) = &self.reach[slot(arm)] {
            let pivot = if at_rest { self.rest_poses[bound.pivot_parent] } else { self.model.link_pose(seed, bound.pivot_parent) };
            let pivot = pivot * bound.pivot_origin;
            if (tcp.translation.vector - pivot.translation.vector).norm() > bound.length + 1e-9 {
                return None;
            }
        }
        let geometry = self.spherical[slot(arm)].as_ref().filter(|_| at_rest);
        if let Some(g) = geometry {
            // A second necessary condition, as the reach bound: no elbow angle gives the
            // wrist centre its distance from the shoulder. The solver would try its seed,
            // then sweep, to find the same.
            if self.ik.params().free_joint_samples > 0 && !g.reaches_wrist(tcp) {
                return None;
            }
        }
        let mut rng = ChaCha8Rng::seed_from_u64(question_seed(arm, tcp, seed));
        match self.ik.solve_with(chain, geometry, tcp, seed, Some(&self.preferred[slot(arm)]), &mut rng) {
            Ok(IkOutcome::Solved(s)) => Some(s.q),
            Ok(IkOutcome::NotReachable(_)) | Err(_) => None,
        }
    }

    fn tcp_pose(&self, arm: Arm, q: &[f64]) -> Isometry3<f64> {
        self.chains[slot(arm)].tip_pose(q)
    }

    fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.model.variables.len()
            && self.model.variables.iter().zip(q).all(|(v, x)| x.is_finite() && *x >= v.limits[0] - 1e-12 && *x <= v.limits[1] + 1e-12)
    }

    fn collisions(&self, q: &[f64], scene: &ObstacleScene, margin: f64) -> Vec<Contact> {
        self.collisions_with(q, &self.environment(scene), margin)
    }

    fn is_free(&self, q: &[f64], scene: &ObstacleScene, margin: f64, allow: Option<(Arm, &str)>) -> bool {
        self.is_free_with(q, &self.environment(scene), margin, allow)
    }

    fn prepare(&self, scene: &ObstacleScene) -> PreparedScene {
        PreparedScene { scene: None, environment: Some(self.environment(scene)), fixed_links: FixedLinksMemo::default() }
    }

    fn prepare_replacing(&self, scene: &PreparedScene, index: usize, object: &Object) -> PreparedScene {
        let mut environment = self.environment_of(scene).into_owned();
        // The planner's objects are validated, and the new one keeps its id.
        environment.replace_object(index, &env_object(object)).expect("validated objects replace validly");
        PreparedScene { scene: None, environment: Some(environment), fixed_links: FixedLinksMemo::default() }
    }

    fn collisions_in(&self, q: &[f64], scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>) -> Vec<Contact> {
        self.collisions_prepared_except(&PreparedConfig::plain(q.to_vec()), scene, margin, allow, &[])
    }

    fn collisions_prepared_except(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>, known: &[usize]) -> Vec<Contact> {
        let env = &*self.environment_of(scene);
        let allowed = self.allowed_except(env, allow.and_then(|(arm, id)| Some((arm, env.object(id)?))), known);
        let mut pairs = Vec::new();
        self.visit_contacts(config, env, &scene.fixed_links, margin, &allowed, |a, b, d| pairs.push(self.collision.pair(env, a, b, d)));
        let mut contacts = self.contacts_of(pairs, env);
        if let Some((arm, object)) = allow {
            contacts.retain(|c| !c.is_allowed_hand_touch(arm, object));
        }
        contacts
    }

    fn contact_indices_prepared_except(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64, allow: Option<(Arm, usize)>, known: &[usize]) -> ContactIndices {
        let env = &*self.environment_of(scene);
        // Objects are the environment's first bodies, in the scene's order.
        let allow = allow.filter(|&(_, j)| env.is_object(j));
        let allowed = self.allowed_except(env, allow, known);
        let mut out = ContactIndices::default();
        self.visit_contacts(config, env, &scene.fixed_links, margin, &allowed, |link, other, _| match other {
            BodyRef::Env(e) if env.is_object(e) => {
                if !allow.is_some_and(|(arm, j)| j == e && self.hand_of(link) == Some(arm)) {
                    out.objects.push(e);
                }
            }
            BodyRef::Env(_) | BodyRef::Link(_) => out.table_or_robot = true,
        });
        out
    }

    fn touches_scene(&self, q: &[f64], scene: &PreparedScene, margin: f64) -> bool {
        self.touches_scene_prepared(&PreparedConfig::plain(q.to_vec()), scene, margin)
    }

    fn touches_scene_prepared(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64) -> bool {
        let q = &config.q;
        let env = &*self.environment_of(scene);
        let none = AllowedContacts::none();
        let Some((a, motion)) = self.moving_arm(q, margin) else {
            return !self.collision.is_free_in(&self.environment_scope, &self.link_poses(q), env, margin, &none);
        };
        scene.fixed_links.touching(a, margin, || !self.collision.is_free_posed(&motion.fixed_env, &self.rest_posed, env, margin, &none))
            || !self.collision.is_free_posed(&motion.moving_env, &self.posed_of(config, a, motion), env, margin, &none)
    }

    fn is_free_in(&self, q: &[f64], scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>) -> bool {
        self.is_free_with(q, &self.environment_of(scene), margin, allow)
    }

    /// The hand's bodies posed from `tcp` and checked with `margin` less the hand's slack
    /// (see `UrdfRobot::hand_hits`).
    fn hand_contacts_at(&self, arm: Arm, tcp: &Isometry3<f64>, scene: &PreparedScene, margin: f64, allow: Option<&str>) -> Option<Vec<Contact>> {
        let env = &*self.environment_of(scene);
        let mut pairs = Vec::new();
        self.hand_hits(arm, tcp, env, margin, allow.and_then(|id| env.object(id)), |link, e, d| pairs.push(self.collision.pair(env, link, BodyRef::Env(e), d)))?;
        Some(self.contacts_of(pairs, env))
    }

    fn hand_contact_indices_at(&self, arm: Arm, tcp: &Isometry3<f64>, scene: &PreparedScene, margin: f64, allow: Option<usize>) -> Option<ContactIndices> {
        let env = &*self.environment_of(scene);
        let mut out = ContactIndices::default();
        self.hand_hits(arm, tcp, env, margin, allow.filter(|&j| env.is_object(j)), |_, e, _| {
            if env.is_object(e) {
                out.objects.push(e);
            } else {
                out.table_or_robot = true;
            }
        })?;
        Some(out)
    }
}

impl UrdfRobot {
    /// The arm (slot and split) that `q` moves alone from rest, when the split's shortcut
    /// holds at `margin`; none for configurations that move anything else.
    fn moving_arm(&self, q: &[f64], margin: f64) -> Option<(usize, &ArmMotion)> {
        if q.len() != self.rest.len() {
            return None;
        }
        self.motions.iter().enumerate().find(|(_, m)| m.covers_margin(margin) && m.moves_alone(q, &self.rest))
    }

    /// The bodies posed at `config`, which moves arm `a` (`motion`) alone: posed once per
    /// prepared configuration.
    fn posed_of<'c>(&self, config: &'c PreparedConfig, a: usize, motion: &ArmMotion) -> std::borrow::Cow<'c, PosedBodies> {
        match config.posed.get_or_init(|| Some((a, self.posed_moving(motion, &config.q)))) {
            Some((arm, posed)) if *arm == a => std::borrow::Cow::Borrowed(posed),
            _ => std::borrow::Cow::Owned(self.posed_moving(motion, &config.q)),
        }
    }

    /// The bodies posed at `q`, which moves `motion`'s arm alone: the rest posture's, with
    /// the arm's links recomputed (the same poses as from every link, bit for bit).
    fn posed_moving(&self, motion: &ArmMotion, q: &[f64]) -> PosedBodies {
        let poses = self.model.link_poses_moving(q, &self.rest_poses, &motion.joints);
        self.collision.reposed(&self.rest_posed, &poses, &motion.moved_links)
    }

    /// The pairs of `config` within `margin` of `env` (whose fixed-link memo is `fixed`) and
    /// of the robot itself, `allowed` aside, to `hit(link, other, distance)`. With one arm
    /// moving from rest: its links' pairs, then the memo's pairs of the links at rest (which
    /// hold every contact of theirs: `allowed` does not filter them); otherwise every pair.
    fn visit_contacts(&self, config: &PreparedConfig, env: &Environment, fixed: &FixedLinksMemo, margin: f64, allowed: &AllowedContacts, mut hit: impl FnMut(LinkId, BodyRef, f64)) {
        let q = &config.q;
        let Some((a, motion)) = self.moving_arm(q, margin) else {
            self.collision.hits(&self.link_poses(q), env, margin, allowed, hit);
            return;
        };
        self.collision.hits_posed(&motion.moving, &self.posed_of(config, a, motion), env, margin, allowed, &mut hit);
        let pairs = fixed.contacts(a, margin, || {
            self.collision.collisions_posed(&motion.fixed_env, &self.rest_posed, env, margin, &AllowedContacts::none())
        });
        for pair in pairs.iter() {
            if let BodyRef::Link(link) = pair.a {
                hit(link, pair.b, pair.distance);
            }
        }
    }

    /// The environment bodies the hand of `arm` comes within `margin` of with its TCP at
    /// `tcp`, whatever the configuration, `skip` aside, to `hit(link, body, distance)`: found
    /// with the margin narrowed by the hand's slack (a contact found so is within `margin`
    /// at every configuration IK returns for `tcp`: each point of the hand moves by less
    /// than the slack, and distances change by no more than the points move). None when the
    /// hand does not hang rigidly from the TCP; no hit when the slack leaves no margin.
    fn hand_hits(&self, arm: Arm, tcp: &Isometry3<f64>, env: &Environment, margin: f64, skip: Option<EnvBodyId>, mut hit: impl FnMut(LinkId, EnvBodyId, f64)) -> Option<()> {
        let hand = self.rigid_hands[slot(arm)].as_ref()?;
        let narrowed = margin - hand.slack;
        if narrowed.is_nan() || narrowed <= 0.0 {
            return Some(());
        }
        for (link, offset) in &hand.links {
            self.collision.link_env_hits_at(*link, &(tcp * offset), env, narrowed, skip, |e, d| hit(*link, e, d));
        }
        Some(())
    }

    /// The contacts a query leaves out: the hand of `allow`'s arm with its object (by
    /// body), and every pair with the objects `known` (by index, which is their body's).
    fn allowed_except(&self, env: &Environment, allow: Option<(Arm, EnvBodyId)>, known: &[usize]) -> AllowedContacts {
        let mut allowed = AllowedContacts::none();
        if let Some((arm, body)) = allow {
            allowed.allow_links_env(&self.hand_links[slot(arm)], body);
        }
        for &j in known.iter().filter(|&&j| env.is_object(j)) {
            allowed.allow_body(j);
        }
        allowed
    }

    fn collisions_with(&self, q: &[f64], env: &Environment, margin: f64) -> Vec<Contact> {
        let pairs = self.collision.collisions(&self.link_poses(q), env, margin, &AllowedContacts::none());
        self.contacts_of(pairs, env)
    }

    fn is_free_with(&self, q: &[f64], env: &Environment, margin: f64, allow: Option<(Arm, &str)>) -> bool {
        self.collision.is_free(&self.link_poses(q), env, margin, &self.allowed_hand_touch(env, allow))
    }

    /// The contacts method.md allows: the hand of `allow`'s arm with its object.
    fn allowed_hand_touch(&self, env: &Environment, allow: Option<(Arm, &str)>) -> AllowedContacts {
        self.allowed_except(env, allow.and_then(|(arm, id)| Some((arm, env.object(id)?))), &[])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    const ARM: &str = r#"<robot name="r">
      <link name="world"/><link name="a"/><link name="b"/><link name="tip"/>
      <joint name="j1" type="revolute"><parent link="world"/><child link="a"/>
        <origin xyz="0 0 1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="0.4 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="t" type="fixed"><parent link="b"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
    </robot>"#;

    #[test]
    fn reach_bound_sums_the_offsets_after_the_first_moving_joint() {
        let model = RobotModel::from_urdf_str(ARM).unwrap();
        let chain = Chain::new(&model, "world", "tip", &[] as &[&str]).unwrap();
        let bound = reach_bound(&model, &chain, "world", "tip").unwrap();
        assert!((bound.length - 0.7).abs() < 1e-12);
        assert_eq!(bound.pivot_origin.translation.vector.z, 1.0);
    }

    #[test]
    fn question_seeds_depend_on_every_input() {
        let pose = Isometry3::from_parts(Translation3::new(0.5, -0.2, 0.1), UnitQuaternion::identity());
        let a = question_seed(Arm::Right, &pose, &[0.0, 1.0]);
        assert_eq!(a, question_seed(Arm::Right, &pose, &[0.0, 1.0]));
        assert_ne!(a, question_seed(Arm::Left, &pose, &[0.0, 1.0]));
        assert_ne!(a, question_seed(Arm::Right, &pose, &[0.0, 1.0 + 1e-12]));
    }
}
