//! Collision geometry and queries for the robot, the table and the world objects.
