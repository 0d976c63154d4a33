# TurtleBot3 Burger (differential drive) with the design chapter's Revisited DWA
# (`--planner revisited-dwa`, Algorithm 5.4), in move_base layout.
#
# Where the values come from (ROBOTIS-GIT/turtlebot3, turtlebot3_navigation/param/, the
# versions the search index holds):
# - RevisitedDWAPlannerROS: the TrajectoryPlannerROS block of base_local_planner_params.yaml
#   (commit 1cc5312), as turtlebot3_burger_trajectory.yaml: the planner takes that block's
#   keys, ranges and meanings (`dwatune profile show --planner revisited-dwa`);
# - the lateral axis: the Burger has none, so max_vel_y 0 (min_vel_y defaults to -max_vel_y)
#   and one lateral sample; the chapter's admissible set then reduces to the vx axis;
# - vx_samples and vtheta_samples: the planner's defaults (ROBOTIS's block sets neither);
# - costmap: costmap_common_params_burger.yaml (commit 3ce3a75) and local_costmap_params.yaml
#   (commit 01beb93), whose cost_scaling_factor (10.0) overrides the common file's 20.0;
# - controller_frequency: move_base_params.yaml (commit 01beb93);
# - robot_radius 0.105 m: ROBOTIS's file has it commented out in favour of a polygon; dwatune
#   ships the round robot (a 16-gon, outline-checked like any footprint).

controller_frequency: 10.0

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

RevisitedDWAPlannerROS:
  admissible_set: ellipse           # the chapter's half-ellipses (here: the vx axis)
  max_vel_x: 0.22                   # base_local_planner_params.yaml, as the other keys below
  min_vel_x: 0.05                   # forward only, as ROBOTIS configures TrajectoryPlanner
  max_vel_y: 0.0                    # differential drive
  vy_samples: 1                     # the one lateral sample, vy 0
  max_vel_theta: 0.5
  min_vel_theta: -0.5
  min_in_place_vel_theta: 0.6
  acc_lim_x: 1.0
  acc_lim_y: 0.0
  acc_lim_theta: 0.6
  xy_goal_tolerance: 0.25
  yaw_goal_tolerance: 0.3
  # ROBOTIS leaves meter_scoring commented out: undefined on the robot, false (cells) here
  meter_scoring: false
