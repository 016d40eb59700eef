//! The robot's two arms, as the planner names them.

use std::fmt;

/// One of the two arms. The right arm comes first: it wins ties (method.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Arm {
    /// The right arm.
    Right,
    /// The left arm.
    Left,
}

impl Arm {
    /// Both arms, right first (the tie-breaking order).
    pub const BOTH: [Arm; 2] = [Arm::Right, Arm::Left];

    /// The other arm.
    pub fn other(self) -> Arm {
        match self {
            Arm::Right => Arm::Left,
            Arm::Left => Arm::Right,
        }
    }

    /// "right" or "left".
    pub fn as_str(self) -> &'static str {
        match self {
            Arm::Right => "right",
            Arm::Left => "left",
        }
    }
}

impl fmt::Display for Arm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}
