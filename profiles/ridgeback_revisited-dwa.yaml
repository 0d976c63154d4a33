# Clearpath Ridgeback (holonomic, mecanum) with the design chapter's Revisited DWA
# (`--planner revisited-dwa`, Algorithm 5.4), in move_base layout.
#
# Where the values come from:
# - footprint 0.96 m x 0.793 m and MAX_Vx = 1.1 m/s: the chapter's Ridgeback
#   (seed/local-planners-chapter.txt);
# - MAX_Vy = 0.5 m/s (the planner's default), below MAX_Vx, and a backward limit MIN_Vx with
#   |MIN_Vx| < MAX_Vx, as the chapter requires (it gives no numbers for either);
# - accelerations and the yaw rate: ridgeback/ridgeback ridgeback_control/config/control.yaml
#   (commit db44c80): 2.5 m/s^2 along x and y, 2.0 rad/s and 1.0 rad/s^2 in yaw;
# - everything else as TrajectoryPlannerROS's defaults (`dwatune profile show`).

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

RevisitedDWAPlannerROS:
  admissible_set: ellipse           # the chapter's two half-ellipses (figure 5.11)
  max_vel_x: 1.1                    # MAX_Vx
  min_vel_x: -0.3                   # MIN_Vx, the backward limit (see the header)
  max_vel_y: 0.5                    # MAX_Vy; min_vel_y defaults to -max_vel_y
  max_vel_theta: 2.0                # control.yaml angular.z
  min_vel_theta: -2.0
  acc_lim_x: 2.5                    # control.yaml
  acc_lim_y: 2.5
  acc_lim_theta: 1.0
  vx_samples: 20
  vy_samples: 10
  vtheta_samples: 20
  meter_scoring: false
  xy_goal_tolerance: 0.1
  yaw_goal_tolerance: 0.05
