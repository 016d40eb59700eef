//! The planner's world: the table and the upright objects on it, validated once so that the
//! rest of the planner can trust every number.
//!
//! Objects are kept sorted by id (byte order): the removal tree expands children "in id
//! order" (method.md), and a sorted list makes that order the index order.

use std::collections::{BTreeMap, BTreeSet};

use nalgebra::Vector2;
use thiserror::Error;

use super::arm::Arm;

/// Largest |x| or |y| of an object's position, metres: anything farther is a perception error.
pub const MAX_COORDINATE: f64 = 5.0;
/// Largest size of an object (radius, height, edge), metres.
pub const MAX_SIZE: f64 = 2.0;
/// Smallest size of an object (radius, height, edge), metres: anything thinner is a unit or
/// perception error (a coin is thicker than this).
pub const MIN_SIZE: f64 = 1e-3;
/// Largest distance of an object's base from the table top, metres. Objects stand on the
/// table (method.md's 2-D analysis); this much allows for perception noise and a coaster.
pub const MAX_BASE_OFFSET: f64 = 0.05;
/// Smallest distance of an object's footprint centre from the robot's base axis, metres:
/// closer, the object frame (the direction from the base) is undefined.
pub const MIN_BASE_DISTANCE: f64 = 0.01;
/// Whether a footprint centre stands off the robot's base axis (at least
/// [`MIN_BASE_DISTANCE`] from x = y = 0), as every object must.
pub fn off_base_axis(centre: Vector2<f64>) -> bool {
    centre.norm() >= MIN_BASE_DISTANCE
}
/// Smallest extent of the table along x and along y, metres.
pub const MIN_TABLE_EXTENT: f64 = 0.05;

/// Why a world (or one object of it) was refused. Every variant names the object and field.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WorldError {
    /// An object without an id.
    #[error("an object has an empty id")]
    EmptyId,
    /// Two objects share an id.
    #[error("two objects have the id {id:?}")]
    DuplicateId {
        /// The repeated id.
        id: String,
    },
    /// A NaN or infinity.
    #[error("object {object:?}: {field} is not a finite number ({value})")]
    NotFinite {
        /// The object's id ("table" for the table).
        object: String,
        /// The field ("position.x", "shape.radius").
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A size that is zero or negative.
    #[error("object {object:?}: {field} must be positive, got {value}")]
    NotPositive {
        /// The object's id ("table" for the table).
        object: String,
        /// The field.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A coordinate or angle outside the sane bounds.
    #[error("object {object:?}: {field} = {value} is outside [-{limit}, {limit}]")]
    OutOfBounds {
        /// The object's id.
        object: String,
        /// The field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The bound on its magnitude.
        limit: f64,
    },
    /// A size above [`MAX_SIZE`].
    #[error("object {object:?}: {field} = {value} m is above the largest size, {limit} m")]
    TooLarge {
        /// The object's id.
        object: String,
        /// The field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The largest size accepted.
        limit: f64,
    },
    /// A size below [`MIN_SIZE`].
    #[error("object {object:?}: {field} = {value} m is below the smallest size, {limit} m")]
    TooSmall {
        /// The object's id.
        object: String,
        /// The field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The smallest size accepted.
        limit: f64,
    },
    /// The base is not on the table top.
    #[error("object {object:?}: base z = {z} m is more than {limit} m from the table top (z = 0); objects stand on the table")]
    NotOnTableTop {
        /// The object's id.
        object: String,
        /// The base height given.
        z: f64,
        /// The largest offset accepted.
        limit: f64,
    },
    /// The footprint centre is on the robot's base axis, where the object frame is undefined.
    #[error("object {object:?}: footprint centre ({x}, {y}) is on the robot's base axis (closer than {limit} m to x = y = 0)")]
    OnBaseAxis {
        /// The object's id.
        object: String,
        /// x of the centre.
        x: f64,
        /// y of the centre.
        y: f64,
        /// The smallest distance accepted.
        limit: f64,
    },
    /// The footprint centre is not over the table.
    #[error("object {object:?}: footprint centre ({x}, {y}) is not on the table")]
    OffTable {
        /// The object's id.
        object: String,
        /// x of the centre.
        x: f64,
        /// y of the centre.
        y: f64,
    },
    /// Two objects' solids share space deeper than [`super::overlap::MAX_OVERLAP`].
    #[error(
        "objects {first:?} and {second:?} overlap by {depth:.3} m (more than the {limit:.3} m that touching objects may): \
         two solid objects cannot share space, so one of them is misplaced, mis-sized or seen twice"
    )]
    Overlap {
        /// The first object's id (the smaller).
        first: String,
        /// The second object's id.
        second: String,
        /// How deep they interpenetrate, metres.
        depth: f64,
        /// The deepest overlap accepted.
        limit: f64,
    },
    /// A held object whose id an object on the table (or another held one) has too.
    #[error("object {id:?} is both held and on the table, or held twice: a held object is off the table, in one hand")]
    HeldTwice {
        /// The repeated id.
        id: String,
    },
    /// Two held objects in one hand.
    #[error("the {arm} hand holds both {first:?} and {second:?}; a hand holds one object")]
    HandHoldsTwo {
        /// The hand.
        arm: Arm,
        /// One object.
        first: String,
        /// The other.
        second: String,
    },
    /// A holding arm's configuration with a NaN or infinity.
    #[error("held object {object:?}: the holding arm's configuration has a value that is not finite ({value}) at variable {index}")]
    HoldingConfiguration {
        /// The held object's id.
        object: String,
        /// The variable's index in the configuration.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// A table whose extent is empty or whose numbers are unusable.
    #[error("table: {field} is invalid ({detail})")]
    BadTable {
        /// The field ("x", "y", "thickness").
        field: &'static str,
        /// What is wrong.
        detail: String,
    },
}

/// The table: an axis-aligned box whose top face is z = 0 (method.md, "World").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Table {
    /// [min, max] of the top face along world x, metres.
    pub x: [f64; 2],
    /// [min, max] of the top face along world y, metres.
    pub y: [f64; 2],
    /// Thickness below z = 0, metres.
    pub thickness: f64,
}

impl Default for Table {
    /// method.md's default table: x in [0.30, 1.10], y in [-0.80, 0.80], 0.05 thick.
    fn default() -> Self {
        Self { x: [0.30, 1.10], y: [-0.80, 0.80], thickness: 0.05 }
    }
}

impl Table {
    /// Checks the extent and thickness: finite, within [`MAX_COORDINATE`] of the robot (the
    /// placement lattice covers the whole table, so its size bounds the planner's memory), at
    /// least [`MIN_TABLE_EXTENT`] wide each way, and a thickness in (0, [`MAX_SIZE`]].
    pub fn validate(&self) -> Result<(), WorldError> {
        for (field, range) in [("x", self.x), ("y", self.y)] {
            if !range.iter().all(|v| v.is_finite()) || range[0] >= range[1] {
                return Err(WorldError::BadTable { field, detail: format!("range {range:?} must be [min, max] with min < max") });
            }
            if range.iter().any(|v| v.abs() > MAX_COORDINATE) {
                return Err(WorldError::BadTable { field, detail: format!("range {range:?} reaches beyond {MAX_COORDINATE} m from the robot") });
            }
            // With a nanometre's slack, so that a table typed as 0.05 m wide is.
            if range[1] - range[0] < MIN_TABLE_EXTENT - 1e-9 {
                return Err(WorldError::BadTable { field, detail: format!("range {range:?} is narrower than {MIN_TABLE_EXTENT} m") });
            }
        }
        if !self.thickness.is_finite() || self.thickness <= 0.0 || self.thickness > MAX_SIZE {
            return Err(WorldError::BadTable { field: "thickness", detail: format!("{} must be in (0, {MAX_SIZE}] m", self.thickness) });
        }
        Ok(())
    }

    /// Whether the point (x, y) lies on the top face.
    pub fn contains_point(&self, x: f64, y: f64) -> bool {
        x >= self.x[0] && x <= self.x[1] && y >= self.y[0] && y <= self.y[1]
    }

    /// Whether a footprint circle of radius `r` at (x, y) lies inside the top face.
    pub fn contains_circle(&self, x: f64, y: f64, r: f64) -> bool {
        x - r >= self.x[0] && x + r <= self.x[1] && y - r >= self.y[0] && y + r <= self.y[1]
    }
}

/// An object's upright bounding shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A vertical cylinder standing on its base.
    Cylinder {
        /// Radius, metres.
        radius: f64,
        /// Height, metres.
        height: f64,
    },
    /// A box standing on its base, turned by `yaw` about world z.
    Box {
        /// Edge lengths along the box's x, y, z, metres.
        size: [f64; 3],
        /// Rotation about world z, radians.
        yaw: f64,
    },
}

impl Shape {
    /// The radius of the footprint circle the 2-D analysis uses: the cylinder's radius, or the
    /// circle circumscribing the box's footprint (method.md).
    pub fn footprint_radius(&self) -> f64 {
        match *self {
            Shape::Cylinder { radius, .. } => radius,
            Shape::Box { size, .. } => 0.5 * size[0].hypot(size[1]),
        }
    }

    /// How wide the shape is between the fingers of a side grasp from horizontal direction
    /// `u` (unit): its footprint's extent along the horizontal perpendicular to `u`, where a
    /// side grasp's fingers close. A cylinder's diameter; a box's width across that line.
    pub fn width_across(&self, u: &Vector2<f64>) -> f64 {
        match *self {
            Shape::Cylinder { radius, .. } => 2.0 * radius,
            Shape::Box { size, yaw } => {
                let across = Vector2::new(-u.y, u.x);
                let (s, c) = yaw.sin_cos();
                size[0] * (c * across.x + s * across.y).abs() + size[1] * (-s * across.x + c * across.y).abs()
            }
        }
    }

    /// The shape's height, metres.
    pub fn height(&self) -> f64 {
        match *self {
            Shape::Cylinder { height, .. } => height,
            Shape::Box { size, .. } => size[2],
        }
    }
}

/// One object on the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// Unique id.
    pub id: String,
    /// What it is ("bottle").
    pub label: String,
    /// Free attributes such as `color`.
    pub attributes: BTreeMap<String, String>,
    /// Whether the robot may move it out of the way.
    pub movable: bool,
    /// x, y of the footprint centre and z of the base, world frame, metres.
    pub position: [f64; 3],
    /// The upright bounding shape.
    pub shape: Shape,
}

impl Object {
    /// The footprint centre (x, y).
    pub fn centre(&self) -> Vector2<f64> {
        Vector2::new(self.position[0], self.position[1])
    }

    /// The footprint radius of the 2-D analysis.
    pub fn footprint_radius(&self) -> f64 {
        self.shape.footprint_radius()
    }

    /// The same object moved to footprint centre (x, y), base height unchanged.
    pub fn moved_to(&self, x: f64, y: f64) -> Object {
        let mut moved = self.clone();
        moved.position[0] = x;
        moved.position[1] = y;
        moved
    }

    /// Checks every number of the object against the sane bounds and the table.
    pub fn validate(&self, table: &Table) -> Result<(), WorldError> {
        self.validate_numbers()?;
        let object = || self.id.clone();
        if self.position[2].abs() > MAX_BASE_OFFSET {
            return Err(WorldError::NotOnTableTop { object: object(), z: self.position[2], limit: MAX_BASE_OFFSET });
        }
        if !table.contains_point(self.position[0], self.position[1]) {
            return Err(WorldError::OffTable { object: object(), x: self.position[0], y: self.position[1] });
        }
        if !off_base_axis(self.centre()) {
            return Err(WorldError::OnBaseAxis { object: object(), x: self.position[0], y: self.position[1], limit: MIN_BASE_DISTANCE });
        }
        Ok(())
    }

    /// Checks the id, the position and the sizes against the sane bounds, wherever the
    /// object is (a held one is off the table).
    fn validate_numbers(&self) -> Result<(), WorldError> {
        if self.id.is_empty() {
            return Err(WorldError::EmptyId);
        }
        let object = || self.id.clone();
        let finite = |field: &'static str, value: f64| {
            if value.is_finite() {
                Ok(())
            } else {
                Err(WorldError::NotFinite { object: object(), field, value })
            }
        };
        let bounded = |field: &'static str, value: f64, limit: f64| {
            finite(field, value)?;
            if value.abs() <= limit {
                Ok(())
            } else {
                Err(WorldError::OutOfBounds { object: object(), field, value, limit })
            }
        };
        let size = |field: &'static str, value: f64| {
            finite(field, value)?;
            if value > MAX_SIZE {
                Err(WorldError::TooLarge { object: object(), field, value, limit: MAX_SIZE })
            } else if value <= 0.0 {
                Err(WorldError::NotPositive { object: object(), field, value })
            } else if value < MIN_SIZE {
                Err(WorldError::TooSmall { object: object(), field, value, limit: MIN_SIZE })
            } else {
                Ok(())
            }
        };
        bounded("position.x", self.position[0], MAX_COORDINATE)?;
        bounded("position.y", self.position[1], MAX_COORDINATE)?;
        bounded("position.z", self.position[2], MAX_SIZE)?;
        match self.shape {
            Shape::Cylinder { radius, height } => {
                size("shape.radius", radius)?;
                size("shape.height", height)?;
            }
            Shape::Box { size: s, yaw } => {
                size("shape.size.x", s[0])?;
                size("shape.size.y", s[1])?;
                size("shape.size.z", s[2])?;
                bounded("shape.yaw", yaw, 100.0)?;
            }
        }
        Ok(())
    }
}

/// An object a hand holds, and where the holding arm stands: while the other arm works, the
/// holding arm keeps the posture its grasp left it in, and the object hangs in its hand. Both
/// are obstacles of the other arm (full checks); the holding arm's own links may touch it.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldObject {
    /// The hand that holds it.
    pub arm: Arm,
    /// The object where the hand holds it: `position` is its base centre, which is off the
    /// table (lifted), and it stays upright.
    pub object: Object,
    /// A full-robot configuration whose values at the holding arm's variables are the arm's
    /// posture; the other values are not read.
    pub configuration: Vec<f64>,
}

/// A validated world: the table and the objects on it, sorted by id.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    table: Table,
    objects: Vec<Object>,
    /// The objects in the hands, by arm (right first).
    held: Vec<HeldObject>,
}

impl World {
    /// Validates the table and every object (unique ids, finite numbers, positive and sane
    /// sizes, bases on the table top, footprint centres on the table and off the robot's base
    /// axis, solids not overlapping) and sorts the objects by id.
    ///
    /// Objects whose solids interpenetrate deeper than [`super::overlap::MAX_OVERLAP`] are
    /// refused ([`WorldError::Overlap`]); the true shapes count, not the circumscribed
    /// circles of the 2-D analysis, whose overlaps are common and which the planner handles
    /// (each object is an obstacle of the other).
    pub fn new(table: Table, mut objects: Vec<Object>) -> Result<Self, WorldError> {
        table.validate()?;
        let mut seen = BTreeSet::new();
        for o in &objects {
            o.validate(&table)?;
            if !seen.insert(o.id.as_str()) {
                return Err(WorldError::DuplicateId { id: o.id.clone() });
            }
        }
        objects.sort_by(|a, b| a.id.cmp(&b.id));
        if let Some(found) = super::overlap::find_overlap(&objects) {
            return Err(WorldError::Overlap {
                first: objects[found.first].id.clone(),
                second: objects[found.second].id.clone(),
                depth: found.depth,
                limit: super::overlap::MAX_OVERLAP,
            });
        }
        Ok(Self { table, objects, held: Vec::new() })
    }

    /// This world with `held` in the hands: each held object's numbers are checked as a table
    /// object's are (it need not stand on the table), its id must be new, a hand holds one
    /// object, and the holding configurations must be finite (their length is checked
    /// against the robot when planning).
    pub fn holding(mut self, mut held: Vec<HeldObject>) -> Result<Self, WorldError> {
        for (i, h) in held.iter().enumerate() {
            h.object.validate_numbers()?;
            let id = &h.object.id;
            if self.index_of(id).is_some() || held[..i].iter().any(|o| &o.object.id == id) {
                return Err(WorldError::HeldTwice { id: id.clone() });
            }
            if let Some(other) = held[..i].iter().find(|o| o.arm == h.arm) {
                return Err(WorldError::HandHoldsTwo { arm: h.arm, first: other.object.id.clone(), second: id.clone() });
            }
            if let Some((index, &value)) = h.configuration.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(WorldError::HoldingConfiguration { object: id.clone(), index, value });
            }
        }
        held.sort_by_key(|h| h.arm);
        self.held = held;
        Ok(self)
    }

    /// The objects in the hands (right first).
    pub fn held(&self) -> &[HeldObject] {
        &self.held
    }

    /// The object `arm` holds, if any.
    pub fn held_by(&self, arm: Arm) -> Option<&HeldObject> {
        self.held.iter().find(|h| h.arm == arm)
    }

    /// The table.
    pub fn table(&self) -> &Table {
        &self.table
    }

    /// The objects, sorted by id.
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// The index (in [`World::objects`]) of the object with this id.
    pub fn index_of(&self, id: &str) -> Option<usize> {
        self.objects.binary_search_by(|o| o.id.as_str().cmp(id)).ok()
    }

    /// The object with this id.
    pub fn object(&self, id: &str) -> Option<&Object> {
        self.index_of(id).map(|i| &self.objects[i])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cylinder(id: &str, x: f64, y: f64) -> Object {
        Object {
            id: id.into(),
            label: "cup".into(),
            attributes: BTreeMap::new(),
            movable: true,
            position: [x, y, 0.0],
            shape: Shape::Cylinder { radius: 0.04, height: 0.1 },
        }
    }

    fn held(arm: Arm, id: &str) -> HeldObject {
        let mut object = cylinder(id, 0.6, -0.2);
        object.position[2] = 0.05;
        HeldObject { arm, object, configuration: vec![0.0; 3] }
    }

    #[test]
    fn held_objects_are_off_the_table_one_per_hand_with_new_ids() {
        let w = || World::new(Table::default(), vec![cylinder("a", 0.5, 0.0)]).unwrap();
        let mut high = held(Arm::Left, "h");
        high.object.position[2] = 0.4;
        let holding = w().holding(vec![high, held(Arm::Right, "g")]).unwrap();
        assert_eq!(holding.held().iter().map(|h| h.arm).collect::<Vec<_>>(), vec![Arm::Right, Arm::Left]);
        assert_eq!(holding.held_by(Arm::Left).unwrap().object.id, "h");
        assert_eq!(w().holding(vec![held(Arm::Right, "a")]).unwrap_err(), WorldError::HeldTwice { id: "a".into() });
        assert_eq!(
            w().holding(vec![held(Arm::Right, "g"), held(Arm::Left, "g")]).unwrap_err(),
            WorldError::HeldTwice { id: "g".into() }
        );
        let two = w().holding(vec![held(Arm::Right, "g"), held(Arm::Right, "h")]).unwrap_err();
        assert_eq!(two, WorldError::HandHoldsTwo { arm: Arm::Right, first: "g".into(), second: "h".into() });
        assert_eq!(two.to_string(), "the right hand holds both \"g\" and \"h\"; a hand holds one object");
        let mut nan = held(Arm::Right, "g");
        nan.configuration[1] = f64::NAN;
        assert!(matches!(w().holding(vec![nan]).unwrap_err(), WorldError::HoldingConfiguration { index: 1, .. }));
        let mut flat = held(Arm::Right, "g");
        flat.object.shape = Shape::Cylinder { radius: 0.04, height: -0.1 };
        assert!(matches!(w().holding(vec![flat]).unwrap_err(), WorldError::NotPositive { .. }));
    }

    #[test]
    fn objects_are_sorted_and_found_by_id() {
        let w = World::new(Table::default(), vec![cylinder("b", 0.5, 0.0), cylinder("a", 0.6, 0.1)]).unwrap();
        assert_eq!(w.objects()[0].id, "a");
        assert_eq!(w.index_of("b"), Some(1));
        assert!(w.object("c").is_none());
    }

    #[test]
    fn bad_objects_are_refused_with_their_field() {
        let t = Table::default();
        let dup = World::new(t, vec![cylinder("a", 0.5, 0.0), cylinder("a", 0.6, 0.1)]);
        assert_eq!(dup, Err(WorldError::DuplicateId { id: "a".into() }));
        let mut nan = cylinder("n", 0.5, 0.0);
        nan.position[1] = f64::NAN;
        assert!(matches!(nan.validate(&t), Err(WorldError::NotFinite { field: "position.y", .. })));
        let mut neg = cylinder("r", 0.5, 0.0);
        neg.shape = Shape::Cylinder { radius: -0.1, height: 0.1 };
        assert!(matches!(neg.validate(&t), Err(WorldError::NotPositive { field: "shape.radius", .. })));
        let mut big = cylinder("h", 0.5, 0.0);
        big.shape = Shape::Box { size: [0.1, 3.0, 0.1], yaw: 0.0 };
        assert!(matches!(big.validate(&t), Err(WorldError::TooLarge { field: "shape.size.y", .. })));
        assert!(big.validate(&t).unwrap_err().to_string().contains("is above the largest size, 2 m"));
        assert!(matches!(cylinder("f", 7.0, 0.0).validate(&t), Err(WorldError::OutOfBounds { field: "position.x", .. })));
        assert!(matches!(cylinder("o", 0.1, 0.0).validate(&t), Err(WorldError::OffTable { .. })));
        let mut tiny = cylinder("t", 0.5, 0.0);
        tiny.shape = Shape::Cylinder { radius: 1e-300, height: 0.1 };
        assert!(matches!(tiny.validate(&t), Err(WorldError::TooSmall { field: "shape.radius", .. })));
        let mut floating = cylinder("z", 0.5, 0.0);
        floating.position[2] = 0.4;
        assert!(matches!(floating.validate(&t), Err(WorldError::NotOnTableTop { .. })));
        floating.position[2] = -0.06;
        assert!(matches!(floating.validate(&t), Err(WorldError::NotOnTableTop { .. })));
        floating.position[2] = 0.01;
        assert!(floating.validate(&t).is_ok(), "perception noise on the base height is accepted");
        // A table reaching the robot's base: an object on the base axis has no object frame.
        let around_base = Table { x: [-0.2, 1.1], y: [-0.8, 0.8], thickness: 0.05 };
        assert!(matches!(cylinder("b", 0.0, 0.0).validate(&around_base), Err(WorldError::OnBaseAxis { .. })));
        assert!(cylinder("b", 0.05, 0.0).validate(&around_base).is_ok());
    }

    #[test]
    fn tables_are_bounded_and_not_degenerate() {
        let table = |x: [f64; 2], y: [f64; 2], thickness: f64| Table { x, y, thickness }.validate();
        assert!(table([0.3, 1.1], [-0.8, 0.8], 0.05).is_ok());
        assert!(table([0.3, 0.35], [0.1, 0.15], 0.05).is_ok(), "0.35 - 0.3 < 0.05 in floating point");
        assert!(table([-5.0, 5.0], [-5.0, 5.0], 2.0).is_ok());
        for (bad, field) in [
            (table([-1e4, 1e4], [-0.8, 0.8], 0.05), "x"),
            (table([0.3, 1e300], [-0.8, 0.8], 0.05), "x"),
            (table([0.3, 1.1], [-6.0, 0.8], 0.05), "y"),
            (table([1e-300, 2e-300], [-0.8, 0.8], 0.05), "x"),
            (table([0.3, 0.349], [-0.8, 0.8], 0.05), "x"),
            (table([0.3, 1.1], [0.8, -0.8], 0.05), "y"),
            (table([0.3, 1.1], [-0.8, 0.8], 1e300), "thickness"),
            (table([0.3, 1.1], [-0.8, 0.8], 0.0), "thickness"),
        ] {
            assert!(matches!(bad, Err(WorldError::BadTable { field: f, .. }) if f == field), "{bad:?}");
        }
    }

    #[test]
    fn overlapping_objects_are_refused_touching_ones_are_not() {
        let err = World::new(Table::default(), vec![cylinder("b", 0.5, 0.0), cylinder("a", 0.52, 0.0)]).unwrap_err();
        assert!(matches!(&err, WorldError::Overlap { first, second, .. } if first == "a" && second == "b"), "{err:?}");
        let message = err.to_string();
        assert!(message.contains("objects \"a\" and \"b\" overlap by 0.0"), "{message}");
        assert!(message.contains("two solid objects cannot share space"), "{message}");
        let radius = cylinder("a", 0.5, 0.0).footprint_radius();
        let touching = World::new(Table::default(), vec![cylinder("a", 0.5, 0.0), cylinder("b", 0.5 + 2.0 * radius - 0.005, 0.0)]);
        assert!(touching.is_ok(), "{touching:?}");
    }

    #[test]
    fn width_across_is_the_extent_between_the_fingers() {
        let cylinder = Shape::Cylinder { radius: 0.04, height: 0.1 };
        assert_eq!(cylinder.width_across(&Vector2::new(0.6, 0.8)), 0.08);
        let plank = Shape::Box { size: [0.50, 0.06, 0.1], yaw: 0.0 };
        // Approached along its long axis the fingers close across the short one, and the
        // other way round.
        assert!((plank.width_across(&Vector2::new(1.0, 0.0)) - 0.06).abs() < 1e-12);
        assert!((plank.width_across(&Vector2::new(0.0, -1.0)) - 0.50).abs() < 1e-12);
        let turned = Shape::Box { size: [0.50, 0.06, 0.1], yaw: std::f64::consts::FRAC_PI_2 };
        assert!((turned.width_across(&Vector2::new(1.0, 0.0)) - 0.50).abs() < 1e-12);
        let diagonal = Shape::Box { size: [0.1, 0.1, 0.1], yaw: std::f64::consts::FRAC_PI_4 };
        assert!((diagonal.width_across(&Vector2::new(1.0, 0.0)) - 0.1 * 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn box_footprint_is_the_circumscribed_circle() {
        let s = Shape::Box { size: [0.06, 0.08, 0.2], yaw: 0.3 };
        assert!((s.footprint_radius() - 0.05).abs() < 1e-15);
    }
}
