# Written by `dwatune scenarios DIR --generate` (dwatune/simulate/scenario_worlds.py).
name: door
finding: eband cannot pass a door narrower than the circle around the robot; a planner that checks the
  real footprint can (figure 5.10)
measure: narrowest_door
start:
- 0.0
- 0.0
- 0.0
goal:
- 3.5
- 0.0
timeout: 15.0
pass_x: 2.1
worlds:
- label: 0.85 m
  map: door_0.85.yaml
  door_width: 0.85
- label: 0.95 m
  map: door_0.95.yaml
  door_width: 0.95
- label: 1.05 m
  map: door_1.05.yaml
  door_width: 1.05
- label: 1.15 m
  map: door_1.15.yaml
  door_width: 1.15
- label: 1.25 m
  map: door_1.25.yaml
  door_width: 1.25
- label: 1.35 m
  map: door_1.35.yaml
  door_width: 1.35
runs:
- label: trajectory
  planner: trajectory
  profiles:
  - ../../../profiles/ridgeback_trajectory.yaml
  - ../../../profiles/sim/ridgeback.yaml
- label: revisited-dwa
  planner: revisited-dwa
  profiles:
  - ../../../profiles/ridgeback_revisited-dwa.yaml
  - ../../../profiles/sim/ridgeback.yaml
- label: eband
  planner: eband
  profiles:
  - ../../../profiles/ridgeback_eband.yaml
  - ../../../profiles/sim/ridgeback.yaml
picture: 0.95 m
