//! Where a hand holds its object after a grasp, from the grasp step's waypoints.
//!
//! A grasp step ends with the object lifted in the hand; its last waypoint is where the arm
//! then stands. The world keeps that posture and the object's place there, so that the other
//! arm's plans take the holding arm where it is and keep clear of the object in its hand.
//! The lift moves the hand straight up without turning it, so the object keeps its
//! orientation and moves by the hand's displacement from the grasp waypoint.

use clearway_proto::{HoldMsg, StepMsg, WaypointName};

/// The hold a succeeded grasp `step` leaves, for an object whose base centre was at
/// `position` when grasped; none when the step has no joints (planned with heuristic checks;
/// the server then asks the backend's `hold_by_ik`) or no grasp waypoint.
pub fn hold_of(step: &StepMsg, position: [f64; 3]) -> Option<HoldMsg> {
    let last = step.waypoints.last()?;
    let grasp = step.waypoints.iter().find(|w| w.name == WaypointName::Grasp)?;
    if last.joints.is_empty() {
        return None;
    }
    let (from, to) = (grasp.tcp.position, last.tcp.position);
    let moved = [0, 1, 2].map(|i| position[i] + (to[i] - from[i]));
    Some(HoldMsg { joints: last.joints.clone(), position: moved })
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use clearway_proto::{ArmName, PoseMsg, StepAction, WaypointMsg};

    use super::*;

    fn waypoint(name: WaypointName, z: f64, joints: &[(&str, f64)]) -> WaypointMsg {
        WaypointMsg {
            name,
            tcp: PoseMsg { position: [0.5, -0.2, z], quaternion: [0.0, 0.0, 0.0, 1.0] },
            joints: joints.iter().map(|&(n, v)| (n.to_owned(), v)).collect::<BTreeMap<_, _>>(),
        }
    }

    fn grasp(waypoints: Vec<WaypointMsg>) -> StepMsg {
        StepMsg { action: StepAction::Grasp, object: "T".into(), arm: ArmName::Right, sector: 0, phi: 0.0, p: 0.0, place: None, waypoints }
    }

    #[test]
    fn the_hold_is_the_last_waypoint_with_the_object_raised_by_the_lift() {
        let step = grasp(vec![
            waypoint(WaypointName::Pregrasp, 0.06, &[("j1", 0.1)]),
            waypoint(WaypointName::Grasp, 0.06, &[("j1", 0.2)]),
            waypoint(WaypointName::Lift, 0.11, &[("j1", 0.3)]),
        ]);
        let hold = hold_of(&step, [0.6, -0.2, 0.0]).unwrap();
        assert_eq!(hold.joints, BTreeMap::from([("j1".to_owned(), 0.3)]));
        assert_eq!(hold.position[..2], [0.6, -0.2]);
        assert!((hold.position[2] - 0.05).abs() < 1e-12, "{:?}", hold.position);
    }

    #[test]
    fn a_grasp_without_joints_leaves_no_hold() {
        assert_eq!(hold_of(&grasp(Vec::new()), [0.6, -0.2, 0.0]), None);
        let no_joints = grasp(vec![waypoint(WaypointName::Grasp, 0.06, &[]), waypoint(WaypointName::Lift, 0.11, &[])]);
        assert_eq!(hold_of(&no_joints, [0.6, -0.2, 0.0]), None);
    }
}
