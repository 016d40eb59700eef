//! The accessibility histogram: equations 1 to 3 of the paper as method.md corrects them.
//!
//! p(i) = p_g(i) + sum_k p_o(i, k) for every sector i of an arm's region G; a sector is open
//! when p(i) < t. Low p means few obstacles near that approach direction.

use std::f64::consts::{FRAC_PI_4, PI};

use nalgebra::Vector2;

use super::arm::Arm;
use super::grasp_frame::{wrap_angle, ObjectFrame};
use super::params::PlannerParams;

/// A footprint circle of the 2-D analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    /// Centre (x, y), metres.
    pub centre: Vector2<f64>,
    /// Radius, metres.
    pub radius: f64,
}

/// Equation 2 with the absolute value: p_g(i) = p_b |45 deg - phi_i| / 45 deg, the preference
/// for the middle of G.
pub fn preference_term(params: &PlannerParams, phi: f64) -> f64 {
    params.p_b * (FRAC_PI_4 - phi).abs() / FRAC_PI_4
}

/// Equation 1 for every sector: the obstacle `obstacle`'s contribution p_o(i, k) to the
/// histogram of the target with footprint `target` (frame `frame`) for `arm`, sector 0 first.
pub fn obstacle_terms(
    params: &PlannerParams,
    frame: &ObjectFrame,
    arm: Arm,
    target_radius: f64,
    obstacle: &Footprint,
) -> Vec<f64> {
    let mut terms = vec![0.0; params.sector_count()];
    write_obstacle_terms(params, frame, arm, target_radius, obstacle, &mut terms);
    terms
}

/// [`obstacle_terms`] written into `out` (one value per sector), for callers that keep many
/// objects' terms in one block.
pub fn write_obstacle_terms(
    params: &PlannerParams,
    frame: &ObjectFrame,
    arm: Arm,
    target_radius: f64,
    obstacle: &Footprint,
    out: &mut [f64],
) {
    let term = ObstacleTerm::new(params, frame, arm, target_radius, obstacle);
    for (i, t) in out.iter_mut().enumerate() {
        *t = term.at(params, i);
    }
}

/// A bound on every one of [`obstacle_terms`]: the term with its angular factor at its
/// largest (1) and its spread at its least (1 sector), 1 / (2 pi sigma_d) exp(-(gap /
/// sigma_d)^2). Cheaper than [`largest_obstacle_term`] (no direction, no spread), it settles
/// most spots of a placement scan, which lie far from the target.
pub fn obstacle_term_peak(params: &PlannerParams, frame: &ObjectFrame, target_radius: f64, obstacle: &Footprint) -> f64 {
    let gap = ((obstacle.centre - frame.centre).norm() - target_radius - obstacle.radius).max(0.0);
    (-(gap / params.sigma_d).powi(2)).exp() / (2.0 * PI * params.sigma_d)
}

/// The largest of [`obstacle_terms`], up to the rounding of `exp`: the term of the sector
/// whose direction is nearest the obstacle's (every other sector's exponent is at least as
/// negative), with that sector's index. Rule 2 of the placement asks whether every term is
/// below a limit, which this answers from one `exp` instead of one per sector.
pub fn largest_obstacle_term(
    params: &PlannerParams,
    frame: &ObjectFrame,
    arm: Arm,
    target_radius: f64,
    obstacle: &Footprint,
) -> (usize, f64) {
    let term = ObstacleTerm::new(params, frame, arm, target_radius, obstacle);
    // The region is one arc of a quarter turn, so the sector nearest a direction is one of
    // the two about it (when it points into the arc) or an end of the arc (when not).
    let last = params.sector_count() - 1;
    let about = ((term.theta / params.sector_width).floor().max(0.0) as usize).min(last);
    let nearest = [0, last, about.saturating_sub(1), about, (about + 1).min(last)]
        .into_iter()
        .min_by(|&a, &b| term.angular(params, a).abs().total_cmp(&term.angular(params, b).abs()).then(a.cmp(&b)))
        .expect("candidates");
    (nearest, term.at(params, nearest))
}

/// Equation 1 for one obstacle, with what its sectors share computed once. Both
/// [`write_obstacle_terms`] and [`largest_obstacle_term`] evaluate a sector through
/// [`ObstacleTerm::at`], so a term is the same bits whichever asks.
struct ObstacleTerm {
    /// The obstacle's direction in the arm's frame, radians.
    theta: f64,
    /// The angular spread in sectors (at least 1).
    spread: f64,
    /// 1 / (2 pi sigma_d spread).
    scale: f64,
    /// (gap / sigma_d)^2.
    radial: f64,
}

impl ObstacleTerm {
    fn new(params: &PlannerParams, frame: &ObjectFrame, arm: Arm, target_radius: f64, obstacle: &Footprint) -> Self {
        let v = obstacle.centre - frame.centre;
        let distance = v.norm();
        let gap = (distance - target_radius - obstacle.radius).max(0.0);
        let spread = (2.0 * (obstacle.radius / distance).min(1.0).asin() / params.sector_width).max(1.0);
        Self {
            theta: frame.angle_of(arm, &v),
            spread,
            scale: 1.0 / (2.0 * PI * params.sigma_d * spread),
            radial: (gap / params.sigma_d).powi(2),
        }
    }

    /// Sector i's angular offset from the obstacle, in sectors.
    fn angular(&self, params: &PlannerParams, i: usize) -> f64 {
        wrap_angle(params.phi(i) - self.theta) / params.sector_width
    }

    /// Sector i's term.
    fn at(&self, params: &PlannerParams, i: usize) -> f64 {
        let s = self.angular(params, i);
        self.scale * (-(self.radial + (s / self.spread).powi(2))).exp()
    }
}

/// Equation 3: the histogram p(i) of the target (footprint `target`) for `arm` among
/// `obstacles` (every other object on the table), sector 0 first. None when the target sits
/// on the base axis.
pub fn histogram(params: &PlannerParams, arm: Arm, target: &Footprint, obstacles: &[Footprint]) -> Option<Vec<f64>> {
    let frame = ObjectFrame::at(target.centre)?;
    let mut p: Vec<f64> = (0..params.sector_count()).map(|i| preference_term(params, params.phi(i))).collect();
    for obstacle in obstacles {
        for (pi, term) in p.iter_mut().zip(obstacle_terms(params, &frame, arm, target.radius, obstacle)) {
            *pi += term;
        }
    }
    Some(p)
}

/// Whether p(i) makes sector i open: p(i) < t.
pub fn is_open(params: &PlannerParams, p: f64) -> bool {
    p < params.threshold
}

/// Compares two p values with method.md's tie rule: closer than `tie_epsilon` is equal.
pub fn compare_p(params: &PlannerParams, a: f64, b: f64) -> std::cmp::Ordering {
    if (a - b).abs() < params.tie_epsilon {
        std::cmp::Ordering::Equal
    } else if a < b {
        std::cmp::Ordering::Less
    } else {
        std::cmp::Ordering::Greater
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_scene_is_the_preference_alone() {
        let params = PlannerParams::default();
        let t = Footprint { centre: Vector2::new(0.6, 0.0), radius: 0.04 };
        let p = histogram(&params, Arm::Right, &t, &[]).unwrap();
        // phi = 42.5 deg: 0.02 * 2.5 / 45.
        assert!((p[8] - 0.02 * 2.5 / 45.0).abs() < 1e-15);
        assert!((p[0] - 0.02 * 42.5 / 45.0).abs() < 1e-15);
    }

    #[test]
    fn touching_obstacle_on_the_sector_gives_the_peak() {
        let params = PlannerParams::default();
        let t = Footprint { centre: Vector2::new(0.6, 0.0), radius: 0.04 };
        let frame = ObjectFrame::at(t.centre).unwrap();
        // An obstacle touching the target exactly along sector 3 of the right arm.
        let u = frame.approach_direction(Arm::Right, params.phi(3));
        let r = 0.02;
        let o = Footprint { centre: t.centre + u * (0.04 + r), radius: r };
        let terms = obstacle_terms(&params, &frame, Arm::Right, t.radius, &o);
        let spread = (2.0 * (r / 0.06f64).asin() / params.sector_width).max(1.0);
        let peak = 1.0 / (2.0 * PI * 0.175 * spread);
        assert!((terms[3] - peak).abs() < 1e-12);
        let one_off = peak * (-(1.0 / spread).powi(2)).exp();
        assert!((terms[4] - one_off).abs() < 1e-12);
    }

    #[test]
    fn the_largest_term_is_the_sector_nearest_the_obstacle() {
        use rand::{Rng, SeedableRng};
        let params = PlannerParams::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut inside_region = 0;
        for _ in 0..2000 {
            let t = Footprint { centre: Vector2::new(rng.gen_range(0.3..1.0), rng.gen_range(-0.8..0.8)), radius: rng.gen_range(0.01..0.08) };
            let Some(frame) = ObjectFrame::at(t.centre) else { continue };
            let o = Footprint {
                centre: t.centre + Vector2::new(rng.gen_range(-0.5..0.5), rng.gen_range(-0.5..0.5)),
                radius: rng.gen_range(0.01..0.08),
            };
            for arm in Arm::BOTH {
                let terms = obstacle_terms(&params, &frame, arm, t.radius, &o);
                let (sector, largest) = largest_obstacle_term(&params, &frame, arm, t.radius, &o);
                // The very term of that sector, and none is larger.
                assert_eq!(largest.to_bits(), terms[sector].to_bits());
                assert!(terms.iter().all(|&v| v <= largest), "{terms:?} has one above {largest} (sector {sector})");
                // Not always the first or the last sector: the obstacle's direction picks it.
                if sector > 0 && sector + 1 < terms.len() {
                    inside_region += 1;
                }
            }
        }
        assert!(inside_region > 500, "{inside_region}");
    }
}
