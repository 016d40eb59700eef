//! The pure planner core: world, robot model, kinematics, collision, accessibility, removal
//! tree, placement and plan. No tokio, no zenoh, no clock, no global RNG, no file I/O: every
//! function here maps its inputs to its outputs and nothing else.

pub mod arm;
pub mod arm_motion;
pub mod collision;
pub mod kinematics;
pub mod robot_model;
pub mod robot_spec;

// The planning core.
pub mod accessibility;
pub mod feasibility;
pub mod grasp_frame;
pub mod grasp_poses;
pub mod overlap;
pub mod params;
pub mod placement;
pub mod plan;
pub mod planning;
pub mod random_scene;
pub mod reach_sphere_robot;
pub mod reachability;
pub mod removal_tree;
pub mod robot_oracle;
pub mod stop_flag;
pub mod urdf_robot;
pub mod world;
