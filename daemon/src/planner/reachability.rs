//! The brute-force reachability analysis of paper section II (figure 2): sample an object's
//! whole circumference and test every approach with IK and collision.
//!
//! Each sample is a side grasp from world angle `angle` (outward direction
//! (cos angle, sin angle)), tested exactly as a sector is: pre-grasp from rest, grasp, lift,
//! the approach samples, with the collision rules of method.md, in the world as perceived. It
//! is the diagnostic the heuristic region G stands in for, and the benchmark's baseline.

use nalgebra::Vector2;

use super::arm::Arm;
use super::feasibility::Evaluator;
use super::plan::{ReachSample, Reachability, Stretch};

impl Evaluator<'_> {
    /// Samples object `k`'s circumference for `arm` every `reachability_step`.
    pub fn brute_force_reachability(&self, k: usize, arm: Arm) -> Reachability {
        let step = self.params.reachability_step;
        let count = (2.0 * std::f64::consts::PI / step).round().max(1.0) as usize;
        let object = &self.world.objects()[k];
        let samples: Vec<ReachSample> = (0..count)
            .map(|s| {
                let angle = s as f64 * step;
                let u = Vector2::new(angle.cos(), angle.sin());
                let (configs, checked) = self.grasp_ik(object, arm, &u);
                let ik = configs.is_some();
                let collision_free = ik && {
                    let summary = self.summarise_contacts(&checked, arm, k, self.perceived());
                    !summary.always_blocked && summary.blockers.is_empty()
                };
                ReachSample { angle, ik, collision_free }
            })
            .collect();
        let largest_stretch = largest_stretch(&samples);
        Reachability { arm, step, samples, largest_stretch }
    }
}

/// The longest run of consecutive reachable samples on the circle; the earliest start wins
/// ties.
pub fn largest_stretch(samples: &[ReachSample]) -> Option<Stretch> {
    let n = samples.len();
    let ok = |i: usize| samples[i % n].ik && samples[i % n].collision_free;
    if n == 0 || !(0..n).any(ok) {
        return None;
    }
    if (0..n).all(ok) {
        return Some(Stretch { start: samples[0].angle, end: samples[n - 1].angle, count: n });
    }
    let mut best: Option<(usize, usize)> = None;
    for start in 0..n {
        if !ok(start) || ok(start + n - 1) {
            continue;
        }
        let mut len = 0;
        while ok(start + len) {
            len += 1;
        }
        if best.is_none_or(|(_, l)| len > l) {
            best = Some((start, len));
        }
    }
    best.map(|(start, count)| Stretch { start: samples[start].angle, end: samples[(start + count - 1) % n].angle, count })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(flags: &[bool]) -> Vec<ReachSample> {
        flags.iter().enumerate().map(|(i, &f)| ReachSample { angle: i as f64, ik: f, collision_free: f }).collect()
    }

    #[test]
    fn stretches_wrap_around() {
        let st = largest_stretch(&s(&[true, true, false, true, false, true, true])).unwrap();
        assert_eq!((st.start, st.end, st.count), (5.0, 1.0, 4));
        assert!(largest_stretch(&s(&[false, false])).is_none());
        assert_eq!(largest_stretch(&s(&[true, true])).unwrap().count, 2);
        let st = largest_stretch(&s(&[false, true, true, false, true])).unwrap();
        assert_eq!((st.start, st.count), (1.0, 2));
    }
}
