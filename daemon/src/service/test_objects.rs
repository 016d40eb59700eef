//! Objects for the service's unit tests: a small cylinder where a test puts it.

use clearway_proto::{ObjectMsg, ShapeMsg};

/// A movable cylinder (radius 3 cm, 10 cm tall) labelled `label`, standing at (`x`, `y`) on
/// the table, with no attributes.
pub fn cylinder_at(id: &str, label: &str, x: f64, y: f64) -> ObjectMsg {
    ObjectMsg {
        id: id.into(),
        label: label.into(),
        attributes: Default::default(),
        movable: true,
        position: [x, y, 0.0],
        shape: ShapeMsg::Cylinder { radius: 0.03, height: 0.1 },
        stamp: None,
    }
}
