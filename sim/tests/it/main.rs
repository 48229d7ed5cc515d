//! The simulator's integration tests, one test binary: each module is one area, its own doc
//! says what it checks.

mod bad_inputs_name_file_and_field;
mod camera;
mod every_indentor_is_grasped;
mod franka_hand_urdf;
mod franka_panda_arm;
mod grasp_variety;
mod indentor_patterns;
mod lift_loads_the_pads_tangentially;
mod randomization_is_seeded_per_episode;
mod tasks;
