//! The object frame of method.md and the approach directions of region G for each arm.
//!
//! For a target at footprint centre c and the robot base at the origin, y_hat points from the
//! base to the object and x_hat to the robot's right. The right arm's sectors sweep the fourth
//! quadrant clockwise from +x_hat towards -y_hat; the left arm's are the mirror image.

use nalgebra::Vector2;

use super::arm::Arm;

/// The object frame (x_hat, y_hat) at a footprint centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectFrame {
    /// The footprint centre c.
    pub centre: Vector2<f64>,
    /// Unit vector to the robot's right, (y_hat.y, -y_hat.x).
    pub x_hat: Vector2<f64>,
    /// Unit vector from the base to the object.
    pub y_hat: Vector2<f64>,
}

impl ObjectFrame {
    /// The frame of an object centred at `centre`; none when the centre is on the base axis
    /// (the direction from the base is then undefined).
    pub fn at(centre: Vector2<f64>) -> Option<Self> {
        let norm = centre.norm();
        if norm.is_nan() || norm <= 1e-9 {
            return None;
        }
        let y_hat = centre / norm;
        let x_hat = Vector2::new(y_hat.y, -y_hat.x);
        Some(Self { centre, x_hat, y_hat })
    }

    /// The outward unit approach direction u of angle `phi` for `arm`:
    /// right: cos(phi) x_hat - sin(phi) y_hat; left: -cos(phi) x_hat - sin(phi) y_hat.
    pub fn approach_direction(&self, arm: Arm, phi: f64) -> Vector2<f64> {
        let (s, c) = phi.sin_cos();
        match arm {
            Arm::Right => self.x_hat * c - self.y_hat * s,
            Arm::Left => -self.x_hat * c - self.y_hat * s,
        }
    }

    /// The angle theta of a vector `v` from the centre, in the convention of `arm`'s phi:
    /// right atan2(-(v . y_hat), v . x_hat); left atan2(-(v . y_hat), -(v . x_hat)).
    pub fn angle_of(&self, arm: Arm, v: &Vector2<f64>) -> f64 {
        let along_x = v.dot(&self.x_hat);
        let along_y = v.dot(&self.y_hat);
        match arm {
            Arm::Right => (-along_y).atan2(along_x),
            Arm::Left => (-along_y).atan2(-along_x),
        }
    }
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::PI;
    // fmod returns its argument unchanged below one turn; skipping the library call there
    // (the common case) gives the same bits. Out of line, or the optimiser calls it anyway.
    #[cold]
    #[inline(never)]
    fn remainder(angle: f64) -> f64 {
        angle % (2.0 * PI)
    }
    let mut a = if angle.abs() < 2.0 * PI { angle } else { remainder(angle) };
    if a <= -PI {
        a += 2.0 * PI;
    } else if a > PI {
        a -= 2.0 * PI;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn frame_straight_ahead() {
        let f = ObjectFrame::at(Vector2::new(0.6, 0.0)).unwrap();
        assert_eq!(f.y_hat, Vector2::new(1.0, 0.0));
        assert_eq!(f.x_hat, Vector2::new(0.0, -1.0));
        // Right arm, phi = 0: u = x_hat, the robot's right; phi = 90 deg: towards the robot.
        let u0 = f.approach_direction(Arm::Right, 0.0);
        assert!((u0 - Vector2::new(0.0, -1.0)).norm() < 1e-15);
        let u90 = f.approach_direction(Arm::Right, 0.5 * PI);
        assert!((u90 - Vector2::new(-1.0, 0.0)).norm() < 1e-15);
        let l0 = f.approach_direction(Arm::Left, 0.0);
        assert!((l0 - Vector2::new(0.0, 1.0)).norm() < 1e-15);
        // theta of u itself is phi, in both conventions.
        for arm in Arm::BOTH {
            let phi = 0.3;
            let u = f.approach_direction(arm, phi);
            assert!((f.angle_of(arm, &u) - phi).abs() < 1e-12);
        }
        assert!(ObjectFrame::at(Vector2::zeros()).is_none());
    }

    #[test]
    fn wrap_is_half_open() {
        assert!((wrap_angle(PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_angle(0.1) - 0.1).abs() < 1e-15);
    }
}
