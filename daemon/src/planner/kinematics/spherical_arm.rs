//! Closed-form inverse kinematics of a 7-DOF "S-R-S" arm, swept over its third joint.
//!
//! An S-R-S arm (the DLR LWR III of Justin, the KUKA iiwa, Franka's shoulder) has a spherical
//! shoulder (the axes of joints 1 to 3 meet in one point S), one elbow joint 4, and a
//! spherical wrist (the axes of joints 5 to 7 meet in one point W). With joint 3 fixed, the
//! arm is a 6-R arm with a spherical wrist and its inverse kinematics has closed form, in the
//! product-of-exponentials form FK(q) = e^(xi1 q1) ... e^(xi7 q7) FK(0) with Paden-Kahan
//! subproblems:
//! - the wrist centre W* of the target; |W* - S| depends on q4 only (subproblem 3);
//! - for each sampled q3, q1 and q2 bring the elbow-rotated wrist centre to W*
//!   (subproblem 2);
//! - the remaining rotation about W* gives q5, q6 (subproblem 2) and q7 (subproblem 1).
//!
//! Every branch (two elbows, two shoulders, two wrists) and every joint limit is checked.
//! When no sample of q3 yields a solution within limits, the sweep reports the near misses
//! (exact, but up to 0.15 rad past some limit), which is where a pose reachable only between
//! two samples of q3 shows up; with none of those either, the pose is unreachable. That is
//! what the numerical solver cannot tell: it would spend its whole restart budget first.
//! When solutions exist they are exact, and the numerical solver starts from the one nearest
//! its seed, then from the near misses.
//!
//! Why by hand: IKFast generates C++ offline from a robot description, and no maintained Rust
//! crate solves S-R-S arms with joint limits; the subproblems are a few lines each.

use nalgebra::{Isometry3, Point3, Rotation3, Unit, UnitQuaternion, Vector3};

use super::{Chain, ChainScratch};

/// Axes closer than this (metres) to a common point count as meeting there.
const MEET_TOLERANCE: f64 = 1e-9;

/// One revolute axis line: a point on it and its unit direction.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    point: Vector3<f64>,
    direction: Vector3<f64>,
}

impl Axis {
    /// Rotation of a point about this axis line by `angle`.
    fn rotate(&self, angle: f64, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation(angle) * (p - self.point) + self.point
    }

    fn rotation(&self, angle: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&Unit::new_unchecked(self.direction), angle)
    }
}

/// One elbow solution of a sweep, with what every sample of q3 reuses.
struct Elbow {
    q4: f64,
    /// How far q4 is past its limits (0 within them).
    excess: f64,
    /// The wrist centre after joint 4 alone.
    wrist: Vector3<f64>,
    /// Joint 4's rotation.
    rotation: UnitQuaternion<f64>,
}

/// The geometry of an S-R-S chain at one position of its base (the locked joints before it).
#[derive(Debug, Clone, PartialEq)]
pub struct SphericalArm {
    axes: [Axis; 7],
    shoulder: Vector3<f64>,
    wrist: Vector3<f64>,
    /// The tip pose with every chain variable at zero.
    home: Isometry3<f64>,
    lower: [f64; 7],
    upper: [f64; 7],
    /// Per joint: the admissible arc, when narrower than a turn.
    arcs: [Option<Arc>; 7],
    /// The chain's scratch with the locked joints before the arm folded in at this position
    /// ([`Chain::scratch_at`]): a solve given this geometry starts from it instead of
    /// evaluating the torso again.
    scratch: ChainScratch,
}

/// The point where two lines meet, when they do (within [`MEET_TOLERANCE`]) and are not
/// parallel.
fn meeting_point(a: &Axis, b: &Axis) -> Option<Vector3<f64>> {
    let n = a.direction.cross(&b.direction);
    let nn = n.norm_squared();
    if nn < 1e-12 {
        return None;
    }
    // Closest points a.point + s a.dir and b.point + t b.dir.
    let d = b.point - a.point;
    let s = d.cross(&b.direction).dot(&n) / nn;
    let t = d.cross(&a.direction).dot(&n) / nn;
    let pa = a.point + a.direction * s;
    let pb = b.point + b.direction * t;
    ((pa - pb).norm() < MEET_TOLERANCE).then(|| (pa + pb) * 0.5)
}

fn passes_through(a: &Axis, p: &Vector3<f64>) -> bool {
    let d = p - a.point;
    (d - a.direction * d.dot(&a.direction)).norm() < MEET_TOLERANCE
}

/// Subproblem 1: the angle about `axis` that takes `p` to `q` (both at the same height along
/// the axis and distance from it), as the arguments (y, x) of its atan2. `None` when `p` lies
/// on the axis: every angle does.
fn rotation_yx(axis: &Axis, p: &Vector3<f64>, q: &Vector3<f64>) -> Option<(f64, f64)> {
    let w = axis.direction;
    let u = p - axis.point;
    let v = q - axis.point;
    let up = u - w * w.dot(&u);
    let vp = v - w * v.dot(&w);
    if up.norm_squared() < 1e-18 {
        return None;
    }
    Some((w.dot(&up.cross(&vp)), up.dot(&vp)))
}

/// A joint's admissible arc (its limits widened by the near-miss slack), for rejecting an
/// angle from its atan2 arguments without the atan2.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Arc {
    /// cos and sin of the arc's middle.
    middle: (f64, f64),
    /// cos of half its width.
    cos_half: f64,
}

impl Arc {
    /// The arc of limits [lower, upper] widened by `slack`; none when it spans a turn.
    fn of(lower: f64, upper: f64, slack: f64) -> Option<Self> {
        let half = 0.5 * (upper - lower) + slack;
        (half < std::f64::consts::PI).then(|| {
            let (s, c) = (0.5 * (lower + upper)).sin_cos();
            Arc { middle: (c, s), cos_half: half.cos() }
        })
    }

    /// Whether the angle atan2(y, x) is clearly outside: cos(angle - middle) is below cos of
    /// half the width by more than rounding could explain (near the edge the exact test
    /// decides).
    fn rejects(&self, y: f64, x: f64) -> bool {
        let h = (x * x + y * y).sqrt();
        x * self.middle.0 + y * self.middle.1 < (self.cos_half - 1e-9) * h
    }
}

/// Subproblem 2 about two axes meeting at `centre`: the points c with
/// e^(a angle_a)^-1 q = c = e^(b angle_b) p, i.e. the intermediate points of the rotations
/// e^(a t1) e^(b t2) p = q. Zero, one or two.
fn intermediate_points(a: &Axis, b: &Axis, centre: &Vector3<f64>, p: &Vector3<f64>, q: &Vector3<f64>) -> ([Vector3<f64>; 2], usize) {
    let (w1, w2) = (a.direction, b.direction);
    let u = p - centre;
    let v = q - centre;
    let c12 = w1.dot(&w2);
    let den = 1.0 - c12 * c12;
    let alpha = (w1.dot(&v) - c12 * w2.dot(&u)) / den;
    let beta = (w2.dot(&u) - c12 * w1.dot(&v)) / den;
    let cross = w1.cross(&w2);
    let rest = u.norm_squared() - alpha * alpha - beta * beta - 2.0 * alpha * beta * c12;
    let base = w1 * alpha + w2 * beta;
    // A slightly negative remainder is a tangent solution up to rounding.
    let scale = u.norm_squared().max(1e-12);
    if rest < -1e-9 * scale {
        return ([Vector3::zeros(); 2], 0);
    }
    let gamma = (rest.max(0.0) / cross.norm_squared()).sqrt();
    if gamma * cross.norm() < 1e-12 {
        return ([base + centre, Vector3::zeros()], 1);
    }
    ([base + cross * gamma + centre, base - cross * gamma + centre], 2)
}

/// Subproblem 3: the angles about `axis` that put `p` at distance `delta` from `q`.
fn distance_angles(axis: &Axis, p: &Vector3<f64>, q: &Vector3<f64>, delta: f64) -> ([f64; 2], usize) {
    let w = axis.direction;
    let u = p - axis.point;
    let v = q - axis.point;
    let up = u - w * w.dot(&u);
    let vp = v - w * w.dot(&v);
    let along = w.dot(&(p - q));
    let dp2 = delta * delta - along * along;
    let (nu, nv) = (up.norm(), vp.norm());
    if dp2 < 0.0 || nu < 1e-12 || nv < 1e-12 {
        return ([0.0; 2], 0);
    }
    let theta0 = w.dot(&up.cross(&vp)).atan2(up.dot(&vp));
    let c = (nu * nu + nv * nv - dp2) / (2.0 * nu * nv);
    if c.abs() > 1.0 + 1e-12 {
        return ([0.0; 2], 0);
    }
    let spread = c.clamp(-1.0, 1.0).acos();
    if spread < 1e-12 {
        return ([theta0, 0.0], 1);
    }
    ([theta0 - spread, theta0 + spread], 2)
}

/// How far past its limits a near miss may put a joint, radians.
const NEAR_MISS_SLACK: f64 = 0.15;

/// How many near misses a sweep keeps, least excess first.
const NEAR_MISSES_KEPT: usize = 4;

/// The value of `angle` (mod 2 pi) within [lower - slack, upper + slack] nearest `near`, and
/// how far past the limits it is (0 within them); none when no turn of it fits.
fn fit(angle: f64, lower: f64, upper: f64, near: f64, slack: f64) -> Option<(f64, f64)> {
    use std::f64::consts::TAU;
    let excess = |a: f64| (lower - a).max(a - upper).max(0.0);
    // Limits narrower than a turn (less the slack on both sides) admit at most one turn of
    // `angle`: the one nearest their middle. With `near` within them that turn is also
    // within one turn of `near`, so the search below would find it and no other.
    if upper - lower + 2.0 * slack < TAU && (lower..=upper).contains(&near) {
        // Rounded half away from zero by a cast (f64::round is a library call here); at a
        // tie both turns are half a turn from the middle and neither fits.
        let x = (0.5 * (lower + upper) - angle) / TAU;
        let turn = (x + 0.5f64.copysign(x)) as i64 as f64;
        let a = angle + turn * TAU;
        let e = excess(a);
        let e = if e < 1e-12 { 0.0 } else { e };
        return (e <= slack).then(|| (if e == 0.0 { a.clamp(lower, upper) } else { a }, e));
    }
    fit_by_search(angle, lower, upper, near, slack)
}

/// [`fit`] by looking at the turns of `angle` around `near`.
fn fit_by_search(angle: f64, lower: f64, upper: f64, near: f64, slack: f64) -> Option<(f64, f64)> {
    use std::f64::consts::TAU;
    let excess = |a: f64| (lower - a).max(a - upper).max(0.0);
    let mut best: Option<(f64, f64)> = None;
    // Shift to the representative nearest `near`, then look one turn either side (the
    // angles come from atan2 and acos, within a turn of 0, so only far `near`s shift).
    let k = if near.abs() <= std::f64::consts::PI { 0.0 } else { ((near - angle) / TAU).round() };
    for turn in [k - 1.0, k, k + 1.0] {
        let a = angle + turn * TAU;
        let e = excess(a);
        // Rounding at a limit is not an excess.
        let e = if e < 1e-12 { 0.0 } else { e };
        if e <= slack && best.is_none_or(|(b, be)| (e, (a - near).abs()) < (be, (b - near).abs())) {
            best = Some((if e == 0.0 { a.clamp(lower, upper) } else { a }, e));
        }
    }
    best
}

/// The `n` ascending values `value(0..n)` ordered by distance from `near`, ties to the
/// smaller value: a walk outwards from `near` (each side's distances grow monotonically),
/// which is the order a sort by (distance, value) gives, without the sort.
fn nearest_first(n: usize, value: impl Fn(usize) -> f64, near: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(n);
    // The first value at or above `near`: the right side starts there, the left below it.
    let mut right = (0..n).find(|&i| value(i) >= near).unwrap_or(n);
    let mut left = right;
    while out.len() < n {
        let take_left = match (left > 0, right < n) {
            (true, true) => (near - value(left - 1)).abs() <= (value(right) - near).abs(),
            (left_open, _) => left_open,
        };
        if take_left {
            left -= 1;
            out.push(value(left));
        } else {
            out.push(value(right));
            right += 1;
        }
    }
    out
}

/// What a sweep found for a pose.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sweep {
    /// Exact solutions within limits, nearest the given configuration first.
    pub solutions: Vec<[f64; 7]>,
    /// When there are none: configurations that reach the pose exactly but put joints up to
    /// 0.15 rad past their limits, least excess first (at most four). A pose reachable only
    /// within one step of the joint-3 grid shows up here, so a local solver started from them
    /// (clamped) can still find it.
    pub near_misses: Vec<[f64; 7]>,
}

impl Sweep {
    /// Whether the sweep found nothing at all: the pose is out of reach.
    pub fn is_empty(&self) -> bool {
        self.solutions.is_empty() && self.near_misses.is_empty()
    }
}

impl SphericalArm {
    /// The S-R-S geometry of `chain` with its locked variables at their values in `q_full`,
    /// or none when the chain is not a 7-R arm whose first three and last three axes meet in
    /// one point each.
    pub fn of(chain: &Chain, q_full: &[f64]) -> Option<Self> {
        if chain.variables().len() != 7 || chain.check_configuration(q_full).is_err() {
            return None;
        }
        let mut zero = q_full.to_vec();
        for &v in chain.variables() {
            zero[v] = 0.0;
        }
        let free: Vec<_> = chain.joint_axes(&zero).into_iter().filter(|a| a.column.is_some()).collect();
        if free.len() != 7 {
            return None;
        }
        let mut axes = [Axis { point: Vector3::zeros(), direction: Vector3::zeros() }; 7];
        for (c, a) in free.iter().enumerate() {
            if a.column != Some(c) || !a.revolute || a.multiplier != 1.0 || a.offset != 0.0 {
                return None;
            }
            axes[c] = Axis { point: a.point, direction: a.direction.normalize() };
        }
        let shoulder = meeting_point(&axes[0], &axes[1])?;
        if !passes_through(&axes[2], &shoulder) {
            return None;
        }
        let wrist = meeting_point(&axes[5], &axes[6])?;
        if !passes_through(&axes[4], &wrist) || (wrist - shoulder).norm() < 1e-6 {
            return None;
        }
        // The sweep needs q1, q2 and q5, q6 to be proper pairs: non-parallel axes.
        meeting_point(&axes[4], &axes[5])?;
        let mut lower = [0.0; 7];
        let mut upper = [0.0; 7];
        lower.copy_from_slice(chain.lower_limits());
        upper.copy_from_slice(chain.upper_limits());
        let arcs = std::array::from_fn(|c| Arc::of(lower[c], upper[c], NEAR_MISS_SLACK));
        Some(Self { axes, shoulder, wrist, home: chain.tip_pose(&zero), lower, upper, arcs, scratch: chain.scratch_at(q_full) })
    }

    /// [`Chain::scratch_at`] of the chain at the configuration the geometry was built at.
    pub fn scratch(&self) -> &ChainScratch {
        &self.scratch
    }

    /// Whether some elbow angle (within its limits plus the near-miss slack) puts the wrist
    /// centre at the distance from the shoulder that `target` needs: a necessary condition
    /// for any solution, a few dozen operations where a failed solve costs a sweep.
    pub fn reaches_wrist(&self, target: &Isometry3<f64>) -> bool {
        let wrist_target = ((target * self.home.inverse()) * Point3::from(self.wrist)).coords;
        !self.elbows(&wrist_target, 0.0).is_empty()
    }

    /// Solutions for the tip pose `target`, from the samples of q3 nearest `near[2]`
    /// outwards: all branches of the first sample of q3 that has any within limits, nearest
    /// `near` first; or, when no sample has one, the near misses of the whole sweep.
    /// `samples` values of q3 span its limits (at most one turn) evenly, ends included.
    pub fn solutions(&self, target: &Isometry3<f64>, near: &[f64; 7], samples: usize) -> Sweep {
        self.sweep(target, near, samples, true)
    }

    /// [`SphericalArm::solutions`], with `prune` false finishing every branch (the reference
    /// the pruning is tested against).
    fn sweep(&self, target: &Isometry3<f64>, near: &[f64; 7], samples: usize, prune: bool) -> Sweep {
        let motion = target * self.home.inverse();
        let motion_rotation = motion.rotation.to_rotation_matrix();
        let wrist_target = (motion * Point3::from(self.wrist)).coords;
        let elbows = self.elbows(&wrist_target, near[3]);
        if elbows.is_empty() || samples == 0 {
            return Sweep::default();
        }
        // One turn covers every orientation of joint 3, also when it is continuous.
        let (lo, hi) = (self.lower[2].max(-std::f64::consts::PI), self.upper[2].min(std::f64::consts::PI));
        let grid: Vec<f64> = if samples == 1 || hi <= lo {
            vec![near[2].clamp(lo, hi)]
        } else {
            nearest_first(samples, |i| lo + (hi - lo) * i as f64 / (samples - 1) as f64, near[2])
        };
        let mut found: Vec<([f64; 7], f64)> = Vec::new();
        let mut near_misses: Vec<([f64; 7], f64)> = Vec::new();
        // Per elbow: the wrist centre after joint 4, and joint 4's rotation.
        let elbows: Vec<Elbow> = elbows
            .into_iter()
            .map(|(q4, excess)| Elbow { q4, excess, wrist: self.axes[3].rotate(q4, &self.wrist), rotation: self.axes[3].rotation(q4) })
            .collect();
        for q3 in grid {
            // Once the kept near misses are full, a branch whose excess reaches the worst of
            // them would be dropped again: it need not be finished (see `branches`).
            let bound = if prune && near_misses.len() == NEAR_MISSES_KEPT { near_misses[NEAR_MISSES_KEPT - 1].1 } else { f64::INFINITY };
            let r3 = self.axes[2].rotation(q3);
            for elbow in &elbows {
                self.branches(&motion_rotation, &wrist_target, (q3, &r3), elbow, near, bound, &mut found);
            }
            if found.iter().any(|(_, e)| *e == 0.0) {
                break;
            }
            near_misses.append(&mut found);
            near_misses.sort_by(|a, b| a.1.total_cmp(&b.1));
            near_misses.truncate(NEAR_MISSES_KEPT);
        }
        let distance = |q: &[f64; 7]| q.iter().zip(near).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
        let mut solutions: Vec<[f64; 7]> = found.into_iter().filter(|(_, e)| *e == 0.0).map(|(q, _)| q).collect();
        solutions.sort_by(|a, b| distance(a).total_cmp(&distance(b)));
        if !solutions.is_empty() {
            return Sweep { solutions, near_misses: Vec::new() };
        }
        Sweep { solutions, near_misses: near_misses.into_iter().map(|(q, _)| q).collect() }
    }

    /// The elbow angles (with their excess over the limits) that put the wrist centre at
    /// the distance of `wrist_target` from the shoulder.
    fn elbows(&self, wrist_target: &Vector3<f64>, near: f64) -> Vec<(f64, f64)> {
        let reach = (wrist_target - self.shoulder).norm();
        let (elbows, elbow_count) = distance_angles(&self.axes[3], &self.wrist, &self.shoulder, reach);
        elbows[..elbow_count].iter().filter_map(|&a| fit(a, self.lower[3], self.upper[3], near, NEAR_MISS_SLACK)).collect()
    }

    /// Every shoulder and wrist branch for fixed q3 and q4 that fits within the limits plus
    /// the near-miss slack, with its summed excess, into `out`; branches whose excess reaches
    /// `bound` are left out as soon as a partial sum shows it.
    ///
    /// Leaving them out changes no sweep: `bound` is the excess of the worst near miss kept
    /// (infinite until the list is full), and a new entry with as much excess is sorted after
    /// the kept ones (the sort is stable) and cut. Excesses are non-negative and rounding is
    /// monotone, so every partial sum is at most the total summed as below.
    #[allow(clippy::too_many_arguments)]
    fn branches(&self, motion: &Rotation3<f64>, wrist_target: &Vector3<f64>, (q3, r3): (f64, &UnitQuaternion<f64>), elbow: &Elbow, near: &[f64; 7], bound: f64, out: &mut Vec<([f64; 7], f64)>) {
        let [a1, a2, a3, _, a5, a6, a7] = &self.axes;
        let (q4, e4) = (elbow.q4, elbow.excess);
        if e4 >= bound {
            return;
        }
        // Joint c's angle about `axis` taking p to q, fitted to its limits (none past the slack).
        let limit = |c: usize, axis: &Axis, p: &Vector3<f64>, q: &Vector3<f64>| {
            let angle = match rotation_yx(axis, p, q) {
                Some((y, x)) if self.arcs[c].is_some_and(|arc| arc.rejects(y, x)) => return None,
                Some((y, x)) => y.atan2(x),
                None => near[c],
            };
            fit(angle, self.lower[c], self.upper[c], near[c], NEAR_MISS_SLACK)
        };
        let wrist = r3 * (elbow.wrist - a3.point) + a3.point;
        let (mids, count) = intermediate_points(a1, a2, &self.shoulder, &wrist, wrist_target);
        for mid in &mids[..count] {
            // q2 first: its range is the narrower, and a branch it rules out needs no q1.
            let Some((q2, e2)) = limit(1, a2, &wrist, mid) else {
                continue;
            };
            if e2 + e4 >= bound {
                continue;
            }
            let Some((q1, e1)) = limit(0, a1, mid, wrist_target) else {
                continue;
            };
            let shoulder = e1 + e2 + e4;
            if shoulder >= bound {
                continue;
            }
            // The rotation left for the wrist, about W* = its rotation about W at home.
            let upper_arm: Rotation3<f64> = (a1.rotation(q1) * a2.rotation(q2) * r3 * elbow.rotation).to_rotation_matrix();
            let left: Rotation3<f64> = upper_arm.inverse() * motion;
            // A point on axis 7 off axis 6, and one off axis 7, both relative to W.
            let on7 = self.wrist + a7.direction;
            let off7 = self.wrist + a7.direction.cross(&a6.direction).normalize();
            let target7 = left * a7.direction + self.wrist;
            let (wrist_mids, wrist_count) = intermediate_points(a5, a6, &self.wrist, &on7, &target7);
            for wm in &wrist_mids[..wrist_count] {
                let Some((q6, e6)) = limit(5, a6, &on7, wm) else {
                    continue;
                };
                if shoulder + e6 >= bound {
                    continue;
                }
                let Some((q5, e5)) = limit(4, a5, wm, &target7) else {
                    continue;
                };
                if shoulder + e5 + e6 >= bound {
                    continue;
                }
                let before7 = (a6.rotation(q6).inverse() * a5.rotation(q5).inverse()).to_rotation_matrix() * left;
                let moved = before7 * (off7 - self.wrist) + self.wrist;
                if let Some((q7, e7)) = limit(6, a7, &off7, &moved) {
                    out.push(([q1, q2, q3, q4, q5, q6, q7], shoulder + e5 + e6 + e7));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::nearest_first;

    #[test]
    fn pruned_sweeps_equal_full_sweeps_on_justin() {
        use crate::defaults::JUSTIN_URDF;
        use crate::planner::kinematics::Chain;
        use crate::planner::robot_model::RobotModel;
        use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
        use rand::{Rng, SeedableRng};
        let model = RobotModel::from_urdf_str(JUSTIN_URDF).unwrap();
        let q = model.mid_configuration();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let (mut with_near_misses, mut with_solutions) = (0, 0);
        for tip in ["right_tcp", "left_tcp"] {
            let chain = Chain::new(&model, "world", tip, &["torso_joint1", "torso_joint2", "torso_joint3"]).unwrap();
            let arm = super::SphericalArm::of(&chain, &q).unwrap();
            let mut near = [0.0; 7];
            for (c, &v) in chain.variables().iter().enumerate() {
                near[c] = q[v];
            }
            // Targets around and beyond the arm's reach: many have near misses only.
            for _ in 0..400 {
                let position = Vector3::new(rng.gen_range(-0.2..1.2), rng.gen_range(-1.0..1.0), rng.gen_range(-0.3..1.3));
                let rotation = UnitQuaternion::from_euler_angles(rng.gen_range(-3.1..3.1), rng.gen_range(-1.5..1.5), rng.gen_range(-3.1..3.1));
                let target = Isometry3::from_parts(Translation3::from(position), rotation);
                let bits = |sweep: &super::Sweep| -> (Vec<Vec<u64>>, Vec<Vec<u64>>) {
                    let b = |qs: &Vec<[f64; 7]>| qs.iter().map(|q| q.iter().map(|v| v.to_bits()).collect()).collect();
                    (b(&sweep.solutions), b(&sweep.near_misses))
                };
                let pruned = arm.sweep(&target, &near, 171, true);
                let full = arm.sweep(&target, &near, 171, false);
                assert_eq!(bits(&pruned), bits(&full), "{tip} at {target:?}");
                with_near_misses += usize::from(!full.near_misses.is_empty());
                with_solutions += usize::from(!full.solutions.is_empty());
            }
        }
        assert!(with_near_misses > 40 && with_solutions > 40, "{with_near_misses} with near misses, {with_solutions} with solutions");
    }

    #[test]
    fn fit_shortcut_answers_as_the_search() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for _ in 0..20_000 {
            let lower = rng.gen_range(-3.1..0.5);
            let upper = rng.gen_range(lower..3.1);
            let near = rng.gen_range(lower..=upper);
            let angle = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
            let got = super::fit(angle, lower, upper, near, super::NEAR_MISS_SLACK);
            let want = super::fit_by_search(angle, lower, upper, near, super::NEAR_MISS_SLACK);
            assert_eq!(got.map(|(a, e)| (a.to_bits(), e.to_bits())), want.map(|(a, e)| (a.to_bits(), e.to_bits())), "angle {angle} in [{lower}, {upper}] near {near}");
        }
    }

    #[test]
    fn arcs_reject_only_what_fit_refuses() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(10);
        let mut rejected = 0;
        for _ in 0..20_000 {
            let lower = rng.gen_range(-3.1..0.5);
            let upper = rng.gen_range(lower..3.1);
            let near = rng.gen_range(lower..=upper);
            let Some(arc) = super::Arc::of(lower, upper, super::NEAR_MISS_SLACK) else { continue };
            let angle: f64 = rng.gen_range(-std::f64::consts::PI..std::f64::consts::PI);
            let h = rng.gen_range(0.01..2.0);
            let (y, x) = (h * angle.sin(), h * angle.cos());
            if arc.rejects(y, x) {
                rejected += 1;
                assert_eq!(super::fit(y.atan2(x), lower, upper, near, super::NEAR_MISS_SLACK), None, "angle {angle} in [{lower}, {upper}]");
            }
        }
        assert!(rejected > 1000, "{rejected}");
    }

    #[test]
    fn nearest_first_is_the_sort_by_distance_then_value() {
        for n in [1usize, 2, 3, 10, 171] {
            let value = |i: usize| -2.9 + 5.8 * i as f64 / (n.max(2) - 1) as f64;
            for near in [-4.0, -2.9, -1.234, 0.0, 0.1, 2.9, 3.5, value(n / 2), 0.5 * (value(0) + value(1))] {
                let mut sorted: Vec<f64> = (0..n).map(value).collect();
                sorted.sort_by(|a, b| (a - near).abs().total_cmp(&(b - near).abs()).then(a.total_cmp(b)));
                let walked = nearest_first(n, value, near);
                assert_eq!(walked.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), sorted.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "n {n}, near {near}");
            }
        }
    }
}
