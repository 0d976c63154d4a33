# TurtleBot3 Burger (differential drive) with dwa_local_planner (`--planner dwa`), in
# move_base layout (move_base, costmap and planner in one file).
#
# Where the values come from (ROBOTIS-GIT/turtlebot3, turtlebot3_navigation/param/, the
# versions the search index holds):
# - DWAPlannerROS: dwa_local_planner_params_burger.yaml (commit 73bba8e), written with the
#   noetic names (that file's max_trans_vel, min_trans_vel, max_rot_vel, min_rot_vel are the
#   old names, which noetic's dwa_local_planner no longer loads); its vy_samples 0 is written
#   as 1, what DWAPlanner.cfg's minimum clamps it to; its latch_xy_goal_tolerance and
#   controller_frequency sit at move_base's root here, where dwa_local_planner reads the first;
# - costmap: costmap_common_params_burger.yaml (commit 3ce3a75) and local_costmap_params.yaml
#   (commit 01beb93), whose cost_scaling_factor (10.0) overrides the common file's 20.0;
# - robot_radius 0.105 m: ROBOTIS's file has it commented out in favour of a polygon.
#   The Burger's top yaw rate is 2.84 rad/s; ROBOTIS configures DWA for 2.75.

controller_frequency: 10.0
latch_xy_goal_tolerance: false

robot_radius: 0.105
footprint_padding: 0.01             # costmap_2d default
obstacle_range: 3.0
raytrace_range: 3.5
inflation_radius: 0.2
map_type: costmap
observation_sources: scan
scan: {sensor_frame: base_scan, data_type: LaserScan, topic: scan, marking: true, clearing: true}

local_costmap:
  global_frame: odom
  robot_base_frame: base_footprint
  update_frequency: 10.0
  publish_frequency: 10.0
  transform_tolerance: 0.5
  cost_scaling_factor: 10.0
  static_map: false
  rolling_window: true
  width: 3
  height: 3
  resolution: 0.05

DWAPlannerROS:
  max_vel_x: 0.22
  min_vel_x: -0.22
  max_vel_y: 0.0                    # differential drive
  min_vel_y: 0.0
  max_vel_trans: 0.22
  min_vel_trans: 0.11
  max_vel_theta: 2.75
  min_vel_theta: 1.37
  acc_lim_x: 2.5
  acc_lim_y: 0.0
  acc_lim_theta: 3.2
  xy_goal_tolerance: 0.05
  yaw_goal_tolerance: 0.17
  sim_time: 1.5
  vx_samples: 20
  vy_samples: 1
  vth_samples: 40
  path_distance_bias: 32.0
  goal_distance_bias: 20.0
  occdist_scale: 0.02
  forward_point_distance: 0.325
  stop_time_buffer: 0.2
  scaling_speed: 0.25
  max_scaling_factor: 0.2
  oscillation_reset_dist: 0.05
  publish_traj_pc: true
  publish_cost_grid_pc: true
