# Clearpath Ridgeback (holonomic, mecanum) with dwa_local_planner (`--planner dwa`), in
# move_base layout (move_base, costmap and planner parameters in one file).
#
# Where the values come from:
# - footprint 0.96 m x 0.793 m and a top speed of 1.1 m/s: the Ridgeback of the design chapter
#   (seed/local-planners-chapter.txt);
# - the other limits: ridgeback/ridgeback ridgeback_control/config/control.yaml (commit
#   db44c80): 1.1 m/s and 2.5 m/s^2 along x and y, 2.0 rad/s and 1.0 rad/s^2 in yaw;
# - the lateral speed is held below the forward one (0.5 m/s), as the chapter's design
#   assumes (|max_vy| < |max_vx|); the base itself allows 1.1 m/s;
# - everything not set here keeps the original's effective default (`dwatune profile show`).

controller_frequency: 20.0          # move_base's default rate (h = 0.05 s)
latch_xy_goal_tolerance: false      # dwa_local_planner reads it here, at move_base's root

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

DWAPlannerROS:
  max_vel_trans: 1.1                # chapter / control.yaml
  min_vel_trans: 0.1                # .cfg default
  max_vel_x: 1.1
  min_vel_x: 0.0                    # .cfg default: no backward motion
  max_vel_y: 0.5                    # see the header
  min_vel_y: -0.5
  max_vel_theta: 2.0                # control.yaml angular.z
  min_vel_theta: 0.4                # .cfg default (a minimum |w|)
  acc_lim_x: 2.5                    # control.yaml
  acc_lim_y: 2.5
  acc_lim_theta: 1.0
  xy_goal_tolerance: 0.1            # .cfg defaults
  yaw_goal_tolerance: 0.1
  vx_samples: 3                     # .cfg defaults
  vy_samples: 10
  vth_samples: 20
