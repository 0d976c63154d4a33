# Clearpath Ridgeback (holonomic, mecanum) with eband_local_planner (`--planner eband`), in
# move_base layout (move_base, costmap and planner parameters in one file).
#
# Where the values come from:
# - footprint 0.96 m x 0.793 m and a top speed of 1.1 m/s: the Ridgeback of the design chapter
#   (seed/local-planners-chapter.txt); eband treats it as a circle of the circumscribed radius
#   (0.64 m once padded), which is why it cannot pass doors the robot fits through (figure 5.10);
# - the other limits: ridgeback/ridgeback ridgeback_control/config/control.yaml (commit
#   db44c80): 2.5 m/s^2 translation, 2.0 rad/s and 1.0 rad/s^2 in yaw;
# - everything not set here keeps EBandPlanner.cfg's default (`dwatune profile show`).

controller_frequency: 20.0          # move_base's default rate

footprint: [[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]]
footprint_padding: 0.01             # costmap_2d default

local_costmap:
  global_frame: odom
  robot_base_frame: base_link
  rolling_window: true
  width: 10                         # 10 m x 10 m at 5 cm
  height: 10
  resolution: 0.05
  update_frequency: 5.0             # costmap_2d default
  plugins:
    - {name: obstacle_layer, type: "costmap_2d::ObstacleLayer"}
    - {name: inflation_layer, type: "costmap_2d::InflationLayer"}
  obstacle_layer:
    observation_sources: front_laser
    # the laser at the front of the chassis
    front_laser: {sensor_frame: front_laser, data_type: LaserScan, topic: front/scan,
                  marking: true, clearing: true, obstacle_range: 2.5, raytrace_range: 3.0}
  inflation_layer:
    inflation_radius: 0.55          # costmap_2d defaults
    cost_scaling_factor: 10.0

EBandPlannerROS:
  differential_drive: false         # the Ridgeback is holonomic: eband's holonomic controller
  max_vel_lin: 1.1                  # chapter / control.yaml
  max_vel_th: 2.0                   # control.yaml angular.z
  max_translational_acceleration: 2.5
  max_rotational_acceleration: 1.0
  xy_goal_tolerance: 0.1            # EBandPlanner.cfg defaults
  yaw_goal_tolerance: 0.05
