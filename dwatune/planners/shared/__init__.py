"""Machinery the planners share: the plan transform (:mod:`.plan`), the map grids
(:mod:`.grids`, :mod:`.bfs`), the footprint cost (:mod:`.footprint_cost`) and the velocity
samples (:mod:`.velocity`)."""
