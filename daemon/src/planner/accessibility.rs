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
    let alpha = params.sector_width;
    let v = obstacle.centre - frame.centre;
    let distance = v.norm();
    let gap = (distance - target_radius - obstacle.radius).max(0.0);
    let theta = frame.angle_of(arm, &v);
    let spread = (2.0 * (obstacle.radius / distance).min(1.0).asin() / alpha).max(1.0);
    let scale = 1.0 / (2.0 * PI * params.sigma_d * spread);
    let radial = (gap / params.sigma_d).powi(2);
    for (i, term) in out.iter_mut().enumerate() {
        let s = wrap_angle(params.phi(i) - theta) / alpha;
        *term = scale * (-(radial + (s / spread).powi(2))).exp();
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
}
