//! Objects whose solids share space. Two solid objects cannot, so perception that reports
//! them so has made an error (one object detected twice, a wrong size or position), and a
//! plan on such a world would grasp into one object to reach the other. Touching objects are
//! fine: a perceived shape is a bounding shape, and noise lets neighbours that touch overlap
//! by a few millimetres, so only overlaps deeper than [`MAX_OVERLAP`] count.
//!
//! The depth is the penetration depth of the two upright solids (the shortest move that
//! parts them), so an object standing on a coaster does not overlap the coaster. Written by
//! hand rather than with parry's contact query, which answers "no contact" for some
//! cylinders that share an axis (two identical cylinders of radius 16, 22 or 31 mm, a
//! detection seen twice): both solids are vertical prisms, so the depth is the smaller of
//! their vertical overlap and the 2-D penetration depth of their footprints (circles and
//! rectangles, by the separating axes), which is exact and cheap.

use nalgebra::{Rotation2, Vector2};

use super::world::{Object, Shape};

/// The deepest interpenetration of two objects' solids accepted, metres: the noise of two
/// bounding shapes that touch.
pub const MAX_OVERLAP: f64 = 0.01;

/// An object's footprint on the table.
#[derive(Debug, Clone, Copy)]
enum Footprint {
    Circle { centre: Vector2<f64>, radius: f64 },
    /// Centre, half extents along the box's own x and y, and its rotation.
    Rectangle { centre: Vector2<f64>, half: Vector2<f64>, rotation: Rotation2<f64> },
}

impl Footprint {
    fn of(o: &Object) -> Self {
        let centre = o.centre();
        match o.shape {
            Shape::Cylinder { radius, .. } => Footprint::Circle { centre, radius },
            Shape::Box { size, yaw } => {
                Footprint::Rectangle { centre, half: Vector2::new(size[0] / 2.0, size[1] / 2.0), rotation: Rotation2::new(yaw) }
            }
        }
    }

    /// Half the footprint's extent along unit axis `axis`, and its centre's position there.
    fn projection(&self, axis: &Vector2<f64>) -> (f64, f64) {
        match *self {
            Footprint::Circle { centre, radius } => (centre.dot(axis), radius),
            Footprint::Rectangle { centre, half, rotation } => {
                let (ex, ey) = (rotation * Vector2::x(), rotation * Vector2::y());
                (centre.dot(axis), half.x * ex.dot(axis).abs() + half.y * ey.dot(axis).abs())
            }
        }
    }
}

/// The penetration depth of two footprints, metres: 0 when they are apart or touch.
fn footprint_depth(a: &Footprint, b: &Footprint) -> f64 {
    match (a, b) {
        (Footprint::Circle { centre: ca, radius: ra }, Footprint::Circle { centre: cb, radius: rb }) => {
            (ra + rb - (cb - ca).norm()).max(0.0)
        }
        (Footprint::Circle { centre, radius }, Footprint::Rectangle { centre: c, half, rotation })
        | (Footprint::Rectangle { centre: c, half, rotation }, Footprint::Circle { centre, radius }) => {
            // The circle's centre in the rectangle's frame: outside, the circle reaches in by
            // its radius less the distance to the rectangle; inside, it must travel out
            // through the nearest side and then a radius more.
            let local = rotation.inverse() * (centre - c);
            let outside = Vector2::new((local.x.abs() - half.x).max(0.0), (local.y.abs() - half.y).max(0.0));
            if outside.x > 0.0 || outside.y > 0.0 {
                (radius - outside.norm()).max(0.0)
            } else {
                radius + (half.x - local.x.abs()).min(half.y - local.y.abs())
            }
        }
        (Footprint::Rectangle { rotation: ra, .. }, Footprint::Rectangle { rotation: rb, .. }) => {
            // Separating axes: the four side normals; the depth is the least overlap on them.
            let axes = [ra * Vector2::x(), ra * Vector2::y(), rb * Vector2::x(), rb * Vector2::y()];
            axes.iter()
                .map(|axis| {
                    let ((pa, ha), (pb, hb)) = (a.projection(axis), b.projection(axis));
                    ha + hb - (pa - pb).abs()
                })
                .fold(f64::INFINITY, f64::min)
                .max(0.0)
        }
    }
}

/// The heights an object spans, [base, top].
fn heights(o: &Object) -> (f64, f64) {
    (o.position[2], o.position[2] + o.shape.height())
}

/// How deep two objects' solids interpenetrate, metres: 0 when they are apart or touch.
pub fn penetration(a: &Object, b: &Object) -> f64 {
    let ((a0, a1), (b0, b1)) = (heights(a), heights(b));
    let vertical = a1.min(b1) - a0.max(b0);
    if vertical <= 0.0 {
        return 0.0;
    }
    footprint_depth(&Footprint::of(a), &Footprint::of(b)).min(vertical)
}

/// The lower and upper x of an object's footprint circle, for the sweep.
fn x_range(o: &Object) -> (f64, f64) {
    let r = o.footprint_radius();
    (o.position[0] - r, o.position[0] + r)
}

/// Two objects that overlap, by index, and how deep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Overlap {
    /// The first object's index.
    pub first: usize,
    /// The second object's index (after the first).
    pub second: usize,
    /// The depth, metres.
    pub depth: f64,
}

/// An overlap among `objects` deeper than [`MAX_OVERLAP`], if there is one: the first a
/// sweep over the footprint circles sorted by their lower x meets (ties in x by index), so
/// the answer is the same for the same objects. Pairs whose circles are apart along x are
/// never tested, and the sweep stops at the first overlap, so a pile of objects on one spot
/// costs one test and a large world little more than its neighbours.
pub fn find_overlap(objects: &[Object]) -> Option<Overlap> {
    let ranges: Vec<(f64, f64)> = objects.iter().map(x_range).collect();
    let mut order: Vec<usize> = (0..objects.len()).collect();
    order.sort_by(|&a, &b| ranges[a].0.total_cmp(&ranges[b].0).then(a.cmp(&b)));
    for (at, &i) in order.iter().enumerate() {
        for &j in &order[at + 1..] {
            if ranges[j].0 > ranges[i].1 {
                break;
            }
            let depth = penetration(&objects[i], &objects[j]);
            if depth > MAX_OVERLAP {
                return Some(Overlap { first: i.min(j), second: i.max(j), depth });
            }
        }
    }
    None
}

/// The deepest overlap of `object` with one of `others` deeper than [`MAX_OVERLAP`]: the
/// other's index and the depth. Others with the object's id are skipped (the object's own
/// earlier version).
pub fn overlap_with(object: &Object, others: &[Object]) -> Option<(usize, f64)> {
    let mut deepest: Option<(usize, f64)> = None;
    for (j, other) in others.iter().enumerate() {
        if other.id == object.id {
            continue;
        }
        let depth = penetration(object, other);
        if depth > MAX_OVERLAP && deepest.is_none_or(|(_, d)| depth > d) {
            deepest = Some((j, depth));
        }
    }
    deepest
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cylinder(id: &str, x: f64, y: f64, radius: f64) -> Object {
        Object {
            id: id.into(),
            label: "cup".into(),
            attributes: Default::default(),
            movable: true,
            position: [x, y, 0.0],
            shape: Shape::Cylinder { radius, height: 0.1 },
        }
    }

    #[test]
    fn cylinders_overlap_by_the_sum_of_radii_less_their_distance() {
        let objects = [cylinder("a", 0.5, 0.0, 0.05), cylinder("b", 0.58, 0.0, 0.05), cylinder("c", 0.7, 0.3, 0.04)];
        let found = find_overlap(&objects).expect("a and b overlap by 0.02 m");
        assert_eq!((found.first, found.second), (0, 1));
        assert!((found.depth - 0.02).abs() < 1e-6, "{}", found.depth);
        // Touching, or overlapping within the noise, is no overlap.
        assert_eq!(find_overlap(&[cylinder("a", 0.5, 0.0, 0.05), cylinder("b", 0.595, 0.0, 0.05)]), None);
        assert_eq!(find_overlap(&[cylinder("a", 0.5, 0.0, 0.05), cylinder("b", 0.7, 0.0, 0.05)]), None);
        let (j, depth) = overlap_with(&cylinder("d", 0.7, 0.27, 0.04), &objects).expect("d overlaps c");
        assert_eq!(j, 2);
        assert!((depth - 0.05).abs() < 1e-6, "{depth}");
        assert_eq!(overlap_with(&cylinder("c", 0.7, 0.31, 0.04), &objects), None, "its own old version is skipped");
    }

    #[test]
    fn boxes_overlap_by_their_true_shape_not_their_circles() {
        let plank = |id: &str, y: f64| Object {
            shape: Shape::Box { size: [0.4, 0.04, 0.1], yaw: 0.0 },
            ..cylinder(id, 0.6, y, 0.01)
        };
        // Circumscribed circles of radius 0.2 overlap deeply; the planks are 0.01 m apart.
        assert_eq!(find_overlap(&[plank("a", 0.0), plank("b", 0.05)]), None);
        let found = find_overlap(&[plank("a", 0.0), plank("b", 0.02)]).expect("0.02 m deep");
        assert!((found.depth - 0.02).abs() < 1e-6, "{}", found.depth);
    }

    #[test]
    fn a_detection_seen_twice_and_an_object_inside_another_overlap() {
        for radius in [0.016, 0.022, 0.031, 0.04, 0.064, 0.07] {
            let found = find_overlap(&[cylinder("a", 0.6, 0.0, radius), cylinder("b", 0.6, 0.0, radius)]).expect("a duplicate");
            assert!((found.depth - (2.0 * radius).min(0.1)).abs() < 1e-12, "r {radius}: {}", found.depth);
        }
        let found = find_overlap(&[cylinder("jar", 0.6, 0.0, 0.05), cylinder("cup", 0.6, 0.0, 0.04)]).expect("cup in jar");
        assert!((found.depth - 0.09).abs() < 1e-12, "{}", found.depth);
        let boxed = |id: &str, x: f64, y: f64, size: [f64; 2], yaw: f64| Object {
            shape: Shape::Box { size: [size[0], size[1], 0.1], yaw },
            ..cylinder(id, x, y, 0.01)
        };
        // A box inside a cylinder, a cylinder reaching 0.02 m into a box's side, and a
        // cylinder 0.005 m from a box's corner.
        assert!(find_overlap(&[cylinder("c", 0.6, 0.0, 0.05), boxed("b", 0.6, 0.0, [0.03, 0.03], 0.4)]).is_some());
        let side = penetration(&cylinder("c", 0.6, 0.0, 0.05), &boxed("b", 0.6, 0.08, [0.1, 0.1], 0.0));
        assert!((side - 0.02).abs() < 1e-12, "{side}");
        let corner = penetration(&cylinder("c", 0.6 + 0.05 + 0.05 / 2f64.sqrt() + 0.005 / 2f64.sqrt(), 0.05 + 0.05 / 2f64.sqrt() + 0.005 / 2f64.sqrt(), 0.05), &boxed("b", 0.6, 0.0, [0.1, 0.1], 0.0));
        assert!(corner.abs() < 1e-12, "{corner}");
        // Two planks crossed like an X overlap by the smaller width; turned boxes side by side
        // do not.
        let cross = penetration(&boxed("a", 0.6, 0.0, [0.3, 0.04], 0.5), &boxed("b", 0.6, 0.0, [0.3, 0.06], -0.7));
        assert!(cross > 0.04 - 1e-12, "{cross}");
        let apart = penetration(&boxed("a", 0.6, 0.0, [0.1, 0.1], 0.3), &boxed("b", 0.6 + 0.1 * 2f64.sqrt(), 0.0, [0.1, 0.1], 0.3));
        assert_eq!(apart, 0.0);
    }

    #[test]
    fn an_object_on_a_coaster_does_not_overlap_it() {
        let coaster = Object { shape: Shape::Cylinder { radius: 0.05, height: 0.005 }, ..cylinder("coaster", 0.6, 0.0, 0.05) };
        let cup = Object { position: [0.6, 0.0, 0.005], ..cylinder("cup", 0.6, 0.0, 0.04) };
        assert_eq!(find_overlap(&[coaster, cup]), None);
    }
}
