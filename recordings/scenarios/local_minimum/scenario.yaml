# Written by `dwatune scenarios DIR --generate` (dwatune/simulate/scenario_worlds.py).
name: local_minimum
finding: with the goal distance along the plan revisited-dwa reaches the goal; the original goal distance
  (from the local goal alone) makes a local minimum
measure: goal
start:
- 0.0
- 0.0
- 0.0
goal:
- 8.0
- 0.0
timeout: 35.0
worlds:
- label: cup
  map: map.yaml
runs:
- label: revisited-dwa, along plan
  planner: revisited-dwa
  profiles:
  - ../../../profiles/ridgeback_revisited-dwa.yaml
  - ../../../profiles/sim/ridgeback.yaml
  set:
  - RevisitedDWAPlannerROS.goal_distance=along_plan
- label: revisited-dwa, local goal
  planner: revisited-dwa
  profiles:
  - ../../../profiles/ridgeback_revisited-dwa.yaml
  - ../../../profiles/sim/ridgeback.yaml
  set:
  - RevisitedDWAPlannerROS.goal_distance=local_goal
