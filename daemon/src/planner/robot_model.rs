//! A robot model loaded from URDF: the kinematic tree, its joint variables and the collision
//! geometry of every link, and the forward kinematics of the whole tree.
//!
//! Parsing is `urdf-rs`'s; this module turns its document into an indexed tree that the
//! kinematics and collision code can walk without string look-ups. Joints are kept in
//! topological order (every joint after the joint of its parent link), so one pass over them
//! computes every link's world pose.
//!
//! The configuration vector `q` of the whole robot holds one value per *variable*: every
//! revolute, continuous or prismatic joint that is not a mimic joint, in URDF document order.
//! Mimic joints follow their leader as `multiplier * q_leader + offset` (chains of mimics are
//! resolved to the first leader).

use std::collections::{HashMap, VecDeque};

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use thiserror::Error;

/// Index of a link in [`RobotModel::links`].
pub type LinkId = usize;
/// Index of a joint in [`RobotModel::joints`].
pub type JointId = usize;

/// Why a URDF could not be turned into a model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RobotModelError {
    /// The text is not a URDF document urdf-rs can read.
    #[error("malformed URDF: {message}")]
    Malformed {
        /// urdf-rs's explanation.
        message: String,
    },
    /// Two links or two joints share a name.
    #[error("URDF has two {kind}s named {name:?}")]
    DuplicateName {
        /// "link" or "joint".
        kind: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A joint names a link that does not exist.
    #[error("joint {joint:?} names unknown {role} link {link:?}")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// "parent" or "child".
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// A link is the child of more than one joint.
    #[error("link {link:?} is the child of two joints ({first:?} and {second:?}); a URDF is a tree")]
    TwoParents {
        /// The link.
        link: String,
        /// One parent joint.
        first: String,
        /// The other.
        second: String,
    },
    /// No link, or more than one, lacks a parent joint; or a cycle leaves links unreachable.
    #[error("URDF is not a single tree: {detail}")]
    NotATree {
        /// What is wrong (roots found, links on a loop).
        detail: String,
    },
    /// A joint type this planner cannot use.
    #[error("joint {joint:?} has type {kind}, which is not supported (fixed, revolute, continuous and prismatic are)")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A zero or non-finite joint axis.
    #[error("joint {joint:?} has an unusable axis {axis:?}")]
    BadAxis {
        /// The joint.
        joint: String,
        /// The axis given.
        axis: [f64; 3],
    },
    /// Lower limit above upper, or a NaN.
    #[error("joint {joint:?} has limits lower {lower} > upper {upper} or not numbers")]
    BadLimits {
        /// The joint.
        joint: String,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A mimic joint follows a joint that does not exist or cannot move.
    #[error("mimic joint {joint:?} follows {leader:?}, which is not a movable joint of this URDF")]
    BadMimic {
        /// The mimic joint.
        joint: String,
        /// The joint it names.
        leader: String,
    },
    /// Mimic joints that follow each other in a circle.
    #[error("mimic joints form a cycle through {joint:?}")]
    MimicCycle {
        /// A joint on the cycle.
        joint: String,
    },
    /// A non-finite number or non-positive size in an origin or a geometry.
    #[error("{element} has a non-finite or non-positive number: {detail}")]
    BadNumber {
        /// Where ("link hand collision 0", "joint j1 origin").
        element: String,
        /// What.
        detail: String,
    },
}

/// The joint types the planner handles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rigid.
    Fixed,
    /// Rotation about the axis within limits.
    Revolute,
    /// Rotation about the axis without limits.
    Continuous,
    /// Translation along the axis within limits.
    Prismatic,
}

/// How a joint's value is obtained from the configuration vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointMotion {
    /// A fixed joint: no value.
    Fixed,
    /// An independent variable: `q[index]`.
    Variable(usize),
    /// A mimic joint: `multiplier * q[variable] + offset`.
    Mimic {
        /// Index of the leading variable.
        variable: usize,
        /// Gain on the leader.
        multiplier: f64,
        /// Offset added, radians or metres.
        offset: f64,
    },
}

/// `rotation * axis`, bit for bit as nalgebra computes it (v + w t + u x t with t = 2 u x v).
/// For the +z axis, about which URDF joints usually turn, the products with its zero
/// components are left out: adding a product that is exactly zero changes no sum but the
/// sign of a zero.
#[inline(always)]
pub(crate) fn rotated_axis(rotation: &UnitQuaternion<f64>, axis: &Vector3<f64>) -> Vector3<f64> {
    if *axis != Vector3::z() {
        return rotation * axis;
    }
    let (ux, uy, uz, w) = (rotation.i, rotation.j, rotation.k, rotation.w);
    let (tx, ty) = (uy * 2.0, -ux * 2.0);
    Vector3::new(tx * w - uz * ty, ty * w + uz * tx, (ux * ty - uy * tx) + 1.0)
}

/// `rotation * UnitQuaternion::from_axis_angle(axis, angle)` for a unit `axis`, bit for bit
/// as nalgebra computes it; for the +z axis without the zero products (see [`rotated_axis`]).
#[inline(always)]
pub(crate) fn then_about(rotation: &UnitQuaternion<f64>, axis: &Vector3<f64>, angle: f64) -> UnitQuaternion<f64> {
    let (s, c) = (0.5 * angle).sin_cos();
    if *axis != Vector3::z() {
        let a = axis * s;
        return rotation * UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(c, a.x, a.y, a.z));
    }
    let (x, y, z, w) = (rotation.i, rotation.j, rotation.k, rotation.w);
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w * c - z * s, x * c + y * s, y * c - x * s, w * s + z * c))
}

/// One joint of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct JointModel {
    /// URDF name.
    pub name: String,
    /// Type.
    pub kind: JointKind,
    /// Parent link.
    pub parent: LinkId,
    /// Child link.
    pub child: LinkId,
    /// Pose of the joint frame in the parent link frame (URDF `origin`).
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Where the value comes from.
    pub motion: JointMotion,
    /// [lower, upper]; infinite for continuous joints.
    pub limits: [f64; 2],
}

impl JointModel {
    /// The joint's own motion for value `value`: a rotation about or translation along the axis.
    pub fn motion_transform(&self, value: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Fixed => Isometry3::identity(),
            JointKind::Revolute | JointKind::Continuous => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, value),
            ),
            JointKind::Prismatic => {
                Isometry3::from_parts(Translation3::from(self.axis.into_inner() * value), UnitQuaternion::identity())
            }
        }
    }

    /// `frame * motion_transform(value)`, bit for bit: a rotation keeps the frame's
    /// translation (its own is zero) and is composed by `then_about`.
    #[inline(always)]
    pub fn moved(&self, frame: &Isometry3<f64>, value: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Fixed => *frame,
            JointKind::Revolute | JointKind::Continuous => Isometry3::from_parts(frame.translation, then_about(&frame.rotation, &self.axis, value)),
            JointKind::Prismatic => frame * self.motion_transform(value),
        }
    }
}

/// A collision primitive, in the link's frame once its `origin` is applied.
#[derive(Debug, Clone, PartialEq)]
pub enum GeometryModel {
    /// A box centred on its frame with these full edge lengths.
    Box {
        /// Edge lengths along x, y, z.
        size: [f64; 3],
    },
    /// A cylinder along its frame's z axis, centred.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Full length.
        length: f64,
    },
    /// A capsule along z, centred (cylinder part `length`).
    Capsule {
        /// Radius.
        radius: f64,
        /// Length of the cylindrical part.
        length: f64,
    },
    /// A sphere at its frame's origin.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// A mesh file; the collision module takes its convex hull or refuses it.
    Mesh {
        /// The URDF's filename attribute, unresolved.
        filename: String,
        /// Scale per axis.
        scale: [f64; 3],
    },
}

/// One `<collision>` element of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionElement {
    /// Pose of the geometry in the link frame.
    pub origin: Isometry3<f64>,
    /// The primitive.
    pub geometry: GeometryModel,
}

/// One link of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkModel {
    /// URDF name.
    pub name: String,
    /// The joint whose child this link is (none for the root).
    pub parent_joint: Option<JointId>,
    /// The link's collision geometry (may be empty).
    pub collisions: Vec<CollisionElement>,
}

/// An independent joint variable: one entry of the configuration vector.
#[derive(Debug, Clone, PartialEq)]
pub struct VariableModel {
    /// The joint's name.
    pub name: String,
    /// The joint it drives.
    pub joint: JointId,
    /// [lower, upper]; infinite for continuous joints.
    pub limits: [f64; 2],
}

/// A robot as a tree of links and joints with its configuration variables.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    /// The URDF's robot name.
    pub name: String,
    /// Links in document order.
    pub links: Vec<LinkModel>,
    /// Joints in topological order (parents first).
    pub joints: Vec<JointModel>,
    /// The root link (no parent joint).
    pub root: LinkId,
    /// The configuration variables, in URDF document order of their joints.
    pub variables: Vec<VariableModel>,
    link_index: HashMap<String, LinkId>,
    joint_index: HashMap<String, JointId>,
    variable_index: HashMap<String, usize>,
}

fn iso_from_pose(pose: &urdf_rs::Pose, element: &str) -> Result<Isometry3<f64>, RobotModelError> {
    let xyz = pose.xyz.0;
    let rpy = pose.rpy.0;
    if xyz.iter().chain(rpy.iter()).any(|v| !v.is_finite()) {
        return Err(RobotModelError::BadNumber {
            element: element.to_owned(),
            detail: format!("origin xyz {xyz:?} rpy {rpy:?}"),
        });
    }
    // URDF's rpy is fixed-axis roll about x, then pitch about y, then yaw about z:
    // R = Rz(yaw) * Ry(pitch) * Rx(roll), which is nalgebra's from_euler_angles.
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

fn geometry_from_urdf(g: &urdf_rs::Geometry, element: &str) -> Result<GeometryModel, RobotModelError> {
    let bad = |detail: String| RobotModelError::BadNumber { element: element.to_owned(), detail };
    let positive = |v: f64| v.is_finite() && v > 0.0;
    Ok(match g {
        urdf_rs::Geometry::Box { size } => {
            if !size.0.iter().all(|v| positive(*v)) {
                return Err(bad(format!("box size {:?}", size.0)));
            }
            GeometryModel::Box { size: size.0 }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            if !positive(*radius) || !positive(*length) {
                return Err(bad(format!("cylinder radius {radius} length {length}")));
            }
            GeometryModel::Cylinder { radius: *radius, length: *length }
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            if !positive(*radius) || !length.is_finite() || *length < 0.0 {
                return Err(bad(format!("capsule radius {radius} length {length}")));
            }
            GeometryModel::Capsule { radius: *radius, length: *length }
        }
        urdf_rs::Geometry::Sphere { radius } => {
            if !positive(*radius) {
                return Err(bad(format!("sphere radius {radius}")));
            }
            GeometryModel::Sphere { radius: *radius }
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.as_ref().map(|s| s.0).unwrap_or([1.0; 3]);
            if !scale.iter().all(|v| positive(*v)) {
                return Err(bad(format!("mesh scale {scale:?}")));
            }
            GeometryModel::Mesh { filename: filename.clone(), scale }
        }
    })
}

impl RobotModel {
    /// Parses URDF text and builds the model.
    pub fn from_urdf_str(text: &str) -> Result<Self, RobotModelError> {
        let doc = urdf_rs::read_from_string(text).map_err(|e| RobotModelError::Malformed { message: e.to_string() })?;
        Self::from_urdf(&doc)
    }

    /// Builds the model from a parsed urdf-rs document.
    pub fn from_urdf(doc: &urdf_rs::Robot) -> Result<Self, RobotModelError> {
        let mut link_index = HashMap::new();
        let mut links = Vec::with_capacity(doc.links.len());
        for link in &doc.links {
            if link_index.insert(link.name.clone(), links.len()).is_some() {
                return Err(RobotModelError::DuplicateName { kind: "link", name: link.name.clone() });
            }
            let mut collisions = Vec::with_capacity(link.collision.len());
            for (i, c) in link.collision.iter().enumerate() {
                let element = format!("link {:?} collision {i}", link.name);
                collisions.push(CollisionElement {
                    origin: iso_from_pose(&c.origin, &element)?,
                    geometry: geometry_from_urdf(&c.geometry, &element)?,
                });
            }
            links.push(LinkModel { name: link.name.clone(), parent_joint: None, collisions });
        }

        // Resolve every joint's links and check the tree shape.
        let mut seen_joint = HashMap::new();
        let mut parent_of_link: Vec<Option<usize>> = vec![None; links.len()];
        let mut ends = Vec::with_capacity(doc.joints.len());
        for (doc_index, j) in doc.joints.iter().enumerate() {
            if seen_joint.insert(j.name.clone(), doc_index).is_some() {
                return Err(RobotModelError::DuplicateName { kind: "joint", name: j.name.clone() });
            }
            let find = |role: &'static str, name: &str| {
                link_index.get(name).copied().ok_or_else(|| RobotModelError::UnknownLink {
                    joint: j.name.clone(),
                    role,
                    link: name.to_owned(),
                })
            };
            let parent = find("parent", &j.parent.link)?;
            let child = find("child", &j.child.link)?;
            if let Some(first) = parent_of_link[child] {
                return Err(RobotModelError::TwoParents {
                    link: links[child].name.clone(),
                    first: doc.joints[first].name.clone(),
                    second: j.name.clone(),
                });
            }
            parent_of_link[child] = Some(doc_index);
            ends.push((parent, child));
        }
        let roots: Vec<LinkId> = (0..links.len()).filter(|&l| parent_of_link[l].is_none()).collect();
        if roots.len() != 1 {
            let names: Vec<&str> = roots.iter().map(|&l| links[l].name.as_str()).collect();
            return Err(RobotModelError::NotATree {
                detail: format!("expected one root link, found {} ({names:?})", roots.len()),
            });
        }
        let root = roots[0];

        // Topological order: breadth first from the root over child joints (document order).
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
        for (doc_index, &(parent, _)) in ends.iter().enumerate() {
            children[parent].push(doc_index);
        }
        let mut order = Vec::with_capacity(ends.len());
        let mut queue = VecDeque::from([root]);
        while let Some(link) = queue.pop_front() {
            for &doc_index in &children[link] {
                order.push(doc_index);
                queue.push_back(ends[doc_index].1);
            }
        }
        if order.len() != ends.len() {
            let reached: std::collections::HashSet<usize> = order.iter().copied().collect();
            let on_loop: Vec<&str> =
                (0..ends.len()).filter(|i| !reached.contains(i)).map(|i| doc.joints[i].name.as_str()).collect();
            return Err(RobotModelError::NotATree { detail: format!("joints on a loop: {on_loop:?}") });
        }

        // Variables: movable non-mimic joints in document order.
        let mut variables = Vec::new();
        let mut variable_index = HashMap::new();
        let mut doc_to_sorted = vec![0usize; ends.len()];
        for (sorted, &doc_index) in order.iter().enumerate() {
            doc_to_sorted[doc_index] = sorted;
        }
        let mut kinds = Vec::with_capacity(ends.len());
        let mut limits_of = Vec::with_capacity(ends.len());
        for j in &doc.joints {
            let kind = match &j.joint_type {
                urdf_rs::JointType::Fixed => JointKind::Fixed,
                urdf_rs::JointType::Revolute => JointKind::Revolute,
                urdf_rs::JointType::Continuous => JointKind::Continuous,
                urdf_rs::JointType::Prismatic => JointKind::Prismatic,
                other => {
                    return Err(RobotModelError::UnsupportedJoint {
                        joint: j.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    })
                }
            };
            let limits = match kind {
                JointKind::Continuous | JointKind::Fixed => [f64::NEG_INFINITY, f64::INFINITY],
                _ => {
                    let (lo, hi) = (j.limit.lower, j.limit.upper);
                    if lo.is_nan() || hi.is_nan() || lo > hi {
                        return Err(RobotModelError::BadLimits { joint: j.name.clone(), lower: lo, upper: hi });
                    }
                    [lo, hi]
                }
            };
            kinds.push(kind);
            limits_of.push(limits);
        }
        for (doc_index, j) in doc.joints.iter().enumerate() {
            if kinds[doc_index] != JointKind::Fixed && j.mimic.is_none() {
                variable_index.insert(j.name.clone(), variables.len());
                variables.push(VariableModel {
                    name: j.name.clone(),
                    joint: doc_to_sorted[doc_index],
                    limits: limits_of[doc_index],
                });
            }
        }

        // Motions, resolving chains of mimics to their first leader.
        let resolve = |start: usize| -> Result<JointMotion, RobotModelError> {
            let (mut multiplier, mut offset) = (1.0, 0.0);
            let mut current = start;
            for _ in 0..=doc.joints.len() {
                let j = &doc.joints[current];
                if kinds[current] == JointKind::Fixed {
                    return if current == start {
                        Ok(JointMotion::Fixed)
                    } else {
                        Err(RobotModelError::BadMimic { joint: doc.joints[start].name.clone(), leader: j.name.clone() })
                    };
                }
                match &j.mimic {
                    None => {
                        let variable = variable_index[&j.name];
                        return Ok(if current == start {
                            JointMotion::Variable(variable)
                        } else {
                            JointMotion::Mimic { variable, multiplier, offset }
                        });
                    }
                    Some(m) => {
                        let m_mult = m.multiplier.unwrap_or(1.0);
                        let m_off = m.offset.unwrap_or(0.0);
                        if !m_mult.is_finite() || !m_off.is_finite() {
                            return Err(RobotModelError::BadNumber {
                                element: format!("joint {:?} mimic", j.name),
                                detail: format!("multiplier {m_mult} offset {m_off}"),
                            });
                        }
                        // value(current) = m_mult * value(leader) + m_off
                        offset += multiplier * m_off;
                        multiplier *= m_mult;
                        current = *seen_joint.get(&m.joint).ok_or_else(|| RobotModelError::BadMimic {
                            joint: j.name.clone(),
                            leader: m.joint.clone(),
                        })?;
                    }
                }
            }
            Err(RobotModelError::MimicCycle { joint: doc.joints[start].name.clone() })
        };

        let mut joints = Vec::with_capacity(ends.len());
        let mut joint_index = HashMap::new();
        for &doc_index in &order {
            let j = &doc.joints[doc_index];
            let (parent, child) = ends[doc_index];
            let axis_raw = Vector3::from(j.axis.xyz.0);
            let kind = kinds[doc_index];
            let axis = if kind == JointKind::Fixed {
                Unit::new_normalize(Vector3::x())
            } else {
                let n = axis_raw.norm();
                if !n.is_finite() || n < 1e-12 {
                    return Err(RobotModelError::BadAxis { joint: j.name.clone(), axis: j.axis.xyz.0 });
                }
                Unit::new_normalize(axis_raw)
            };
            joint_index.insert(j.name.clone(), joints.len());
            links[child].parent_joint = Some(joints.len());
            joints.push(JointModel {
                name: j.name.clone(),
                kind,
                parent,
                child,
                origin: iso_from_pose(&j.origin, &format!("joint {:?} origin", j.name))?,
                axis,
                motion: resolve(doc_index)?,
                limits: limits_of[doc_index],
            });
        }

        Ok(Self { name: doc.name.clone(), links, joints, root, variables, link_index, joint_index, variable_index })
    }

    /// The index of the link named `name`.
    pub fn link_id(&self, name: &str) -> Option<LinkId> {
        self.link_index.get(name).copied()
    }

    /// The index of the joint named `name`.
    pub fn joint_id(&self, name: &str) -> Option<JointId> {
        self.joint_index.get(name).copied()
    }

    /// The configuration-vector index of the variable (movable, non-mimic joint) `name`.
    pub fn variable_id(&self, name: &str) -> Option<usize> {
        self.variable_index.get(name).copied()
    }

    /// The value of joint `joint` in configuration `q`.
    pub fn joint_value(&self, joint: JointId, q: &[f64]) -> f64 {
        match self.joints[joint].motion {
            JointMotion::Fixed => 0.0,
            JointMotion::Variable(v) => q[v],
            JointMotion::Mimic { variable, multiplier, offset } => multiplier * q[variable] + offset,
        }
    }

    /// A configuration with every variable at the middle of its limits (0 where unlimited).
    pub fn mid_configuration(&self) -> Vec<f64> {
        self.variables
            .iter()
            .map(|v| if v.limits[0].is_finite() && v.limits[1].is_finite() { 0.5 * (v.limits[0] + v.limits[1]) } else { 0.0 })
            .collect()
    }

    /// World (root-frame) pose of every link for configuration `q`, indexed by [`LinkId`].
    ///
    /// `q` must have one value per variable; values are not clamped to limits.
    pub fn link_poses(&self, q: &[f64]) -> Vec<Isometry3<f64>> {
        assert_eq!(q.len(), self.variables.len(), "configuration has {} values, robot has {} variables", q.len(), self.variables.len());
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        for (id, joint) in self.joints.iter().enumerate() {
            poses[joint.child] = self.child_pose(id, &poses[joint.parent], q);
        }
        poses
    }

    /// [`RobotModel::link_poses`] of `q` from `reference_poses` (the link poses of a
    /// configuration that differs from `q` only in variables driving `joints`), recomputing
    /// the children of `joints` alone. `joints` must hold, in id order, every joint below the
    /// first of them (those whose child `collision::links_moved_by` marks); the poses are then
    /// link_poses(q)'s, bit for bit.
    pub fn link_poses_moving(&self, q: &[f64], reference_poses: &[Isometry3<f64>], joints: &[JointId]) -> Vec<Isometry3<f64>> {
        assert_eq!(q.len(), self.variables.len(), "configuration has {} values, robot has {} variables", q.len(), self.variables.len());
        let mut poses = reference_poses.to_vec();
        for &j in joints {
            let joint = &self.joints[j];
            poses[joint.child] = self.child_pose(j, &poses[joint.parent], q);
        }
        poses
    }

    /// The world pose of one link at `q`: [`RobotModel::link_poses`]`(q)[link]`, bit for bit,
    /// composing only the joints above it.
    pub fn link_pose(&self, q: &[f64], link: LinkId) -> Isometry3<f64> {
        assert_eq!(q.len(), self.variables.len(), "configuration has {} values, robot has {} variables", q.len(), self.variables.len());
        let mut joints = Vec::new();
        let mut current = link;
        while let Some(j) = self.links[current].parent_joint {
            joints.push(j);
            current = self.joints[j].parent;
        }
        joints.iter().rev().fold(Isometry3::identity(), |pose, &j| self.child_pose(j, &pose, q))
    }

    fn child_pose(&self, joint_id: JointId, parent: &Isometry3<f64>, q: &[f64]) -> Isometry3<f64> {
        let joint = &self.joints[joint_id];
        let frame = parent * joint.origin;
        if joint.kind == JointKind::Fixed {
            frame
        } else {
            joint.moved(&frame, self.joint_value(joint_id, q))
        }
    }

    /// [`RobotModel::link_poses`] of `q`, reusing `reference_poses` (the link poses of
    /// `reference`) for every link whose chain from the root has the same joint values in
    /// both: when one arm moves, the torso and the other arm cost a copy. Bit for bit the
    /// same as `link_poses(q)`.
    pub fn link_poses_near(&self, q: &[f64], reference: &[f64], reference_poses: &[Isometry3<f64>]) -> Vec<Isometry3<f64>> {
        assert_eq!(q.len(), self.variables.len(), "configuration has {} values, robot has {} variables", q.len(), self.variables.len());
        assert_eq!(reference.len(), q.len(), "the reference configuration has {} values, expected {}", reference.len(), q.len());
        let mut poses = reference_poses.to_vec();
        let mut moved = vec![false; self.links.len()];
        for (id, joint) in self.joints.iter().enumerate() {
            let same = joint.kind == JointKind::Fixed || self.joint_value(id, q).to_bits() == self.joint_value(id, reference).to_bits();
            if moved[joint.parent] || !same {
                poses[joint.child] = self.child_pose(id, &poses[joint.parent], q);
                moved[joint.child] = true;
            }
        }
        poses
    }

    /// The links on the path from `from` down to `to` (both included), or none when `to`
    /// is not below `from`.
    pub fn path_down(&self, from: LinkId, to: LinkId) -> Option<Vec<LinkId>> {
        let mut path = vec![to];
        let mut current = to;
        while current != from {
            let joint = self.links[current].parent_joint?;
            current = self.joints[joint].parent;
            path.push(current);
        }
        path.reverse();
        Some(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_z_axis_shortcuts_are_nalgebras_products_bit_for_bit() {
        use nalgebra::Quaternion;
        use rand::{Rng, SeedableRng};
        let z = Vector3::z();
        let bits = |q: &UnitQuaternion<f64>| q.coords.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..20_000 {
            let rotation = UnitQuaternion::from_quaternion(Quaternion::new(
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
            ));
            let angle: f64 = rng.gen_range(-7.0..7.0);
            let general = rotation * z;
            let short = rotated_axis(&rotation, &z);
            assert_eq!(general.map(f64::to_bits), short.map(f64::to_bits), "{rotation:?}");
            let (s, c) = (0.5 * angle).sin_cos();
            let a = z * s;
            let general = rotation * UnitQuaternion::new_unchecked(Quaternion::new(c, a.x, a.y, a.z));
            assert_eq!(bits(&general), bits(&then_about(&rotation, &z, angle)), "{rotation:?} by {angle}");
            let from_axis_angle = rotation * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle);
            assert_eq!(bits(&from_axis_angle), bits(&then_about(&rotation, &z, angle)), "{rotation:?} by {angle}");
        }
    }

    const TWO_LINK: &str = r#"<robot name="r">
      <link name="base"/><link name="a"/><link name="b"/><link name="tip"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
        <origin xyz="0 0 1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
        <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
      <joint name="m" type="revolute"><parent link="b"/><child link="tip"/>
        <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/>
        <mimic joint="j2" multiplier="-1" offset="0.5"/></joint>
    </robot>"#;

    #[test]
    fn planar_chain_forward_kinematics() {
        let m = RobotModel::from_urdf_str(TWO_LINK).unwrap();
        assert_eq!(m.variables.len(), 2);
        let tip = m.link_id("tip").unwrap();
        let q = [0.3, -0.7];
        let poses = m.link_poses(&q);
        let p = poses[tip].translation.vector;
        let expect_x = 0.3f64.cos() + (0.3f64 - 0.7).cos();
        let expect_y = 0.3f64.sin() + (0.3f64 - 0.7).sin();
        assert!((p.x - expect_x).abs() < 1e-12 && (p.y - expect_y).abs() < 1e-12 && (p.z - 1.0).abs() < 1e-12);
        // The mimic joint turns the tip by -q2 + 0.5 on top of q1 + q2.
        let yaw = poses[tip].rotation.euler_angles().2;
        assert!((yaw - (0.3 + 0.5)).abs() < 1e-12);
    }

    #[test]
    fn malformed_and_broken_trees_are_refused() {
        assert!(matches!(RobotModel::from_urdf_str("<robot"), Err(RobotModelError::Malformed { .. })));
        let unknown = TWO_LINK.replace(r#"<child link="tip"/>"#, r#"<child link="nowhere"/>"#);
        assert!(matches!(RobotModel::from_urdf_str(&unknown), Err(RobotModelError::UnknownLink { .. })));
        let looped = TWO_LINK.replace(
            r#"<parent link="base"/><child link="a"/>"#,
            r#"<parent link="tip"/><child link="a"/>"#,
        );
        assert!(matches!(RobotModel::from_urdf_str(&looped), Err(RobotModelError::NotATree { .. })));
        let bad_mimic = TWO_LINK.replace(r#"<mimic joint="j2""#, r#"<mimic joint="zz""#);
        assert!(matches!(RobotModel::from_urdf_str(&bad_mimic), Err(RobotModelError::BadMimic { .. })));
    }
}
