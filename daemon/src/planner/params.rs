//! Every constant of method.md as a configuration value (config section `planner`), with
//! method.md's defaults.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why a parameter set was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamsError {
    /// A value that must be a positive finite number is not.
    #[error("planner.{field} must be a positive finite number, got {value}")]
    NotPositive {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// The sector width does not divide the quarter circle into whole sectors.
    #[error("planner.sector_width = {value} rad does not divide 90 degrees into whole sectors")]
    SectorWidth {
        /// The value given.
        value: f64,
    },
    /// A count that must be at least one is zero.
    #[error("planner.{field} must be at least {min}")]
    TooSmall {
        /// The parameter.
        field: &'static str,
        /// The smallest allowed value.
        min: usize,
    },
    /// A value so fine or so large that planning would need more memory or time than any
    /// machine has (a lattice, a sector or a sample count grows with it).
    #[error("planner.{field} = {value} is out of range: {bound}")]
    OutOfRange {
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The bound it breaks, in words.
        bound: &'static str,
    },
}

/// Most sectors per arm (a sector of 0.25 degrees): every sector costs IK and collision
/// checks per object, so finer sectors than this only multiply the work.
pub const MAX_SECTORS: usize = 360;
/// Most configurations on one approach segment.
pub const MAX_APPROACH_SAMPLES: usize = 1000;
/// The finest step of the brute-force reachability analysis, radians (0.25 degrees).
pub const MIN_REACHABILITY_STEP: f64 = 0.25 * PI / 180.0;
/// The finest placement lattice, metres: a 10 m table then has 4 million spots.
pub const MIN_PLACEMENT_GRID: f64 = 0.005;

/// The planner's parameters; `Default` carries method.md's values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerParams {
    /// Sector width alpha, radians (default 5 degrees, so 18 sectors per arm).
    pub sector_width: f64,
    /// sigma_d of equation 1, metres (default 0.175).
    pub sigma_d: f64,
    /// p_b of equation 2 (default 0.02).
    pub p_b: f64,
    /// Accessibility threshold t: a sector is open when p(i) < t (default 0.04).
    pub threshold: f64,
    /// p values closer than this are equal (default 1e-12).
    pub tie_epsilon: f64,
    /// Distance from the footprint circle to the TCP at the grasp, metres (default 0.02).
    pub tcp_standoff: f64,
    /// Grasp height as a fraction of the object's height (default 0.5) ...
    pub grasp_height_fraction: f64,
    /// ... but at least this far below its top, metres (default 0.02).
    pub grasp_top_clearance: f64,
    /// Pre-grasp (and retreat) distance along +u, metres (default 0.10).
    pub pregrasp_distance: f64,
    /// The widest object the hand closes on, metres (default 0.15): a sector whose object
    /// is wider between the fingers ([`super::world::Shape::width_across`]) is not feasible
    /// in full checks. method.md is silent on the hand's opening; a side grasp of a 0.5 m
    /// crate would otherwise be planned. 0.15 m is about the span of a four-finger hand
    /// the size of a human one, such as DLR's Hand II on Justin.
    pub max_grasp_width: f64,
    /// Lift height above the grasp, metres (default 0.05).
    pub lift_height: f64,
    /// Collision margin, metres (default 0.01).
    pub collision_margin: f64,
    /// Configurations checked on the joint-space segment from pre-grasp to grasp, both ends
    /// included (default 10).
    pub approach_samples: usize,
    /// Deepest layer of the removal tree (default 6).
    pub max_depth: usize,
    /// Most nodes of the removal tree, root included (default 20 000).
    pub max_nodes: usize,
    /// Spacing of the placement lattice, metres (default 0.05).
    pub placement_grid: f64,
    /// Clearance between a placed footprint and every other footprint, metres (default 0.03).
    pub placement_clearance: f64,
    /// Height of place-above over place, metres (default 0.05).
    pub place_above_height: f64,
    /// A placed object must add less than this fraction of t to the target's p(i) in every
    /// sector of both arms (default 0.1, i.e. t / 10).
    pub placement_influence_fraction: f64,
    /// Angular step of the brute-force reachability analysis, radians (default 5 degrees).
    pub reachability_step: f64,
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            sector_width: 5.0_f64.to_radians(),
            sigma_d: 0.175,
            p_b: 0.02,
            threshold: 0.04,
            tie_epsilon: 1e-12,
            tcp_standoff: 0.02,
            grasp_height_fraction: 0.5,
            grasp_top_clearance: 0.02,
            pregrasp_distance: 0.10,
            max_grasp_width: 0.15,
            lift_height: 0.05,
            collision_margin: 0.01,
            approach_samples: 10,
            max_depth: 6,
            max_nodes: 20_000,
            placement_grid: 0.05,
            placement_clearance: 0.03,
            place_above_height: 0.05,
            placement_influence_fraction: 0.1,
            reachability_step: 5.0_f64.to_radians(),
        }
    }
}

impl PlannerParams {
    /// Checks that every value is usable.
    pub fn validate(&self) -> Result<(), ParamsError> {
        let positive = [
            ("sector_width", self.sector_width),
            ("sigma_d", self.sigma_d),
            ("threshold", self.threshold),
            ("tcp_standoff", self.tcp_standoff),
            ("grasp_height_fraction", self.grasp_height_fraction),
            ("pregrasp_distance", self.pregrasp_distance),
            ("max_grasp_width", self.max_grasp_width),
            ("lift_height", self.lift_height),
            ("placement_grid", self.placement_grid),
            ("place_above_height", self.place_above_height),
            ("placement_influence_fraction", self.placement_influence_fraction),
            ("reachability_step", self.reachability_step),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamsError::NotPositive { field, value });
            }
        }
        let non_negative = [
            ("p_b", self.p_b),
            ("tie_epsilon", self.tie_epsilon),
            ("grasp_top_clearance", self.grasp_top_clearance),
            ("collision_margin", self.collision_margin),
            ("placement_clearance", self.placement_clearance),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamsError::NotPositive { field, value });
            }
        }
        let n = (0.5 * PI / self.sector_width).round();
        if n > MAX_SECTORS as f64 {
            let bound = "at least 0.25 degrees (at most 360 sectors per arm)";
            return Err(ParamsError::OutOfRange { field: "sector_width", value: self.sector_width, bound });
        }
        if n < 1.0 || (n * self.sector_width - 0.5 * PI).abs() > 1e-9 {
            return Err(ParamsError::SectorWidth { value: self.sector_width });
        }
        if self.approach_samples < 2 {
            return Err(ParamsError::TooSmall { field: "approach_samples", min: 2 });
        }
        if self.approach_samples > MAX_APPROACH_SAMPLES {
            let bound = "at most 1000";
            return Err(ParamsError::OutOfRange { field: "approach_samples", value: self.approach_samples as f64, bound });
        }
        if !(MIN_REACHABILITY_STEP..=PI).contains(&self.reachability_step) {
            let bound = "between 0.25 degrees and pi radians";
            return Err(ParamsError::OutOfRange { field: "reachability_step", value: self.reachability_step, bound });
        }
        if self.placement_grid < MIN_PLACEMENT_GRID {
            return Err(ParamsError::OutOfRange { field: "placement_grid", value: self.placement_grid, bound: "at least 0.005 m" });
        }
        if self.max_nodes < 1 {
            return Err(ParamsError::TooSmall { field: "max_nodes", min: 1 });
        }
        Ok(())
    }

    /// The number of sectors per arm, n = 90 deg / alpha.
    pub fn sector_count(&self) -> usize {
        (0.5 * PI / self.sector_width).round() as usize
    }

    /// The approach angle phi_i = i alpha + alpha / 2 of sector i, radians.
    pub fn phi(&self, sector: usize) -> f64 {
        sector as f64 * self.sector_width + 0.5 * self.sector_width
    }

    /// The most a placed object may add to any sector of the target: t times the fraction.
    pub fn placement_influence_limit(&self) -> f64 {
        self.threshold * self.placement_influence_fraction
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_method_md() {
        let p = PlannerParams::default();
        p.validate().unwrap();
        assert_eq!(p.sector_count(), 18);
        assert!((p.phi(0).to_degrees() - 2.5).abs() < 1e-12);
        assert!((p.phi(17).to_degrees() - 87.5).abs() < 1e-12);
        assert!((p.placement_influence_limit() - 0.004).abs() < 1e-15);
    }

    #[test]
    fn config_rejects_unknown_fields_and_bad_widths() {
        let parsed: PlannerParams = serde_json::from_str(r#"{"threshold": 0.05}"#).unwrap();
        assert_eq!(parsed.threshold, 0.05);
        assert_eq!(parsed.sigma_d, 0.175);
        assert!(serde_json::from_str::<PlannerParams>(r#"{"treshold": 0.05}"#).is_err());
        let bad = PlannerParams { sector_width: 7.0_f64.to_radians(), ..PlannerParams::default() };
        assert!(matches!(bad.validate(), Err(ParamsError::SectorWidth { .. })));
    }

    /// Values that pass the simple checks but would make planning allocate without bound
    /// (a lattice or histogram per value) are refused with the field's name.
    #[test]
    fn values_that_would_exhaust_memory_are_refused() {
        let base = PlannerParams::default();
        let cases = [
            ("sector_width", PlannerParams { sector_width: 1e-9, ..base.clone() }),
            ("sector_width", PlannerParams { sector_width: 0.5 * PI / 361.0, ..base.clone() }),
            ("approach_samples", PlannerParams { approach_samples: 100_000_000_000, ..base.clone() }),
            ("reachability_step", PlannerParams { reachability_step: 1e-9, ..base.clone() }),
            ("reachability_step", PlannerParams { reachability_step: 4.0, ..base.clone() }),
            ("placement_grid", PlannerParams { placement_grid: 1e-6, ..base.clone() }),
        ];
        for (field, params) in cases {
            match params.validate() {
                Err(ParamsError::OutOfRange { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: {other:?}"),
            }
        }
        PlannerParams { sector_width: 0.5 * PI / 360.0, approach_samples: 1000, ..base.clone() }.validate().unwrap();
        PlannerParams { placement_grid: 0.005, reachability_step: MIN_REACHABILITY_STEP, ..base }.validate().unwrap();
    }
}
