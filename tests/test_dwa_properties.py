"""Properties of every DWA decision: kept samples respect the limits and the dynamic window, and
the chosen trajectory never puts a lethal or unknown cell on the footprint outline."""

import math
from dataclasses import replace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig
from dwatune.planners.dwa import DWAParams, DWAPlanner
from dwatune.planners.shared.footprint_cost import footprint_costs
from dwatune.types import Costmap, DecisionStatus, PlannerInput, SampleStatus

FOOTPRINT = Footprint.build([[-0.3, -0.25], [-0.3, 0.25], [0.3, 0.25], [0.3, -0.25]])
EPS = 1e-6  # float32 rounding of the samples


@st.composite
def worlds(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    data = np.zeros((60, 60), dtype=np.uint8)
    for _ in range(draw(st.integers(0, 10))):
        x, y = rng.integers(0, 60, 2)
        r = int(rng.integers(0, 4))
        data[max(0, y - r) : y + r + 1, max(0, x - r) : x + r + 1] = rng.choice(
            [254, 255, 253, 180]
        )
    heading = draw(st.floats(-math.pi, math.pi))
    t = np.arange(0.0, 1.4, 0.05)
    plan = np.stack([t * math.cos(heading), t * math.sin(heading), np.zeros_like(t)], 1)
    params = replace(
        DWAParams(),
        use_dwa=draw(st.booleans()),
        vx_samples=draw(st.integers(1, 4)),
        vy_samples=draw(st.integers(1, 4)),
        vth_samples=draw(st.integers(1, 8)),
        max_vel_y=draw(st.sampled_from([0.0, 0.1, 0.3])),
        min_vel_y=draw(st.sampled_from([0.0, -0.1, -0.3])),
        min_vel_x=draw(st.sampled_from([0.0, -0.1])),
        max_vel_trans=draw(st.sampled_from([0.55, 0.3])),
    )
    p = params
    vel = (
        draw(st.floats(p.min_vel_x, p.max_vel_x)),
        draw(st.floats(p.min_vel_y, p.max_vel_y)),
        draw(st.floats(-p.max_vel_theta, p.max_vel_theta)),
    )
    yaw = draw(st.floats(-math.pi, math.pi))
    return Costmap(data, 0.05, -1.5, -1.5), params, vel, yaw, plan


@settings(max_examples=30, deadline=None)
@given(worlds())
def test_kept_samples_lie_in_the_limits_and_the_window(world) -> None:
    costmap, p, vel, yaw, plan = world
    planner = DWAPlanner(PlannerConfig(p, FOOTPRINT, 20.0))
    d = planner.plan(PlannerInput(costmap, np.array([0.0, 0.0, yaw]), np.array(vel), plan))
    s = d.samples
    assert s is not None
    kept = s.status == SampleStatus.KEPT
    vx, vy, w = s.vx[kept], s.vy[kept], s.omega[kept]
    assert np.all((vx >= p.min_vel_x - EPS) & (vx <= p.max_vel_x + EPS))
    assert np.all((vy >= p.min_vel_y - EPS) & (vy <= p.max_vel_y + EPS))
    assert np.all(np.abs(w) <= p.max_vel_theta + EPS)
    speed = np.hypot(vx, vy)
    assert np.all(speed <= p.max_vel_trans + 1e-4)
    assert not np.any((speed + 1e-4 < p.min_vel_trans) & (np.abs(w) + 1e-4 < p.min_vel_theta))
    horizon = 0.05 if p.use_dwa else p.sim_time
    for got, now, acc in ((vx, vel[0], p.acc_lim_x), (vy, vel[1], p.acc_lim_y)):
        assert np.all(np.abs(got - now) <= acc * horizon + EPS)
    assert np.all(np.abs(w - vel[2]) <= p.acc_lim_theta * horizon + EPS)
    assert np.isfinite(s.total[kept]).all()
    assert (s.total[kept] >= 0).all()


@settings(max_examples=30, deadline=None)
@given(worlds())
def test_the_chosen_trajectory_has_no_lethal_outline_cell(world) -> None:
    costmap, p, vel, yaw, plan = world
    planner = DWAPlanner(PlannerConfig(p, FOOTPRINT, 20.0))
    d = planner.plan(PlannerInput(costmap, np.array([0.0, 0.0, yaw]), np.array(vel), plan))
    s = d.samples
    assert s is not None
    if s.chosen < 0:
        assert d.status == DecisionStatus.NO_VALID_TRAJECTORY
        assert d.command.tolist() == [0.0, 0.0, 0.0]
        return
    assert d.status == DecisionStatus.OK
    rollout = s.chosen_rollout
    assert rollout is not None
    assert len(rollout) > 0
    # the footprint the obstacle critic checks: scaled up beyond scaling_speed
    speed = math.hypot(d.command[0], d.command[1])
    scale = 1.0
    if speed > p.scaling_speed:
        ratio = (speed - p.scaling_speed) / (p.max_vel_trans - p.scaling_speed)
        scale = p.max_scaling_factor * ratio + 1.0
    costs = footprint_costs(costmap, FOOTPRINT.vertices * scale, rollout)
    assert np.all(costs >= 0)  # no 254 / 255 on the outline, no vertex off the map
