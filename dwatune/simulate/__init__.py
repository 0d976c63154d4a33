"""Closed-loop simulation: a world, a global planner, a robot, a supervisor and the outcome.

- :mod:`dwatune.simulate.world`: occupancy grids from map_server maps;
- :mod:`dwatune.simulate.mapping`: a recording's own world (its ``/map`` or a map of its
  scans), start, goal and laser;
- :mod:`dwatune.simulate.raycast`: simulated laser ranges;
- :mod:`dwatune.simulate.navfn`: navfn's global plan on the inflated map;
- :mod:`dwatune.simulate.robot`: the base (kinematics, acceleration limits, realism knobs),
  its laser and odometry;
- :mod:`dwatune.simulate.config`: the profile's ``dwatune:`` block;
- :mod:`dwatune.simulate.metrics`: the outcome of a run;
- :mod:`dwatune.simulate.record`: what the robot publishes, the engine's frames made from it,
  and the run's recording;
- :mod:`dwatune.simulate.run`: :func:`~dwatune.simulate.run.run_simulation`.
"""
