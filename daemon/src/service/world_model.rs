//! The daemon's world model: what perception reported, changed by executed steps, with a
//! revision that increases by one with every change. Every mutation validates first, so a
//! refused message leaves the world as it was.
//!
//! Every message taken counts as a change, a scene republished as it was included: the
//! revision then tells a publisher that its message arrived and was taken (`clearway scene
//! publish` waits for it), and what perception last saw (its stamps) did change. Nothing
//! else follows from the number alone: waiting plans are replanned by what the world's content
//! is (see `invalidation`), so an unchanged scene replans nothing.

use std::collections::BTreeMap;

use clearway_proto::{ArmName, ErrorCode, ErrorMsg, HeldMsg, HoldMsg, ObjectMsg, SceneMsg, TableMsg, WorldMsg};

use tracing::{info, warn};

use super::validate::{validate_object, validate_scene};

/// The table of method.md when perception reports none: x in [0.30, 1.10], y in
/// [-0.80, 0.80], 0.05 thick.
pub fn default_table() -> TableMsg {
    TableMsg { x: [0.30, 1.10], y: [-0.80, 0.80], thickness: 0.05 }
}

/// The longest a camera frame may take from capture to the daemon, seconds: a scene stamped
/// later than that before the last one, or an executed step stamped later than that after a
/// scene, means the two clocks disagree rather than a slow frame.
pub const MAX_FRAME_DELAY_S: f64 = 10.0;

/// Whether a report stamped `stamp` was captured before something that happened at `at`,
/// by at most [`MAX_FRAME_DELAY_S`]: farther back, the two clocks disagree.
fn captured_before(stamp: f64, at: f64) -> bool {
    stamp < at && at - stamp <= MAX_FRAME_DELAY_S
}

/// When `scene` saw each object it lists: the object's own stamp, or the scene's.
fn views(scene: &SceneMsg) -> BTreeMap<&str, Option<f64>> {
    scene.objects.iter().map(|o| (o.id.as_str(), o.stamp.or(scene.stamp))).collect()
}

/// Objects on the table and in the hands, with a revision.
#[derive(Debug, Clone)]
pub struct WorldModel {
    robot: String,
    revision: u64,
    table: TableMsg,
    objects: BTreeMap<String, ObjectMsg>,
    held: Vec<HeldMsg>,
    max_objects: usize,
    /// The stamp of the last stamped scene taken: earlier stamps are out of order.
    last_stamp: Option<f64>,
    /// Per object, the stamp of the last executed step that changed it (a grasp, a removal),
    /// while no stamped scene as new has come: a scene captured before the step, delivered
    /// after it, must not undo it.
    effects: BTreeMap<String, f64>,
    /// Per object on the table, the stamp of the last stamped report of it taken (its own
    /// stamp, or its scene's): a per-object update stamped earlier is out of order.
    seen: BTreeMap<String, f64>,
}

impl WorldModel {
    /// An empty world (revision 0) of robot `robot` holding at most `max_objects` objects.
    pub fn new(robot: &str, max_objects: usize) -> Self {
        Self {
            robot: robot.to_owned(),
            revision: 0,
            table: default_table(),
            objects: BTreeMap::new(),
            held: Vec::new(),
            max_objects,
            last_stamp: None,
            effects: BTreeMap::new(),
            seen: BTreeMap::new(),
        }
    }

    /// The current revision.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The table objects stand on.
    pub fn table(&self) -> &TableMsg {
        &self.table
    }

    /// One object on the table.
    pub fn object(&self, id: &str) -> Option<&ObjectMsg> {
        self.objects.get(id)
    }

    /// The objects on the table, by id.
    pub fn objects(&self) -> impl Iterator<Item = &ObjectMsg> {
        self.objects.values()
    }

    /// The world as `WorldMsg` (objects sorted by id).
    pub fn snapshot(&self) -> WorldMsg {
        WorldMsg {
            robot: self.robot.clone(),
            revision: self.revision,
            table: self.table.clone(),
            objects: self.objects.values().cloned().collect(),
            held: self.held.clone(),
        }
    }

    fn bump(&mut self) -> u64 {
        self.revision += 1;
        self.revision
    }

    /// Replaces the table's objects with a full scene (held objects it lists are put back on
    /// the table); returns the new revision.
    ///
    /// A scene stamped earlier than the last stamped scene taken is refused: frames can arrive
    /// out of order (two perception nodes, a replay, a slow pipeline), and a late one would
    /// put back what a newer one moved or took away. One stamped more than
    /// [`MAX_FRAME_DELAY_S`] earlier is no late frame but a reset of perception's clock (a
    /// restarted simulation, a replayed log, a clock step): it is taken, and the stamps seen
    /// so far are forgotten, so that one bad stamp cannot shut perception out for good.
    ///
    /// Objects that an executed step changed, or a per-object update reported, after the
    /// scene saw them, by at most [`MAX_FRAME_DELAY_S`], keep the world's version (in the hand,
    /// at the placement, where the update put them); see [`Self::kept_against`]. Held objects
    /// the scene does not list stay in the hand (a camera sees the table), with what is known
    /// of them. Objects a stamped scene no longer shows are gone as of its stamp: a late
    /// update of one is out of order.
    pub fn replace(&mut self, scene: SceneMsg) -> Result<u64, ErrorMsg> {
        self.replace_with(scene, true)
    }

    /// [`Self::replace`] taking every object the scene lists as it has it, executed steps and
    /// newer updates or not: for a late scene whose objects the world's newer ones would run
    /// into.
    pub fn replace_as_perceived(&mut self, scene: SceneMsg) -> Result<u64, ErrorMsg> {
        self.replace_with(scene, false)
    }

    fn replace_with(&mut self, scene: SceneMsg, keep_newer: bool) -> Result<u64, ErrorMsg> {
        validate_scene(&scene, self.max_objects)?;
        if let (Some(stamp), Some(last)) = (scene.stamp, self.last_stamp) {
            if stamp < last - MAX_FRAME_DELAY_S {
                warn!(stamp, last, "a scene stamped far earlier than the last one: perception's clock was reset; its stamps start again");
                self.last_stamp = None;
                self.effects.clear();
                self.seen.clear();
            } else if stamp < last {
                return Err(ErrorMsg {
                    code: ErrorCode::InvalidValue,
                    message: format!(
                        "the scene is stamped {stamp} s, earlier than the last scene taken ({last} s): an out-of-order frame is dropped"
                    ),
                });
            }
        }
        self.last_stamp = scene.stamp.or(self.last_stamp);
        let newer = if keep_newer { self.kept_against(&scene) } else { BTreeMap::new() };
        let views: BTreeMap<String, Option<f64>> = views(&scene).into_iter().map(|(id, view)| (id.to_owned(), view)).collect();
        self.table = scene.table.unwrap_or_else(default_table);
        let mut objects = BTreeMap::new();
        for object in scene.objects.into_iter().filter(|o| !newer.contains_key(&o.id)) {
            objects.insert(object.id.clone(), ObjectMsg { stamp: None, ..object });
        }
        for id in newer.keys() {
            if let Some(kept) = self.objects.get(id) {
                objects.insert(id.clone(), kept.clone());
            }
        }
        if !newer.is_empty() {
            info!(
                objects = ?newer.keys().collect::<Vec<_>>(),
                stamp = scene.stamp,
                "the scene saw these objects before executed steps or updates changed them: they keep the world's version"
            );
        }
        let before = std::mem::replace(&mut self.objects, objects);
        let objects = &self.objects;
        self.held.retain(|h| !objects.contains_key(&h.object.id));
        let held = &self.held;
        let in_hand = |id: &str| held.iter().any(|h| h.object.id == id);
        // What is known of when perception saw each object: the kept objects and those in a
        // hand keep theirs, the others take the scene's; those it no longer shows are gone as
        // of its stamp, and such marks last while a late update could still come.
        let mut seen = BTreeMap::new();
        for (id, &at) in &self.seen {
            let keep = if objects.contains_key(id) || in_hand(id) {
                newer.contains_key(id) || in_hand(id)
            } else if before.contains_key(id) {
                scene.stamp.is_none() // gone now: marked with the scene's stamp below, if it has one
            } else {
                scene.stamp.is_none_or(|now| now - at <= MAX_FRAME_DELAY_S)
            };
            if keep {
                seen.insert(id.clone(), at);
            }
        }
        for (id, view) in &views {
            if let (Some(at), false) = (view, newer.contains_key(id)) {
                seen.insert(id.clone(), *at);
            }
        }
        if let Some(now) = scene.stamp {
            for id in before.keys().filter(|id| !objects.contains_key(*id) && !in_hand(id)) {
                seen.insert(id.clone(), now);
            }
        }
        self.seen = seen;
        // A step's stamp is kept while its object is in the world and no stamped report seen
        // after the step took the word on it: held objects the scene does not list, and the
        // kept ones, keep theirs. An unstamped report (an executor's republish) counts as now
        // but leaves them: a camera's late frame may still come.
        self.effects.retain(|id, _| {
            let listed = views.get(id);
            (objects.contains_key(id) || in_hand(id)) && (newer.contains_key(id) || listed.is_none_or(|view| view.is_none()))
        });
        self.forget_oldest_marks();
        Ok(self.bump())
    }

    /// Bounds the marks of objects gone: at most the object limit of them, the newest kept.
    fn forget_oldest_marks(&mut self) {
        let mut gone: Vec<(f64, String)> = self
            .seen
            .iter()
            .filter(|(id, _)| !self.objects.contains_key(*id) && self.hand_holding(id).is_none())
            .map(|(id, &at)| (at, id.clone()))
            .collect();
        if gone.len() > self.max_objects {
            gone.sort_by(|a, b| a.0.total_cmp(&b.0));
            let excess = gone.len() - self.max_objects;
            for (_, id) in gone.into_iter().take(excess) {
                self.seen.remove(&id);
            }
        }
    }

    /// The objects (with the newer stamps) that keep the world's version against `scene`:
    /// those an executed step changed, or a per-object update reported, after the scene saw
    /// them (an object's own stamp, else the scene's), by at most [`MAX_FRAME_DELAY_S`] (a
    /// later step or update means clocks that disagree, and the scene's word wins). Unstamped
    /// reports count as now and keep nothing. Held objects the scene does not list need no
    /// keeping: they stay in the hand.
    pub fn kept_against(&self, scene: &SceneMsg) -> BTreeMap<String, f64> {
        let views = views(scene);
        let seen_at = |id: &str| views.get(id).copied().unwrap_or(scene.stamp);
        let effects = self.effects.iter().map(|(id, &at)| (id, at));
        let updates = self.seen.iter().filter(|(id, _)| self.objects.contains_key(*id)).map(|(id, &at)| (id, at));
        let mut kept = BTreeMap::new();
        for (id, at) in effects.chain(updates) {
            if seen_at(id).is_some_and(|stamp| captured_before(stamp, at)) {
                let newest = kept.entry(id.clone()).or_insert(at);
                *newest = newest.max(at);
            }
        }
        kept
    }

    /// Refuses an update of one object that comes out of order: stamped earlier than the last
    /// stamped report of the object taken, or captured before an executed step changed the
    /// object (the step's effect stands), each by at most [`MAX_FRAME_DELAY_S`]. Farther back
    /// is a reset of perception's clock, and the update is taken. Unstamped updates count as
    /// now.
    pub fn check_update_order(&self, object: &ObjectMsg) -> Result<(), ErrorMsg> {
        let (Some(stamp), id) = (object.stamp, &object.id) else { return Ok(()) };
        if let Some(&last) = self.seen.get(id).filter(|&&last| captured_before(stamp, last)) {
            let last_report = if self.objects.contains_key(id) || self.hand_holding(id).is_some() {
                format!("the last report of it taken ({last} s)")
            } else {
                format!("the scene of {last} s, which no longer showed it")
            };
            return Err(ErrorMsg {
                code: ErrorCode::InvalidValue,
                message: format!("the update of {id:?} is stamped {stamp} s, earlier than {last_report}: an out-of-order update is dropped"),
            });
        }
        if let Some(&at) = self.effects.get(id).filter(|&&at| captured_before(stamp, at)) {
            let change = match self.hand_holding(id) {
                Some(arm) => format!("put it in the {} hand", arm.as_str()),
                None => "moved it".to_owned(),
            };
            return Err(ErrorMsg {
                code: ErrorCode::InvalidValue,
                message: format!(
                    "the update of {id:?} was captured at {stamp} s, before the executed step at {at} s that {change}: the step's effect stands, and a report captured after the step is taken"
                ),
            });
        }
        Ok(())
    }

    /// Drops what is known of object `id` newer than a scene (the stamp of the step that last
    /// changed it, and of its last update): the next scene's word on it is taken, however
    /// late.
    pub fn forget_newer(&mut self, id: &str) {
        self.effects.remove(id);
        self.seen.remove(id);
    }

    /// Notes that an executed step changed object `id` at `stamp` (seconds, the clock of the
    /// scenes' stamps): a stamped scene captured earlier (by at most [`MAX_FRAME_DELAY_S`])
    /// keeps the step's effect on it.
    pub fn record_effect(&mut self, id: &str, stamp: f64) {
        self.effects.insert(id.to_owned(), stamp);
    }

    /// Adds or replaces one object; returns the new revision.
    pub fn upsert(&mut self, object: ObjectMsg) -> Result<u64, ErrorMsg> {
        validate_object(&object)?;
        self.check_update_order(&object)?;
        if !self.objects.contains_key(&object.id) && self.objects.len() >= self.max_objects {
            return Err(ErrorMsg {
                code: ErrorCode::PayloadTooLarge,
                message: format!("the world already holds {} objects, the limit", self.max_objects),
            });
        }
        self.held.retain(|h| h.object.id != object.id);
        match object.stamp {
            Some(stamp) => {
                if self.seen.get(&object.id).is_some_and(|&last| stamp < last) {
                    warn!(object = %object.id, stamp, "an update stamped far earlier than the last report of the object: perception's clock was reset");
                }
                self.seen.insert(object.id.clone(), stamp);
                self.effects.remove(&object.id);
            }
            None => {
                self.seen.remove(&object.id);
            }
        }
        self.objects.insert(object.id.clone(), ObjectMsg { stamp: None, ..object });
        Ok(self.bump())
    }

    /// Removes one object from the table or from a hand; returns the new revision.
    ///
    /// A delete of a held object empties its hand: the object left the robot (it was handed
    /// over, after "bring me"), and perception is the one to tell. Without it the hand would
    /// stay full until the object was reported back on the table.
    pub fn delete(&mut self, id: &str) -> Result<u64, ErrorMsg> {
        self.seen.remove(id);
        if self.objects.remove(id).is_none() {
            let held = self.held.len();
            self.held.retain(|h| h.object.id != id);
            if self.held.len() == held {
                return Err(ErrorMsg {
                    code: ErrorCode::UnknownObject,
                    message: format!("the world of {} has no object {id:?}, on the table or in a hand", self.robot),
                });
            }
        }
        self.effects.remove(id);
        Ok(self.bump())
    }

    /// The arm whose hand holds object `id`, if one does.
    pub fn hand_holding(&self, id: &str) -> Option<ArmName> {
        self.held.iter().find(|h| h.object.id == id).map(|h| h.arm)
    }

    /// The id of the object the hand of `arm` holds, if any.
    pub fn holding(&self, arm: ArmName) -> Option<&str> {
        self.held.iter().find(|h| h.arm == arm).map(|h| h.object.id.as_str())
    }

    /// The effect of a succeeded `remove`: the object now stands at `place` ([x, y]).
    ///
    /// A placement off the table as it is now (perception may have measured the table again
    /// since the plan was made) is refused and the object stays where perception last saw it:
    /// a world with an object off its table could not be planned on, and perception's next
    /// scene tells where the object really is.
    pub fn move_object(&mut self, id: &str, place: [f64; 2]) -> Result<u64, ErrorMsg> {
        if !place.iter().all(|v| v.is_finite()) {
            return Err(ErrorMsg { code: ErrorCode::InvalidValue, message: format!("placement {place:?} is not finite") });
        }
        let t = &self.table;
        if !(t.x[0] <= place[0] && place[0] <= t.x[1] && t.y[0] <= place[1] && place[1] <= t.y[1]) {
            return Err(ErrorMsg {
                code: ErrorCode::InvalidValue,
                message: format!(
                    "placement {place:?} of {id:?} is off the table (x {:?}, y {:?}); the object stays where perception last saw it",
                    t.x, t.y
                ),
            });
        }
        let object = self.objects.get_mut(id).ok_or_else(|| Self::unknown_in(&self.robot, id))?;
        object.position[0] = place[0];
        object.position[1] = place[1];
        Ok(self.bump())
    }

    /// Takes back the changes made since `earlier` (a clone of this model) while keeping the
    /// revision: it never goes back, since plan statuses may already name the later one.
    pub fn roll_back_to(&mut self, earlier: WorldModel) {
        let revision = self.revision.max(earlier.revision);
        *self = earlier;
        self.revision = revision;
    }

    /// The effect of a succeeded `grasp`: the object leaves the table for the hand `arm`,
    /// which holds it where `hold` says (when the grasp's waypoints told).
    pub fn attach(&mut self, id: &str, arm: ArmName, hold: Option<HoldMsg>) -> Result<u64, ErrorMsg> {
        let object = self.objects.remove(id).ok_or_else(|| Self::unknown_in(&self.robot, id))?;
        self.hold(object, arm, hold)
    }

    /// The effect of a succeeded `grasp` whose target perception already took off the table:
    /// the hand `arm` now holds `object`, where `hold` says.
    pub fn hold(&mut self, object: ObjectMsg, arm: ArmName, hold: Option<HoldMsg>) -> Result<u64, ErrorMsg> {
        self.objects.remove(&object.id);
        self.held.retain(|h| h.arm != arm && h.object.id != object.id);
        self.held.push(HeldMsg { arm, object, hold });
        self.held.sort_by_key(|h| h.arm);
        Ok(self.bump())
    }

    fn unknown_in(robot: &str, id: &str) -> ErrorMsg {
        ErrorMsg { code: ErrorCode::UnknownObject, message: format!("the world of {robot} has no object {id:?} on the table") }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::service::test_objects::cylinder_at;

    fn cyl(id: &str, x: f64) -> ObjectMsg {
        cylinder_at(id, "cup", x, 0.0)
    }

    fn scene(objects: Vec<ObjectMsg>) -> SceneMsg {
        SceneMsg { objects, table: None, seq: None, stamp: None }
    }

    #[test]
    fn scenes_replace_puts_upsert_deletes_remove_and_revision_counts() {
        let mut w = WorldModel::new("justin", 10);
        assert_eq!(w.revision(), 0);
        assert_eq!(w.replace(scene(vec![cyl("a", 0.5), cyl("b", 0.6)])).unwrap(), 1);
        assert_eq!(w.replace(scene(vec![cyl("c", 0.7)])).unwrap(), 2);
        let ids: Vec<String> = w.snapshot().objects.into_iter().map(|o| o.id).collect();
        assert_eq!(ids, vec!["c"]);
        assert_eq!(w.upsert(cyl("a", 0.4)).unwrap(), 3);
        assert_eq!(w.upsert(cyl("a", 0.45)).unwrap(), 4);
        assert_eq!(w.object("a").unwrap().position[0], 0.45);
        assert_eq!(w.delete("c").unwrap(), 5);
        let snap = w.snapshot();
        assert_eq!(snap.revision, 5);
        assert_eq!(snap.objects.len(), 1);
        assert_eq!(snap.table, default_table());
    }

    #[test]
    fn refused_messages_leave_the_world_unchanged() {
        let mut w = WorldModel::new("justin", 2);
        w.replace(scene(vec![cyl("a", 0.5)])).unwrap();
        let before = w.snapshot();
        let mut nan = cyl("b", 0.5);
        nan.position[2] = f64::NAN;
        assert!(w.upsert(nan).is_err());
        assert!(w.replace(scene(vec![cyl("x", 0.5), cyl("x", 0.6)])).is_err());
        assert!(w.replace(scene(vec![cyl("x", 0.5), cyl("y", 0.6), cyl("z", 0.7)])).is_err());
        assert_eq!(w.delete("nope").unwrap_err().code, ErrorCode::UnknownObject);
        w.upsert(cyl("b", 0.6)).unwrap();
        assert_eq!(w.upsert(cyl("c", 0.7)).unwrap_err().code, ErrorCode::PayloadTooLarge);
        assert_eq!(w.snapshot().revision, before.revision + 1);
        assert!(w.object("c").is_none());
    }

    #[test]
    fn executed_steps_move_and_attach_objects() {
        let mut w = WorldModel::new("justin", 10);
        w.replace(scene(vec![cyl("a", 0.5), cyl("T", 0.6)])).unwrap();
        assert_eq!(w.move_object("a", [0.4, -0.6]).unwrap(), 2);
        assert_eq!(w.object("a").unwrap().position, [0.4, -0.6, 0.0]);
        assert_eq!(w.attach("T", ArmName::Right, None).unwrap(), 3);
        let snap = w.snapshot();
        assert!(snap.objects.iter().all(|o| o.id != "T"));
        assert_eq!(snap.held.len(), 1);
        assert_eq!(snap.held[0].arm, ArmName::Right);
        assert_eq!(snap.held[0].object.id, "T");
        assert!(w.attach("T", ArmName::Left, None).is_err(), "a held object is not on the table");
        let earlier = w.clone();
        w.move_object("a", [0.5, 0.1]).unwrap();
        w.roll_back_to(earlier.clone());
        assert_eq!(w.object("a"), earlier.object("a"));
        assert_eq!(w.revision(), earlier.revision() + 1, "the revision never goes back");
        let before = w.snapshot();
        let off = w.move_object("a", [0.2, 0.0]).unwrap_err();
        assert!(off.message.contains("off the table"), "{}", off.message);
        assert_eq!(w.snapshot(), before, "a refused move changes nothing");
        // Perception seeing it on the table again puts it back.
        w.upsert(cyl("T", 0.6)).unwrap();
        assert!(w.snapshot().held.is_empty());
    }

    #[test]
    fn a_hold_is_kept_with_its_object_until_the_hand_is_emptied() {
        let mut w = WorldModel::new("justin", 10);
        w.replace(scene(vec![cyl("a", 0.5), cyl("T", 0.6)])).unwrap();
        let hold = HoldMsg { joints: [("right_arm_joint2".to_owned(), -1.1)].into(), position: [0.6, 0.0, 0.05] };
        w.attach("T", ArmName::Right, Some(hold.clone())).unwrap();
        // A camera frame without the object leaves the hand as it is.
        w.replace(scene(vec![cyl("a", 0.5)])).unwrap();
        assert_eq!(w.snapshot().held[0].hold, Some(hold));
        // Seen on the table again: the hand is empty, and its hold gone with it.
        w.replace(scene(vec![cyl("a", 0.5), cyl("T", 0.7)])).unwrap();
        assert!(w.snapshot().held.is_empty());
    }

    #[test]
    fn a_delete_of_a_held_object_empties_its_hand() {
        let mut w = WorldModel::new("justin", 10);
        w.replace(scene(vec![cyl("a", 0.5), cyl("T", 0.6)])).unwrap();
        w.attach("T", ArmName::Left, None).unwrap();
        assert_eq!(w.holding(ArmName::Left), Some("T"));
        assert_eq!(w.delete("T").unwrap(), 3);
        assert_eq!(w.holding(ArmName::Left), None);
        assert_eq!(w.snapshot().objects.len(), 1, "the table is untouched");
        let error = w.delete("T").unwrap_err();
        assert_eq!(error.code, ErrorCode::UnknownObject);
        assert!(error.message.contains("on the table or in a hand"), "{}", error.message);
        assert_eq!(w.revision(), 3);
    }

    #[test]
    fn an_out_of_order_stamped_scene_is_refused() {
        let mut w = WorldModel::new("justin", 10);
        let stamped = |stamp: Option<f64>, x: f64| SceneMsg { stamp, ..scene(vec![cyl("a", x)]) };
        w.replace(stamped(Some(100.0), 0.5)).unwrap();
        let late = w.replace(stamped(Some(99.5), 0.6)).unwrap_err();
        assert_eq!(late.code, ErrorCode::InvalidValue);
        assert!(late.message.contains("earlier than the last scene taken (100 s)"), "{}", late.message);
        assert_eq!(w.object("a").unwrap().position[0], 0.5);
        // Unstamped scenes (an executor's republish) are taken and leave the last stamp.
        w.replace(stamped(None, 0.7)).unwrap();
        assert!(w.replace(stamped(Some(99.9), 0.6)).is_err());
        w.replace(stamped(Some(100.0), 0.8)).unwrap();
        assert_eq!((w.object("a").unwrap().position[0], w.revision()), (0.8, 3));
        // Far earlier is perception's clock reset (a restarted simulation), not a late frame:
        // taken, and its stamps start again; so does a bad stamp far in the future recover.
        w.replace(stamped(Some(5.0), 0.5)).unwrap();
        assert!(w.replace(stamped(Some(4.0), 0.6)).is_err());
        w.replace(stamped(Some(1e300), 0.6)).unwrap();
        w.replace(stamped(Some(6.0), 0.7)).unwrap();
        assert_eq!(w.object("a").unwrap().position[0], 0.7);
    }

    #[test]
    fn steps_stamped_far_after_a_frame_do_not_shield_their_objects() {
        let mut w = WorldModel::new("justin", 10);
        let frame = |stamp: f64, x: f64| SceneMsg { stamp: Some(stamp), ..scene(vec![cyl("a", x)]) };
        w.replace(frame(100.0, 0.5)).unwrap();
        w.move_object("a", [0.7, 0.3]).unwrap();
        // The executor's clock is 100 s ahead of the camera's: its step cannot be newer than
        // a frame by that much, so the frame is taken.
        w.record_effect("a", 205.0);
        assert!(w.kept_against(&frame(104.0, 0.55)).is_empty());
        w.replace(frame(104.0, 0.55)).unwrap();
        assert_eq!(w.object("a").unwrap().position[..2], [0.55, 0.0]);
        // Within the delay it is kept, unless taken as perceived.
        w.move_object("a", [0.7, 0.3]).unwrap();
        w.record_effect("a", 106.0);
        assert_eq!(w.kept_against(&frame(105.0, 0.55)).len(), 1);
        w.replace_as_perceived(frame(105.0, 0.56)).unwrap();
        assert_eq!(w.object("a").unwrap().position[..2], [0.56, 0.0]);
    }

    #[test]
    fn a_frame_captured_before_an_executed_step_does_not_undo_it() {
        let mut w = WorldModel::new("justin", 10);
        let frame = |stamp: f64, b_x: f64| SceneMsg { stamp: Some(stamp), ..scene(vec![cyl("a", 0.5), cyl("b", b_x), cyl("c", 0.9)]) };
        w.replace(frame(100.0, 0.7)).unwrap();
        // At 101 s the executor moved "b" and grasped "a".
        w.move_object("b", [0.75, -0.4]).unwrap();
        w.record_effect("b", 101.0);
        w.attach("a", ArmName::Right, None).unwrap();
        w.record_effect("a", 101.0);
        // A frame captured at 100.5 s, before both steps, arrives after them: "b" keeps its
        // placement, "a" stays in the hand, and "c" takes the frame's news (it is gone).
        let late = SceneMsg { stamp: Some(100.5), ..scene(vec![cyl("a", 0.5), cyl("b", 0.71)]) };
        w.replace(late).unwrap();
        assert_eq!(w.object("b").unwrap().position[..2], [0.75, -0.4]);
        assert_eq!(w.holding(ArmName::Right), Some("a"));
        assert!(w.object("c").is_none());
        // A frame captured after the steps is perception's word again: "a" was put back.
        w.replace(frame(101.5, 0.76)).unwrap();
        assert_eq!(w.holding(ArmName::Right), None);
        assert_eq!(w.object("a").unwrap().position[0], 0.5);
        assert_eq!(w.object("b").unwrap().position[0], 0.76);
        // An unstamped frame (an executor's republish) is taken as it is, and leaves the
        // steps' stamps for a camera frame that comes late.
        w.attach("a", ArmName::Left, None).unwrap();
        w.record_effect("a", 102.0);
        w.replace(scene(vec![cyl("b", 0.7)])).unwrap();
        assert_eq!(w.holding(ArmName::Left), Some("a"), "the republish shows the table only");
        w.replace(frame(101.8, 0.7)).unwrap();
        assert_eq!(w.holding(ArmName::Left), Some("a"), "the late camera frame does not undo the grasp");
        w.replace(scene(vec![cyl("a", 0.5)])).unwrap();
        assert_eq!(w.holding(ArmName::Left), None);
    }

    fn seen_at(id: &str, x: f64, stamp: f64) -> ObjectMsg {
        ObjectMsg { stamp: Some(stamp), ..cyl(id, x) }
    }

    #[test]
    fn per_object_updates_are_taken_in_the_order_perception_saw_them() {
        let mut w = WorldModel::new("justin", 10);
        w.replace(SceneMsg { stamp: Some(100.0), ..scene(vec![cyl("a", 0.5), cyl("b", 0.7)]) }).unwrap();
        let late = w.upsert(seen_at("a", 0.6, 99.5)).unwrap_err();
        assert_eq!(late.code, ErrorCode::InvalidValue);
        assert!(late.message.contains("earlier than the last report of it taken (100 s)"), "{}", late.message);
        assert_eq!((w.object("a").unwrap().position[0], w.revision()), (0.5, 1));
        w.upsert(seen_at("a", 0.61, 100.2)).unwrap();
        assert!(w.upsert(seen_at("a", 0.62, 100.1)).is_err(), "earlier than the update taken");
        // Each object has its own order: "b" was last seen in the scene, at 100 s.
        w.upsert(seen_at("b", 0.72, 100.1)).unwrap();
        // Far earlier is perception's clock reset, taken; unstamped updates count as now.
        w.upsert(seen_at("a", 0.63, 50.0)).unwrap();
        w.upsert(cyl("a", 0.64)).unwrap();
        w.upsert(seen_at("a", 0.65, 10.0)).unwrap();
        assert_eq!((w.object("a").unwrap().position[0], w.object("b").unwrap().position[0]), (0.65, 0.72));
        // The world answers what it knows, not when perception saw it.
        assert!(w.snapshot().objects.iter().all(|o| o.stamp.is_none()));
        // An object's own stamp in a scene stands for it in place of the scene's.
        w.replace(SceneMsg { stamp: Some(200.0), ..scene(vec![seen_at("a", 0.5, 198.0), cyl("b", 0.7)]) }).unwrap();
        w.upsert(seen_at("a", 0.51, 199.0)).unwrap();
        assert!(w.upsert(seen_at("b", 0.71, 199.0)).is_err());
        // A delete forgets the object's reports: one put back later starts afresh.
        w.delete("a").unwrap();
        w.upsert(seen_at("a", 0.52, 190.0)).unwrap();
    }

    #[test]
    fn an_update_captured_before_an_executed_step_does_not_undo_it() {
        let mut w = WorldModel::new("justin", 10);
        w.replace(SceneMsg { stamp: Some(100.0), ..scene(vec![cyl("a", 0.5), cyl("b", 0.7)]) }).unwrap();
        // At 101 s the executor moved "b" and grasped "a".
        w.move_object("b", [0.75, -0.4]).unwrap();
        w.record_effect("b", 101.0);
        w.attach("a", ArmName::Right, None).unwrap();
        w.record_effect("a", 101.0);
        let moved = w.upsert(seen_at("b", 0.7, 100.5)).unwrap_err();
        assert!(moved.message.contains("before the executed step at 101 s that moved it: the step's effect stands"), "{}", moved.message);
        let grasped = w.upsert(seen_at("a", 0.5, 100.5)).unwrap_err();
        assert!(grasped.message.contains("that put it in the right hand"), "{}", grasped.message);
        assert_eq!((w.holding(ArmName::Right), w.object("b").unwrap().position[1]), (Some("a"), -0.4));
        // Seen after the step, the object is perception's again: "a" was put back, and a late
        // frame keeps it where that update put it, not in the hand.
        w.upsert(seen_at("a", 0.55, 101.5)).unwrap();
        assert_eq!(w.holding(ArmName::Right), None);
        let kept = w.kept_against(&SceneMsg { stamp: Some(100.8), ..scene(vec![]) });
        assert_eq!(kept, BTreeMap::from([("a".to_owned(), 101.5), ("b".to_owned(), 101.0)]));
        // A step stamped far after the update means clocks that disagree: the update is taken.
        w.record_effect("b", 200.0);
        w.upsert(seen_at("b", 0.7, 101.6)).unwrap();
        assert_eq!(w.object("b").unwrap().position[..2], [0.7, 0.0]);
    }

    #[test]
    fn a_scene_object_seen_before_a_step_keeps_the_step_even_in_a_later_scene() {
        let mut w = WorldModel::new("justin", 10);
        w.replace(SceneMsg { stamp: Some(100.0), ..scene(vec![cyl("b", 0.7)]) }).unwrap();
        w.move_object("b", [0.75, -0.4]).unwrap();
        w.record_effect("b", 101.0);
        // The scene is stamped after the step, but its camera saw "b" before it.
        w.replace(SceneMsg { stamp: Some(102.0), ..scene(vec![seen_at("b", 0.7, 100.5), cyl("c", 0.9)]) }).unwrap();
        assert_eq!(w.object("b").unwrap().position[..2], [0.75, -0.4]);
        assert!(w.object("c").is_some());
        // An unstamped scene (an executor's republish) with an object seen after the step
        // gives "b" back to perception: a late frame is kept from it by that report, no
        // longer by the step.
        w.replace(scene(vec![seen_at("b", 0.71, 101.5)])).unwrap();
        assert_eq!(w.object("b").unwrap().position[..2], [0.71, 0.0]);
        let kept = w.kept_against(&SceneMsg { stamp: Some(100.9), ..scene(vec![]) });
        assert_eq!(kept, BTreeMap::from([("b".to_owned(), 101.5)]));
    }

    #[test]
    fn a_fresh_scene_leaves_a_held_object_its_protection() {
        let mut w = WorldModel::new("justin", 10);
        w.replace(SceneMsg { stamp: Some(1000.0), ..scene(vec![cyl("T", 0.5), cyl("b", 0.7)]) }).unwrap();
        w.attach("T", ArmName::Right, None).unwrap();
        w.record_effect("T", 1003.2);
        // The camera sees the table after the grasp; the bottle is in the hand, not listed.
        w.replace(SceneMsg { stamp: Some(1004.0), ..scene(vec![cyl("b", 0.7)]) }).unwrap();
        assert_eq!(w.holding(ArmName::Right), Some("T"));
        // The tracker's update from before the grasp still comes too late.
        let late = w.upsert(seen_at("T", 0.5, 1002.7)).unwrap_err();
        assert!(late.message.contains("that put it in the right hand"), "{}", late.message);
        assert_eq!(w.holding(ArmName::Right), Some("T"));
    }

    #[test]
    fn a_late_scene_does_not_undo_a_newer_object_update() {
        let mut w = WorldModel::new("justin", 10);
        w.replace(SceneMsg { stamp: Some(100.0), ..scene(vec![cyl("a", 0.5), cyl("b", 0.7)]) }).unwrap();
        w.upsert(seen_at("a", 0.55, 105.0)).unwrap();
        // A scene of 102 is newer than the last scene, but older than the update of "a".
        w.replace(SceneMsg { stamp: Some(102.0), ..scene(vec![cyl("a", 0.5), cyl("b", 0.72)]) }).unwrap();
        assert_eq!((w.object("a").unwrap().position[0], w.object("b").unwrap().position[0]), (0.55, 0.72));
        assert!(w.upsert(seen_at("a", 0.56, 103.0)).is_err(), "the update of 105 s is still the last report");
        // An object's own stamp in a scene counts the same way.
        w.replace(SceneMsg { stamp: Some(106.0), ..scene(vec![seen_at("a", 0.5, 104.0), cyl("b", 0.72)]) }).unwrap();
        assert_eq!(w.object("a").unwrap().position[0], 0.55);
        // A scene that saw it later takes the word.
        w.replace(SceneMsg { stamp: Some(107.0), ..scene(vec![cyl("a", 0.57), cyl("b", 0.72)]) }).unwrap();
        assert_eq!(w.object("a").unwrap().position[0], 0.57);
        // An object the world kept from a late scene is still there when that scene omits it.
        w.upsert(seen_at("a", 0.58, 110.0)).unwrap();
        w.replace(SceneMsg { stamp: Some(108.0), ..scene(vec![cyl("b", 0.72)]) }).unwrap();
        assert_eq!(w.object("a").unwrap().position[0], 0.58);
    }

    #[test]
    fn an_object_a_stamped_scene_no_longer_shows_is_gone_as_of_its_stamp() {
        let mut w = WorldModel::new("justin", 10);
        w.replace(SceneMsg { stamp: Some(100.0), ..scene(vec![cyl("a", 0.5), cyl("b", 0.7)]) }).unwrap();
        w.replace(SceneMsg { stamp: Some(102.0), ..scene(vec![cyl("b", 0.7)]) }).unwrap();
        let late = w.upsert(seen_at("a", 0.5, 101.0)).unwrap_err();
        assert!(late.message.contains("earlier than the scene of 102 s, which no longer showed it"), "{}", late.message);
        assert!(w.object("a").is_none());
        // The mark lasts through later scenes while a late update could still come.
        w.replace(SceneMsg { stamp: Some(103.0), ..scene(vec![cyl("b", 0.7)]) }).unwrap();
        assert!(w.upsert(seen_at("a", 0.5, 101.5)).is_err());
        w.replace(SceneMsg { stamp: Some(115.0), ..scene(vec![cyl("b", 0.7)]) }).unwrap();
        w.upsert(seen_at("a", 0.5, 101.5)).unwrap();
        // Seen again after the scene, it is back.
        w.upsert(seen_at("a", 0.52, 116.0)).unwrap();
        assert_eq!(w.object("a").unwrap().position[0], 0.52);
    }

    #[test]
    fn marks_of_objects_gone_are_bounded_by_the_object_limit() {
        let mut w = WorldModel::new("justin", 3);
        for n in 0..20 {
            let ids: Vec<String> = (0..3).map(|k| format!("o{n}_{k}")).collect();
            let objects = ids.iter().enumerate().map(|(k, id)| cyl(id, 0.4 + 0.1 * k as f64)).collect();
            w.replace(SceneMsg { stamp: Some(100.0 + 0.1 * n as f64), ..scene(objects) }).unwrap();
        }
        assert!(w.seen.len() <= 3 + 3, "{} marks", w.seen.len());
        // The newest marks are the ones kept.
        assert!(w.upsert(seen_at("o18_0", 0.4, 101.0)).is_err());
    }
}
