//! An independent validator of plans: it re-derives every rule of method.md from the wire plan
//! and the world, with its own formulas, and asks the robot only for FK, limits and contacts.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use clearway::planner::arm::Arm;
use clearway::planner::params::PlannerParams;
use clearway::planner::robot_oracle::{Obstacle, ObstacleScene, RobotOracle};
use clearway::planner::world::{Object, World};
use clearway_proto::{ArmName, InfeasibleCode, PlanMsg, PlanOutcome, PoseMsg, StepAction, StepMsg, WaypointName};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector2, Vector3};

/// Tolerances of the FK and pose checks.
const POSITION_TOL: f64 = 1e-4;
const ANGLE_TOL: f64 = 1e-3;

fn arm_of(a: ArmName) -> Arm {
    match a {
        ArmName::Right => Arm::Right,
        ArmName::Left => Arm::Left,
    }
}

fn pose_of(msg: &PoseMsg) -> Isometry3<f64> {
    let [x, y, z, w] = msg.quaternion;
    let [px, py, pz] = msg.position;
    Isometry3::from_parts(Translation3::new(px, py, pz), UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)))
}

fn poses_close(a: &Isometry3<f64>, b: &Isometry3<f64>) -> bool {
    (a.translation.vector - b.translation.vector).norm() < POSITION_TOL && a.rotation.angle_to(&b.rotation) < ANGLE_TOL
}

/// The validator's own reading of method.md.
pub struct Validator<'a> {
    /// The world as perceived.
    pub world: &'a World,
    /// The robot.
    pub robot: &'a dyn RobotOracle,
    /// The parameters.
    pub params: &'a PlannerParams,
    /// Arms the request allowed.
    pub arms: Vec<Arm>,
    /// Heuristic checks: feasible = open, no joints to check.
    pub heuristic: bool,
}

/// Objects by id with their current footprint centres.
type Positions = BTreeMap<String, Object>;

impl Validator<'_> {
    fn frame(c: Vector2<f64>) -> (Vector2<f64>, Vector2<f64>) {
        let y = c / c.norm();
        (Vector2::new(y.y, -y.x), y)
    }

    fn u(c: Vector2<f64>, arm: Arm, phi: f64) -> Vector2<f64> {
        let (x, y) = Self::frame(c);
        match arm {
            Arm::Right => x * phi.cos() - y * phi.sin(),
            Arm::Left => -x * phi.cos() - y * phi.sin(),
        }
    }

    /// Equations 1 to 3 for object `id` among `objects`.
    pub fn histogram(&self, objects: &Positions, id: &str, arm: Arm) -> Vec<f64> {
        let p = self.params;
        let t = &objects[id];
        let c = t.centre();
        let (xh, yh) = Self::frame(c);
        let a = p.sector_width;
        (0..p.sector_count())
            .map(|i| {
                let phi = i as f64 * a + a / 2.0;
                let mut v = p.p_b * (PI / 4.0 - phi).abs() / (PI / 4.0);
                for (oid, o) in objects {
                    if oid == id {
                        continue;
                    }
                    let d_vec = o.centre() - c;
                    let big_d = d_vec.norm();
                    let d = (big_d - t.footprint_radius() - o.footprint_radius()).max(0.0);
                    let theta = match arm {
                        Arm::Right => (-d_vec.dot(&yh)).atan2(d_vec.dot(&xh)),
                        Arm::Left => (-d_vec.dot(&yh)).atan2(-d_vec.dot(&xh)),
                    };
                    let w = (phi - theta).sin().atan2((phi - theta).cos());
                    let s = w / a;
                    let ss = (2.0 * (o.footprint_radius() / big_d).min(1.0).asin() / a).max(1.0);
                    v += 1.0 / (2.0 * PI * p.sigma_d * ss) * (-((d / p.sigma_d).powi(2) + (s / ss).powi(2))).exp();
                }
                v
            })
            .collect()
    }

    fn grasp_pose(&self, o: &Object, u: Vector2<f64>) -> Isometry3<f64> {
        let p = self.params;
        let h = o.shape.height();
        let zg = (0.5 * h).min(h - 0.02);
        let at = o.centre() + u * (o.footprint_radius() + p.tcp_standoff);
        let z = Vector3::new(-u.x, -u.y, 0.0);
        let x = Vector3::z();
        let y = z.cross(&x);
        let r = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z]));
        Isometry3::from_parts(Translation3::new(at.x, at.y, o.position[2] + zg), UnitQuaternion::from_rotation_matrix(&r))
    }

    fn scene(&self, objects: &Positions) -> ObstacleScene {
        let mut scene = ObstacleScene::new(Some(*self.world.table()), objects.values().cloned().collect());
        scene.held = self.world.held().iter().map(|h| (h.arm, h.object.clone())).collect();
        scene
    }

    /// Whether `q` is free in `scene`, allowing only `allow`'s hand touching its object.
    fn free(&self, q: &[f64], scene: &ObstacleScene, allow: Option<(Arm, &str)>) -> Result<(), String> {
        for c in self.robot.collisions(q, scene, self.params.collision_margin) {
            let allowed = match (&c.obstacle, allow) {
                (Obstacle::Object(id), Some((arm, obj))) => c.hand_of == Some(arm) && id == obj,
                _ => false,
            };
            if !allowed {
                return Err(format!("contact {c:?}"));
            }
        }
        Ok(())
    }

    fn config(&self, joints: &BTreeMap<String, f64>) -> Result<Vec<f64>, String> {
        let names = self.robot.variable_names();
        if joints.len() != names.len() {
            return Err(format!("{} joints named, robot has {}", joints.len(), names.len()));
        }
        names.iter().map(|n| joints.get(n).copied().ok_or_else(|| format!("joint {n} missing"))).collect()
    }

    /// The robot where a plan starts: at rest, but for an arm that holds an object, which
    /// stands where it holds it.
    fn start_posture(&self) -> Vec<f64> {
        let mut q = self.robot.rest_configuration();
        let names = self.robot.variable_names();
        for held in self.world.held() {
            for (i, n) in names.iter().enumerate() {
                if n.starts_with(held.arm.as_str()) {
                    q[i] = held.configuration[i];
                }
            }
        }
        q
    }

    /// IK and collision for a grasp of `id` by `arm` from `sector` in `objects`, with the
    /// robot's own IK (pre-grasp from where the plan starts), as an independent
    /// accessibility check.
    pub fn sector_feasible(&self, objects: &Positions, id: &str, arm: Arm, sector: usize) -> bool {
        let o = &objects[id];
        let u = Self::u(o.centre(), arm, self.params.phi(sector));
        let g = self.grasp_pose(o, u);
        let mut pre = g;
        pre.translation.vector += Vector3::new(u.x, u.y, 0.0) * self.params.pregrasp_distance;
        let mut lift = g;
        lift.translation.vector.z += self.params.lift_height;
        let start = self.start_posture();
        let Some(q1) = self.robot.solve_ik(arm, &pre, &start) else { return false };
        let Some(q2) = self.robot.solve_ik(arm, &g, &q1) else { return false };
        let Some(q3) = self.robot.solve_ik(arm, &lift, &q2) else { return false };
        let scene = self.scene(objects);
        if self.free(&q1, &scene, None).is_err() {
            return false;
        }
        let n = self.params.approach_samples;
        for s in 1..n {
            let t = s as f64 / (n - 1) as f64;
            let q: Vec<f64> = q1.iter().zip(&q2).map(|(a, b)| a + (b - a) * t).collect();
            if self.free(&q, &scene, Some((arm, id))).is_err() {
                return false;
            }
        }
        self.free(&q3, &scene, Some((arm, id))).is_ok()
    }

    /// Whether `id` is accessible in `objects` by an allowed arm (open and feasible sector).
    pub fn accessible(&self, objects: &Positions, id: &str) -> bool {
        self.arms.iter().any(|&arm| {
            let h = self.histogram(objects, id, arm);
            (0..h.len()).any(|i| h[i] < self.params.threshold && (self.heuristic || self.sector_feasible(objects, id, arm, i)))
        })
    }

    fn check_step(&self, objects: &Positions, step: &StepMsg, target: &str) -> Result<(), String> {
        let p = self.params;
        let arm = arm_of(step.arm);
        if !self.arms.contains(&arm) {
            return Err(format!("arm {arm} not allowed"));
        }
        let o = objects.get(&step.object).ok_or("unknown object")?;
        if step.action == StepAction::Remove && (!o.movable || step.object == target) {
            return Err("removes an unmovable object or the target".into());
        }
        if (step.phi - p.phi(step.sector)).abs() > 1e-12 {
            return Err(format!("phi {} is not sector {}'s", step.phi, step.sector));
        }
        let h = self.histogram(objects, &step.object, arm);
        if (h[step.sector] - step.p).abs() > 1e-9 || h[step.sector] >= p.threshold {
            return Err(format!("p {} vs recomputed {} (t {})", step.p, h[step.sector], p.threshold));
        }
        let u = Self::u(o.centre(), arm, step.phi);
        let grasp = self.grasp_pose(o, u);
        let up = |pose: &Isometry3<f64>, dz: f64| {
            let mut q = *pose;
            q.translation.vector.z += dz;
            q
        };
        let out = |pose: &Isometry3<f64>| {
            let mut q = *pose;
            q.translation.vector += Vector3::new(u.x, u.y, 0.0) * p.pregrasp_distance;
            q
        };
        let mut expected = vec![(WaypointName::Pregrasp, out(&grasp)), (WaypointName::Grasp, grasp), (WaypointName::Lift, up(&grasp, p.lift_height))];
        let mut placed = objects.clone();
        if step.action == StepAction::Remove {
            let [sx, sy] = step.place.ok_or("remove without place")?;
            let g = p.placement_grid;
            if ((sx / g).round() * g - sx).abs() > 1e-9 || ((sy / g).round() * g - sy).abs() > 1e-9 {
                return Err(format!("spot ({sx}, {sy}) is off the lattice"));
            }
            let r = o.footprint_radius();
            if !self.world.table().contains_circle(sx, sy, r) {
                return Err("spot off the table".into());
            }
            for (oid, other) in objects {
                if oid != &step.object {
                    let gap = (other.centre() - Vector2::new(sx, sy)).norm() - other.footprint_radius() - r;
                    if gap < p.placement_clearance - 1e-9 {
                        return Err(format!("spot {gap} m from {oid}"));
                    }
                }
            }
            let mut place = grasp;
            place.translation.vector += Vector3::new(sx - o.centre().x, sy - o.centre().y, 0.0);
            expected.push((WaypointName::PlaceAbove, up(&place, p.place_above_height)));
            expected.push((WaypointName::Place, place));
            expected.push((WaypointName::Retreat, out(&place)));
            let mut moved = o.clone();
            moved.position[0] = sx;
            moved.position[1] = sy;
            placed.insert(step.object.clone(), moved);
            // The influence rule: the object at the spot adds < t/10 to every sector of both arms.
            let with = placed.clone();
            let mut without = placed.clone();
            without.remove(&step.object);
            if step.object != target {
                for a in Arm::BOTH {
                    let (hw, hwo) = (self.histogram(&with, target, a), self.histogram(&without, target, a));
                    if hw.iter().zip(&hwo).any(|(x, y)| x - y >= p.placement_influence_limit() + 1e-12) {
                        return Err("placed object influences the target".into());
                    }
                }
            }
        }
        if step.waypoints.len() != expected.len() {
            return Err(format!("{} waypoints, expected {}", step.waypoints.len(), expected.len()));
        }
        if self.heuristic {
            for (w, (name, pose)) in step.waypoints.iter().zip(&expected) {
                if w.name != *name || !poses_close(&pose_of(&w.tcp), pose) || !w.joints.is_empty() {
                    return Err(format!("{name:?}: not method.md's pose, or joints without IK"));
                }
            }
            return Ok(());
        }
        let rest = self.robot.rest_configuration();
        let names = self.robot.variable_names();
        let scene = self.scene(objects);
        let placed_scene = self.scene(&placed);
        let mut configs = Vec::new();
        for (w, (name, pose)) in step.waypoints.iter().zip(&expected) {
            if w.name != *name {
                return Err(format!("waypoint {:?}, expected {name:?}", w.name));
            }
            let stated = pose_of(&w.tcp);
            if !poses_close(&stated, pose) {
                return Err(format!("{name:?}: stated TCP {stated:?} is not method.md's {pose:?}"));
            }
            let q = self.config(&w.joints)?;
            if !self.robot.within_limits(&q) {
                return Err(format!("{name:?}: outside joint limits"));
            }
            if !poses_close(&self.robot.tcp_pose(arm, &q), &stated) {
                return Err(format!("{name:?}: FK does not match the stated TCP"));
            }
            // The idle arm holds its posture: rest, or where it holds an object.
            let other = arm.other().as_str();
            let idle = self.world.held_by(arm.other()).map_or(&rest, |h| &h.configuration);
            for (i, n) in names.iter().enumerate() {
                if n.starts_with(other) && (q[i] - idle[i]).abs() > 1e-9 {
                    return Err(format!("{name:?}: idle joint {n} left its posture"));
                }
            }
            let r = match name {
                WaypointName::Pregrasp => self.free(&q, &scene, None),
                WaypointName::Grasp | WaypointName::Lift => self.free(&q, &scene, Some((arm, &step.object))),
                WaypointName::PlaceAbove | WaypointName::Place => self.free(&q, &placed_scene, Some((arm, &step.object))),
                WaypointName::Retreat => self.free(&q, &placed_scene, None),
            };
            r.map_err(|e| format!("{name:?}: {e}"))?;
            configs.push(q);
        }
        let n = p.approach_samples;
        for s in 1..n - 1 {
            let t = s as f64 / (n - 1) as f64;
            let q: Vec<f64> = configs[0].iter().zip(&configs[1]).map(|(a, b)| a + (b - a) * t).collect();
            self.free(&q, &scene, Some((arm, &step.object))).map_err(|e| format!("approach sample {s}: {e}"))?;
        }
        Ok(())
    }

    /// The removal tree's shape: parents before children, one more removal per layer, no
    /// removed set twice in a layer, leaves only in the last layer, the chosen leaf best by
    /// method.md's rule among them.
    pub fn check_tree(&self, msg: &PlanMsg) -> Result<(), String> {
        let t = &msg.diagnostics.tree;
        let mut sets = std::collections::BTreeSet::new();
        for (i, n) in t.nodes.iter().enumerate() {
            if n.id != i {
                return Err(format!("node {i} has id {}", n.id));
            }
            match n.parent {
                None if i != 0 => return Err(format!("node {i} has no parent")),
                Some(p) if p >= i || t.nodes[p].depth + 1 != n.depth || t.nodes[p].leaf => {
                    return Err(format!("node {i}: bad parent {p}"))
                }
                _ => {}
            }
            if n.removed.len() != n.depth {
                return Err(format!("node {i}: depth {} with {} removed", n.depth, n.removed.len()));
            }
            let mut set = n.removed.clone();
            set.sort();
            if !sets.insert(set) {
                return Err(format!("node {i}: removed set {:?} made twice", n.removed));
            }
        }
        let deepest = t.nodes.iter().map(|n| n.depth).max().unwrap_or(0);
        for &l in &t.leaves {
            if !t.nodes[l].leaf || t.nodes[l].depth != deepest {
                return Err(format!("leaf {l} is not a leaf of the last layer"));
            }
        }
        if let Some(c) = t.chosen_leaf {
            let best = t.leaves.iter().map(|&l| t.nodes[l].target_p.unwrap()).fold(f64::INFINITY, f64::min);
            if t.nodes[c].target_p.unwrap() > best + self.params.tie_epsilon {
                return Err(format!("chosen leaf {c} is not the one with the smallest target p"));
            }
            let path: Vec<&str> = t.nodes[c].removed.iter().map(String::as_str).collect();
            let steps: Vec<&str> = msg.steps.iter().filter(|s| s.action == StepAction::Remove).map(|s| s.object.as_str()).collect();
            if path != steps {
                return Err(format!("steps {steps:?} do not follow the chosen leaf {path:?}"));
            }
        }
        Ok(())
    }

    /// Validates a plan: every step and waypoint, the order of accessibility, or the reason.
    pub fn validate(&self, msg: &PlanMsg) -> Result<(), String> {
        self.check_tree(msg)?;
        let mut objects: Positions = self.world.objects().iter().map(|o| (o.id.clone(), o.clone())).collect();
        let target = msg.target.as_str();
        match msg.status {
            PlanOutcome::Ok => {
                let (last, removals) = msg.steps.split_last().ok_or("ok plan without steps")?;
                if last.action != StepAction::Grasp || last.object != target {
                    return Err("the last step is not the target's grasp".into());
                }
                for step in removals {
                    if step.action != StepAction::Remove {
                        return Err("a grasp before the end".into());
                    }
                    if self.accessible(&objects, target) {
                        return Err(format!("the target was accessible before removing {}", step.object));
                    }
                    self.check_step(&objects, step, target).map_err(|e| format!("remove {}: {e}", step.object))?;
                    let [x, y] = step.place.expect("checked");
                    let o = objects.get_mut(&step.object).expect("checked");
                    o.position[0] = x;
                    o.position[1] = y;
                }
                self.check_step(&objects, last, target).map_err(|e| format!("grasp {target}: {e}"))
            }
            PlanOutcome::Infeasible => {
                if !msg.steps.is_empty() {
                    return Err("an infeasible plan with steps".into());
                }
                let reason = msg.reason.as_ref().ok_or("infeasible without reason")?;
                if self.accessible(&objects, target) {
                    return Err("infeasible, yet the target is accessible at the root".into());
                }
                objects.retain(|id, o| id == target || !o.movable);
                match reason.code {
                    InfeasibleCode::UnmovableBlocker => {
                        if reason.blockers.is_empty() {
                            return Err("unmovable_blocker without blockers".into());
                        }
                        for b in &reason.blockers {
                            if !objects.contains_key(b) {
                                return Err(format!("blocker {b} is movable or unknown"));
                            }
                        }
                        if self.accessible(&objects, target) {
                            return Err("unmovable_blocker, yet the target is accessible among the unmovable objects alone".into());
                        }
                        Ok(())
                    }
                    InfeasibleCode::UnreachableTarget => {
                        let any_open = self.arms.iter().any(|&a| self.histogram(&objects, target, a).iter().any(|&v| v < self.params.threshold));
                        if any_open {
                            Ok(())
                        } else {
                            Err("unreachable_target, yet unmovable objects close every sector".into())
                        }
                    }
                    InfeasibleCode::BudgetSpent => {
                        let t = &msg.diagnostics.tree;
                        let deepest = t.nodes.iter().map(|n| n.depth).max().unwrap_or(0);
                        if t.budget_spent && (t.nodes.len() >= self.params.max_nodes || deepest >= self.params.max_depth) {
                            Ok(())
                        } else {
                            Err("budget_spent, yet no limit was reached".into())
                        }
                    }
                }
            }
        }
    }
}
