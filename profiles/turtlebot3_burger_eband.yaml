# TurtleBot3 Burger (differential drive) with eband_local_planner (`--planner eband`), in
# move_base layout (move_base, costmap and planner in one file).
#
# ROBOTIS ships no eband parameters for the Burger. Where the values come from:
# - speed limits: the Burger's 0.22 m/s and 2.84 rad/s (ROBOTIS turtlebot3_teleop's
#   BURGER_MAX_LIN_VEL / BURGER_MAX_ANG_VEL); accelerations 2.5 m/s^2 and 3.2 rad/s^2 and the
#   goal tolerances from dwa_local_planner_params_burger.yaml (commit 73bba8e);
# - costmap and controller_frequency as turtlebot3_burger_dwa.yaml (ROBOTIS's
#   costmap_common_params_burger.yaml, local_costmap_params.yaml, move_base_params.yaml);
# - everything else EBandPlanner.cfg's defaults (`dwatune profile show`).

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

EBandPlannerROS:
  differential_drive: true          # the .cfg default, and the Burger's drive
  max_vel_lin: 0.22
  max_vel_th: 2.84
  min_vel_lin: 0.1                  # .cfg default
  max_translational_acceleration: 2.5
  max_rotational_acceleration: 3.2
  xy_goal_tolerance: 0.05
  yaw_goal_tolerance: 0.17
