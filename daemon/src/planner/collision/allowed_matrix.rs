//! The allowed-pairs matrix: robot link pairs that self-collision checking skips, built once
//! with the model, as MoveIt's setup assistant builds its SRDF's disabled collisions.
//!
//! A pair is allowed when
//! - both links are rigidly joined (fixed joints collapse links into one rigid body);
//! - the links' rigid bodies are adjacent: joined by one movable joint, or by a path through
//!   rigid bodies that have no collision geometry at all (as MoveIt does, a link without
//!   geometry does not separate its neighbours);
//! - the configuration lists it;
//! - in `N` random in-limit configurations the pair was never within the margin ("never"), or
//!   always within it ("always").
//!
//! Pairs where a link has no collision geometry are never checked and are not in the matrix.

use std::fmt;

use rand::Rng;

use super::error::CollisionError;
use super::robot_bodies::{PosedBodies, RobotBodies};
use crate::planner::robot_model::{JointKind, LinkId, RobotModel};

/// Why a link pair is not checked for self collision.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum AllowReason {
    /// The links are joined by fixed joints: one rigid body.
    Rigid,
    /// The links' rigid bodies are joined by a movable joint (possibly through bodies without
    /// geometry).
    Adjacent,
    /// The configuration's `allowed_pairs` lists the pair.
    Configured,
    /// Never within the margin in any sampled configuration.
    Never,
    /// Within the margin in every sampled configuration.
    Always,
}

impl AllowReason {
    /// A lower-case word for reports ("adjacent").
    pub fn as_str(self) -> &'static str {
        match self {
            AllowReason::Rigid => "rigid",
            AllowReason::Adjacent => "adjacent",
            AllowReason::Configured => "configured",
            AllowReason::Never => "never",
            AllowReason::Always => "always",
        }
    }
}

/// For every pair of links with geometry: allowed (and why) or checked.
#[derive(Debug, Clone, PartialEq)]
pub struct AllowedMatrix {
    names: Vec<String>,
    has_geometry: Vec<bool>,
    reasons: Vec<Option<AllowReason>>,
    samples: usize,
}

/// Union-find root with path halving.
fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// One uniformly drawn in-limit value per variable (continuous joints in [-pi, pi]).
pub fn random_configuration(model: &RobotModel, rng: &mut impl Rng) -> Vec<f64> {
    model
        .variables
        .iter()
        .map(|v| {
            let (lo, hi) = if v.limits[0].is_finite() && v.limits[1].is_finite() {
                (v.limits[0], v.limits[1])
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            if hi > lo {
                rng.gen_range(lo..=hi)
            } else {
                lo
            }
        })
        .collect()
}

impl AllowedMatrix {
    /// Builds the matrix for `model` whose bodies are `bodies`: adjacency, the configured
    /// pairs (by link name), then `samples` random configurations drawn from `rng` with
    /// pairs counted as colliding when closer than `margin`.
    pub fn build(
        model: &RobotModel,
        bodies: &RobotBodies,
        configured: &[[String; 2]],
        samples: usize,
        margin: f64,
        rng: &mut impl Rng,
    ) -> Result<Self, CollisionError> {
        let n = model.links.len();
        let names: Vec<String> = model.links.iter().map(|l| l.name.clone()).collect();
        let has_geometry: Vec<bool> = bodies.link_slots.iter().map(Option::is_some).collect();
        let mut m = Self { names, has_geometry, reasons: vec![None; n * n], samples };

        // Rigid bodies: links joined by fixed joints.
        let mut group: Vec<usize> = (0..n).collect();
        for j in &model.joints {
            if j.kind == JointKind::Fixed {
                let (a, b) = (find(&mut group, j.parent), find(&mut group, j.child));
                group[a] = b;
            }
        }
        let group: Vec<usize> = (0..n).map(|l| find(&mut group, l)).collect();
        let group_has_geometry: Vec<bool> = {
            let mut g = vec![false; n];
            for l in 0..n {
                g[group[l]] |= m.has_geometry[l];
            }
            g
        };
        // Rigid-body graph through movable joints.
        let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); n];
        for j in &model.joints {
            let (a, b) = (group[j.parent], group[j.child]);
            if a != b {
                neighbours[a].push(b);
                neighbours[b].push(a);
            }
        }
        // Bodies adjacent to each body: its neighbours, and through bodies without geometry.
        let mut adjacent_groups = vec![false; n * n];
        for start in (0..n).filter(|&g| group[g] == g && group_has_geometry[g]) {
            let mut seen = vec![false; n];
            seen[start] = true;
            let mut stack: Vec<usize> = neighbours[start].clone();
            while let Some(g) = stack.pop() {
                if seen[g] {
                    continue;
                }
                seen[g] = true;
                adjacent_groups[start * n + g] = true;
                if !group_has_geometry[g] {
                    stack.extend(neighbours[g].iter().copied());
                }
            }
        }
        for a in 0..n {
            for b in (a + 1)..n {
                if !(m.has_geometry[a] && m.has_geometry[b]) {
                    continue;
                }
                if group[a] == group[b] {
                    m.set(a, b, AllowReason::Rigid);
                } else if adjacent_groups[group[a] * n + group[b]] {
                    m.set(a, b, AllowReason::Adjacent);
                }
            }
        }
        for [a, b] in configured {
            let id = |name: &String| model.link_id(name).ok_or_else(|| CollisionError::UnknownLink { name: name.clone() });
            let (a, b) = (id(a)?, id(b)?);
            if a != b && m.reason(a, b).is_none() {
                m.set(a, b, AllowReason::Configured);
            }
        }

        // Sampling: a pair leaves the undecided list once it has been seen both colliding and
        // free; what remains after `samples` draws is "never" or "always".
        let mut undecided: Vec<(usize, usize, bool, bool)> = Vec::new();
        for sa in 0..bodies.slot_links.len() {
            for sb in (sa + 1)..bodies.slot_links.len() {
                if m.reason(bodies.slot_links[sa], bodies.slot_links[sb]).is_none() {
                    undecided.push((sa, sb, false, false));
                }
            }
        }
        if samples > 0 {
            let mut posed = PosedBodies::default();
            for _ in 0..samples {
                if undecided.is_empty() {
                    break;
                }
                let q = random_configuration(model, rng);
                bodies.pose(&model.link_poses(&q), &mut posed);
                undecided.retain_mut(|(sa, sb, hit, free)| {
                    if bodies.slot_pair_within(&posed, *sa, *sb, margin, true).is_some() {
                        *hit = true;
                    } else {
                        *free = true;
                    }
                    !(*hit && *free)
                });
            }
            for (sa, sb, hit, _) in undecided {
                let reason = if hit { AllowReason::Always } else { AllowReason::Never };
                m.set(bodies.slot_links[sa], bodies.slot_links[sb], reason);
            }
        }
        Ok(m)
    }

    fn set(&mut self, a: LinkId, b: LinkId, reason: AllowReason) {
        let n = self.names.len();
        self.reasons[a * n + b] = Some(reason);
        self.reasons[b * n + a] = Some(reason);
    }

    /// Why links `a` and `b` are not checked, or `None` when they are checked (or when one of
    /// them has no geometry).
    pub fn reason(&self, a: LinkId, b: LinkId) -> Option<AllowReason> {
        self.reasons[a * self.names.len() + b]
    }

    /// Whether self-collision checking skips links `a` and `b`.
    pub fn is_allowed(&self, a: LinkId, b: LinkId) -> bool {
        self.reason(a, b).is_some()
    }

    /// Every allowed pair (lower link id first) and its reason, in link order.
    pub fn allowed_pairs(&self) -> Vec<(LinkId, LinkId, AllowReason)> {
        let n = self.names.len();
        let mut out = Vec::new();
        for a in 0..n {
            for b in (a + 1)..n {
                if let Some(r) = self.reason(a, b) {
                    out.push((a, b, r));
                }
            }
        }
        out
    }

    /// Every checked pair of links with geometry (lower link id first), in link order.
    pub fn checked_pairs(&self) -> Vec<(LinkId, LinkId)> {
        let n = self.names.len();
        let mut out = Vec::new();
        for a in 0..n {
            for b in (a + 1)..n {
                if self.has_geometry[a] && self.has_geometry[b] && self.reason(a, b).is_none() {
                    out.push((a, b));
                }
            }
        }
        out
    }

    /// How many random configurations the never/always analysis drew.
    pub fn samples(&self) -> usize {
        self.samples
    }
}

impl fmt::Display for AllowedMatrix {
    /// One line per pair of links with geometry: both names and `checked` or the reason.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.names.len();
        writeln!(f, "# link pairs: allowed (reason) or checked; {} samples", self.samples)?;
        for a in 0..n {
            for b in (a + 1)..n {
                if self.has_geometry[a] && self.has_geometry[b] {
                    let verdict = self.reason(a, b).map_or("checked", AllowReason::as_str);
                    writeln!(f, "{} {} {}", self.names[a], self.names[b], verdict)?;
                }
            }
        }
        Ok(())
    }
}
