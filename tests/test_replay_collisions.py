"""predicted_collision (the planner's own footprint check) and footprint_overlap (the true outline
on a lethal cell the planner's raster stepped over): properties against the planners and against
a plain polygon-cell overlap (shapely)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LinearRing, LineString, box

from dwatune.costmap.clearance import ObstacleDistance, judge_rollout
from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig, load_planner
from dwatune.planners.shared.footprint_cost import footprint_cells
from dwatune.types import Costmap, DecisionStatus, PlannerInput

RES = 0.05
ORIGIN = -1.5
FOOTPRINTS = [
    Footprint.build([[-0.3, -0.25], [-0.3, 0.25], [0.3, 0.25], [0.3, -0.25]]),
    Footprint.build([[-0.2, -0.2], [0.35, 0.0], [-0.2, 0.2]]),
    Footprint.build(robot_radius=0.22),
]


def _outline_meets_lethal(costmap: Costmap, footprint: Footprint, poses: np.ndarray) -> bool:
    """The reference: does the outline polygon's boundary at any pose intersect a lethal cell's
    square (a hair smaller than the cell, so that touching across a shared edge by rounding
    does not count)?"""
    ys, xs = np.nonzero(costmap.data == 254)
    cells = [
        box(costmap.origin_x + x * RES, costmap.origin_y + y * RES,
            costmap.origin_x + (x + 1) * RES, costmap.origin_y + (y + 1) * RES).buffer(1e-9)
        for x, y in zip(xs, ys, strict=True)
    ]  # fmt: skip
    v = footprint.vertices
    for x, y, th in poses:
        c, s = math.cos(th), math.sin(th)
        ring = LinearRing([(x + c * a - s * b, y + s * a + c * b) for a, b in v])
        if any(ring.intersects(cell) for cell in cells):
            return True
    return False


@st.composite
def worlds(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    data = np.zeros((60, 60), dtype=np.uint8)
    for _ in range(draw(st.integers(1, 12))):
        x, y = rng.integers(0, 60, 2)
        r = int(rng.integers(0, 3))
        data[max(0, y - r) : y + r + 1, max(0, x - r) : x + r + 1] = rng.choice([254, 253, 120])
    return Costmap(data, RES, ORIGIN, ORIGIN), rng


@settings(max_examples=60, deadline=None)
@given(worlds(), st.sampled_from(range(len(FOOTPRINTS))), st.integers(1, 6))
def test_an_overlap_is_only_reported_where_the_outline_covers_a_lethal_cell(world, fp, n):
    costmap, rng = world
    footprint = FOOTPRINTS[fp]
    poses = np.column_stack(
        [rng.uniform(-1.2, 1.2, n), rng.uniform(-1.2, 1.2, n), rng.uniform(-math.pi, math.pi, n)]
    )
    row = judge_rollout(ObstacleDistance(costmap), footprint, poses)
    if row["footprint_overlap"] or row["clearance_m"] == 0.0:
        assert _outline_meets_lethal(costmap, footprint, poses)
    if row["footprint_overlap"]:
        assert not row["predicted_collision"]


def test_an_edge_the_raster_steps_over_is_an_overlap_not_a_predicted_collision():
    # A triangle whose long edge runs at a shallow slope: Bresenham between its vertex cells
    # leaves out cells that the edge itself crosses.
    footprint = Footprint.build([[-0.4, -0.11], [0.4, 0.07], [0.0, 0.3]], padding=0.0)
    data = np.zeros((60, 60), dtype=np.uint8)
    costmap = Costmap(data, RES, ORIGIN, ORIGIN)
    pose = np.array([[0.013, 0.021, 0.0]])
    raster = {tuple(c) for c in footprint_cells(costmap, footprint.vertices, *pose[0], fill=False)}
    # the cells the true edge crosses, longest crossing first
    (ax, ay), (bx, by) = footprint.vertices[0] + pose[0, :2], footprint.vertices[1] + pose[0, :2]
    edge = LineString([(ax, ay), (bx, by)])
    crossed = []
    for mx in range(60):
        for my in range(60):
            cell = box(ORIGIN + mx * RES, ORIGIN + my * RES,
                       ORIGIN + (mx + 1) * RES, ORIGIN + (my + 1) * RES)  # fmt: skip
            length = edge.intersection(cell).length
            if length > 0.0 and (mx, my) not in raster:
                crossed.append((length, mx, my))
    assert crossed, "the raster misses no cell of this edge: pick another slope"
    _, mx, my = max(crossed)
    data[my, mx] = 254
    row = judge_rollout(ObstacleDistance(costmap), footprint, pose)
    assert row == {"clearance_m": 0.0, "predicted_collision": False, "footprint_overlap": True}
    # the same cell on the raster is a predicted collision by the planner's model
    data[my, mx] = 0
    rmx, rmy = sorted(raster)[len(raster) // 2]
    data[rmy, rmx] = 254
    row = judge_rollout(ObstacleDistance(costmap), footprint, pose)
    assert row["predicted_collision"]
    assert not row["footprint_overlap"]


def test_no_trajectory_and_no_obstacle_are_nan_not_inf():
    costmap = Costmap(np.zeros((20, 20), dtype=np.uint8), RES, 0.0, 0.0)
    d = ObstacleDistance(costmap)
    none = judge_rollout(d, FOOTPRINTS[0], None)
    assert math.isnan(none["clearance_m"])
    assert not none["predicted_collision"]
    free = judge_rollout(d, FOOTPRINTS[0], np.array([[0.5, 0.5, 0.0]]))
    assert math.isnan(free["clearance_m"])
    assert not free["predicted_collision"]
    assert not free["footprint_overlap"]


@pytest.mark.parametrize("name", ["trajectory", "dwa", "revisited-dwa"])
@settings(max_examples=25, deadline=None)
@given(world=worlds(), heading=st.floats(-math.pi, math.pi), speed=st.floats(0.0, 0.4))
def test_an_ok_decision_is_never_a_predicted_collision(name, world, heading, speed):
    costmap, rng = world
    cls = load_planner(name)
    footprint = FOOTPRINTS[int(rng.integers(0, len(FOOTPRINTS)))]
    planner = cls(PlannerConfig(cls.Params(), footprint, 10.0))
    t = np.arange(0.0, 1.4, 0.05)
    plan = np.stack([t * math.cos(heading), t * math.sin(heading), np.full_like(t, heading)], 1)
    yaw = float(rng.uniform(-math.pi, math.pi))
    inp = PlannerInput(costmap, np.array([0.0, 0.0, yaw]), np.array([speed, 0.0, 0.0]), plan)
    decision = planner.plan(inp)
    samples = decision.samples
    chosen = samples is not None and samples.chosen >= 0 and samples.chosen_rollout is not None
    rollout = samples.chosen_rollout if chosen else None
    row = judge_rollout(ObstacleDistance(costmap), footprint, rollout, judged=chosen)
    if decision.status is DecisionStatus.OK:
        assert not row["predicted_collision"]
