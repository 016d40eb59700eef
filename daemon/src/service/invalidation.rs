//! When a world change makes a waiting plan stale.
//!
//! A plan is made on one world revision. The world it waits in invalidates it, compared with
//! that world (not with the previous revision, so that many small changes add up), when a
//! difference can change the plan's steps or make them unsafe:
//! - an object the plan touches (its target, an object it removes) disappears or changes, or
//! - the table changes (placements may leave it), or
//! - a hand the plan uses takes an object (it can grasp nothing else until it is free), or
//! - with full checks, the other arm's hold changes (it took an object and stands where its
//!   grasp left it, or it put its object down and is taken at rest again): the plan's
//!   configurations were checked against that arm where it stood, or
//! - any other object appears, disappears or changes (in either version) with its footprint
//!   (the circle around it, so a long box counts by its ends) within `radius` of the target,
//!   of an object the plan removes, or of a placement spot: it may block an approach sector,
//!   a placement, or free a better one.
//!
//! Changes further away leave the plan waiting. The radius is `replan.invalidation_radius`
//! (default 0.25 m, about a hand's width beyond the objects near a grasp); a radius larger than
//! the table makes every change invalidate. An object counts as changed only when it moved by
//! more than `replan.position_tolerance` (default 5 mm), turned by more than
//! `replan.yaw_tolerance` (default 0.02 rad), grew or shrank in a dimension by more than the
//! position tolerance, or changed in anything else (label, attributes, movable, shape kind); the
//! table counts as changed when an edge or its thickness moved by more than the position
//! tolerance. A camera's noise, in positions and in the sizes it measures, must not replan a
//! waiting plan at every frame, and a grasp tolerates millimetres. An
//! invalidated plan is replanned on the new world under a new id and superseded.

use std::collections::{BTreeMap, BTreeSet};

use clearway_proto::{ArmName, ChecksMode, HoldMsg, ObjectMsg, PlanMsg, ShapeMsg, TableMsg, WorldMsg};

/// What makes a difference between two worlds count, from `replan` of the config.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Staleness {
    /// How near a plan's objects and spots another object's footprint must come, metres.
    pub radius: f64,
    /// A move up to this distance, metres, is no change.
    pub position_tolerance: f64,
    /// A box turned up to this angle, radians, is no change.
    pub yaw_tolerance: f64,
}

impl Staleness {
    /// Exact comparison: every difference counts.
    pub fn exact(radius: f64) -> Self {
        Self { radius, position_tolerance: 0.0, yaw_tolerance: 0.0 }
    }

    /// Whether `a` and `b` (versions of one object, same id, either absent) differ beyond the
    /// tolerances.
    fn differ(&self, a: Option<&ObjectMsg>, b: Option<&ObjectMsg>) -> bool {
        let (a, b) = match (a, b) {
            (None, None) => return false,
            (Some(a), Some(b)) => (a, b),
            _ => return true,
        };
        let moved = a.position.iter().zip(&b.position).map(|(p, q)| (p - q).powi(2)).sum::<f64>().sqrt();
        let shape_differs = match (&a.shape, &b.shape) {
            (ShapeMsg::Box { size: s, yaw: y }, ShapeMsg::Box { size: t, yaw: z }) => {
                // Yaw wrapped to (-pi, pi]: a box turned by 2 pi is the same box.
                let turn = (y - z).sin().atan2((y - z).cos()).abs();
                s.iter().zip(t).any(|(s, t)| self.lengths_differ(*s, *t)) || turn > self.yaw_tolerance
            }
            (ShapeMsg::Cylinder { radius: r, height: h }, ShapeMsg::Cylinder { radius: q, height: g }) => {
                self.lengths_differ(*r, *q) || self.lengths_differ(*h, *g)
            }
            _ => true,
        };
        moved > self.position_tolerance || shape_differs || a.label != b.label || a.attributes != b.attributes || a.movable != b.movable
    }

    /// Whether two measurements of one length (a size, a table edge) differ by more than the
    /// position tolerance: perception measures sizes and the table with the noise it measures
    /// positions with.
    fn lengths_differ(&self, a: f64, b: f64) -> bool {
        (a - b).abs() > self.position_tolerance
    }

    /// Whether two versions of the table differ beyond the tolerance in an edge or the
    /// thickness.
    fn tables_differ(&self, a: &TableMsg, b: &TableMsg) -> bool {
        a.x.iter().chain(&a.y).zip(b.x.iter().chain(&b.y)).any(|(p, q)| self.lengths_differ(*p, *q))
            || self.lengths_differ(a.thickness, b.thickness)
    }
}

/// Ids the plan acts on: its target and every object a step moves.
pub fn touched_objects(plan: &PlanMsg) -> BTreeSet<String> {
    let mut ids: BTreeSet<String> = plan.steps.iter().map(|s| s.object.clone()).collect();
    ids.insert(plan.target.clone());
    ids
}

/// The [x, y] spots the plan depends on in `world`: touched objects' positions, placements.
pub fn plan_spots(plan: &PlanMsg, world: &WorldMsg) -> Vec<[f64; 2]> {
    let touched = touched_objects(plan);
    let mut spots: Vec<[f64; 2]> =
        world.objects.iter().filter(|o| touched.contains(&o.id)).map(|o| [o.position[0], o.position[1]]).collect();
    spots.extend(plan.steps.iter().filter_map(|s| s.place));
    spots
}

/// The radius of the circle around an object's footprint, metres: a cylinder's radius, half
/// a box's diagonal.
fn footprint_radius(o: &ObjectMsg) -> f64 {
    match &o.shape {
        ShapeMsg::Cylinder { radius, .. } => *radius,
        ShapeMsg::Box { size, .. } => 0.5 * size[0].hypot(size[1]),
    }
}

fn by_id(world: &WorldMsg) -> BTreeMap<&str, &ObjectMsg> {
    world.objects.iter().map(|o| (o.id.as_str(), o)).collect()
}

/// What `arm` holds and where it stands with it, when the world knows (a hold).
fn hold_in(world: &WorldMsg, arm: ArmName) -> Option<(&str, &HoldMsg)> {
    world.held.iter().find(|h| h.arm == arm).and_then(|h| Some((h.object.id.as_str(), h.hold.as_ref()?)))
}

/// Whether `now` invalidates `plan`, made on `made_on` (see the module doc).
pub fn is_invalidated(plan: &PlanMsg, made_on: &WorldMsg, now: &WorldMsg, rules: &Staleness) -> bool {
    if rules.tables_differ(&made_on.table, &now.table) {
        return true;
    }
    let newly_full = |arm| now.held.iter().any(|h| h.arm == arm) && !made_on.held.iter().any(|h| h.arm == arm);
    if plan.steps.iter().any(|s| newly_full(s.arm)) {
        return true;
    }
    if plan.checks == ChecksMode::Full && [ArmName::Right, ArmName::Left].into_iter().any(|arm| hold_in(made_on, arm) != hold_in(now, arm)) {
        return true;
    }
    let (old, new) = (by_id(made_on), by_id(now));
    let touched = touched_objects(plan);
    if touched.iter().any(|id| rules.differ(old.get(id.as_str()).copied(), new.get(id.as_str()).copied())) {
        return true;
    }
    let spots = plan_spots(plan, made_on);
    let near = |o: &ObjectMsg| {
        let reach = rules.radius + footprint_radius(o);
        spots.iter().any(|s| (o.position[0] - s[0]).hypot(o.position[1] - s[1]) <= reach)
    };
    let ids: BTreeSet<&str> = old.keys().chain(new.keys()).copied().collect();
    ids.into_iter().any(|id| {
        let (a, b) = (old.get(id).copied(), new.get(id).copied());
        rules.differ(a, b) && (a.is_some_and(near) || b.is_some_and(near))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::test_objects::cylinder_at;
    use clearway_proto::{DiagnosticsMsg, PlanOutcome, StepAction, StepMsg};

    fn obj(id: &str, x: f64, y: f64) -> ObjectMsg {
        cylinder_at(id, "can", x, y)
    }

    fn world(objects: Vec<ObjectMsg>) -> WorldMsg {
        WorldMsg { robot: "justin".into(), revision: 1, table: TableMsg { x: [0.3, 1.1], y: [-0.8, 0.8], thickness: 0.05 }, objects, held: vec![] }
    }

    fn step(action: StepAction, object: &str, place: Option<[f64; 2]>) -> StepMsg {
        StepMsg { action, object: object.into(), arm: ArmName::Right, sector: 3, phi: 0.3, p: 0.01, place, waypoints: vec![] }
    }

    fn plan() -> PlanMsg {
        PlanMsg {
            plan_id: "p".into(),
            world_revision: 1,
            status: PlanOutcome::Ok,
            reason: None,
            target: "T".into(),
            alternatives: vec![],
            arms: vec![ArmName::Right],
            checks: ChecksMode::Full,
            steps: vec![step(StepAction::Remove, "1", Some([0.4, -0.6])), step(StepAction::Grasp, "T", None)],
            diagnostics: DiagnosticsMsg::default(),
        }
    }

    fn base() -> Vec<ObjectMsg> {
        vec![obj("T", 0.62, -0.2), obj("1", 0.4, -0.29), obj("far", 1.0, 0.7)]
    }

    #[test]
    fn changes_far_away_keep_the_plan() {
        let before = world(base());
        let mut moved = base();
        moved[2].position = [1.0, 0.6, 0.0];
        assert!(!is_invalidated(&plan(), &before, &world(moved), &Staleness::exact(0.25)));
        let mut added = base();
        added.push(obj("new", 0.9, 0.5));
        assert!(!is_invalidated(&plan(), &before, &world(added), &Staleness::exact(0.25)));
        assert!(!is_invalidated(&plan(), &before, &before.clone(), &Staleness::exact(0.25)));
    }

    #[test]
    fn changes_to_touched_or_nearby_objects_invalidate() {
        let before = world(base());
        let mut target_moved = base();
        target_moved[0].position[0] += 0.01;
        assert!(is_invalidated(&plan(), &before, &world(target_moved), &Staleness::exact(0.25)));
        let removed_gone: Vec<ObjectMsg> = base().into_iter().filter(|o| o.id != "1").collect();
        assert!(is_invalidated(&plan(), &before, &world(removed_gone), &Staleness::exact(0.25)));
        let mut near_target = base();
        near_target.push(obj("new", 0.70, -0.1));
        assert!(is_invalidated(&plan(), &before, &world(near_target), &Staleness::exact(0.25)));
        let mut on_the_spot = base();
        on_the_spot.push(obj("new", 0.42, -0.62));
        assert!(is_invalidated(&plan(), &before, &world(on_the_spot), &Staleness::exact(0.25)));
        let mut far_moved_near = base();
        far_moved_near[2].position = [0.65, -0.25, 0.0];
        assert!(is_invalidated(&plan(), &before, &world(far_moved_near), &Staleness::exact(0.25)));
        let mut table = world(base());
        table.table.x = [0.3, 0.9];
        assert!(is_invalidated(&plan(), &before, &table, &Staleness::exact(0.25)));
    }

    /// A long object counts by its extent, not its centre: a bench whose centre is 0.26 m
    /// from a placement spot but whose end covers it makes the plan stale.
    #[test]
    fn a_large_object_over_a_spot_invalidates_though_its_centre_is_far() {
        let before = world(base());
        let mut bench = obj("bench", 0.4 + 0.26, -0.6);
        bench.shape = ShapeMsg::Box { size: [0.6, 0.1, 0.1], yaw: 0.0 };
        let mut added = base();
        added.push(bench.clone());
        assert!(is_invalidated(&plan(), &before, &world(added), &Staleness::exact(0.25)));
        // The same centre with a small footprint stays out of reach.
        bench.shape = ShapeMsg::Cylinder { radius: 0.005, height: 0.1 };
        let mut small = base();
        small.push(bench);
        assert!(!is_invalidated(&plan(), &before, &world(small), &Staleness::exact(0.25)));
    }

    #[test]
    fn a_hand_the_plan_uses_taking_an_object_invalidates() {
        use clearway_proto::HeldMsg;
        let before = world(base());
        // The far object goes into the left hand: the right-arm plan stays.
        let mut left_full = world(base().into_iter().filter(|o| o.id != "far").collect());
        left_full.held.push(HeldMsg { arm: ArmName::Left, object: obj("far", 1.0, 0.7), hold: None });
        assert!(!is_invalidated(&plan(), &before, &left_full, &Staleness::exact(0.25)));
        // Into the right hand: the plan's hand is full.
        let mut right_full = left_full.clone();
        right_full.held[0].arm = ArmName::Right;
        assert!(is_invalidated(&plan(), &before, &right_full, &Staleness::exact(0.25)));
        // A hand that was full already changes nothing.
        assert!(!is_invalidated(&plan(), &right_full, &right_full.clone(), &Staleness::exact(0.25)));
    }

    #[test]
    fn the_other_arm_standing_elsewhere_invalidates_a_plan_with_full_checks() {
        use clearway_proto::{HeldMsg, HoldMsg};
        let before = world(base());
        let hold = HoldMsg { joints: [("left_arm_joint1".to_owned(), 0.4)].into(), position: [1.0, 0.7, 0.05] };
        let mut holding = world(base().into_iter().filter(|o| o.id != "far").collect());
        holding.held.push(HeldMsg { arm: ArmName::Left, object: obj("far", 1.0, 0.7), hold: Some(hold.clone()) });
        assert!(is_invalidated(&plan(), &before, &holding, &Staleness::exact(0.25)), "the left arm left rest");
        let heuristic = PlanMsg { checks: ChecksMode::Heuristic, ..plan() };
        assert!(!is_invalidated(&heuristic, &before, &holding, &Staleness::exact(0.25)), "heuristic plans check no arm");
        assert!(!is_invalidated(&plan(), &holding, &holding.clone(), &Staleness::exact(0.25)));
        // The arm moved with its object, or put it down and rests again.
        let mut moved = holding.clone();
        moved.held[0].hold.as_mut().unwrap().joints.insert("left_arm_joint1".to_owned(), 0.5);
        assert!(is_invalidated(&plan(), &holding, &moved, &Staleness::exact(0.25)));
        assert!(is_invalidated(&plan(), &holding, &world(base()), &Staleness::exact(0.25)));
    }

    #[test]
    fn moves_within_the_tolerance_are_no_change_but_they_add_up() {
        let rules = Staleness { radius: 0.25, position_tolerance: 0.005, yaw_tolerance: 0.02 };
        let made_on = world(base());
        let mut jitter = base();
        jitter[0].position[0] += 0.003;
        jitter[1].position[1] -= 0.004;
        assert!(!is_invalidated(&plan(), &made_on, &world(jitter.clone()), &rules));
        // Compared with the plan's own world, drift in one direction counts once it adds up.
        jitter[0].position[0] += 0.003;
        assert!(is_invalidated(&plan(), &made_on, &world(jitter), &rules));
        // Anything but the pose still counts at once.
        let mut recoloured = base();
        recoloured[0].attributes.insert("color".into(), "red".into());
        assert!(is_invalidated(&plan(), &made_on, &world(recoloured), &rules));
        // A box near the target turned a little, then a lot, then by a full turn.
        let mut boxed = base();
        boxed.push(ObjectMsg { shape: ShapeMsg::Box { size: [0.1, 0.1, 0.1], yaw: 0.0 }, ..obj("b", 0.7, -0.2) });
        let made_on = world(boxed.clone());
        let turned = |yaw: f64| {
            let mut w = boxed.clone();
            w[3].shape = ShapeMsg::Box { size: [0.1, 0.1, 0.1], yaw };
            world(w)
        };
        assert!(!is_invalidated(&plan(), &made_on, &turned(0.01), &rules));
        assert!(is_invalidated(&plan(), &made_on, &turned(0.1), &rules));
        assert!(!is_invalidated(&plan(), &made_on, &turned(2.0 * std::f64::consts::PI), &rules));
    }

    /// Sizes and the table are measured with the noise of positions: changes within the
    /// position tolerance are no change, larger ones and a change of shape kind count.
    #[test]
    fn size_and_table_noise_within_the_tolerance_is_no_change() {
        let rules = Staleness { radius: 0.25, position_tolerance: 0.005, yaw_tolerance: 0.02 };
        let made_on = world(base());
        let resized = |radius: f64, height: f64| {
            let mut w = base();
            w[0].shape = ShapeMsg::Cylinder { radius, height };
            world(w)
        };
        assert!(!is_invalidated(&plan(), &made_on, &resized(0.0301, 0.1001), &rules));
        assert!(!is_invalidated(&plan(), &made_on, &resized(0.034, 0.096), &rules));
        assert!(is_invalidated(&plan(), &made_on, &resized(0.036, 0.1), &rules));
        assert!(is_invalidated(&plan(), &made_on, &resized(0.03, 0.11), &rules));
        let mut boxed = base();
        boxed[0].shape = ShapeMsg::Box { size: [0.06, 0.06, 0.1], yaw: 0.0 };
        assert!(is_invalidated(&plan(), &made_on, &world(boxed), &rules), "a cylinder seen as a box is another object");
        let table = |x1: f64, thickness: f64| {
            let mut w = world(base());
            w.table = TableMsg { x: [0.3, x1], y: [-0.8, 0.8], thickness };
            w
        };
        assert!(!is_invalidated(&plan(), &made_on, &table(1.1001, 0.0501), &rules));
        assert!(is_invalidated(&plan(), &made_on, &table(1.09, 0.05), &rules));
        assert!(is_invalidated(&plan(), &made_on, &table(1.1, 0.06), &rules));
        // Exact rules count every difference, as before.
        assert!(is_invalidated(&plan(), &made_on, &resized(0.0301, 0.1), &Staleness::exact(0.25)));
        assert!(is_invalidated(&plan(), &made_on, &table(1.1001, 0.05), &Staleness::exact(0.25)));
    }
}
