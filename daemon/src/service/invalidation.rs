//! When a world change makes a waiting plan stale.
//!
//! A plan is made on one world revision. A later change invalidates it when it can change the
//! plan's steps or make them unsafe:
//! - an object the plan touches (its target, an object it removes) disappears or changes, or
//! - the table changes (placements may leave it), or
//! - a hand the plan uses takes an object (it can grasp nothing else until it is free), or
//! - any other object appears, disappears or changes (in either version) with its footprint
//!   (the circle around it, so a long box counts by its ends) within `radius` of the target,
//!   of an object the plan removes, or of a placement spot: it may block an approach sector,
//!   a placement, or free a better one.
//!
//! Changes further away leave the plan waiting. The radius is `replan.invalidation_radius`
//! (default 0.25 m, about a hand's width beyond the objects near a grasp); a radius larger than
//! the table makes every change invalidate. An invalidated plan is replanned on the new
//! world under a new id and superseded.

use std::collections::{BTreeMap, BTreeSet};

use clearway_proto::{ObjectMsg, PlanMsg, ShapeMsg, WorldMsg};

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

/// Whether the change from `before` to `after` invalidates `plan` (see the module doc).
pub fn is_invalidated(plan: &PlanMsg, before: &WorldMsg, after: &WorldMsg, radius: f64) -> bool {
    if before.table != after.table {
        return true;
    }
    let newly_full = |arm| after.held.iter().any(|h| h.arm == arm) && !before.held.iter().any(|h| h.arm == arm);
    if plan.steps.iter().any(|s| newly_full(s.arm)) {
        return true;
    }
    let (old, new) = (by_id(before), by_id(after));
    let touched = touched_objects(plan);
    if touched.iter().any(|id| old.get(id.as_str()) != new.get(id.as_str())) {
        return true;
    }
    let spots = plan_spots(plan, before);
    let near = |o: &ObjectMsg| {
        let reach = radius + footprint_radius(o);
        spots.iter().any(|s| (o.position[0] - s[0]).hypot(o.position[1] - s[1]) <= reach)
    };
    let ids: BTreeSet<&str> = old.keys().chain(new.keys()).copied().collect();
    ids.into_iter().any(|id| {
        let (a, b) = (old.get(id), new.get(id));
        a != b && (a.is_some_and(|o| near(o)) || b.is_some_and(|o| near(o)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clearway_proto::{ArmName, ChecksMode, DiagnosticsMsg, PlanOutcome, StepAction, StepMsg, TableMsg};

    fn obj(id: &str, x: f64, y: f64) -> ObjectMsg {
        ObjectMsg {
            id: id.into(),
            label: "can".into(),
            attributes: Default::default(),
            movable: true,
            position: [x, y, 0.0],
            shape: ShapeMsg::Cylinder { radius: 0.03, height: 0.1 },
        }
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
        assert!(!is_invalidated(&plan(), &before, &world(moved), 0.25));
        let mut added = base();
        added.push(obj("new", 0.9, 0.5));
        assert!(!is_invalidated(&plan(), &before, &world(added), 0.25));
        assert!(!is_invalidated(&plan(), &before, &before.clone(), 0.25));
    }

    #[test]
    fn changes_to_touched_or_nearby_objects_invalidate() {
        let before = world(base());
        let mut target_moved = base();
        target_moved[0].position[0] += 0.01;
        assert!(is_invalidated(&plan(), &before, &world(target_moved), 0.25));
        let removed_gone: Vec<ObjectMsg> = base().into_iter().filter(|o| o.id != "1").collect();
        assert!(is_invalidated(&plan(), &before, &world(removed_gone), 0.25));
        let mut near_target = base();
        near_target.push(obj("new", 0.70, -0.1));
        assert!(is_invalidated(&plan(), &before, &world(near_target), 0.25));
        let mut on_the_spot = base();
        on_the_spot.push(obj("new", 0.42, -0.62));
        assert!(is_invalidated(&plan(), &before, &world(on_the_spot), 0.25));
        let mut far_moved_near = base();
        far_moved_near[2].position = [0.65, -0.25, 0.0];
        assert!(is_invalidated(&plan(), &before, &world(far_moved_near), 0.25));
        let mut table = world(base());
        table.table.x = [0.3, 0.9];
        assert!(is_invalidated(&plan(), &before, &table, 0.25));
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
        assert!(is_invalidated(&plan(), &before, &world(added), 0.25));
        // The same centre with a small footprint stays out of reach.
        bench.shape = ShapeMsg::Cylinder { radius: 0.005, height: 0.1 };
        let mut small = base();
        small.push(bench);
        assert!(!is_invalidated(&plan(), &before, &world(small), 0.25));
    }

    #[test]
    fn a_hand_the_plan_uses_taking_an_object_invalidates() {
        use clearway_proto::HeldMsg;
        let before = world(base());
        // The far object goes into the left hand: the right-arm plan stays.
        let mut left_full = world(base().into_iter().filter(|o| o.id != "far").collect());
        left_full.held.push(HeldMsg { arm: ArmName::Left, object: obj("far", 1.0, 0.7) });
        assert!(!is_invalidated(&plan(), &before, &left_full, 0.25));
        // Into the right hand: the plan's hand is full.
        let mut right_full = left_full.clone();
        right_full.held[0].arm = ArmName::Right;
        assert!(is_invalidated(&plan(), &before, &right_full, 0.25));
        // A hand that was full already changes nothing.
        assert!(!is_invalidated(&plan(), &right_full, &right_full.clone(), 0.25));
    }
}
