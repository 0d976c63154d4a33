"""``sweep``: many configurations of one or more planners over recordings (product.md
section 7), run on local processes or a Dask cluster, kept run by run, ranked and explained.

From Python::

    from dwatune.sweep import SweepSpec, PlannerChoice, plan_sweep, run_sweep, read_results
    spec = SweepSpec((PlannerChoice("dwa", ("profiles/ridgeback_dwa.yaml",)),),
                     (("recordings/door_ridgeback.bag",),),
                     ("DWAPlannerROS.sim_time=1.0:2.0:0.5",))
    run_sweep(plan_sweep(spec), Path("sweep"), jobs=2)
    read_results(Path("sweep"))   # one row per (configuration, recording)

As the CLI does, the workers can be started before the sweep is checked, so that their
start-up overlaps the checking (``start_workers(spec, jobs=2)``, then
``run_sweep(..., workers=workers)`` and ``workers.close()``).
"""

from __future__ import annotations

from dwatune.sweep.plan import PlannerChoice, Sweep, SweepSpec, plan_sweep
from dwatune.sweep.session import Outcome, run_sweep, start_workers
from dwatune.sweep.store import read_log, read_manifest, read_results, read_ticks

__all__ = [
    "Outcome",
    "PlannerChoice",
    "Sweep",
    "SweepSpec",
    "plan_sweep",
    "read_log",
    "read_manifest",
    "read_results",
    "read_ticks",
    "run_sweep",
    "start_workers",
]
