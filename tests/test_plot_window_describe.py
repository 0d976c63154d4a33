"""plot-window draws what the planners say they searched (their ``describe``), and no more."""

import ast
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.planners.base import build_planner, describe, load_planner
from dwatune.plots.window import Side, synthetic_tick, window_figure
from dwatune.profiles import resolve_profile
from dwatune.types import SampleStatus

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = "tests.plugins.straight:StraightPlanner"
runner = CliRunner()


def profile(name: str, robot: str = "ridgeback") -> Path:
    return ROOT / "profiles" / f"{robot}_{name}.yaml"


def found(fig, gid):
    return fig.findobj(lambda a: a.get_gid() == gid)


def _imports(path: Path) -> list[str]:
    """Every module ``path`` imports, and every ``module.name`` it imports from one."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            out += [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
    return out


def test_figures_import_no_planner_internals():
    # The shared planner API only: the protocol, the description and the plan transform.
    allowed = {
        "dwatune.planners.base",
        "dwatune.planners.description",
        "dwatune.planners.shared.plan",
    }
    files = [ROOT / "dwatune" / "velocity_sets.py", *sorted((ROOT / "dwatune/plots").glob("*.py"))]
    bad = {}
    for path in files:
        names = _imports(path)
        wrong = [
            n
            for n in names
            if n.startswith("dwatune.planners")
            and not any(n == a or n.startswith(a + ".") for a in allowed)
        ]
        wrong += [n for n in names if n.endswith("Params")]
        if wrong:
            bad[path.name] = sorted(set(wrong))
    assert bad == {}
    assert not (ROOT / "dwatune" / "window.py").exists()


def _desc(planner, robot="ridgeback", sets=()):
    cls = load_planner(planner)
    prof = resolve_profile(cls.Params, [profile(planner, robot)] if robot else [], list(sets))
    return describe(build_planner(cls, prof.config()))


def test_every_builtin_describes_its_space_and_plane():
    views = {p: _desc(p).view for p in ("trajectory", "dwa", "revisited-dwa", "eband")}
    assert views == {"trajectory": "vx-omega", "dwa": "vx-vy", "revisited-dwa": "vx-vy",
                     "eband": "vx-vy"}  # fmt: skip
    assert _desc("revisited-dwa").space.ellipse == (1.1, 0.3, pytest.approx(0.5, abs=1.0))
    assert _desc("dwa").space.max_speed is not None
    assert _desc("eband").window is None
    assert _desc("eband").braking is None
    assert "differential_drive is true" in _desc("eband", "turtlebot3_burger").no_vy


def test_a_plugin_with_a_description_gets_the_full_figure(tmp_path):
    tick = synthetic_tick(Side(PLUGIN), np.array([0.2, 0.0, 0.0]))
    assert tick.description is not None
    fig = window_figure([tick])
    for gid in ("vs", "vd", "vr", "chosen", "measured"):
        assert found(fig, gid), gid
    [vd] = found(fig, "vd")
    h = tick.sim_period
    assert vd.get_x() == pytest.approx(0.2 - 0.5 * h)  # accel 0.5 m/s^2 over one period
    out = tmp_path / "plugin.png"
    result = runner.invoke(app, ["plot-window", "--velocity", "0.2,0,0", "--planner", PLUGIN,
                                 "--out", str(out), "--dpi", "30"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert Image.open(out).format == "PNG"
    # vx-vy is refused with the plugin's own reason
    result = runner.invoke(app, ["plot-window", "--velocity", "0.2,0,0", "--planner", PLUGIN,
                                 "--view", "vx-vy", "--out", str(out)])  # fmt: skip
    assert result.exit_code == 2
    assert "StraightPlannerROS drives straight" in result.stderr


def test_a_planner_without_describe_gets_its_samples_alone(monkeypatch):
    from tests.plugins.straight import StraightPlanner

    monkeypatch.delattr(StraightPlanner, "describe")
    tick = synthetic_tick(Side(PLUGIN), np.array([0.2, 0.0, 0.0]))
    assert tick.description is None
    fig = window_figure([tick])
    assert found(fig, "chosen")
    assert not found(fig, "vs")
    assert not found(fig, "vd")


def test_zero_acceleration_limit_with_motion_on_that_axis_is_drawn(tmp_path):
    # issue 11 item 2: acc_lim_y 0 and a measured vy gave OverflowError (infinite braking).
    out = tmp_path / "x.png"
    args = ["plot-window", "--velocity", "0.1,0.2,0", "--planner", "dwa", "--profile",
            str(profile("dwa", "turtlebot3_burger")), "--view", "vx-omega", "--out", str(out),
            "--dpi", "30"]  # fmt: skip
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert Image.open(out).format == "PNG"


def test_revisited_window_is_the_set_it_sampled_near_the_goal():
    # issue 11 item 11: near the goal revisited-dwa limits vx (goal distance / sim_time), and
    # its window reverses below the measured velocity: the figure draws where the samples are.
    side = Side("revisited-dwa", (profile("revisited-dwa"),),
                ("RevisitedDWAPlannerROS.vx_samples=5", "RevisitedDWAPlannerROS.vy_samples=3",
                 "RevisitedDWAPlannerROS.vtheta_samples=3"))  # fmt: skip
    tick = synthetic_tick(side, np.array([0.6, 0.0, 0.0]), plan_to=(0.5, 0.0))
    s = tick.decision.samples
    assert s is not None
    assert len(s)
    limits = tick.decision.extras["limits"]
    assert limits["vx"][1] < 0.6 - 2.5 * tick.sim_period  # the clamp: below Vd
    fig = window_figure([tick], view="vx-vy")
    [sampled] = found(fig, "sampled")
    x0, x1 = sampled.get_x(), sampled.get_x() + sampled.get_width()
    assert x0 - 1e-9 <= s.vx.min()
    assert s.vx.max() <= x1 + 1e-9
    [vr] = found(fig, "vr")
    vx = vr.get_xy()[:, 0]
    assert vx.min() == pytest.approx(s.vx.min(), abs=1e-6)
    assert vx.max() == pytest.approx(s.vx.max(), abs=1e-6)
    assert "goal" in sampled.get_label()
    # Without the clamp (far from the goal) the sampled set is Vs ∩ Vd: nothing extra is drawn.
    far = synthetic_tick(side, np.array([0.6, 0.0, 0.0]))
    assert found(window_figure([far], view="vx-vy"), "sampled") == []


def test_colour_bar_clips_outliers_and_says_so():
    tick = synthetic_tick(Side("dwa", (profile("dwa"),), ("DWAPlannerROS.vx_samples=4",)),
                          np.array([0.4, 0.0, 0.0]))  # fmt: skip
    s = tick.decision.samples
    kept = np.flatnonzero(s.status == SampleStatus.KEPT)
    assert kept.size > 10
    s.total[kept[0]] = 1e4  # one outlier far above the rest
    fig = window_figure([tick])
    [bar] = [a for a in fig.axes if "total cost" in a.get_ylabel()]
    assert "clipped" in bar.get_ylabel()
    _low, high = bar.get_ylim()
    assert high < 1e3
    [samples] = found(fig, "samples-kept")
    assert samples.norm.vmax == pytest.approx(np.percentile(s.total[kept], 98))


def test_goal_within_the_costmap_is_named_the_plans_end():
    tick = synthetic_tick(Side("dwa", (profile("dwa"),)), np.zeros(3), plan_to=(0.15, 0.0))
    fig = window_figure([tick])
    [goal] = found(fig, "local-goal")
    assert goal.get_label() == "goal: the plan's end (0.15 m off)"
    far = synthetic_tick(Side("dwa", (profile("dwa"),)), np.zeros(3), plan_to=(9.0, 0.0))
    [goal] = found(window_figure([far]), "local-goal")
    assert goal.get_label().startswith("local goal (")  # where the plan leaves the costmap


def test_set_is_the_first_planners_and_compare_set_the_seconds(tmp_path):
    out = tmp_path / "c.png"
    args = ["plot-window", "--velocity", "0.3,0,0", "--planner", "dwa", "--profile",
            str(profile("dwa")), "--set", "DWAPlannerROS.vx_samples=3", "--compare",
            "trajectory", "--compare-profile", str(profile("trajectory")), "--compare-set",
            "TrajectoryPlannerROS.vx_samples=3", "--view", "vx-omega", "--out", str(out),
            "--dpi", "30"]  # fmt: skip
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    help_text = runner.invoke(app, ["plot-window", "--help"], env={"COLUMNS": "200"}).stdout
    assert "--compare-set overrides the compared one" in " ".join(help_text.split())


def test_long_titles_stay_within_the_figure():
    sets = tuple(f"DWAPlannerROS.{k}={v}" for k, v in
                 (("vx_samples", 3), ("vy_samples", 3), ("vth_samples", 5), ("sim_time", 1.5),
                  ("path_distance_bias", 30.0), ("goal_distance_bias", 20.0)))  # fmt: skip
    tick = synthetic_tick(Side("dwa", (profile("dwa"),), sets), np.array([0.3, 0.0, 0.0]))
    fig = window_figure([tick, tick])
    renderer = fig.canvas.get_renderer()
    width = fig.get_size_inches()[0] * fig.dpi
    titles = [t for t in fig.texts if "--set" in t.get_text()]
    assert len(titles) == 2
    for t in fig.texts:
        assert t.get_window_extent(renderer).x1 <= width
    assert all("goal_distance_bias=20.0" in t.get_text().replace("\n", " ") for t in titles)
