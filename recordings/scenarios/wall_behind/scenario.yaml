# Written by `dwatune scenarios DIR --generate` (dwatune/simulate/scenario_worlds.py).
name: wall_behind
finding: trajectory's escape backs into the wall behind; revisited-dwa's escape search does not
measure: escape
start:
- 0.0
- 0.0
- 0.0
goal:
- 0.0
- 2.2
timeout: 6.0
worlds:
- label: corridor
  map: map.yaml
runs:
- label: trajectory, front laser
  planner: trajectory
  profiles:
  - ../../../profiles/ridgeback_trajectory.yaml
  - ../../../profiles/sim/ridgeback.yaml
  set: &id001
  - TrajectoryPlannerROS.min_vel_x=0.1
- label: revisited-dwa, front laser
  planner: revisited-dwa
  profiles:
  - ../../../profiles/ridgeback_revisited-dwa.yaml
  - ../../../profiles/sim/ridgeback.yaml
- label: trajectory, 360 laser
  planner: trajectory
  profiles:
  - ../../../profiles/ridgeback_trajectory.yaml
  - ../../../profiles/sim/ridgeback.yaml
  - laser_360.yaml
  set: *id001
- label: revisited-dwa, 360 laser
  planner: revisited-dwa
  profiles:
  - ../../../profiles/ridgeback_revisited-dwa.yaml
  - ../../../profiles/sim/ridgeback.yaml
  - laser_360.yaml
- label: trajectory, min_vel_x 0
  planner: trajectory
  profiles:
  - ../../../profiles/ridgeback_trajectory.yaml
  - ../../../profiles/sim/ridgeback.yaml
