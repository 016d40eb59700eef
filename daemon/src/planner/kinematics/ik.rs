//! Numerical inverse kinematics of a chain for a full 6-D pose within joint limits.
//!
//! Why by hand: the Rust crates for IK (k, optimization-engine based solvers) either mutate a
//! shared node graph, ignore mimic joints or allocate per iteration; the planner needs a pure,
//! allocation-free, seeded solver over [`Chain`], which is a few dozen lines of damped least
//! squares on top of nalgebra.
//!
//! The method: Levenberg-Marquardt on the weighted pose error e = (p* - p, w * log(R* R^T))
//! (base frame). A step is dq = J_w^T (J_w J_w^T + lambda^2 I)^-1 e_w plus, when a preferred
//! posture is given, the damped null-space projection of k (q_pref - q). The new q is clamped
//! to the joint limits and each step is capped at `max_step`. A trial that lowers |e_w| is
//! kept and lambda shrinks; otherwise lambda grows, and past `max_damping` the attempt stops.
//! The first attempt starts at the seed. For an S-R-S arm the later ones start at the
//! closed-form solutions and near misses of [`SphericalArm`] (these with a budget of 8 steps),
//! nearest the seed first, and
//! when those are spent (or there are none) the pose is reported unreachable. For other
//! chains later attempts start at configurations drawn uniformly within the limits from the
//! caller's RNG, up to `max_restarts`. The result is a pure function of (chain, target, seed,
//! preferred, RNG state).

use nalgebra::{Isometry3, Matrix6, Vector3, Vector6};
use rand::Rng;

use super::{Chain, ChainScratch, IkParams, KinematicsError, SphericalArm};

/// A configuration that reaches the target within tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// The full-robot configuration; only the chain's variables differ from the seed.
    pub q: Vec<f64>,
    /// Position residual, metres.
    pub position_error: f64,
    /// Orientation residual (rotation angle), radians.
    pub orientation_error: f64,
    /// Steps tried over all attempts.
    pub iterations: usize,
    /// Attempts after the seed's that were needed (0: the seed's attempt succeeded).
    pub restarts: usize,
}

/// The best an unsuccessful solve found.
#[derive(Debug, Clone, PartialEq)]
pub struct IkFailure {
    /// The full-robot configuration with the smallest weighted residual found.
    pub best_q: Vec<f64>,
    /// Its position residual, metres.
    pub position_error: f64,
    /// Its orientation residual, radians.
    pub orientation_error: f64,
    /// Steps tried over all attempts.
    pub iterations: usize,
    /// Attempts made after the seed's (closed-form starts and random restarts).
    pub restarts: usize,
}

/// What a solve produced: a solution, or "not reachable" with the best residual found.
#[derive(Debug, Clone, PartialEq)]
pub enum IkOutcome {
    /// Within tolerance and limits.
    Solved(IkSolution),
    /// The budget ran out first.
    NotReachable(IkFailure),
}

impl IkOutcome {
    /// The solution, if any.
    pub fn solution(&self) -> Option<&IkSolution> {
        match self {
            IkOutcome::Solved(s) => Some(s),
            IkOutcome::NotReachable(_) => None,
        }
    }

    /// The solution, or [`KinematicsError::Unreachable`] with the best residuals.
    pub fn into_result(self) -> Result<IkSolution, KinematicsError> {
        match self {
            IkOutcome::Solved(s) => Ok(s),
            IkOutcome::NotReachable(f) => Err(KinematicsError::Unreachable {
                position_error: f.position_error,
                orientation_error: f.orientation_error,
            }),
        }
    }
}

/// The pose error of `pose` towards `target`: (position, rotation vector), base frame.
#[inline]
fn pose_error(pose: &Isometry3<f64>, target: &Isometry3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let dp = target.translation.vector - pose.translation.vector;
    let dr = (target.rotation * pose.rotation.inverse()).scaled_axis();
    (dp, dr)
}

/// The IK solver: parameters only, so one solver serves every chain and thread.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolver {
    params: IkParams,
}

/// The state of one attempt, kept in preallocated buffers.
struct Work {
    scratch: ChainScratch,
    /// The trial's pose and Jacobian: an accepted step's Jacobian is then ready without
    /// evaluating the chain twice.
    trial_scratch: ChainScratch,
    q: Vec<f64>,
    trial: Vec<f64>,
    dq: Vec<f64>,
    null: Vec<f64>,
}

impl IkSolver {
    /// A solver with these parameters.
    pub fn new(params: IkParams) -> Self {
        Self { params }
    }

    /// The solver's parameters.
    pub fn params(&self) -> &IkParams {
        &self.params
    }

    /// Solves for the tip pose `target` (base frame). `seed_full` is the full-robot
    /// configuration to start from: locked and other variables keep its values. `preferred`
    /// (full-robot, optional) is the posture the redundant degrees of freedom are pulled to.
    ///
    /// Errors only on configurations of the wrong length; "not reachable" is an outcome.
    pub fn solve<R: Rng + ?Sized>(
        &self,
        chain: &Chain,
        target: &Isometry3<f64>,
        seed_full: &[f64],
        preferred: Option<&[f64]>,
        rng: &mut R,
    ) -> Result<IkOutcome, KinematicsError> {
        self.solve_with(chain, None, target, seed_full, preferred, rng)
    }

    /// [`IkSolver::solve`] with the chain's S-R-S geometry given: `SphericalArm::of(chain,
    /// seed_full)`, which a caller asking many questions with the same locked variables
    /// builds once. `None` builds it when the sweep is first needed.
    pub fn solve_with<R: Rng + ?Sized>(
        &self,
        chain: &Chain,
        geometry: Option<&SphericalArm>,
        target: &Isometry3<f64>,
        seed_full: &[f64],
        preferred: Option<&[f64]>,
        rng: &mut R,
    ) -> Result<IkOutcome, KinematicsError> {
        chain.check_configuration(seed_full)?;
        if let Some(p) = preferred {
            chain.check_configuration(p)?;
        }
        let n = chain.variables().len();
        // The geometry was built with the seed's locked variables, so its scratch has the
        // prefix this seed would give.
        let scratch = geometry.map_or_else(|| chain.scratch_at(seed_full), |g| g.scratch().clone());
        let mut work = Work {
            trial_scratch: scratch.clone(),
            scratch,
            q: seed_full.to_vec(),
            trial: seed_full.to_vec(),
            dq: vec![0.0; n],
            null: vec![0.0; n],
        };
        let lower = chain.lower_limits();
        let upper = chain.upper_limits();
        // The seed itself is clamped into the limits.
        for (c, &v) in chain.variables().iter().enumerate() {
            work.q[v] = work.q[v].clamp(lower[c], upper[c]);
        }
        let seed = work.q.clone();
        let mut best_q = work.q.clone();
        let mut best_cost = f64::INFINITY;
        let mut iterations = 0;
        // Attempts after the seed's: for an S-R-S arm from the sweep's starts, and no more (the
        // sweep covers the arm's whole self-motion, so random restarts would only search it
        // again; a pose it does not reach at all is unreachable); otherwise from random
        // configurations, up to `max_restarts`.
        //
        // The descent from the seed comes first, before any closed-form answer, on purpose:
        // its null-space pull lands on postures that clear the clutter. Answering with the
        // closed-form solution at the seed's q3 instead (13% less work per plan) left fewer
        // objects removable in clutter-20: its removal tree made 24 nodes instead of 52 and
        // no leaf, and the plan came out infeasible. The solution nearest the preferred
        // posture over 19 samples of q3 also gave an infeasible plan, at 25% more work.
        let mut sweep: Option<std::vec::IntoIter<([f64; 7], bool)>> = None;
        // Steps for the attempt about to run.
        let mut budget = self.params.max_iterations;
        let mut random_restarts = 0;
        let mut attempt = 0;
        loop {
            if attempt == 1 {
                sweep = self.sweep_starts(chain, geometry, target, &seed);
            }
            if attempt > 0 {
                match &mut sweep {
                    Some(starts) => {
                        let Some((start, near_miss)) = starts.next() else { break };
                        for (c, &v) in chain.variables().iter().enumerate() {
                            work.q[v] = start[c].clamp(lower[c], upper[c]);
                        }
                        budget = if near_miss { self.params.max_iterations.min(NEAR_MISS_STEPS) } else { self.params.max_iterations };
                    }
                    None => {
                        if random_restarts == self.params.max_restarts {
                            break;
                        }
                        random_restarts += 1;
                        for (c, &v) in chain.variables().iter().enumerate() {
                            let (lo, hi) = sample_range(lower[c], upper[c]);
                            work.q[v] = rng.gen_range(lo..=hi);
                        }
                    }
                }
            }
            let (cost, converged, used, (dp, dr)) = self.attempt(chain, target, preferred, budget, &mut work);
            iterations += used;
            if converged {
                return Ok(IkOutcome::Solved(IkSolution {
                    q: work.q,
                    position_error: dp.norm(),
                    orientation_error: dr.norm(),
                    iterations,
                    restarts: attempt,
                }));
            }
            if cost < best_cost {
                best_cost = cost;
                best_q.copy_from_slice(&work.q);
            }
            attempt += 1;
        }
        let (dp, dr) = pose_error(&chain.tip_pose(&best_q), target);
        Ok(IkOutcome::NotReachable(IkFailure {
            best_q,
            position_error: dp.norm(),
            orientation_error: dr.norm(),
            iterations,
            restarts: attempt - 1,
        }))
    }

    /// The closed-form starts for `target` when `chain` is an S-R-S arm (solutions nearest
    /// `seed` first, then near misses; empty when the pose is out of reach), none for other
    /// chains or with the sweep turned off.
    fn sweep_starts(&self, chain: &Chain, geometry: Option<&SphericalArm>, target: &Isometry3<f64>, seed: &[f64]) -> Option<std::vec::IntoIter<([f64; 7], bool)>> {
        if self.params.free_joint_samples == 0 {
            return None;
        }
        let built;
        let arm = match geometry {
            Some(g) => g,
            None => {
                built = SphericalArm::of(chain, seed)?;
                &built
            }
        };
        let mut near = [0.0; 7];
        for (c, &v) in chain.variables().iter().enumerate() {
            near[c] = seed[v];
        }
        let sweep = arm.solutions(target, &near, self.params.free_joint_samples);
        let mut starts: Vec<([f64; 7], bool)> = sweep.solutions.into_iter().map(|q| (q, false)).collect();
        starts.extend(sweep.near_misses.into_iter().map(|q| (q, true)));
        Some(starts.into_iter())
    }

    fn converged(&self, dp: &Vector3<f64>, dr: &Vector3<f64>) -> bool {
        dp.norm() < self.params.position_tolerance && dr.norm() < self.params.orientation_tolerance
    }

    fn weighted(&self, dp: &Vector3<f64>, dr: &Vector3<f64>) -> Vector6<f64> {
        let w = self.params.orientation_weight;
        Vector6::new(dp.x, dp.y, dp.z, w * dr.x, w * dr.y, w * dr.z)
    }

    /// One LM descent from `work.q` of at most `steps` steps; returns (final weighted cost,
    /// converged, steps used, pose error of the final `work.q`).
    fn attempt(
        &self,
        chain: &Chain,
        target: &Isometry3<f64>,
        preferred: Option<&[f64]>,
        steps: usize,
        work: &mut Work,
    ) -> (f64, bool, usize, (Vector3<f64>, Vector3<f64>)) {
        let p = &self.params;
        let vars = chain.variables();
        let (lower, upper) = (chain.lower_limits(), chain.upper_limits());
        let w = p.orientation_weight;
        let mut lambda = p.initial_damping;
        let start = chain.pose_and_jacobian_into(&work.q, &mut work.scratch);
        let (mut dp, mut dr) = pose_error(&start, target);
        let mut e = self.weighted(&dp, &dr);
        let mut cost = e.norm_squared();
        let mut use_null = preferred.is_some() && p.null_space_gain > 0.0;
        for step in 0..steps {
            if self.converged(&dp, &dr) {
                return (cost, true, step, (dp, dr));
            }
            // A = J_w J_w^T + lambda^2 I, with J_w the Jacobian with its angular rows weighted.
            let cols = &work.scratch.columns;
            let mut a = Matrix6::<f64>::identity() * (lambda * lambda);
            for c in cols {
                let cw = Vector6::new(c[0], c[1], c[2], w * c[3], w * c[4], w * c[5]);
                a.ger(1.0, &cw, &cw, 1.0);
            }
            let Some(chol) = a.cholesky() else {
                return (cost, false, step, (dp, dr));
            };
            let y = chol.solve(&e);
            for (k, c) in cols.iter().enumerate() {
                work.dq[k] = c[0] * y[0] + c[1] * y[1] + c[2] * y[2] + w * (c[3] * y[3] + c[4] * y[4] + c[5] * y[5]);
            }
            if let (true, Some(pref)) = (use_null, preferred) {
                // v - J_w^T A^-1 J_w v: the damped null-space projection of the pull v.
                let mut jv = Vector6::zeros();
                for (k, c) in cols.iter().enumerate() {
                    let v = p.null_space_gain * (pref[vars[k]] - work.q[vars[k]]);
                    work.null[k] = v;
                    jv += Vector6::new(c[0], c[1], c[2], w * c[3], w * c[4], w * c[5]) * v;
                }
                let z = chol.solve(&jv);
                for (k, c) in cols.iter().enumerate() {
                    let back = c[0] * z[0] + c[1] * z[1] + c[2] * z[2] + w * (c[3] * z[3] + c[4] * z[4] + c[5] * z[5]);
                    work.dq[k] += work.null[k] - back;
                }
            }
            let largest = work.dq.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            let scale = if largest > p.max_step { p.max_step / largest } else { 1.0 };
            work.trial.copy_from_slice(&work.q);
            for (k, &v) in vars.iter().enumerate() {
                work.trial[v] = (work.q[v] + scale * work.dq[k]).clamp(lower[k], upper[k]);
            }
            let trial_pose = chain.pose_and_jacobian_into(&work.trial, &mut work.trial_scratch);
            let (tdp, tdr) = pose_error(&trial_pose, target);
            let te = self.weighted(&tdp, &tdr);
            let tcost = te.norm_squared();
            if tcost < cost {
                std::mem::swap(&mut work.q, &mut work.trial);
                std::mem::swap(&mut work.scratch, &mut work.trial_scratch);
                (dp, dr, e, cost) = (tdp, tdr, te, tcost);
                lambda = (lambda * 0.3).max(1e-9);
                use_null = preferred.is_some() && p.null_space_gain > 0.0;
            } else {
                lambda *= 4.0;
                use_null = false;
                if lambda > p.max_damping {
                    return (cost, false, step + 1, (dp, dr));
                }
            }
        }
        (cost, self.converged(&dp, &dr), steps, (dp, dr))
    }
}

/// Steps at most for an attempt from a near miss of the sweep. A near miss reaches the pose
/// exactly with a joint up to 0.15 rad past a limit; when the pose is reachable between two
/// samples of joint 3, the clamped start is within a degree of a solution and converges in a
/// few steps, and when it is not, the full budget is spent for nothing.
const NEAR_MISS_STEPS: usize = 8;

/// The range random restarts draw a variable from: its limits, or [-pi, pi] where unlimited.
fn sample_range(lower: f64, upper: f64) -> (f64, f64) {
    let lo = if lower.is_finite() { lower } else { -std::f64::consts::PI };
    let hi = if upper.is_finite() { upper } else { std::f64::consts::PI };
    if lo <= hi {
        (lo, hi)
    } else {
        (hi, lo)
    }
}
