//! Seeded random scenes of the `clutter-20` kind, for property tests and scaling benchmarks:
//! a target bottle amid cups, jars and boxes that do not overlap, on the default table.

use std::collections::BTreeMap;

use rand::Rng;

use super::world::{Object, Shape, Table, World};

/// The knobs of the generator.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSpec {
    /// Objects besides the target.
    pub others: usize,
    /// Largest distance of an obstacle's centre from the target's, metres.
    pub spread: f64,
    /// Share of obstacles that are unmovable.
    pub unmovable_share: f64,
    /// Share of obstacles that are boxes.
    pub box_share: f64,
    /// Smallest gap between two footprints, metres.
    pub min_gap: f64,
}

impl Default for SceneSpec {
    /// 19 others within 0.3 m, one in ten unmovable, one in five a box, 5 mm gaps.
    fn default() -> Self {
        Self { others: 19, spread: 0.3, unmovable_share: 0.1, box_share: 0.2, min_gap: 0.005 }
    }
}

/// The id of the generated target.
pub const TARGET_ID: &str = "target";

/// A random scene: the target bottle at x in [0.5, 0.7], |y| <= 0.3, and up to
/// `spec.others` obstacles placed by rejection sampling (fewer when the area is full).
pub fn random_scene(rng: &mut impl Rng, spec: &SceneSpec) -> World {
    let table = Table::default();
    let target = Object {
        id: TARGET_ID.into(),
        label: "bottle".into(),
        attributes: BTreeMap::from([("color".to_owned(), "green".to_owned())]),
        movable: true,
        position: [rng.gen_range(0.5..0.7), rng.gen_range(-0.3..0.3), 0.0],
        shape: Shape::Cylinder { radius: 0.035, height: 0.25 },
    };
    let mut objects = vec![target];
    let labels = ["cup", "jar", "mug", "glass", "can"];
    let mut attempts = 0;
    while objects.len() < spec.others + 1 && attempts < 200 * (spec.others + 1) {
        attempts += 1;
        let shape = if rng.gen_bool(spec.box_share) {
            Shape::Box { size: [rng.gen_range(0.04..0.07), rng.gen_range(0.04..0.07), rng.gen_range(0.08..0.2)], yaw: rng.gen_range(-1.5..1.5) }
        } else {
            Shape::Cylinder { radius: rng.gen_range(0.025..0.05), height: rng.gen_range(0.08..0.25) }
        };
        let angle: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
        let distance = rng.gen_range(0.0..spec.spread);
        let (cx, cy) = (objects[0].position[0] + distance * angle.cos(), objects[0].position[1] + distance * angle.sin());
        let r = shape.footprint_radius();
        if !table.contains_circle(cx, cy, r) {
            continue;
        }
        let clear = objects.iter().all(|o| {
            let d = ((o.position[0] - cx).powi(2) + (o.position[1] - cy).powi(2)).sqrt();
            d - o.footprint_radius() - r >= spec.min_gap
        });
        if !clear {
            continue;
        }
        let n = objects.len();
        objects.push(Object {
            id: format!("{}_{n}", labels[n % labels.len()]),
            label: labels[n % labels.len()].into(),
            attributes: BTreeMap::new(),
            movable: !rng.gen_bool(spec.unmovable_share),
            position: [cx, cy, 0.0],
            shape,
        });
    }
    World::new(table, objects).expect("generated objects are valid")
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn scenes_are_reproducible_and_non_overlapping() {
        let spec = SceneSpec::default();
        let a = random_scene(&mut ChaCha8Rng::seed_from_u64(7), &spec);
        let b = random_scene(&mut ChaCha8Rng::seed_from_u64(7), &spec);
        assert_eq!(a, b);
        assert!(a.objects().len() > 10);
        for (i, o) in a.objects().iter().enumerate() {
            for p in &a.objects()[i + 1..] {
                let d = (o.centre() - p.centre()).norm();
                assert!(d - o.footprint_radius() - p.footprint_radius() >= spec.min_gap - 1e-12);
            }
        }
    }
}
