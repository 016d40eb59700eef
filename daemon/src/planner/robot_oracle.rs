//! The robot as the planning core sees it: inverse and forward kinematics, joint limits and
//! collision queries behind one trait, so that the core can be tested with a simple robot and
//! run with the URDF robot unchanged.

use std::sync::OnceLock;

use nalgebra::Isometry3;

use super::arm::Arm;
use super::arm_motion::FixedLinksMemo;
use super::collision::{Environment, PosedBodies};
use super::world::{Object, Table};

/// What a configuration is checked against: the table (when present), the objects of one
/// state of the world, and the objects the hands hold. The robot's own links are always
/// checked against each other.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleScene {
    /// The table, or none to check against the objects alone.
    pub table: Option<Table>,
    /// The objects, at their positions in this state.
    pub objects: Vec<Object>,
    /// The objects in the hands, each where its hand holds it: an obstacle of every link
    /// but the holding arm's (which holds it), reported as [`Obstacle::Held`].
    pub held: Vec<(Arm, Object)>,
}

impl ObstacleScene {
    /// The table and `objects`, nothing held.
    pub fn new(table: Option<Table>, objects: Vec<Object>) -> Self {
        Self { table, objects, held: Vec::new() }
    }
}

/// A scene made ready for many queries by [`RobotOracle::prepare`]: the scene and, for
/// robots with a collision model, its collision bodies, built once instead of per query.
#[derive(Debug, Clone)]
pub struct PreparedScene {
    /// The scene as given, for oracles that query it directly; none when the collision
    /// bodies stand for it (copying every object's labels per prepared scene cost more than
    /// moving one body).
    pub(crate) scene: Option<ObstacleScene>,
    /// Its collision bodies, when the oracle uses them.
    pub(crate) environment: Option<Environment>,
    /// The contacts of the links an arm's motion leaves at rest, filled on first use.
    pub(crate) fixed_links: FixedLinksMemo,
}

impl PreparedScene {
    /// A scene without prepared bodies: queries on it see `scene` itself.
    pub fn plain(scene: ObstacleScene) -> Self {
        Self { scene: Some(scene), environment: None, fixed_links: FixedLinksMemo::default() }
    }

    /// The scene as given. Panics for scenes prepared by an oracle that keeps only their
    /// collision bodies: such an oracle answers every query itself.
    pub fn scene(&self) -> &ObstacleScene {
        self.scene.as_ref().expect("a scene prepared with collision bodies is queried through its own oracle")
    }
}

/// A configuration made ready ([`PreparedConfig::plain`], posed on first use) for many collision queries:
/// for robots with a collision model, its bodies posed once (the planner checks each of its
/// configurations against several scenes).
#[derive(Debug, Clone)]
pub struct PreparedConfig {
    /// The configuration.
    pub q: Vec<f64>,
    /// The arm it moves alone from rest (by slot, right 0) and the robot's bodies posed at
    /// it, filled by the first query that needs them (many configurations are never checked:
    /// a sector's checks stop at its first configuration that is blocked whatever happens).
    pub(crate) posed: OnceLock<Option<(usize, PosedBodies)>>,
}

impl PartialEq for PreparedConfig {
    fn eq(&self, other: &Self) -> bool {
        self.q == other.q
    }
}

impl PreparedConfig {
    /// A configuration whose bodies are posed on first use.
    pub fn plain(q: Vec<f64>) -> Self {
        Self { q, posed: OnceLock::new() }
    }
}

/// What a robot link touched.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Obstacle {
    /// The table.
    Table,
    /// The object with this id.
    Object(String),
    /// Another link of the robot (self-collision), by link name.
    RobotLink(String),
    /// An object a hand holds, by id: the other arm must keep clear of it.
    Held(String),
}

/// One contact: a robot link closer than the margin to an obstacle.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Contact {
    /// The robot link, by name.
    pub link: String,
    /// The arm whose hand the link belongs to, when it is a hand link.
    pub hand_of: Option<Arm>,
    /// What it touched.
    pub obstacle: Obstacle,
}

impl Contact {
    /// Whether method.md allows this contact: the hand of `arm` touching object `object`.
    pub fn is_allowed_hand_touch(&self, arm: Arm, object: &str) -> bool {
        self.hand_of == Some(arm) && matches!(&self.obstacle, Obstacle::Object(id) if id == object)
    }
}

/// Contacts as the planner's summaries need them, without the names of [`Contact`] (a name is
/// an allocation, and the summaries are made from thousands of queries per plan): whether
/// something nothing can move is touched (the table, or another link of the robot), and
/// which objects of the scene, by index in its object list.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ContactIndices {
    /// Some link touches the table or another link (or an object the scene does not hold).
    pub table_or_robot: bool,
    /// The objects touched, by index in the scene's objects; one may be listed more than once.
    pub objects: Vec<usize>,
}

impl ContactIndices {
    /// The indices of `contacts`, whose objects are among `objects`.
    pub fn of(contacts: &[Contact], objects: &[Object]) -> Self {
        let mut out = Self::default();
        for contact in contacts {
            match &contact.obstacle {
                Obstacle::Object(id) => match objects.iter().position(|o| &o.id == id) {
                    Some(j) => out.objects.push(j),
                    None => out.table_or_robot = true,
                },
                Obstacle::Table | Obstacle::RobotLink(_) | Obstacle::Held(_) => out.table_or_robot = true,
            }
        }
        out
    }
}

/// A robot's kinematics and collision model. Every method is a pure function of its inputs
/// (an IK solver that samples must seed its generator from its inputs), so plans are
/// reproducible bit for bit. Shared by the threads of one search, hence `Sync`.
pub trait RobotOracle: Sync {
    /// Names of the configuration variables, in the order of `q` (`RobotModel::variables`).
    fn variable_names(&self) -> &[String];

    /// Both arms at rest, the torso at its posture.
    fn rest_configuration(&self) -> Vec<f64>;

    /// The variables (indices into `q`) that `arm`'s IK moves: where a holding arm's posture
    /// is read from. The default, none, leaves a holding arm at rest.
    fn arm_variables(&self, arm: Arm) -> Vec<usize> {
        let _ = arm;
        Vec::new()
    }

    /// This robot with `start` as the posture its plans start from (a holding arm where it
    /// stands), when it answers faster so: queries about configurations near `start` may
    /// have shortcuts that hold near rest only. The answers must be `self`'s. None, the
    /// default, keeps `self`, which answers right from any posture.
    fn starting_at(&self, start: &[f64]) -> Option<Box<dyn RobotOracle>> {
        let _ = start;
        None
    }

    /// A full configuration that puts `arm`'s TCP at `tcp`, changing only that arm's joints
    /// of `seed` (and the torso's when the robot lets IK move it), within joint limits; none
    /// when no solution is found.
    fn solve_ik(&self, arm: Arm, tcp: &Isometry3<f64>, seed: &[f64]) -> Option<Vec<f64>>;

    /// The world pose of `arm`'s TCP at configuration `q`.
    fn tcp_pose(&self, arm: Arm, q: &[f64]) -> Isometry3<f64>;

    /// Whether every variable of `q` is within its limits.
    fn within_limits(&self, q: &[f64]) -> bool;

    /// Every contact closer than `margin` of the robot at `q` with the scene and with itself,
    /// each (link, obstacle) pair once, sorted.
    fn collisions(&self, q: &[f64], scene: &ObstacleScene, margin: f64) -> Vec<Contact>;

    /// Whether `q` is free of contacts other than the hand of `allow`'s arm touching its
    /// object. Implementations may override this with an early exit.
    fn is_free(&self, q: &[f64], scene: &ObstacleScene, margin: f64, allow: Option<(Arm, &str)>) -> bool {
        self.collisions(q, scene, margin)
            .iter()
            .all(|c| allow.is_some_and(|(arm, object)| c.is_allowed_hand_touch(arm, object)))
    }

    /// Whether some robot link at `q` comes within `margin` of the table or an object of
    /// `scene`; self-collision is not checked (the caller knows it already).
    fn touches_scene(&self, q: &[f64], scene: &PreparedScene, margin: f64) -> bool {
        self.collisions_in(q, scene, margin, None).iter().any(|c| !matches!(c.obstacle, Obstacle::RobotLink(_)))
    }

    /// `scene` made ready for the `_in` queries below; the planner prepares each scene it
    /// checks many configurations against once.
    fn prepare(&self, scene: &ObstacleScene) -> PreparedScene {
        PreparedScene::plain(scene.clone())
    }

    /// `scene` with its object `index` replaced by `object`, prepared. Robots with collision
    /// bodies rebuild that one body instead of the whole scene.
    fn prepare_replacing(&self, scene: &PreparedScene, index: usize, object: &Object) -> PreparedScene {
        let mut replaced = scene.scene().clone();
        replaced.objects[index] = object.clone();
        self.prepare(&replaced)
    }

    /// [`RobotOracle::collisions`] against a prepared scene, without the contacts of the
    /// hand of `allow`'s arm with its object (which implementations need not compute).
    fn collisions_in(&self, q: &[f64], scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>) -> Vec<Contact> {
        let mut contacts = self.collisions(q, scene.scene(), margin);
        contacts.retain(|c| !allow.is_some_and(|(arm, object)| c.is_allowed_hand_touch(arm, object)));
        contacts
    }

    /// [`RobotOracle::collisions_in`] for a prepared configuration, except that contacts
    /// with the scene's objects at the indices `known` may be left out: a caller collecting
    /// which objects block a set of configurations has those already, and robots can skip
    /// their pairs.
    fn collisions_prepared_except(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>, known: &[usize]) -> Vec<Contact> {
        let _ = known;
        self.collisions_in(&config.q, scene, margin, allow)
    }

    /// [`RobotOracle::collisions_prepared_except`] as [`ContactIndices`], the object the
    /// hand of `allow`'s arm may touch given by its index in the scene.
    fn contact_indices_prepared_except(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64, allow: Option<(Arm, usize)>, known: &[usize]) -> ContactIndices {
        let objects = &scene.scene().objects;
        let allow = allow.map(|(arm, j)| (arm, objects[j].id.as_str()));
        ContactIndices::of(&self.collisions_prepared_except(config, scene, margin, allow, known), objects)
    }

    /// [`RobotOracle::touches_scene`] for a prepared configuration.
    fn touches_scene_prepared(&self, config: &PreparedConfig, scene: &PreparedScene, margin: f64) -> bool {
        self.touches_scene(&config.q, scene, margin)
    }

    /// Contacts that every IK solution for `arm`'s TCP at `tcp` has, whatever its joint
    /// angles: those of the arm's hand, which hangs rigidly from the TCP, with the table and
    /// the objects of `scene`, found with `margin` narrowed by how far the IK's tolerance lets
    /// the hand stray from `tcp`. Contacts with the object `allow` names (the one the hand
    /// may touch there) are left out. None when the robot cannot tell, which is the default:
    /// the planner then learns the contacts from the configurations alone.
    ///
    /// Why: in clutter the hand at a pre-grasp pose often stands in a neighbour, and this
    /// proves the approach blocked without solving IK for it.
    fn hand_contacts_at(&self, arm: Arm, tcp: &Isometry3<f64>, scene: &PreparedScene, margin: f64, allow: Option<&str>) -> Option<Vec<Contact>> {
        let _ = (arm, tcp, scene, margin, allow);
        None
    }

    /// [`RobotOracle::hand_contacts_at`] as [`ContactIndices`], the object `allow` given by
    /// its index in the scene.
    fn hand_contact_indices_at(&self, arm: Arm, tcp: &Isometry3<f64>, scene: &PreparedScene, margin: f64, allow: Option<usize>) -> Option<ContactIndices> {
        let allow = allow.map(|j| scene.scene().objects[j].id.as_str());
        let contacts = self.hand_contacts_at(arm, tcp, scene, margin, allow)?;
        Some(ContactIndices::of(&contacts, &scene.scene().objects))
    }

    /// [`RobotOracle::is_free`] against a prepared scene.
    fn is_free_in(&self, q: &[f64], scene: &PreparedScene, margin: f64, allow: Option<(Arm, &str)>) -> bool {
        self.is_free(q, scene.scene(), margin, allow)
    }
}
