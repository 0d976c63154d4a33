# Written by `dwatune scenarios DIR --generate` (dwatune/simulate/scenario_worlds.py).
name: diagonal
finding: with the rectangular admissible set the speed exceeds MAX_Vx on a diagonal leg; with the ellipse
  it never exceeds the ellipse bound
measure: speed
start:
- 0.0
- 0.0
- 0.0
goal:
- 4.0
- 1.8
timeout: 15.0
worlds:
- label: room
  map: map.yaml
runs:
- label: revisited-dwa, rectangle
  planner: revisited-dwa
  profiles:
  - ../../../profiles/ridgeback_revisited-dwa.yaml
  - ../../../profiles/sim/ridgeback.yaml
  set:
  - RevisitedDWAPlannerROS.admissible_set=rectangle
- label: revisited-dwa, ellipse
  planner: revisited-dwa
  profiles:
  - ../../../profiles/ridgeback_revisited-dwa.yaml
  - ../../../profiles/sim/ridgeback.yaml
  set:
  - RevisitedDWAPlannerROS.admissible_set=ellipse
