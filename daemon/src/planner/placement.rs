//! Where a removed object is put down (method.md, "Placement of a removed object").
//!
//! Candidate spots are the points of the world lattice (grid a, grid b) whose footprint lies
//! inside the table; the whole table is searched, nearest spot first (distance to the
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

use std::collections::BTreeSet;

use super::accessibility::obstacle_terms;
use super::arm::Arm;
use super::feasibility::{CheckedConfig, ContactSummary, Evaluator, Spot, State, Whereabouts};
use super::grasp_poses::place_poses;
use super::plan::Checks;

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
    /// object, and rule 2 costs two histograms).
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
        let mut spots = Vec::new();
        for a in a0..=a1 {
            for b in b0..=b1 {
                let c = self.spot_centre((a, b));
                if table.contains_circle(c.x, c.y, r) {
                    let d = ((c - origin).norm() * 1e9).round() as i64;
                    spots.push((d, a, b));
                }
            }
        }
        spots.sort();
        let order = spots.into_iter().map(|(_, a, b)| ((a, b), self.spot_centre((a, b)), None)).collect();
        self.spot_orders.insert((target, k), order);
    }

    /// Rule 1: clearance from every other present object in `state`, for `k` at `spot`
    /// (whose footprint centre is `c`).
    fn spot_is_clear(&self, state: &State, k: usize, c: nalgebra::Vector2<f64>) -> bool {
        let r = self.footprints[k].radius;
        (0..state.whereabouts.len()).filter(|&j| j != k).all(|j| match self.footprint_in(state, j) {
            None => true,
            Some(f) => (f.centre - c).norm() - f.radius - r >= self.params.placement_clearance - 1e-12,
        })
    }

    /// Rule 2: object `k` at `spot` adds less than the limit to every sector of both arms of
    /// the target `target`.
    pub(crate) fn spot_spares_target(&self, target: usize, k: usize, spot: Spot) -> bool {
        let frame = self.frames[target].expect("frames of evaluated objects exist");
        let placed = super::accessibility::Footprint { centre: self.spot_centre(spot), radius: self.footprints[k].radius };
        let limit = self.params.placement_influence_limit();
        // Every term is at most its peak 1 / (2 pi sigma_d sigma_s) exp(-(d / sigma_d)^2), with
        // sigma_s >= 1: a spot whose peak is below the limit passes without the sector terms.
        let gap = ((placed.centre - frame.centre).norm() - self.footprints[target].radius - placed.radius).max(0.0);
        let peak = (-(gap / self.params.sigma_d).powi(2)).exp() / (2.0 * std::f64::consts::PI * self.params.sigma_d);
        let ok = peak < limit * (1.0 - 1e-12)
            || Arm::BOTH.iter().all(|&arm| {
                obstacle_terms(self.params, &frame, arm, self.footprints[target].radius, &placed).iter().all(|&t| t < limit)
            });
        ok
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
            self.place_checks.insert(key, PlaceCheck { configs, checked, summary });
        }
        &self.place_checks[&key]
    }

    /// Rule 3 in `state`: whether putting `k` (held by `arm` from `sector`) down at `spot` is
    /// reachable and collision-free.
    fn spot_is_reachable(&mut self, state: &State, k: usize, arm: Arm, sector: usize, spot: Spot, lift: &[f64]) -> bool {
        let check = self.place_check(k, arm, sector, spot, lift);
        if check.configs.is_none() || check.summary.always_blocked {
            return false;
        }
        if check.summary.blockers.iter().any(|&j| state.whereabouts[j] == Whereabouts::Perceived) {
            return false;
        }
        for j in 0..state.whereabouts.len() {
            if let Whereabouts::Placed(other) = state.whereabouts[j] {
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
        for (spot, centre, spares_target) in &mut order {
            let spot = *spot;
            if !self.spot_is_clear(state, k, *centre) {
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
        let limit = self.params.placement_influence_limit();
        let mut out = BTreeSet::new();
        let frame = self.frames[target].expect("frames of evaluated objects exist");
        for (j, o) in self.world.objects().iter().enumerate() {
            if j == target || o.movable {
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
