"""Per-tick planning time of the built-in sampling planners against their plain-Python references.

The scene of issue 3: the Ridgeback footprint (0.96 m x 0.793 m, padding 0.01), a 200 x 200
costmap at 0.05 m (origin (-5, -5), robot at (0, 0, 0)) with a wall 2 m ahead (lethal cells
x in [2.0, 2.1), y in [-1, 1]) inflated to 0.55 m (scaling 10), a plan straight ahead through
the wall ((0, 0) to (4.9, 0) every 0.05 m), 20 Hz; the robot at rest and moving at 0.3 m/s.
Two more (issue 12, issue 11 item 10): the wall 0.8 m ahead, where rollouts reach it and most
samples collide part-way; and the robot boxed in by four such walls 0.8 m away with
revisited-dwa escaping (halved limits, doubled sample counts, backing up searched).

For each configuration and velocity: the median and min of ``--repeat`` ticks, each on a fresh
planner built outside the timed region (after one warm-up tick that compiles or loads numba), so
every tick does the same work; the rollout poses stored by one ``keep_rollouts=True`` tick, and
those per second; the plain-Python reference (tests/reference) timed over ``--ref-repeat`` ticks
in the same run, with a check that it decides the same command; and the original C++ planner's
published time with the target of half of it. Run from the repository root::

    /work/venv/bin/python benchmarks/plan.py [--repeat 50] [--ref-repeat 2] [--quick]
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from dwatune.costmap import inflate  # noqa: E402 - after the repository root joins sys.path
from dwatune.footprint import Footprint  # noqa: E402
from dwatune.planners.base import PlannerConfig  # noqa: E402
from dwatune.planners.dwa import DWAParams, DWAPlanner  # noqa: E402
from dwatune.planners.dwa.generator import quaternion_yaw  # noqa: E402
from dwatune.planners.revisited_dwa import RevisitedDWAPlanner  # noqa: E402
from dwatune.planners.revisited_dwa.params import RevisitedParams  # noqa: E402
from dwatune.planners.revisited_dwa.window import tick_limits  # noqa: E402
from dwatune.planners.shared.plan import prune_plan, transform_plan  # noqa: E402
from dwatune.planners.trajectory import TrajectoryPlanner  # noqa: E402
from dwatune.planners.trajectory.candidates import parse_y_vels  # noqa: E402
from dwatune.planners.trajectory.params import TrajectoryParams  # noqa: E402
from dwatune.types import Costmap, Decision, PlannerInput, SampleStatus  # noqa: E402
from tests.reference import dwa as ref_dwa  # noqa: E402
from tests.reference import footprint_cost as ref_fc  # noqa: E402
from tests.reference import grids as ref_grids  # noqa: E402
from tests.reference import revisited as ref_rev  # noqa: E402
from tests.reference import trajectory as ref_tp  # noqa: E402

RIDGEBACK = [[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]]
FREQUENCY = 20.0
H = 1.0 / FREQUENCY
VELOCITIES = {"rest": (0.0, 0.0, 0.0), "0.3 m/s": (0.3, 0.0, 0.0)}
FAILED = [SampleStatus.COLLISION, SampleStatus.OFF_MAP, SampleStatus.NO_PATH]


def f32(v: float) -> float:
    """``v`` rounded to float32, as the planners hand the pose and odometry to their search."""
    return float(np.float32(v))


@dataclass(frozen=True, slots=True)
class Scene:
    """The benchmark tick's inputs, without the velocity."""

    footprint: Footprint
    costmap: Costmap
    pose: np.ndarray
    plan: np.ndarray

    def tick(self, velocity: tuple[float, float, float]) -> PlannerInput:
        """The planner input of this scene moving at ``velocity``."""
        return PlannerInput(self.costmap, self.pose, np.array(velocity, dtype=float), self.plan)

    def local_plan(self, prune: bool) -> np.ndarray:
        """The plan as the planners see it: transformGlobalPlan, then prunePlan if ``prune``."""
        local = transform_plan(self.plan, self.pose, self.costmap)
        return prune_plan(local, self.pose) if prune else local


def build_scene(wall_x: float = 2.0, boxed: bool = False) -> Scene:
    """The wall ``wall_x`` m ahead (``boxed``: walls on every side, as far), the plan through
    it, the robot at the origin."""
    footprint = Footprint.build(RIDGEBACK, padding=0.01)
    res, origin, n = 0.05, -5.0, 200
    centres = origin + (np.arange(n) + 0.5) * res
    in_x = (centres >= wall_x) & (centres < wall_x + 0.1)
    in_y = (centres >= -1.0) & (centres <= 1.0)
    data = np.zeros((n, n), dtype=np.uint8)
    data[np.ix_(in_y, in_x)] = 254
    if boxed:
        data[np.ix_(in_x, in_y)] = 254  # the same wall on the left
        data[np.ix_(in_y, in_x[::-1])] = 254  # behind (the grid is symmetric about 0)
        data[np.ix_(in_x[::-1], in_y)] = 254  # on the right
    data = inflate(data, res, footprint.inscribed_radius, 0.55, 10.0)
    xs = np.linspace(0.0, 4.9, 99)
    plan = np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs)])
    return Scene(footprint, Costmap(data, res, origin, origin), np.zeros(3), plan)


# -- the references, driven as tests/test_trajectory.py, test_dwa_kernels.py, test_revisited.py --


@dataclass(frozen=True, slots=True)
class RefDecision:
    """What a reference decided: the chosen sample index (-1 none), the command, its cost."""

    chosen: int
    command: tuple[float, float, float]
    cost: float


def ref_trajectory(
    scene: Scene, p: TrajectoryParams, vel: tuple[float, float, float]
) -> RefDecision:
    """ReferenceTP.find_best_path on the pruned plan, from the float32 pose and odometry."""
    local = [tuple(float(v) for v in row) for row in scene.local_plan(p.prune_plan)]
    ref = ref_tp.ReferenceTP(p, scene.footprint.vertices, H, ref_tp.Flags())
    pose = tuple(f32(v) for v in scene.pose)
    odom = tuple(f32(v) for v in vel)
    tried, best, cost = ref.find_best_path(scene.costmap, local, pose, odom, parse_y_vels(p.y_vels))
    if cost < 0:
        return RefDecision(-1, (0.0, 0.0, 0.0), math.nan)
    r = tried[best]
    return RefDecision(best, (r.vx, r.vy, quaternion_yaw(r.w)), cost)


def ref_dwa_planner(scene: Scene, p: DWAParams, vel: tuple[float, float, float]) -> RefDecision:
    """The sequential DWAPlanner::findBestPath (early stop) on the windowed plan."""
    cm = scene.costmap
    rcm = ref_dwa.Costmap(cm.data, cm.resolution, cm.origin_x, cm.origin_y)
    odom = (vel[0], vel[1], quaternion_yaw(vel[2]))
    local = scene.local_plan(p.prune_plan)
    res = ref_dwa.find_best_path(
        rcm, scene.footprint.vertices, p, tuple(scene.pose), odom, local, H, {}, early_stop=True
    )
    if res.best < 0:
        return RefDecision(-1, (0.0, 0.0, 0.0), math.nan)
    c = res.command
    return RefDecision(res.best, (float(c[0]), float(c[1]), quaternion_yaw(float(c[2]))), res.cost)


def ref_revisited(
    scene: Scene, p: RevisitedParams, vel: tuple[float, float, float], escaping: bool = False
) -> RefDecision:
    """Reference grids (path BFS, along-plan Dijkstra), the 3-D sample loop, and the search."""
    cm = scene.costmap
    data, res, ox, oy = cm.data, cm.resolution, cm.origin_x, cm.origin_y
    local = scene.local_plan(p.prune_plan)
    x, y, th = (f32(v) for v in scene.pose)
    odom = [f32(v) for v in vel]
    vertices = scene.footprint.vertices
    within = np.zeros(data.shape, dtype=bool)
    for cx, cy in ref_fc.footprint_cells(data.shape, res, ox, oy, vertices, x, y, th, True):
        within[cy, cx] = True
    dense = ref_grids.densify(local, res)
    path_grid = ref_grids.bfs(data, ref_grids.seeds(data, res, ox, oy, dense), within)
    goal_grid = ref_grids.dijkstra(data, *ref_rev.along_plan_seeds(data, res, ox, oy, dense))
    goal_distance = math.hypot(float(local[-1, 0]) - x, float(local[-1, 1]) - y)
    lim = tick_limits(p, np.array(odom), goal_distance, escaping, H)
    loop = ref_rev.sample_loop(lim, p.max_vel_x, p.max_vel_y, p.max_vel_theta)
    scale = res if p.meter_scoring else 1.0
    c = dict(sim_time=p.sim_time, sim_granularity=p.sim_granularity,
             angular_sim_granularity=p.angular_sim_granularity,
             heading_scoring=p.heading_scoring, simple_attractor=p.simple_attractor,
             hst=p.heading_scoring_timestep, goal_x=local[-1, 0], goal_y=local[-1, 1],
             impossible=float(data.size), acc_x=p.acc_lim_x, acc_y=p.acc_lim_y,
             acc_th=p.acc_lim_theta, b_p=p.path_distance_bias * scale,
             b_g=p.goal_distance_bias * scale, c_o=p.occdist_scale)  # fmt: skip
    samples = [s[:3] for s in loop]
    moving = [s[3] for s in loop]
    _, totals, best, _ = ref_rev.search(
        data, res, ox, oy, vertices, path_grid, goal_grid, local[:, :2], (x, y, th), odom,
        samples, moving, c,
    )  # fmt: skip
    if best < 0:
        return RefDecision(-1, (0.0, 0.0, 0.0), math.nan)
    vx, vy, w = samples[best]
    return RefDecision(best, (vx, vy, w), totals[best])


# -- the cases ------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Case:
    """One planner configuration with its reference and the published C++ time (ms) if any,
    on one scene (``escaping``: the planner starts in its escape state, as after a tick with
    no legal sample)."""

    label: str
    samples: str
    planner: type[Any]
    params: Any
    reference: Callable[..., RefDecision]
    cpp_ms: float | None
    scene: str = "wall 2 m"
    escaping: bool = False


DWA_WIDE = replace(DWAParams(), vx_samples=20, max_vel_y=0.5, min_vel_y=-0.5)
REVISITED = RevisitedParams(vx_samples=20, vy_samples=10, vtheta_samples=20)
CASES = [
    Case("trajectory", "20 x 20", TrajectoryPlanner, TrajectoryParams(), ref_trajectory, 6.8),
    Case("dwa", "3 x 10 x 20", DWAPlanner, DWAParams(), ref_dwa_planner, 4.4),
    Case("dwa", "20 x 10 x 20 vy 0.5", DWAPlanner, DWA_WIDE, ref_dwa_planner, 21.0),
    Case("revisited-dwa", "20 x 10 x 20", RevisitedDWAPlanner, REVISITED, ref_revisited, None),
    # rollouts reach the obstacle: most samples collide part-way, the best is found late
    Case("trajectory", "20 x 20", TrajectoryPlanner, TrajectoryParams(), ref_trajectory, None,
         "wall 0.8 m"),
    Case("dwa", "3 x 10 x 20", DWAPlanner, DWAParams(), ref_dwa_planner, None, "wall 0.8 m"),
    Case("revisited-dwa", "20 x 10 x 20", RevisitedDWAPlanner, REVISITED, ref_revisited, None,
         "wall 0.8 m"),
    # boxed in, escaping: halved limits, doubled counts (40 x 20 x 40), backing up searched
    # (10 x 5 x 10 doubled: the plain reference of 32,000 escape samples takes minutes a tick)
    Case("revisited-dwa", "10 x 5 x 10, escape 20 x 10 x 20", RevisitedDWAPlanner,
         replace(REVISITED, vx_samples=10, vy_samples=5, vtheta_samples=10), ref_revisited, None,
         "boxed 0.8 m", escaping=True),
]  # fmt: skip
SCENES = {
    "wall 2 m": lambda: build_scene(),
    "wall 0.8 m": lambda: build_scene(0.8),
    "boxed 0.8 m": lambda: build_scene(0.8, boxed=True),
}


@dataclass(frozen=True, slots=True)
class Measured:
    """One (case, velocity) row's figures."""

    times: list[float]
    poses: int
    samples: int
    decision: Decision
    ref_times: list[float]
    ref_checks: int
    same: bool
    failed: int


def fresh(case: Case, scene: Scene, keep: bool = False) -> Any:
    """A new planner of ``case`` for ``scene``."""
    planner = case.planner(
        PlannerConfig(case.params, scene.footprint, FREQUENCY), keep_rollouts=keep
    )
    if case.escaping:
        planner.set_state({**planner.get_state(), "escaping": True})
    return planner


class CountChecks:
    """Counts the reference's footprint cost calls while active (the poses it really checked)."""

    MODULES = (ref_fc, ref_dwa, ref_rev)

    def __init__(self) -> None:
        self.calls = 0
        self._original = ref_fc.footprint_cost

    def __enter__(self) -> CountChecks:
        def counted(*args: Any) -> float:
            self.calls += 1
            return self._original(*args)

        for module in self.MODULES:
            module.footprint_cost = counted  # type: ignore[attr-defined]
        return self

    def __exit__(self, *exc: object) -> None:
        for module in self.MODULES:
            module.footprint_cost = self._original  # type: ignore[attr-defined]


def same_decision(d: Decision, r: RefDecision) -> bool:
    """Same chosen sample, same command (angular to 1e-12) and same cost (1e-12 relative)."""
    if d.samples is None or d.samples.chosen != r.chosen:
        return False
    if r.chosen < 0:
        return bool(np.all(d.command == 0.0))
    cmd = d.command.tolist()
    return (
        cmd[:2] == list(r.command[:2])
        and abs(cmd[2] - r.command[2]) <= 1e-12
        and math.isclose(d.cost, r.cost, rel_tol=1e-12)
    )


def measure(
    case: Case, scene: Scene, vel: tuple[float, float, float], repeat: int, ref_repeat: int
) -> Measured:
    """Time ``repeat`` fast ticks and ``ref_repeat`` reference ticks of ``case`` at ``vel``."""
    inp = scene.tick(vel)
    fresh(case, scene).plan(inp)  # warm-up: numba compiles or loads its cache
    times = []
    for _ in range(repeat):
        planner = fresh(case, scene)
        t0 = time.perf_counter()
        planner.plan(inp)
        times.append(time.perf_counter() - t0)
    kept = fresh(case, scene, keep=True).plan(inp)
    s = kept.samples
    if s is None or s.rollouts is None:
        msg = f"{case.label} kept no rollouts on the benchmark scene ({kept.mode})"
        raise RuntimeError(msg)
    poses = sum(len(r) for r in s.rollouts)
    ref_times = []
    with CountChecks() as counter:
        for _ in range(ref_repeat):
            t0 = time.perf_counter()
            extra = {"escaping": True} if case.escaping else {}
            r = case.reference(scene, case.params, vel, **extra)
            ref_times.append(time.perf_counter() - t0)
    ref_checks = counter.calls // ref_repeat
    plain = fresh(case, scene).plan(inp)
    same = same_decision(kept, r) and plain.command.tolist() == kept.command.tolist()
    failed = int(np.isin(s.status, FAILED).sum())
    return Measured(times, poses, len(s), kept, ref_times, ref_checks, same, failed)


# -- the report -----------------------------------------------------------------------------------


def ms(seconds: float) -> str:
    """``seconds`` in milliseconds: three significant figures, whole above 100."""
    value = seconds * 1e3
    return f"{value:.0f}" if value >= 100 else f"{value:.3g}"


def rate(count: float, seconds: float) -> str:
    """``count / seconds`` with a k or M suffix."""
    r = count / seconds
    return f"{r / 1e6:.2f} M" if r >= 1e6 else f"{r / 1e3:.1f} k"


def verdict(median: float, best: float, cpp_ms: float | None) -> str:
    """Whether the median tick (and, failing that, the fastest) is within half the C++ time."""
    if cpp_ms is None:
        return "n/a (no C++ original)"
    target = cpp_ms / 2e3
    if median <= target:
        return "[green]yes[/green]"
    return "[yellow]min only[/yellow]" if best <= target else "[red]no[/red]"


ROW = ("planner", "samples", "scene", "velocity")
SPEED_COLUMNS = (*ROW, "median ms", "min ms", "rollout poses", "poses/s", "C++ ms", "target ms",
                 "meets target")  # fmt: skip
VERSUS_COLUMNS = (*ROW, "ref ms", "ref poses/s", "fast ms", "speed-up", "ref checks",
                  "same decision", "command vx vy w")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=50, help="Timed fast ticks per row.")
    parser.add_argument("--ref-repeat", type=int, default=2, help="Timed reference ticks per row.")
    parser.add_argument("--quick", action="store_true", help="10 fast and 1 reference tick a row.")
    args = parser.parse_args()
    repeat, ref_repeat = (10, 1) if args.quick else (args.repeat, args.ref_repeat)
    if repeat < 1 or ref_repeat < 1:
        parser.error("--repeat and --ref-repeat must be at least 1")
    con = Console(width=max(Console().width, 150))
    scenes = {name: build() for name, build in SCENES.items()}
    start = time.perf_counter()
    speed = Table(title=f"per-tick planning time: median and min of {repeat} ticks, fresh planner "
                  f"each (vs the C++ originals)")  # fmt: skip
    for col in SPEED_COLUMNS:
        speed.add_column(col, justify="right")
    ticks = f"{ref_repeat} tick" + ("s" if ref_repeat > 1 else "")
    versus = Table(title=f"against the plain-Python reference (median of {ticks})")
    for col in VERSUS_COLUMNS:
        versus.add_column(col, justify="right")
    failed = 0
    for case in CASES:
        scene = scenes[case.scene]
        for name, vel in VELOCITIES.items():
            m = measure(case, scene, vel, repeat, ref_repeat)
            median, best = statistics.median(m.times), min(m.times)
            ref_median = statistics.median(m.ref_times)
            failed += m.failed
            row = (case.label, case.samples, case.scene, name)
            speed.add_row(
                *row,
                ms(median),
                ms(best),
                f"{m.poses}",
                rate(m.poses, median),
                "-" if case.cpp_ms is None else f"{case.cpp_ms:g}",
                "-" if case.cpp_ms is None else f"{case.cpp_ms / 2:g}",
                verdict(median, best, case.cpp_ms),
            )
            versus.add_row(
                *row,
                ms(ref_median),
                rate(m.poses, ref_median),
                ms(median),
                f"{ref_median / median:.0f}x",
                f"{m.ref_checks}",
                "[green]yes[/green]" if m.same else "[red]NO[/red]",
                "{:.3f} {:.3f} {:.3f}".format(*m.decision.command.tolist()),
            )
    con.print(speed)
    con.print(
        "rollout poses: the poses stored in decision.samples.rollouts of one keep_rollouts=True "
        "tick. trajectory and revisited-dwa store a pose once its footprint cost was checked "
        "legal (a failing rollout keeps the poses before the failing one); dwa stores every "
        "generated pose of each sample that passed the speed filter, and its obstacle critic "
        "checks them from the last pose back, skipping outlines that per-tick block maxima "
        "show cannot change the cost. poses/s = "
        "rollout poses / median tick. C++: the original noetic planners on these inputs, as "
        "issue 3 reports them (the velocity state is not stated); target: half the C++ time, "
        "met by the median tick ('min only': by the fastest tick only)."
    )
    con.print(versus)
    outcome = (
        "no sample failed on this scene (collision, off the map, no path), so every rollout "
        "pose is one footprint check"
        if failed == 0
        else f"{failed} samples failed on this scene (collision, off the map, no path)"
    )
    con.print(
        "ref: the tests/reference implementations driven as the kernel tests drive them (their "
        "own grids, sampling, rollouts and scoring); ref poses/s = the fast planner's rollout "
        "poses / median reference tick. ref checks: the reference's footprint cost calls in one "
        "tick, counted while timing (one extra Python call each, well under 1 %); "
        f"{outcome}. Same decision: the reference chose the same sample, command (w to 1e-12) "
        "and cost (1e-12 relative), and a tick without keep_rollouts commanded the same."
    )
    con.print(f"total run {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
