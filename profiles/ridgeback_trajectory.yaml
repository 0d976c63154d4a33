# Clearpath Ridgeback (holonomic, mecanum) with base_local_planner's TrajectoryPlanner
# (`dwatune ... --planner trajectory`), in move_base layout: one file holding what
# move_base_params.yaml, costmap_common_params.yaml, local_costmap_params.yaml and
# base_local_planner_params.yaml would hold on the robot.
#
# Where the values come from:
# - footprint 0.96 m x 0.793 m and a top speed of 1.1 m/s: the Ridgeback of the design chapter
#   (seed/local-planners-chapter.txt), which ran this planner by default in its tutorials;
# - the other velocity and acceleration limits: the Ridgeback's own mecanum controller,
#   ridgeback/ridgeback ridgeback_control/config/control.yaml (commit db44c80): 1.1 m/s and
#   2.5 m/s^2 along x and y, 2.0 rad/s and 1.0 rad/s^2 in yaw;
# - everything not set here keeps the original's effective default (`dwatune profile show`).

controller_frequency: 20.0          # move_base's default rate (h = 0.05 s)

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

TrajectoryPlannerROS:
  holonomic_robot: true             # the Ridgeback is holonomic (also the .cfg default)
  max_vel_x: 1.1                    # chapter / control.yaml linear.x
  min_vel_x: 0.0                    # the .cfg range forbids backward sampling
  max_vel_theta: 2.0                # control.yaml angular.z
  min_vel_theta: -2.0
  max_rotational_vel: 2.0           # the wrapper's rotate-to-goal bound (default 1.0)
  min_in_place_vel_theta: 0.4       # .cfg default
  acc_lim_x: 2.5                    # control.yaml linear.x max_acceleration
  acc_lim_y: 2.5                    # control.yaml linear.y max_acceleration
  acc_lim_theta: 1.0                # control.yaml angular.z max_acceleration
  escape_vel: -0.1                  # .cfg default: the blind back-up the chapter reports
  meter_scoring: false              # set explicitly: the original leaves it undefined otherwise
  xy_goal_tolerance: 0.1            # wrapper defaults
  yaw_goal_tolerance: 0.05
  # y_vels keeps the .cfg default "-0.3,-0.1,0.1,-0.3" (its typo included), as on the robot
