//! Where a removed object is put down (method.md, "Placement of a removed object").
//!
//! Candidate spots are the points of the world lattice (grid a, grid b) whose footprint lies
//! inside the table, except the one on the robot's base axis (no object may stand there, see
//! `World`); the whole table is searched, nearest spot first (distance to the
//! object's perceived position rounded to 1e-9 m, ties to the smaller x, then the smaller y).
//! A spot is admissible when
//! 1. the footprint keeps `placement_clearance` from every other object's footprint in the
//!    state (the target included) and lies inside the table;
//! 2. the object there adds less than t * `placement_influence_fraction` to the target's p(i)
//!    in every sector of both arms;
//! 3. with full checks: IK finds place-above (seeded from the lift), place (from place-above)
//!    and retreat (from place), and each is free of collision with the margin. The scene of
//!    these checks is the state's, with the carried object standing at the spot: at
//!    place-above and place the hand may touch it (it holds it), at retreat nothing may touch
//!    it. The transfer from lift to place-above is not checked: it is path planning's part.
//!
//! Rule 3 is checked last, and a spot whose hand alone (it hangs rigidly from the TCP)
//! already stands in the table or in an object still where it was perceived is refused
//! without solving IK for it.

use std::collections::BTreeSet;

use super::accessibility::{largest_obstacle_term, obstacle_term_peak, obstacle_terms, Footprint};
use super::arm::Arm;
use super::feasibility::{lattice_coordinate, round_half_away, CheckedConfig, ContactSummary, Evaluator, Spot, State, Whereabouts};
use super::grasp_poses::place_poses;
use super::plan::Checks;
use super::world::off_base_axis;

/// Bits of each lattice index in a spot's sort key (see `spot_order`).
const SPOT_INDEX_BITS: u32 = 12;

/// The bits of one lattice index in a spot's sort key.
const SPOT_INDEX_MASK: u64 = (1 << SPOT_INDEX_BITS) - 1;

/// The configurations of putting an object down.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceConfigs {
    /// At place-above.
    pub place_above: Vec<f64>,
    /// At place.
    pub place: Vec<f64>,
    /// At retreat.
    pub retreat: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PlaceCheck {
    pub configs: Option<PlaceConfigs>,
    pub checked: Vec<CheckedConfig>,
    pub summary: ContactSummary,
}

impl Evaluator<'_> {
    /// Object `k`'s candidate spots for target `target`, nearest first: those inside the
    /// table, each with rule 2 (sparing the target), which depends on neither the state nor
    /// the robot and is decided when a scan first reaches the spot (most scans stop near the
    /// object, and rule 2 costs a term or more per arm).
    fn spot_order(&mut self, target: usize, k: usize) {
        if self.spot_orders.contains_key(&(target, k)) {
            return;
        }
        let table = *self.world.table();
        let g = self.params.placement_grid;
        let r = self.footprints[k].radius;
        let origin = self.footprints[k].centre;
        let (a0, a1) = ((table.x[0] / g).floor() as i64 - 1, (table.x[1] / g).ceil() as i64 + 1);
        let (b0, b1) = ((table.y[0] / g).floor() as i64 - 1, (table.y[1] / g).ceil() as i64 + 1);
        // Each spot's sort key (rounded distance, a, b) packed into one u64, whose order is
        // the tuple's (a and b as offsets from a0 and b0, which are never negative): one
        // comparison of machine words per pair instead of three, in a sort of hundreds of
        // spots per object. The fields fit: a table lies within `MAX_COORDINATE` (5 m) of the
        // robot and the grid is at least 5 mm, so an offset is under 2003 < 2^12 and a
        // distance under 15 m, i.e. 1.5e10 nm < 2^40.
        let offset = |v: i64, from: i64| u64::try_from(v - from).ok().filter(|&o| o <= SPOT_INDEX_MASK).expect("a table spans fewer than 4096 lattice points each way");
        // A column's x and a row's y are computed once, not once per spot.
        let xs: Vec<f64> = (a0..=a1).map(|a| lattice_coordinate(self.params, a)).collect();
        let ys: Vec<f64> = (b0..=b1).map(|b| lattice_coordinate(self.params, b)).collect();
        let centre = |a: i64, b: i64| nalgebra::Vector2::new(xs[(a - a0) as usize], ys[(b - b0) as usize]);
        let mut keys = Vec::with_capacity(xs.len() * ys.len());
        for a in a0..=a1 {
            for b in b0..=b1 {
                let c = centre(a, b);
                // A spot must be a place the world accepts an object at: on the table, off
                // the robot's base axis.
                if table.contains_circle(c.x, c.y, r) && off_base_axis(c) {
                    let d = round_half_away((c - origin).norm() * 1e9) as u64;
                    assert!(d < 1 << (64 - 2 * SPOT_INDEX_BITS), "a spot lies within 2^40 nm (1099 m) of the object");
                    keys.push(d << (2 * SPOT_INDEX_BITS) | offset(a, a0) << SPOT_INDEX_BITS | offset(b, b0));
                }
            }
        }
        // The keys are distinct (one per lattice point), so an unstable sort gives the one order.
        keys.sort_unstable();
        let order = keys
            .into_iter()
            .map(|key| {
                let spot = (a0 + ((key >> SPOT_INDEX_BITS) & SPOT_INDEX_MASK) as i64, b0 + (key & SPOT_INDEX_MASK) as i64);
                (spot, centre(spot.0, spot.1), None)
            })
            .collect();
        self.spot_orders.insert((target, k), std::sync::Arc::new(order));
    }

    /// Rule 1: clearance from every other present object in `state`, for `k` at `spot`
    /// (whose footprint centre is `c`): the rule as stated, which tests hold the scan's
    /// [`SpotObstacles`] to.
    #[cfg(test)]
    fn spot_is_clear(&self, state: &State, k: usize, c: nalgebra::Vector2<f64>) -> bool {
        let r = self.footprints[k].radius;
        (0..state.len()).filter(|&j| j != k).all(|j| match self.footprint_in(state, j) {
            None => true,
            Some(f) => (f.centre - c).norm() - f.radius - r >= self.params.placement_clearance - 1e-12,
        })
    }

    /// Rule 2: object `k` at `spot` adds less than the limit to every sector of both arms of
    /// the target `target`.
    pub(crate) fn spot_spares_target(&self, target: usize, k: usize, spot: Spot) -> bool {
        let frame = self.frames[target].expect("frames of evaluated objects exist");
        let placed = Footprint { centre: self.spot_centre(spot), radius: self.footprints[k].radius };
        let limit = self.params.placement_influence_limit();
        let radius = self.footprints[target].radius;
        // A spot whose peak (the bound on every term) is below the limit passes without the
        // sector terms.
        obstacle_term_peak(self.params, &frame, radius, &placed) < limit * (1.0 - 1e-12)
            || Arm::BOTH.iter().all(|&arm| {
                // The largest term decides, up to exp's rounding: at or over the limit it is
                // itself a term that fails; clearly under it, every term passes; only within
                // a relative 1e-12 of the limit are all the terms made.
                let (_, largest) = largest_obstacle_term(self.params, &frame, arm, radius, &placed);
                if largest >= limit {
                    false
                } else if largest < limit * (1.0 - 1e-12) {
                    true
                } else {
                    obstacle_terms(self.params, &frame, arm, radius, &placed).iter().all(|&t| t < limit)
                }
            })
    }

    fn place_check(&mut self, k: usize, arm: Arm, sector: usize, spot: Spot, lift: &[f64]) -> &PlaceCheck {
        let key = (k, arm, sector, spot);
        if !self.place_checks.contains_key(&key) {
            let u = self.approach(k, arm, sector);
            let object = &self.world.objects()[k];
            let c = self.spot_centre(spot);
            let poses = place_poses(self.params, object, &u, &c);
            let solve = |pose, seed: &[f64]| self.robot.solve_ik(arm, pose, seed).filter(|q| self.robot.within_limits(q));
            let configs = solve(&poses.place_above, lift).and_then(|place_above| {
                let place = solve(&poses.place, &place_above)?;
                let retreat = solve(&poses.retreat, &place)?;
                Some(PlaceConfigs { place_above, place, retreat })
            });
            let (checked, summary) = match &configs {
                None => (Vec::new(), ContactSummary { always_blocked: true, blockers: Vec::new() }),
                Some(pc) => {
                    let checked = vec![
                        CheckedConfig::new(pc.place_above.clone(), true),
                        CheckedConfig::new(pc.place.clone(), true),
                        CheckedConfig::new(pc.retreat.clone(), false),
                    ];
                    let scene = self.robot.prepare_replacing(self.perceived(), k, &object.moved_to(c.x, c.y));
                    let summary = self.summarise_contacts(&checked, arm, k, &scene);
                    (checked, summary)
                }
            };
            self.place_checks.insert(key, std::sync::Arc::new(PlaceCheck { configs, checked, summary }));
        }
        &self.place_checks[&key]
    }

    /// Whether the hand alone proves putting `k` (held by `arm` from `sector`) down at `spot`
    /// blocked in `state`, before any IK: its contacts at the place-above, place and retreat
    /// poses with the perceived scene ([`Evaluator::hand_summary`]). Object `k` is left out:
    /// the scene of rule 3 has it at the spot instead of where it was perceived. Every
    /// configuration IK could return for those poses has these contacts, so a spot blocked
    /// here fails rule 3 in every state that keeps the blockers where they were perceived,
    /// whatever IK would find. The poses are checked in that order, each once per plan and
    /// only when the ones before it left the question open.
    fn place_hand_blocks(&mut self, state: &State, k: usize, arm: Arm, sector: usize, spot: Spot) -> bool {
        self.staged_hand_blocks(|ev| &mut ev.place_hand_checks, (k, arm, sector, spot), state, |ev, stage| {
            let poses = place_poses(ev.params, &ev.world.objects()[k], &ev.approach(k, arm, sector), &ev.spot_centre(spot));
            ev.hand_summary(arm, [&poses.place_above, &poses.place, &poses.retreat][stage], k, true)
        })
    }

    /// Rule 3 in `state`: whether putting `k` (held by `arm` from `sector`) down at `spot` is
    /// reachable and collision-free. A spot not solved yet whose hand alone proves it
    /// blocked in `state` ([`Evaluator::place_hand_blocks`]) is not solved.
    fn spot_is_reachable(&mut self, state: &State, k: usize, arm: Arm, sector: usize, spot: Spot, lift: &[f64]) -> bool {
        if !self.place_checks.contains_key(&(k, arm, sector, spot)) && self.place_hand_blocks(state, k, arm, sector, spot) {
            return false;
        }
        self.spot_passes_place_check(state, k, arm, sector, spot, lift)
    }

    /// Rule 3 in `state` from the place check itself (IK and the configurations' contacts).
    fn spot_passes_place_check(&mut self, state: &State, k: usize, arm: Arm, sector: usize, spot: Spot, lift: &[f64]) -> bool {
        let check = self.place_check(k, arm, sector, spot, lift);
        if check.configs.is_none() || check.summary.blocks_in(state) {
            return false;
        }
        for (j, whereabouts) in state.changes() {
            if let Whereabouts::Placed(other) = whereabouts {
                if j == k {
                    continue;
                }
                let key = (k, arm, sector, spot, j, other);
                let blocked = match self.moved_blocks_place.get(&key) {
                    Some(&b) => b,
                    None => {
                        let checked = &self.place_checks[&(k, arm, sector, spot)].checked;
                        let b = self.blocked_by_object_at(checked, j, other);
                        self.moved_blocks_place.insert(key, b);
                        b
                    }
                };
                if blocked {
                    return false;
                }
            }
        }
        true
    }

    /// The nearest admissible spot for object `k`, removed by `arm` from `sector` in `state`,
    /// for target `target`; none when no spot of the table is admissible.
    pub fn find_spot(&mut self, state: &State, target: usize, k: usize, arm: Arm, sector: usize) -> Option<Spot> {
        let lift = match self.checks {
            Checks::Heuristic => None,
            Checks::Full => Some(self.grasp_configs(k, arm, sector)?.lift),
        };
        self.spot_order(target, k);
        // Borrow the order out of the cache for the scan (no copy), and put it back after.
        let mut order = self.spot_orders.remove(&(target, k)).expect("just computed");
        let mut found = None;
        let mut obstacles = SpotObstacles::new(self, state, k);
        // A clone only when another evaluator shares this one (a fork of the layer search).
        for (spot, centre, spares_target) in std::sync::Arc::make_mut(&mut order).iter_mut() {
            let spot = *spot;
            // Rule 2 once decided is a cached answer, cheaper than rule 1; both must hold.
            if *spares_target == Some(false) || !obstacles.clear_at(*centre) {
                continue;
            }
            if !*spares_target.get_or_insert_with(|| self.spot_spares_target(target, k, spot)) {
                continue;
            }
            match &lift {
                None => {
                    found = Some(spot);
                    break;
                }
                Some(lift) => {
                    if self.spot_is_reachable(state, k, arm, sector, spot, lift) {
                        found = Some(spot);
                        break;
                    }
                }
            }
        }
        self.spot_orders.insert((target, k), order);
        found
    }

    /// The configurations of putting `k` down at `spot` (full checks, after `find_spot`).
    pub fn place_configs(&self, k: usize, arm: Arm, sector: usize, spot: Spot) -> Option<PlaceConfigs> {
        self.place_checks.get(&(k, arm, sector, spot)).and_then(|c| c.configs.clone())
    }

    /// The objects that block the target in the "every movable object gone" state, used to
    /// explain an infeasible answer: every unmovable object whose term reaches the placement
    /// influence limit in some sector of `arms`.
    pub fn unmovable_influencers(&mut self, target: usize, arms: &[Arm]) -> Vec<usize> {
        self.influencers_where(target, arms, |o| !o.movable)
    }

    /// The objects other than the target that `keep` selects whose term (at their perceived
    /// position) reaches the placement influence limit in some sector of `arms`.
    pub fn influencers_where(&mut self, target: usize, arms: &[Arm], keep: impl Fn(&super::world::Object) -> bool) -> Vec<usize> {
        let limit = self.params.placement_influence_limit();
        let mut out = BTreeSet::new();
        let frame = self.frames[target].expect("frames of evaluated objects exist");
        for (j, o) in self.world.objects().iter().enumerate() {
            if j == target || !keep(o) {
                continue;
            }
            for &arm in arms {
                let terms = obstacle_terms(self.params, &frame, arm, self.footprints[target].radius, &self.footprints[j]);
                if terms.iter().any(|&t| t >= limit) {
                    out.insert(j);
                }
            }
        }
        out.into_iter().collect()
    }
}

/// The footprints rule 1 keeps a spot clear of: those of the objects present in a state,
/// the one being placed aside. Gathered once per scan, so that each spot of the scan costs
/// one pass over plain data instead of a lookup of every object's whereabouts.
struct SpotObstacles {
    footprints: Vec<Footprint>,
    /// The radius of the object being placed.
    radius: f64,
    /// The clearance rule 1 asks for, less the float slack it allows.
    clearance: f64,
    /// The footprint that refused the last spot, tried first: the scan's spots run in rings
    /// around the object, and the next spot is often refused by the same neighbour. The order
    /// in which footprints are tried cannot change the answer, only how soon it comes.
    last_refusal: usize,
}

impl SpotObstacles {
    fn new(evaluator: &Evaluator<'_>, state: &State, k: usize) -> Self {
        let mut footprints = Vec::with_capacity(state.len());
        for (j, whereabouts) in state.iter().enumerate() {
            if j != k {
                footprints.extend(evaluator.footprint_at(whereabouts, j));
            }
        }
        Self {
            footprints,
            radius: evaluator.footprints[k].radius,
            clearance: evaluator.params.placement_clearance - 1e-12,
            last_refusal: 0,
        }
    }

    /// Whether the placed object's footprint centred at `c` keeps the clearance from every
    /// footprint.
    fn clear_at(&mut self, c: nalgebra::Vector2<f64>) -> bool {
        let keeps_clear = |f: &Footprint| (f.centre - c).norm() - f.radius - self.radius >= self.clearance;
        if self.footprints.get(self.last_refusal).is_some_and(|f| !keeps_clear(f)) {
            return false;
        }
        match self.footprints.iter().position(|f| !keeps_clear(f)) {
            Some(i) => {
                self.last_refusal = i;
                false
            }
            None => true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defaults::JUSTIN_URDF;
    use crate::planner::collision::CollisionParams;
    use crate::planner::feasibility::tests::clutter_20;
    use crate::planner::kinematics::IkParams;
    use crate::planner::params::PlannerParams;
    use crate::planner::robot_spec::RobotSpec;
    use crate::planner::urdf_robot::UrdfRobot;

    /// The hand's refusals before IK never change rule 3. On clutter-20, in the perceived
    /// state and in states with objects gone or moved, every spot the hand refuses fails the
    /// place check too, and `find_spot` finds the spot that a scan by the place check alone
    /// finds.
    #[test]
    fn refusals_by_the_hand_agree_with_the_place_check() {
        let robot = UrdfRobot::new(JUSTIN_URDF, &RobotSpec::default(), IkParams::default(), &CollisionParams::default()).unwrap();
        let world = clutter_20();
        let params = PlannerParams::default();
        let n = world.objects().len();
        let target = world.index_of("bottle_1").unwrap();
        let movable: Vec<usize> = (0..n).filter(|&j| j != target && world.objects()[j].movable).collect();
        let mut states = vec![State::perceived(n)];
        let mut gone = State::perceived(n);
        let mut moved = State::perceived(n);
        let g = params.placement_grid;
        for (rank, &j) in movable.iter().enumerate() {
            if rank % 3 == 0 {
                gone.set(j, Whereabouts::Absent);
            }
            if rank % 4 == 1 {
                let c = world.objects()[j].centre();
                moved.set(j, Whereabouts::Placed(((c.x / g).round() as i64 + 2, (c.y / g).round() as i64 - 1)));
            }
        }
        states.extend([gone, moved]);

        let mut fast = Evaluator::new(&world, &params, &robot, Checks::Full);
        let mut reference = Evaluator::new(&world, &params, &robot, Checks::Full);
        let (mut scans, mut found, mut refused) = (0, 0, 0);
        for state in &states {
            for &k in &movable {
                if !state.is_perceived(k) {
                    continue;
                }
                for arm in Arm::BOTH {
                    // The first two sectors with grasp IK, by index.
                    let sectors: Vec<usize> =
                        (0..params.sector_count()).filter(|&s| reference.grasp_configs(k, arm, s).is_some()).take(2).collect();
                    for sector in sectors {
                        let lift = reference.grasp_configs(k, arm, sector).unwrap().lift;
                        reference.spot_order(target, k);
                        let order = reference.spot_orders[&(target, k)].to_vec();
                        let mut expected = None;
                        for (spot, centre, _) in order {
                            if !reference.spot_is_clear(state, k, centre) || !reference.spot_spares_target(target, k, spot) {
                                continue;
                            }
                            let passes = reference.spot_passes_place_check(state, k, arm, sector, spot, &lift);
                            if reference.place_hand_blocks(state, k, arm, sector, spot) {
                                assert!(!passes, "the hand refused {spot:?} for {k} ({arm:?}, sector {sector}), which passes the place check");
                                refused += 1;
                            }
                            if passes {
                                expected = Some(spot);
                                break;
                            }
                        }
                        assert_eq!(fast.find_spot(state, target, k, arm, sector), expected, "object {k}, {arm:?}, sector {sector}");
                        scans += 1;
                        found += usize::from(expected.is_some());
                    }
                }
            }
        }
        // 170 scans, 162 spots found and 1714 refusals by the hand when this was written.
        assert!(scans >= 150 && found >= 120, "{scans} scans, {found} spots found");
        assert!(refused >= 1000, "only {refused} refusals by the hand");
    }

    /// Rule 2 as the scan decides it (the largest term, see `spot_spares_target`) is rule 2
    /// as stated: every term of both arms under the limit, at every spot of every object.
    #[test]
    fn rule_2_holds_every_term_under_the_limit() {
        let robot = crate::planner::reach_sphere_robot::ReachSphereRobot::default();
        let world = clutter_20();
        let params = PlannerParams::default();
        let n = world.objects().len();
        let limit = params.placement_influence_limit();
        let mut evaluator = Evaluator::new(&world, &params, &robot, Checks::Heuristic);
        let (mut spared, mut refused) = (0, 0);
        for target in ["bottle_1", "mug_6", "box_12"].map(|id| world.index_of(id).unwrap()) {
            let frame = evaluator.frames[target].unwrap();
            let radius = evaluator.footprints[target].radius;
            for k in (0..n).filter(|&k| k != target) {
                evaluator.spot_order(target, k);
                for (spot, centre, _) in evaluator.spot_orders[&(target, k)].iter().copied() {
                    // The rule as stated: every term of both arms under the limit.
                    let placed = Footprint { centre, radius: evaluator.footprints[k].radius };
                    let stated = Arm::BOTH.iter().all(|&arm| obstacle_terms(&params, &frame, arm, radius, &placed).iter().all(|&t| t < limit));
                    assert_eq!(evaluator.spot_spares_target(target, k, spot), stated, "object {k} at {spot:?} for target {target}");
                    // Spared by the terms, not by the peak bound alone (which every spot
                    // far enough passes).
                    if stated && obstacle_term_peak(&params, &frame, radius, &placed) >= limit {
                        spared += 1;
                    } else if !stated {
                        refused += 1;
                    }
                }
            }
        }
        // Both answers, many times each: 6361 spots spared past the peak bound and 6847
        // refused when this was written.
        assert!(spared > 3000 && refused > 3000, "{spared} spared past the peak bound, {refused} refused");
    }

    /// The scan order is the one the module states (nearest first by the distance rounded
    /// to 1e-9 m, ties to the smaller x, then the smaller y, each spot with its centre), and
    /// with rules 1 and 2 alone (heuristic checks) `find_spot` finds the first spot of that
    /// order that both rules admit, in states with objects gone, moved onto the lattice and
    /// moved next to the object being placed.
    #[test]
    fn the_scan_takes_the_nearest_spot_the_rules_admit() {
        let robot = crate::planner::reach_sphere_robot::ReachSphereRobot::default();
        let world = clutter_20();
        let params = PlannerParams::default();
        let n = world.objects().len();
        let target = world.index_of("bottle_1").unwrap();
        let g = params.placement_grid;
        let table = *world.table();
        let movable: Vec<usize> = (0..n).filter(|&j| j != target && world.objects()[j].movable).collect();
        let mut evaluator = Evaluator::new(&world, &params, &robot, Checks::Heuristic);
        let mut states = vec![State::perceived(n)];
        for shift in [1i64, 2, 3] {
            let mut state = State::perceived(n);
            for (rank, &j) in movable.iter().enumerate() {
                let c = world.objects()[j].centre();
                match rank as i64 % (shift + 1) {
                    0 => state.set(j, Whereabouts::Absent),
                    1 => state.set(j, Whereabouts::Placed(((c.x / g).round() as i64 + shift, (c.y / g).round() as i64 - shift))),
                    _ => {}
                }
            }
            states.push(state);
        }
        let (mut scans, mut skipped) = (0, 0);
        for &k in &movable {
            let r = evaluator.footprints[k].radius;
            let origin = evaluator.footprints[k].centre;
            let mut expected_order = Vec::new();
            for a in (table.x[0] / g).floor() as i64 - 1..=(table.x[1] / g).ceil() as i64 + 1 {
                for b in (table.y[0] / g).floor() as i64 - 1..=(table.y[1] / g).ceil() as i64 + 1 {
                    let c = evaluator.spot_centre((a, b));
                    if table.contains_circle(c.x, c.y, r) && off_base_axis(c) {
                        expected_order.push((((c - origin).norm() * 1e9).round() as i64, a, b));
                    }
                }
            }
            expected_order.sort();
            evaluator.spot_order(target, k);
            let order = evaluator.spot_orders[&(target, k)].to_vec();
            let spots: Vec<(Spot, nalgebra::Vector2<f64>)> = order.iter().map(|&(spot, centre, _)| (spot, centre)).collect();
            let expected: Vec<(Spot, nalgebra::Vector2<f64>)> =
                expected_order.iter().map(|&(_, a, b)| ((a, b), evaluator.spot_centre((a, b)))).collect();
            assert_eq!(spots, expected, "the scan order of object {k}");
            for state in &states {
                if !state.is_perceived(k) {
                    continue;
                }
                let first = order.iter().position(|&(spot, centre, _)| {
                    evaluator.spot_is_clear(state, k, centre) && evaluator.spot_spares_target(target, k, spot)
                });
                let found = evaluator.find_spot(state, target, k, Arm::Right, 0);
                assert_eq!(found, first.map(|i| order[i].0), "object {k} in state {state:?}");
                skipped += first.unwrap_or(order.len());
                scans += 1;
            }
        }
        // 34 scans passing over 1657 spots when this was written.
        assert!(scans >= 30 && skipped >= 1000, "{scans} scans passing over {skipped} spots");
    }
}
