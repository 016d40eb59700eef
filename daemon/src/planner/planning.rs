//! The entry points of the planning core: `plan`, `explain` and `best_root_p`. Each is a pure
//! function of (world, robot, parameters, request).

use std::collections::BTreeSet;

use super::accessibility::{histogram, is_open, obstacle_terms, preference_term, Footprint};
use super::arm::Arm;
use super::feasibility::{start_posture, Evaluator, State, Whereabouts};
use super::grasp_poses::{grasp_height, grasp_poses, place_poses};
use super::params::PlannerParams;
use super::plan::{
    Checks, Explanation, HistogramReport, Infeasibility, InfeasibleCode, Plan, PlanError, PlanRequest, Removal, RemovalTree,
    Step, StepAction, TreeNode, Waypoint, WaypointKind,
};
use super::removal_tree::{search, search_with_threads, SearchResult};
use super::robot_oracle::{Contact, Obstacle, RobotOracle};
use super::stop_flag::StopFlag;
use super::world::World;

fn check_inputs(world: &World, robot: &dyn RobotOracle, params: &PlannerParams, object: &str, arms: &[Arm], checks: Checks) -> Result<usize, PlanError> {
    params.validate()?;
    if arms.is_empty() {
        return Err(PlanError::NoArms);
    }
    let target = world.index_of(object).ok_or_else(|| PlanError::UnknownObject { id: object.to_owned() })?;
    if checks == Checks::Full {
        let expected = robot.variable_names().len();
        let mut lengths = std::iter::once(robot.rest_configuration().len()).chain(world.held().iter().map(|h| h.configuration.len()));
        if let Some(got) = lengths.find(|&got| got != expected) {
            return Err(PlanError::RobotLayout { expected, got });
        }
    }
    Ok(target)
}

/// The allowed arms, right first, without repeats, and without an arm whose hand holds an
/// object (it cannot grasp another).
fn normalised_arms(world: &World, arms: &[Arm]) -> Vec<Arm> {
    Arm::BOTH.into_iter().filter(|&a| arms.contains(&a) && world.held_by(a).is_none()).collect()
}

/// [`normalised_arms`], refused when every allowed arm holds an object.
fn free_arms(world: &World, arms: &[Arm]) -> Result<Vec<Arm>, PlanError> {
    let free = normalised_arms(world, arms);
    if free.is_empty() {
        let held = arms.iter().filter_map(|&a| world.held_by(a).map(|h| format!("the {a} hand holds {:?}", h.object.id))).collect::<Vec<_>>();
        return Err(PlanError::HandsFull { held: held.join(", ") });
    }
    Ok(free)
}

/// The robot resting where the plan starts when a hand holds an object (full checks), if
/// that answers faster ([`RobotOracle::starting_at`]).
fn rebased(world: &World, robot: &dyn RobotOracle, checks: Checks) -> Option<Box<dyn RobotOracle>> {
    if checks != Checks::Full || world.held().is_empty() {
        return None;
    }
    robot.starting_at(&start_posture(world, robot))
}

/// Plans the removals and the grasp of `request.target` (method.md, all of it), on one
/// thread.
pub fn plan(world: &World, robot: &dyn RobotOracle, params: &PlannerParams, request: &PlanRequest) -> Result<Plan, PlanError> {
    plan_with_threads(world, robot, params, request, 1)
}

/// The most threads one plan's search uses; more only add forks, and a layer seldom has
/// enough independent candidates for them.
pub const MAX_SEARCH_THREADS: usize = 64;

/// [`plan`] with the removal tree's layers searched on up to `threads` threads (at most
/// [`MAX_SEARCH_THREADS`]): the plan is the same for every thread count, only its latency
/// changes.
pub fn plan_with_threads(world: &World, robot: &dyn RobotOracle, params: &PlannerParams, request: &PlanRequest, threads: usize) -> Result<Plan, PlanError> {
    plan_watching(world, robot, params, request, threads, &StopFlag::default())
}

/// [`plan_with_threads`] that gives up with [`PlanError::Stopped`] once `stop` is set (a
/// cancelled command); until then the plan is the same.
pub fn plan_watching(
    world: &World,
    robot: &dyn RobotOracle,
    params: &PlannerParams,
    request: &PlanRequest,
    threads: usize,
    stop: &StopFlag,
) -> Result<Plan, PlanError> {
    let threads = threads.clamp(1, MAX_SEARCH_THREADS);
    let target = check_inputs(world, robot, params, &request.target, &request.arms, request.checks)?;
    // Explained, but never planned for: its histograms and tree still say what surrounds it.
    if !world.objects()[target].movable {
        return Err(PlanError::FixedTarget { id: request.target.clone() });
    }
    let arms = free_arms(world, &request.arms)?;
    let rebased = rebased(world, robot, request.checks);
    let robot = rebased.as_deref().unwrap_or(robot);
    let mut ev = Evaluator::new(world, params, robot, request.checks).watching(stop);
    let result = search_with_threads(&mut ev, target, &arms, threads);
    if stop.is_set() {
        return Err(PlanError::Stopped);
    }
    let tree = tree_report(&ev, &result);
    let variable_names = if request.checks == Checks::Full { robot.variable_names().to_vec() } else { Vec::new() };
    let mut plan = Plan {
        target: request.target.clone(),
        arms: arms.clone(),
        checks: request.checks,
        variable_names,
        infeasible: None,
        steps: Vec::new(),
        tree,
        histograms: Vec::new(),
    };
    match result.chosen {
        Some(leaf) => {
            let path = result.path_to(leaf);
            for &node in &path {
                let removed = removed_ids(&ev, &result, node);
                plan.histograms.extend(histogram_reports(&mut ev, &result.nodes[node].state, target, &arms, &removed));
            }
            plan.steps = build_steps(&mut ev, &result, &path, target);
        }
        None => {
            plan.histograms.extend(histogram_reports(&mut ev, &result.nodes[0].state, target, &arms, &[]));
            plan.infeasible = Some(infeasibility(&mut ev, &result, target, &arms));
        }
    }
    Ok(plan)
}

/// Explains an object: its histograms at the root (every open sector checked), the
/// brute-force reachability per allowed arm (with full checks), and the removal tree.
pub fn explain(world: &World, robot: &dyn RobotOracle, params: &PlannerParams, object: &str, arms: &[Arm], checks: Checks) -> Result<Explanation, PlanError> {
    let target = check_inputs(world, robot, params, object, arms, checks)?;
    let arms = free_arms(world, arms)?;
    let rebased = rebased(world, robot, checks);
    let robot = rebased.as_deref().unwrap_or(robot);
    let mut ev = Evaluator::new(world, params, robot, checks);
    let histograms = histogram_reports(&mut ev, &State::perceived(world.objects().len()), target, &arms, &[]);
    let reachability = match checks {
        Checks::Full => arms.iter().map(|&arm| ev.brute_force_reachability(target, arm)).collect(),
        Checks::Heuristic => Vec::new(),
    };
    let result = search(&mut ev, target, &arms);
    let tree = tree_report(&ev, &result);
    let infeasible = if result.chosen.is_none() { Some(infeasibility(&mut ev, &result, target, &arms)) } else { None };
    Ok(Explanation { object: object.to_owned(), histograms, reachability, tree, infeasible })
}

/// The smallest p(i) of `object` over every sector of the allowed `arms` in the world as
/// perceived (no IK, no collision): a cheap measure of how accessible it is, for choosing
/// among objects an ambiguous command names. None for an unknown object or one on the base
/// axis.
pub fn best_root_p(world: &World, params: &PlannerParams, object: &str, arms: &[Arm]) -> Option<f64> {
    let k = world.index_of(object)?;
    let objects = world.objects();
    let target = Footprint { centre: objects[k].centre(), radius: objects[k].footprint_radius() };
    let others: Vec<Footprint> = objects
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != k)
        .map(|(_, o)| Footprint { centre: o.centre(), radius: o.footprint_radius() })
        .collect();
    normalised_arms(world, arms)
        .into_iter()
        .filter_map(|arm| histogram(params, arm, &target, &others))
        .flat_map(|p| p.into_iter())
        .reduce(f64::min)
}

fn removed_ids(ev: &Evaluator<'_>, result: &SearchResult, node: usize) -> Vec<String> {
    result.nodes[node].removed.iter().map(|&k| ev.world.objects()[k].id.clone()).collect()
}

fn histogram_reports(ev: &mut Evaluator<'_>, state: &State, target: usize, arms: &[Arm], removed: &[String]) -> Vec<HistogramReport> {
    let params = ev.params;
    let n = params.sector_count();
    Arm::BOTH
        .into_iter()
        .map(|arm| {
            let (p, ik, collision_free) = if arms.contains(&arm) {
                let access = ev.arm_access(state, target, arm, true);
                (access.p, access.ik, access.collision_free)
            } else {
                (ev.histogram(state, target, arm), vec![None; n], vec![None; n])
            };
            HistogramReport {
                object: ev.world.objects()[target].id.clone(),
                arm,
                removed: removed.to_vec(),
                phi: (0..n).map(|i| params.phi(i)).collect(),
                open: p.iter().map(|&v| is_open(params, v)).collect(),
                p,
                ik,
                collision_free,
                threshold: params.threshold,
            }
        })
        .collect()
}

fn tree_report(ev: &Evaluator<'_>, result: &SearchResult) -> RemovalTree {
    let nodes = result
        .nodes
        .iter()
        .enumerate()
        .map(|(id, node)| TreeNode {
            id,
            parent: node.parent,
            depth: node.removed.len(),
            removed: removed_ids(ev, result, id),
            removal: node.removal.map(|(k, choice, spot)| {
                let c = ev.spot_centre(spot);
                Removal { object: ev.world.objects()[k].id.clone(), arm: choice.arm, sector: choice.sector, p: choice.p, place: [c.x, c.y] }
            }),
            leaf: node.target.is_some(),
            target_p: node.target.map(|c| c.p),
        })
        .collect();
    RemovalTree { nodes, leaves: result.leaves.clone(), chosen_leaf: result.chosen, budget_spent: result.budget_spent }
}

fn build_steps(ev: &mut Evaluator<'_>, result: &SearchResult, path: &[usize], target: usize) -> Vec<Step> {
    let params = ev.params;
    let mut steps = Vec::new();
    for &node in &path[1..] {
        let (k, choice, spot) = result.nodes[node].removal.expect("non-root nodes record their removal");
        let object = &ev.world.objects()[k];
        let u = ev.approach(k, choice.arm, choice.sector);
        let grasp = grasp_poses(params, object, &u);
        let c = ev.spot_centre(spot);
        let place = place_poses(params, object, &u, &c);
        let configs = ev.grasp_configs(k, choice.arm, choice.sector);
        let place_configs = if configs.is_some() { ev.place_configs(k, choice.arm, choice.sector, spot) } else { None };
        let (g, pl) = (configs.as_ref(), place_configs.as_ref());
        let waypoints = vec![
            Waypoint { kind: WaypointKind::Pregrasp, tcp: grasp.pregrasp, joints: g.map(|g| g.pregrasp.clone()) },
            Waypoint { kind: WaypointKind::Grasp, tcp: grasp.grasp, joints: g.map(|g| g.grasp.clone()) },
            Waypoint { kind: WaypointKind::Lift, tcp: grasp.lift, joints: g.map(|g| g.lift.clone()) },
            Waypoint { kind: WaypointKind::PlaceAbove, tcp: place.place_above, joints: pl.map(|p| p.place_above.clone()) },
            Waypoint { kind: WaypointKind::Place, tcp: place.place, joints: pl.map(|p| p.place.clone()) },
            Waypoint { kind: WaypointKind::Retreat, tcp: place.retreat, joints: pl.map(|p| p.retreat.clone()) },
        ];
        steps.push(Step {
            action: StepAction::Remove,
            object: object.id.clone(),
            arm: choice.arm,
            sector: choice.sector,
            phi: params.phi(choice.sector),
            p: choice.p,
            place: Some([c.x, c.y]),
            waypoints,
        });
    }
    let leaf = *path.last().expect("paths start at the root");
    let choice = result.nodes[leaf].target.expect("the chosen leaf has a target choice");
    let object = &ev.world.objects()[target];
    let u = ev.approach(target, choice.arm, choice.sector);
    let grasp = grasp_poses(params, object, &u);
    let configs = ev.grasp_configs(target, choice.arm, choice.sector);
    let g = configs.as_ref();
    steps.push(Step {
        action: StepAction::Grasp,
        object: object.id.clone(),
        arm: choice.arm,
        sector: choice.sector,
        phi: params.phi(choice.sector),
        p: choice.p,
        place: None,
        waypoints: vec![
            Waypoint { kind: WaypointKind::Pregrasp, tcp: grasp.pregrasp, joints: g.map(|g| g.pregrasp.clone()) },
            Waypoint { kind: WaypointKind::Grasp, tcp: grasp.grasp, joints: g.map(|g| g.grasp.clone()) },
            Waypoint { kind: WaypointKind::Lift, tcp: grasp.lift, joints: g.map(|g| g.lift.clone()) },
        ],
    });
    steps
}

/// "the table (links torso_link3, left_arm_link2) and \"crate\" (link head_link)": what the
/// robot touches at rest, with up to three links each; `None` when it touches nothing
/// (self-contacts of the model are not the world's fault and are left out).
fn describe_rest_contacts(contacts: &[Contact]) -> Option<String> {
    let mut touched: Vec<(String, Vec<&str>)> = Vec::new();
    for c in contacts {
        let what = match &c.obstacle {
            Obstacle::Table => "the table".to_owned(),
            Obstacle::Object(id) => format!("{id:?}"),
            Obstacle::Held(id) => format!("{id:?} (held)"),
            Obstacle::RobotLink(_) => continue,
        };
        match touched.iter_mut().find(|(w, _)| *w == what) {
            Some((_, links)) => links.push(&c.link),
            None => touched.push((what, vec![&c.link])),
        }
    }
    let parts: Vec<String> = touched
        .into_iter()
        .map(|(what, mut links)| {
            links.sort_unstable();
            links.dedup();
            let more = links.len().saturating_sub(3);
            links.truncate(3);
            let noun = if links.len() + more == 1 { "link" } else { "links" };
            let more = if more > 0 { format!(" and {more} more") } else { String::new() };
            format!("{what} ({noun} {}{more})", links.join(", "))
        })
        .collect();
    match parts.split_last() {
        None => None,
        Some((last, [])) => Some(last.clone()),
        Some((last, rest)) => Some(format!("{} and {last}", rest.join(", "))),
    }
}

/// How the hand fits object `k` in the open sectors of `arms` in `state` (full checks; the
/// heuristic checks no hand): how many sectors are open, in how many the object is wider
/// than the hand opens, and the narrowest width among those.
struct HandFit {
    open: usize,
    too_wide: usize,
    narrowest: f64,
}

fn hand_fit(ev: &mut Evaluator<'_>, state: &State, k: usize, arms: &[Arm]) -> HandFit {
    let mut fit = HandFit { open: 0, too_wide: 0, narrowest: f64::INFINITY };
    for &arm in arms {
        // None: no open sector for this arm.
        let Some(p) = ev.open_histogram(state, k, arm) else { continue };
        for (sector, &p) in p.iter().enumerate() {
            if is_open(ev.params, p) {
                fit.open += 1;
                if ev.checks == Checks::Full && !ev.hand_spans(k, arm, sector) {
                    fit.too_wide += 1;
                    fit.narrowest = fit.narrowest.min(ev.width_across(k, arm, sector));
                }
            }
        }
    }
    fit
}

/// Why object `k` cannot be taken at all in `state`, when that is so for a reason of its
/// own rather than of the scene: too flat for a side grasp, or wider than the hand opens in
/// every open sector.
fn cannot_be_taken(ev: &mut Evaluator<'_>, state: &State, k: usize, arms: &[Arm]) -> Option<String> {
    if !ev.stands_tall_enough(k) {
        return Some(format!("too flat ({:.3} m tall)", ev.world.objects()[k].shape.height()));
    }
    let fit = hand_fit(ev, state, k, arms);
    (fit.open > 0 && fit.too_wide == fit.open).then(|| format!("at least {:.3} m across between the fingers", fit.narrowest))
}

/// The fewest unmovable objects without which some sector of the target would open (every
/// movable object gone): for each sector of each arm, its largest unmovable terms taken
/// away, largest first, until the sector opens; the sector that needs the fewest wins
/// (the right arm and the smaller sector first on a tie). Names what closes a histogram
/// whose sectors are shut by many small terms, none reaching the placement influence limit.
fn fewest_closing_unmovables(ev: &Evaluator<'_>, target: usize, arms: &[Arm]) -> Vec<usize> {
    let Some(frame) = ev.frames[target] else { return Vec::new() };
    let radius = ev.footprints[target].radius;
    let unmovable: Vec<usize> = (0..ev.world.objects().len()).filter(|&j| j != target && !ev.world.objects()[j].movable).collect();
    let mut best: Option<Vec<usize>> = None;
    for &arm in arms {
        let rows: Vec<Vec<f64>> = unmovable.iter().map(|&j| obstacle_terms(ev.params, &frame, arm, radius, &ev.footprints[j])).collect();
        for sector in 0..ev.params.sector_count() {
            let preference = preference_term(ev.params, ev.params.phi(sector));
            // This sector's terms, largest first (the smaller index on a tie), and what is left
            // of their sum once the first `count` are taken away (`rest[count]`).
            let column: Vec<f64> = rows.iter().map(|row| row[sector]).collect();
            let mut by_size: Vec<usize> = (0..column.len()).collect();
            by_size.sort_by(|&a, &b| column[b].total_cmp(&column[a]).then(a.cmp(&b)));
            let mut rest = vec![0.0; column.len() + 1];
            for count in (0..column.len()).rev() {
                rest[count] = rest[count + 1] + column[by_size[count]];
            }
            let Some(needed) = (0..=column.len()).find(|&count| is_open(ev.params, preference + rest[count])) else { continue };
            if best.as_ref().is_none_or(|b| needed < b.len()) {
                let mut ids: Vec<usize> = by_size[..needed].iter().map(|&i| unmovable[i]).collect();
                ids.sort_unstable();
                best = Some(ids);
            }
        }
    }
    best.unwrap_or(unmovable)
}

/// Why the search found no leaf. The target is looked at with every movable object gone:
/// - no open sector then: unmovable objects block it (`UnmovableBlocker`, naming those whose
///   term reaches the placement influence limit in some sector, or, when the sectors are
///   closed by many small terms and none reaches it, the fewest without which a sector
///   would open);
/// - open sectors, but each fails IK or collides with unmovable objects only: if some open
///   sector reaches IK and is blocked by unmovable objects alone, `UnmovableBlocker`, naming
///   those the robot touches there besides those of the histogram (an arm reaching across the
///   table can strike an object far from the target), otherwise `UnreachableTarget`;
/// - accessible then: the movable blockers cannot all be taken away, and every removal
///   sequence leaves the target inaccessible (`UnreachableTarget`); the reason lists the
///   movable objects in its way at the start and what stands against removing each.
///
/// A search stopped by a limit is `BudgetSpent`, and the reason says which limit.
fn infeasibility(ev: &mut Evaluator<'_>, result: &SearchResult, target: usize, arms: &[Arm]) -> Infeasibility {
    let id = ev.world.objects()[target].id.clone();
    if result.budget_spent {
        // Which limit stopped it: the node budget, or the deepest layer allowed.
        let deepest = result.nodes.iter().map(|node| node.removed.len()).max().unwrap_or(0);
        let message = if result.nodes.len() >= ev.params.max_nodes {
            format!(
                "no removal sequence frees {id:?} within max_nodes {} (the search had reached {deepest} removals deep, \
                 max_depth {})",
                ev.params.max_nodes, ev.params.max_depth
            )
        } else {
            format!(
                "no sequence of up to max_depth {} removals frees {id:?} ({} nodes made, max_nodes {}): a longer one might",
                ev.params.max_depth,
                result.nodes.len(),
                ev.params.max_nodes
            )
        };
        return Infeasibility { code: InfeasibleCode::BudgetSpent, message, blockers: Vec::new() };
    }
    if !ev.stands_tall_enough(target) {
        let object = &ev.world.objects()[target];
        let message = format!(
            "{id:?} is {:.3} m tall: too flat for a side grasp, which holds an object min({} h, h - {} m) above its base",
            object.shape.height(),
            ev.params.grasp_height_fraction,
            ev.params.grasp_top_clearance
        );
        return Infeasibility { code: InfeasibleCode::UnreachableTarget, message, blockers: Vec::new() };
    }
    let n = ev.world.objects().len();
    let mut clear = State::perceived(n);
    for (j, o) in ev.world.objects().iter().enumerate() {
        if j != target && o.movable {
            clear.set(j, Whereabouts::Absent);
        }
    }
    let names = |ev: &Evaluator<'_>, ks: &mut dyn Iterator<Item = usize>| -> Vec<String> { ks.map(|k| ev.world.objects()[k].id.clone()).collect() };
    let mut any_open = false;
    let mut accessible = false;
    // The unmovable objects the robot touches in the open sectors IK reaches.
    let mut struck = BTreeSet::new();
    // The movable objects the robot touches at the start in the sectors free without them.
    let mut in_the_way = BTreeSet::new();
    // The sectors (by arm) free with the movable objects gone.
    let mut free_sectors = Vec::new();
    // Sectors that IK reaches but that collide, and how many of those put the arm on the table.
    let (mut colliding, mut on_table) = (0, 0);
    for &arm in arms {
        let access = ev.arm_access(&clear, target, arm, true);
        any_open |= access.p.iter().any(|&p| is_open(ev.params, p));
        accessible |= access.chosen.is_some();
        for sector in 0..access.p.len() {
            if access.ik[sector] == Some(true) && access.collision_free[sector] == Some(true) {
                // Free with the movable objects gone: those the robot touches there at the
                // start are in the target's way.
                let movable = |j: usize| j != target && ev.world.objects()[j].movable;
                let touched: Vec<usize> = ev.sector_blockers(target, arm, sector).into_iter().filter(|&j| movable(j)).collect();
                in_the_way.extend(touched);
                free_sectors.push((arm, sector));
            }
            if access.ik[sector] == Some(true) && access.collision_free[sector] == Some(false) {
                if ev.sector_blocked_by_objects_only(target, arm, sector) {
                    struck.extend(ev.sector_blockers(target, arm, sector).into_iter().filter(|&j| j != target && clear.is_perceived(j)));
                }
                colliding += 1;
                on_table += usize::from(ev.arm_touches_table_in_sector(target, arm, sector));
            }
        }
    }
    if !any_open {
        let mut closing = ev.unmovable_influencers(target, arms);
        if closing.is_empty() {
            closing = fewest_closing_unmovables(ev, target, arms);
        }
        let blockers = names(ev, &mut closing.into_iter());
        return Infeasibility {
            code: InfeasibleCode::UnmovableBlocker,
            message: format!(
                "no accessible removal frees {id:?}: with every movable object gone, the unmovable objects {blockers:?} still close \
                 every sector of its histogram"
            ),
            blockers,
        };
    }
    if !accessible && !struck.is_empty() {
        let influencers = ev.unmovable_influencers(target, arms);
        let histogram = names(ev, &mut influencers.iter().copied());
        let touched = names(ev, &mut struck.iter().copied());
        let blockers = names(ev, &mut influencers.into_iter().chain(struck).collect::<BTreeSet<_>>().into_iter());
        let mut message = format!(
            "no accessible removal frees {id:?}: with every movable object gone, no open sector passes IK and collision checks, \
             and in those that IK reaches the robot touches the unmovable objects {touched:?}"
        );
        if !histogram.is_empty() {
            message.push_str(&format!(", and unmovable objects {histogram:?} weigh on its histogram"));
        }
        return Infeasibility { code: InfeasibleCode::UnmovableBlocker, message, blockers };
    }
    if !accessible {
        let fit = hand_fit(ev, &clear, target, arms);
        let hand = ev.params.max_grasp_width;
        if fit.open > 0 && fit.too_wide == fit.open {
            let message = format!(
                "{id:?} is too wide for the hand: it is at least {:.3} m across between the fingers from every open sector, \
                 and the hand closes on objects up to {hand:.3} m (planner.max_grasp_width)",
                fit.narrowest
            );
            return Infeasibility { code: InfeasibleCode::UnreachableTarget, message, blockers: Vec::new() };
        }
        let names: Vec<&str> = arms.iter().map(|a| a.as_str()).collect();
        let mut message = format!("{id:?} has open sectors, but none passes IK and collision checks for the {} arm", names.join(" or the "));
        if fit.too_wide > 0 {
            message.push_str(&format!(
                "; in {} of its {} open sectors it is wider than the hand opens ({hand:.3} m, planner.max_grasp_width), so those are not tried",
                fit.too_wide, fit.open
            ));
        }
        if let Some(touched) = describe_rest_contacts(&ev.contacts_at_rest()) {
            message.push_str(&format!(
                "; at its rest posture the robot already touches {touched}; the world reaches into the robot's body"
            ));
        } else if colliding > 0 && on_table == colliding {
            let object = &ev.world.objects()[target];
            message.push_str(&format!(
                "; in every sector that IK reaches the arm touches the table: {id:?} is {:.3} m tall, so it is grasped {:.3} m \
                 above the table, too low for the arm",
                object.shape.height(),
                grasp_height(ev.params, object)
            ));
        }
        return Infeasibility { code: InfeasibleCode::UnreachableTarget, message, blockers: Vec::new() };
    }
    let mut message = format!(
        "{id:?} would be accessible with the movable objects gone, but no sequence of accessible, placeable removals frees it ({} nodes made)",
        result.nodes.len()
    );
    // The movable objects in its way at the start (by their terms or by contact), each with
    // what stands against taking it away first.
    let perceived = State::perceived(n);
    in_the_way.extend(ev.influencers_where(target, arms, |o| o.movable));
    let standing: Vec<String> = in_the_way
        .into_iter()
        .map(|j| format!("{:?} ({})", ev.world.objects()[j].id, first_removal_of(ev, &perceived, target, j, arms, &free_sectors)))
        .collect();
    if !standing.is_empty() {
        message.push_str(&format!("; in its way at the start: {}", standing.join(", ")));
    }
    Infeasibility { code: InfeasibleCode::UnreachableTarget, message, blockers: Vec::new() }
}

/// What stands against removing object `k` from `state` on the way to `target`: the hand
/// cannot take it at all, it is not accessible, no spot of the table is admissible for it,
/// or nothing ("removable": its removal is in the tree, and it left the target blocked),
/// and then whether at its spot it still blocks the target's grasps `free_sectors` (those
/// free with every movable object gone). A spot keeps clear of the target's histogram, not
/// of the arm that reaches for the target.
fn first_removal_of(ev: &mut Evaluator<'_>, state: &State, target: usize, k: usize, arms: &[Arm], free_sectors: &[(Arm, usize)]) -> String {
    if let Some(why) = cannot_be_taken(ev, state, k, arms) {
        return format!("the hand cannot take it: {why}");
    }
    let Some(choice) = ev.object_choice(state, k, arms) else {
        return "not accessible".to_owned();
    };
    match ev.find_spot(state, target, k, choice.arm, choice.sector) {
        None => format!("accessible to the {} arm, but no spot on the table is admissible for it", choice.arm.as_str()),
        Some(spot) => {
            let still = free_sectors.iter().filter(|&&(arm, sector)| ev.sector_blocked_by_object_at(target, arm, sector, k, spot)).count();
            let c = ev.spot_centre(spot);
            let at = format!("removable, but at its spot ({:.2}, {:.2}) the robot still touches it", c.x, c.y);
            match still {
                0 => "removable".to_owned(),
                n if n == free_sectors.len() => format!("{at} in every grasp that is free with the movable objects gone"),
                n => format!("{at} in {n} of the {} grasps that are free with the movable objects gone", free_sectors.len()),
            }
        }
    }
}
