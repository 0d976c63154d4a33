"""plot-window: the drawn figure holds what the planner decided, and bad input is one line."""

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.errors import UsageError
from dwatune.footprint import Footprint
from dwatune.plots.admissible import admissibility
from dwatune.plots.window import Side, tick_at, ticks_between, window_figure
from dwatune.recording import open_recording
from dwatune.types import Cost, Costmap, SampleSet, SampleStatus
from dwatune.velocity_sets import (
    clip_convex,
    collapse,
    default_view,
    plane,
    rectangle,
    view_problem,
)
from tests import scenario
from tests.scenes import write_scene

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()
SAMPLING = ("trajectory", "dwa", "revisited-dwa")


def profile(name: str, robot: str = "ridgeback") -> Path:
    return ROOT / "profiles" / f"{robot}_{name}.yaml"


def run(*args):
    return runner.invoke(app, ["plot-window", *(str(a) for a in args)])


def found(fig, gid):
    return fig.findobj(lambda a: a.get_gid() == gid)


def first_xy(scatter):
    return np.asarray(scatter.get_offsets())[0].tolist()


@pytest.fixture(scope="module")
def scene(tmp_path_factory) -> Path:
    """3 s along a corridor toward a wall 1.0 m ahead of the robot at t = 1 s."""
    return write_scene(tmp_path_factory.mktemp("pw") / "wall.mcap", "mcap", wall_x=1.2)


@pytest.fixture(scope="module")
def open_scene(tmp_path_factory) -> Path:
    return write_scene(tmp_path_factory.mktemp("pw") / "open.mcap", "mcap")


@pytest.fixture(scope="module")
def ticks(scene) -> dict:
    return {p: tick_at([scene], Side(p, (profile(p),)), 1.0) for p in SAMPLING}


@pytest.mark.parametrize("planner", SAMPLING)
def test_one_marker_per_sample_by_status(planner, ticks, tmp_path):
    tick = ticks[planner]
    assert tick.time_s == pytest.approx(1.0)
    s = tick.decision.samples
    fig = window_figure([tick])
    drawn = 0
    for status in SampleStatus:
        artists = found(fig, f"samples-{status.name.lower()}")
        count = s.count(status)
        if count == 0:
            assert artists == []
            continue
        [scatter] = artists
        assert len(scatter.get_offsets()) == count
        drawn += count
    assert drawn == len(s)
    assert len({status for status in s.status}) >= 2  # the wall makes more than one status
    # Kept markers are coloured by their total cost.
    [kept] = found(fig, "samples-kept")
    kept_totals = s.total[s.status == SampleStatus.KEPT]
    assert sorted(kept.get_array()) == pytest.approx(sorted(kept_totals))
    # The costmap panel draws one line per kept rollout.
    [lines] = found(fig, "rollouts-kept")
    assert len(lines.get_segments()) == s.count(SampleStatus.KEPT)
    out = tmp_path / f"{planner}.png"
    fig.savefig(out, dpi=50)
    with Image.open(out) as img:
        assert img.format == "PNG"
        assert img.size[0] > 500


@pytest.mark.parametrize("planner", SAMPLING)
def test_chosen_marker_sits_at_the_command(planner, ticks):
    tick = ticks[planner]
    fig = window_figure([tick])
    pl = plane(default_view(tick.description))
    [star] = found(fig, "chosen")
    assert first_xy(star) == pytest.approx(pl.project(tick.decision.command).tolist())
    [rec] = found(fig, "recorded")
    assert first_xy(rec) == pytest.approx(pl.project(tick.recorded).tolist())


def test_the_view_follows_the_planners_search():
    ridgeback = {p: default_view(_params(p, "ridgeback")) for p in (*SAMPLING, "eband")}
    assert ridgeback == {"trajectory": "vx-omega", "dwa": "vx-vy", "revisited-dwa": "vx-vy",
                         "eband": "vx-vy"}  # fmt: skip
    burger = _params("trajectory", "turtlebot3_burger")
    assert "holonomic_robot is false" in view_problem(burger, "vx-vy")
    assert view_problem(_params("dwa", "turtlebot3_burger"), "vx-vy").startswith(
        "DWAPlannerROS.max_vel_y = min_vel_y = 0"
    )


def _params(planner, robot):
    """The planner's description of its search space (no tick yet)."""
    from dwatune.planners.base import build_planner, describe, load_planner
    from dwatune.profiles import resolve_profile

    cls = load_planner(planner)
    return describe(
        build_planner(cls, resolve_profile(cls.Params, [profile(planner, robot)]).config())
    )


def test_ellipse_only_for_revisited_dwa(ticks):
    fig = window_figure([ticks["revisited-dwa"]], zoom="limits")
    [ellipse] = found(fig, "ellipse")
    x, y = ellipse.get_data()
    axes = ticks["revisited-dwa"].decision.extras["limits"]["axes"]  # forward, backward, lateral
    assert max(x) == pytest.approx(axes[0])
    assert min(x) == pytest.approx(-axes[1])
    assert max(y) == pytest.approx(axes[2], rel=1e-3)
    assert found(window_figure([ticks["dwa"]]), "ellipse") == []


def test_window_sets_are_drawn_from_the_limits(ticks):
    tick = ticks["dwa"]
    fig = window_figure([tick])
    p, v, h = tick.profile.params, tick.input.velocity, tick.sim_period
    [vd] = found(fig, "vd")
    assert vd.get_x() == pytest.approx(v[0] - p.acc_lim_x * h)
    assert vd.get_width() == pytest.approx(2 * p.acc_lim_x * h)
    [vr] = found(fig, "vr")
    xy = vr.get_xy()
    assert xy[:, 0].min() >= max(p.min_vel_x, v[0] - p.acc_lim_x * h) - 1e-9
    assert np.hypot(xy[:, 0], xy[:, 1]).max() <= p.max_vel_trans + 1e-9
    assert found(fig, "vs")


def test_eband_draws_its_band_and_command(open_scene):
    tick = tick_at([open_scene], Side("eband", (profile("eband"),)), 1.0)
    fig = window_figure([tick])
    [bubbles] = found(fig, "bubbles")
    assert len(bubbles.get_paths()) == len(tick.decision.extras["bubbles"]) > 0
    [star] = found(fig, "chosen")
    assert first_xy(star) == pytest.approx(tick.decision.command[[0, 1]].tolist())
    assert not any(found(fig, f"samples-{s.name.lower()}") for s in SampleStatus)
    texts = [t.get_text() for t in fig.findobj(lambda a: hasattr(a, "get_text"))]
    assert any("eband samples no velocities" in t for t in texts)


def test_compare_draws_two_velocity_panels(scene, ticks):
    other = tick_at([scene], Side("dwa", (profile("dwa"),), ("DWAPlannerROS.vy_samples=3",)), 1.0)
    fig = window_figure([ticks["dwa"], other])
    panels = found(fig, "velocity-panel")
    assert len(panels) == 2
    assert panels[0].get_xlim() == panels[1].get_xlim()
    counts = [len(a.get_offsets()) for a in found(fig, "samples-kept")]
    assert counts == [ticks["dwa"].decision.samples.count(SampleStatus.KEPT),
                      other.decision.samples.count(SampleStatus.KEPT)]  # fmt: skip


def _sample_set(vx, rollouts):
    n = len(vx)
    return SampleSet(
        vx=np.array(vx), vy=np.zeros(n), omega=np.zeros(n),
        status=np.zeros(n, dtype=np.int8), terms=np.zeros((n, 0)), term_names=(),
        term_scales=np.zeros(0), total=np.zeros(n), group=np.zeros(n, dtype=np.int8),
        group_names=("window",), chosen=-1, chosen_rollout=None, rollouts=tuple(rollouts),
    )  # fmt: skip


def test_admissible_means_braking_before_the_obstacle():
    # A wall of lethal cells at x in [1.0, 1.1); a 0.2 m square robot (front at x + 0.11).
    data = np.zeros((40, 40), dtype=np.uint8)
    data[:, 20:22] = Cost.LETHAL
    costmap = Costmap(data, 0.05, 0.0, -1.0)
    footprint = Footprint.build([[-0.1, -0.1], [-0.1, 0.1], [0.1, 0.1], [0.1, -0.1]], padding=0.01)

    def straight(x0, length):
        x = np.linspace(x0, x0 + length, 41)
        return np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)

    # From x = 0.5 the front meets the wall after 1.0 - 0.61 = 0.39 m (within one 0.05 cell).
    samples = _sample_set(
        [0.6, 0.9, 0.9, 0.0],
        [straight(0.5, 0.8), straight(0.5, 0.8), straight(0.2, 0.3), straight(0.5, 0.0)],
    )
    adm = admissibility(samples, costmap, footprint, (0.5, 0.5, 1.0), 0.05)
    # braking: 0.36 m at 0.6 m/s, 0.81 m at 0.9 m/s (a = 0.5 m/s^2)
    assert adm.brake[:, 0] == pytest.approx([0.36, 0.81, 0.81, 0.0])
    assert 0.37 <= adm.dist[0, 0] <= 0.41
    # the third rollout ends before the wall: extended at 0.9 m/s, it meets it after 0.69 m
    assert 0.67 <= adm.dist[2, 0] <= 0.71
    assert math.isinf(adm.dist[3, 0]) or adm.dist[3, 0] >= 0.0
    assert adm.admissible.tolist() == [1, 0, 0, 1]


def test_collapse_keeps_the_best_sample_of_each_point():
    s = _sample_set([0.1, 0.1, 0.2], [np.zeros((1, 3))] * 3)
    fields = {f: getattr(s, f) for f in s.__slots__}
    fields["omega"] = np.array([0.0, 0.5, 0.0])
    fields["total"] = np.array([3.0, 1.0, np.nan])
    fields["status"] = np.array([0, 0, SampleStatus.COLLISION], dtype=np.int8)
    s = SampleSet(**fields)
    col = collapse(s, plane("vx-vy"))
    assert col.points.tolist() == [[0.1, 0.0], [0.2, 0.0]]
    assert col.best.tolist() == [1, 2]
    assert col.order[-1] == 1  # the cheapest kept sample is drawn last, on top


def test_clip_convex_is_the_intersection():
    square = rectangle(0.0, 2.0, 0.0, 2.0)
    inner = clip_convex(square, rectangle(1.0, 3.0, -1.0, 1.0))
    assert sorted(map(tuple, inner.round(12).tolist())) == [(1, 0), (1, 1), (2, 0), (2, 1)]
    assert clip_convex(square, rectangle(5.0, 6.0, 5.0, 6.0)).shape == (0, 2)


def test_animation_has_one_frame_per_tick(scene, tmp_path):
    out = tmp_path / "window.gif"
    result = run(scene, "--planner", "dwa", "--profile", profile("dwa"), "--animate",
                 "--from", 0.5, "--to", 0.8, "--out", out, "--dpi", 30)  # fmt: skip
    assert result.exit_code == 0, result.output
    rec = open_recording([scene])
    times = [(f.time_ns - rec.start_ns) / 1e9 for f in rec.ticks(20.0)]
    expected = sum(1 for t in times if 0.5 - 1e-6 <= t <= 0.8 + 1e-6)
    assert expected == 7
    with Image.open(out) as gif:
        assert gif.n_frames == expected
    assert f"{expected} frames" in result.stdout


def test_animation_of_a_comparison(scene, tmp_path):
    out = tmp_path / "both.gif"
    compared = ("--compare", "trajectory", "--compare-profile", profile("trajectory"))
    args = ("--animate", "--from", 0.5, "--to", 0.6, "--view", "vx-omega", "--dpi", 20)
    result = run(scene, "--planner", "dwa", "--profile", profile("dwa"), *args, *compared,
                 "--out", out)  # fmt: skip
    assert result.exit_code == 0, result.output
    with Image.open(out) as gif:
        assert gif.n_frames == 3
        width, height = gif.size
    assert height > width  # two rows


def test_a_span_before_the_first_tick_names_where_ticks_start(tmp_path):
    rec = scenario.write(tmp_path / "late_plan.mcap", "mcap")
    frames = ticks_between([rec], Side("dwa", (profile("dwa"),)), 0.1, 0.2)
    with pytest.raises(UsageError, match=r"--from 0.1 s is outside the span .* \(0.\d+ s on"):
        next(frames)


def test_cli_writes_the_figure(scene, tmp_path):
    out = tmp_path / "w.svg"
    result = run(scene, "--at", 1.0, "--planner", "revisited-dwa", "--profile",
                 profile("revisited-dwa"), "--compare", "dwa", "--compare-profile",
                 profile("dwa"), "--out", out)  # fmt: skip
    assert result.exit_code == 0, result.output
    assert out.read_text().count('id="velocity-panel"') == 2


def test_cli_without_a_recording(tmp_path):
    image = tmp_path / "wall.pgm"
    pixels = np.full((60, 60), 254, dtype=np.uint8)
    pixels[:, 40:42] = 0  # a black wall (map_server: occupied), 1 m ahead of the middle
    Image.fromarray(pixels).save(image)
    out = tmp_path / "v.png"
    result = run("--velocity", "0.5,0,0", "--planner", "trajectory", "--profile",
                 profile("trajectory", "turtlebot3_burger"), "--costmap", image, "--resolution",
                 0.05, "--out", out)  # fmt: skip
    assert result.exit_code == 0, result.output
    with Image.open(out) as img:
        assert img.format == "PNG"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--at", 5.0], "--at 5 s is outside the recording, which spans 0 to 3.00 s"),
        (["--at", 1.0, "--view", "vx-vy", "--profile", profile("trajectory", "turtlebot3_burger")],
         "TrajectoryPlannerROS.holonomic_robot is false"),
        (["--at", 1.0, "--view", "vy-omega"], "--view 'vy-omega': expected one of vx-vy"),
        (["--at", 1.0, "--out", "x.gif"], "expected a .png, .svg, .pdf file (or --animate"),
        (["--animate", "--out", "x.png"], "--animate writes a .gif file"),
        (["--animate", "--from", 2.0, "--to", 1.0, "--out", "x.gif"],
         "--to 1.0 must be after --from 2.0 (the order is reversed)"),
        ([], "--at T is needed with a recording"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_and_exit_code_2(scene, args, message, tmp_path):
    if "--profile" not in args:
        args = [*args, "--profile", profile("trajectory")]
    result = run(scene, "--planner", "trajectory", *args)
    assert result.exit_code == 2, result.output
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_time_outside_the_ticks_names_their_span(tmp_path):
    # The scenario's plan arrives 0.5 s in: the replay ticks from there.
    rec = scenario.write(tmp_path / "late_plan.mcap", "mcap")
    with pytest.raises(UsageError, match=r"--at 0.1 s is outside the span the replay has ticks"):
        tick_at([rec], Side("dwa", (profile("dwa"),)), 0.1)


def test_a_reversed_animation_span_names_the_order(tmp_path: Path) -> None:
    # Issue 11 item 15: --from 20 --to 10 said "outside the span"; it is a reversed order.
    door = str(ROOT / "recordings" / "door_ridgeback.bag")
    args = ["plot-window", door, "--planner", "dwa", "--animate", "--from", "20", "--to", "10"]
    result = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "w.gif")])
    assert result.exit_code == 2
    assert "the order is reversed" in result.output
