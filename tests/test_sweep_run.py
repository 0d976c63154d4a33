"""Real sweeps over the shipped recordings: local processes and Dask give the same results,
a killed sweep (or Dask worker) loses only unfinished runs, ``--resume`` runs nothing twice,
failing configurations are rows, and ``plot-sweep`` draws the results' means."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import dask
import numpy as np
import pandas as pd
import pytest
from PIL import Image
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.plots.sweep import heatmap_table, plot_sweep
from dwatune.replay import ReplayOptions
from dwatune.sweep import PlannerChoice, SweepSpec, plan_sweep, read_log, read_results, run_sweep
from dwatune.sweep.executors import LOCAL_CLUSTER_CONFIG, DaskWorkers
from dwatune.sweep.store import RESULTS, RUNS, TIMING, read_ticks

ROOT = Path(__file__).resolve().parents[1]
BAG = ROOT / "recordings" / "door_ridgeback.bag"
MCAP = ROOT / "recordings" / "door_ridgeback.mcap"
PROFILE = ROOT / "profiles" / "ridgeback_dwa.yaml"
SIM, VX = "DWAPlannerROS.sim_time", "DWAPlannerROS.vx_samples"
GRID = (f"{SIM}=1.0:2.0:0.5", f"{VX}=3,6,10")
# Half a second of the drive (11 ticks) keeps every run short.
SPAN = ("--from", "2", "--to", "2.5")
OPTIONS = ReplayOptions(2.0, 2.5)

runner = CliRunner()


def cli(*args):
    return runner.invoke(app, [str(a) for a in args])


def sweep_args(out, *recordings, extra=()):
    grid = [x for g in GRID for x in ("--grid", g)]
    rec = recordings or (BAG, MCAP)
    return [*rec, "--planner", "dwa", "--profile", PROFILE, *grid, *SPAN, "--out", out, *extra]


def behaviour(table: pd.DataFrame) -> pd.DataFrame:
    """The results without the columns that measure time."""
    return table.drop(columns=[c for c in TIMING if c in table]).reset_index(drop=True)


@pytest.fixture(scope="module")
def dask_workers():
    """One real Dask LocalCluster of two single-threaded worker processes for the module, as
    ``--scheduler local`` starts it; the tests reach it by its address."""
    workers = DaskWorkers("local", 2)
    workers.ready()
    yield workers
    workers.close()


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory):
    """The 3 x 3 grid over two recordings on two local processes, through the CLI."""
    out = tmp_path_factory.mktemp("sweep") / "local"
    result = cli("sweep", *sweep_args(out, extra=("--jobs", "2")))
    assert result.exit_code == 0, result.output
    return out, result.stdout


def _parts(out: Path) -> set[str]:
    return {p.stem for p in (out / RUNS).glob("*.json")}


def test_a_killed_sweep_keeps_its_rows_and_resume_runs_nothing_twice(local_sweep, tmp_path):
    out = tmp_path / "killed"
    args = sweep_args(out, BAG, extra=("--jobs", "2"))
    proc = subprocess.Popen(
        [sys.executable, "-m", "dwatune", "sweep", *map(str, args)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 600
        while len(_parts(out)) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    finally:
        # The sweep's own workers, which the kill left behind.
        os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    before = _parts(out)
    assert 3 <= len(before) < 9
    kept = read_results(out)
    assert len(kept) == len(before)
    assert set(kept["status"]) == {"ok"}
    assert kept["ticks"].notna().all()
    result = cli("sweep", *args, "--resume")
    assert result.exit_code == 0, result.output
    log = read_log(out)
    resumed = [line["run"] for line in log if line["session"] != log[0]["session"]]
    assert len(resumed) == len(set(resumed)) == 9 - len(before)
    assert not set(resumed) & before
    full = pd.read_parquet(out / RESULTS)
    reference = pd.read_parquet(local_sweep[0] / RESULTS)
    reference = reference[reference["recording"] == "door_ridgeback.bag"]
    pd.testing.assert_frame_equal(behaviour(full), behaviour(reference))
    # Resuming a finished sweep runs nothing.
    assert cli("sweep", *args, "--resume").exit_code == 0
    assert len(read_log(out)) == len(log)


def test_failing_configurations_are_error_rows_and_the_sweep_goes_on(tmp_path):
    out = tmp_path / "failing"
    result = cli(
        "sweep", BAG, "--planner", "tests.plugins.failing:FailingPlanner",
        "--grid", "FailingPlannerROS.fail_at=0,5,1000", "--set", "FailingPlannerROS.how=error",
        *SPAN, "--jobs", "1", "--out", out, "--keep-ticks",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    table = read_results(out).set_index("FailingPlannerROS.fail_at")
    # --keep-ticks: each run's per-tick table, as many rows as the run's ticks.
    kept = read_ticks(out, int(table.loc[1000, "config"]))
    assert len(kept) == table.loc[1000, "ticks"]
    assert kept["cmd_vx"].eq(0.1).all()
    assert len(read_ticks(out, int(table.loc[5, "config"]))) == 5
    assert table.loc[1000, "status"] == "ok"
    assert table.loc[0, "status"] == "error"
    assert "PlannerError" in table.loc[0, "error"]
    assert np.isnan(table.loc[0, "ticks"])
    # Stopped part-way: an error, with the metrics of the ticks it planned.
    assert table.loc[5, "status"] == "error"
    assert "bad data" in table.loc[5, "error"]
    assert table.loc[5, "ticks"] == 5
    assert "failed runs" in result.stdout
    assert "2 failed" in result.stdout


def test_plot_sweep_heatmap_cells_are_the_results_means(local_sweep, tmp_path):
    out, _ = local_sweep
    results = read_results(out)
    fig = plot_sweep(results, SIM, "agreement_rmse", VX, best=0)
    drawn = np.asarray(fig.axes[0].images[0].get_array())
    expected = results.groupby([VX, SIM])["agreement_rmse"].mean().unstack(SIM)
    np.testing.assert_allclose(drawn, expected.to_numpy(), rtol=0, atol=0)
    np.testing.assert_array_equal(heatmap_table(results, SIM, VX, "agreement_rmse"), expected)
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert labels == [f"{v:.3g}" for v in expected.to_numpy().ravel()]
    png = tmp_path / "heat.png"
    result = cli("plot-sweep", out, "--x", "sim_time", "--y", "vx_samples", "--metric",
                 "agreement_rmse", "--out", png)  # fmt: skip
    assert result.exit_code == 0, result.output
    with Image.open(png) as image:
        assert image.size[0] > 300
    line = cli("plot-sweep", out, "--x", "sim_time", "--metric", "agreement_rmse", "--out", png)
    assert line.exit_code == 0, line.output
    front = cli("plot-sweep", out, "--pareto", "--x", "predicted_collisions",
                "--metric", "agreement_rmse", "--out", png)  # fmt: skip
    assert front.exit_code == 0, front.output


def _one_line_error(result, *needles):
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.output
    for needle in needles:
        assert needle in lines[0], lines[0]


@pytest.mark.parametrize(
    ("grid", "needles"),
    [
        ("DWAPlannerROS.sim_tme=1,2", ("no such parameter", "did you mean DWAPlannerROS.sim_time")),
        ("DWAPlannerROS.sim_time=3:1:0.5", ("reversed",)),
        ("DWAPlannerROS.sim_time=1:1.5:0", ("step",)),
        ("DWAPlannerROS.vx_samples=0,3", ("outside the parameter's range",)),
        ("DWAPlannerROS.sim_time=fast,slow", ("expected a number",)),
    ],
)
def test_bad_sweeps_fail_before_any_run_in_one_line(tmp_path, grid, needles):
    out = tmp_path / "bad"
    result = cli("sweep", BAG, "--planner", "dwa", "--grid", grid, "--out", out)
    _one_line_error(result, *needles)
    assert not out.exists()


def test_a_recording_that_does_not_open_and_a_foreign_resume_folder(local_sweep, tmp_path):
    broken = tmp_path / "broken.bag"
    broken.write_bytes(BAG.read_bytes()[:5000])
    _one_line_error(cli("sweep", *sweep_args(tmp_path / "x", broken)), "broken.bag")
    other = cli("sweep", *sweep_args(local_sweep[0], BAG, extra=("--resume",)))
    _one_line_error(other, "another sweep")
    again = cli("sweep", *sweep_args(local_sweep[0]))
    _one_line_error(again, "already holds a sweep", "--resume")


def test_a_sweep_from_a_file_with_random_draws(tmp_path):
    (tmp_path / "rec").mkdir()
    (tmp_path / "rec" / BAG.name).write_bytes(BAG.read_bytes())
    config = tmp_path / "sweep.yaml"
    config.write_text(
        "planner: tests.plugins.failing:FailingPlanner\n"
        f"recordings: [rec/{BAG.name}]\n"
        "grid: {FailingPlannerROS.fail_at: 'int:100:200'}\n"
        "set: [FailingPlannerROS.how=error]\n"
        "random: 3\nseed: 4\nfrom: 2\nto: 2.5\n"
        "objective: -ticks\n"
    )
    out = tmp_path / "random"
    result = cli("sweep", "--config", config, "--jobs", "1", "--out", out)
    assert result.exit_code == 0, result.output
    table = read_results(out)
    assert len(table) == 3
    assert set(table["status"]) == {"ok"}
    assert table["FailingPlannerROS.fail_at"].between(100, 200).all()
    assert "Spearman" in result.stdout
    assert "-ticks" in result.stdout
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["definition"]["random"] == 3
    assert manifest["recordings"][0]["files"][0]["sha256"]
    bad = tmp_path / "bad.yaml"
    bad.write_text("planner: dwa\ngrdi: {}\n")
    _one_line_error(cli("sweep", "--config", bad, "--out", tmp_path / "b"), "did you mean grid")


def test_a_killed_local_worker_costs_only_the_runs_in_flight(tmp_path):
    spec = SweepSpec(
        (PlannerChoice("tests.plugins.failing:FailingPlanner"),),
        ((str(BAG),),),
        ("FailingPlannerROS.fail_at=100:107:1",),
        sets=("FailingPlannerROS.how=error",),
        options=OPTIONS,
    )
    sweep = plan_sweep(spec)
    out = tmp_path / "local-kill"
    killed = []

    def kill_one_worker():
        while len(_parts(out)) < 2:
            time.sleep(0.01)
        # A worker of this sweep (the log names it), likely busy with its next run.
        pid = int(read_log(out)[0]["worker"].rsplit(":", 1)[1])
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    killer = threading.Thread(target=kill_one_worker, daemon=True)
    killer.start()
    outcome = run_sweep(sweep, out, jobs=2)
    killer.join(timeout=60)
    assert killed
    assert outcome.ran == 8
    assert outcome.failed == 0
    log = read_log(out)
    assert sorted(line["run"] for line in log) == sorted(t.run_id for t in sweep.tasks)
    assert len(read_results(out)) == 8
    # A fresh worker took the killed one's place and ran what was left.
    workers = {line["worker"] for line in log}
    assert len(workers) >= 3


def test_a_run_in_a_sweep_gives_the_replay_s_own_summary():
    """The runner reuses a worker's opened recording and reads it whole; its rows must be
    what ``run_replay`` (fresh, a window at a time) summarises, timings aside."""
    from dwatune.replay import run_replay
    from dwatune.sweep.runner import flatten, run_one

    spec = SweepSpec(
        (PlannerChoice("dwa", (str(PROFILE),)),),
        ((str(BAG),), (str(MCAP),)),
        (f"{SIM}=1.0,2.0", f"{VX}=3,10"),
        zip=True,
        options=OPTIONS,
    )
    for task in plan_sweep(spec).tasks:
        row = run_one(task)
        assert row["status"] == "ok"
        summary = run_replay(
            list(task.recording), "dwa", list(task.profiles), list(task.sets), task.options
        ).summary
        expected = {k: v for k, v in flatten(summary).items() if k not in TIMING}
        assert {k: row[k] for k in expected} == expected


# The Dask tests last: the module's LocalCluster runs threads in this process, and local
# workers are forked only from a process without threads (spawned otherwise, which is slower).


def test_local_processes_and_a_dask_local_cluster_give_the_same_results(
    local_sweep, dask_workers, tmp_path
):
    out, text = local_sweep
    local = pd.read_parquet(out / RESULTS)
    assert len(local) == 18
    assert set(local["status"]) == {"ok"}
    assert sorted(local[SIM].unique()) == [1.0, 1.5, 2.0]
    assert sorted(local[VX].unique()) == [3, 6, 10]
    assert set(local["recording"]) == {"door_ridgeback.bag", "door_ridgeback.mcap"}
    for column in ("ticks", "predicted_collisions", "no_valid_share", "min_clearance_m"):
        assert column in local
    for column in ("agreement_vx_rmse", "agreement_omega_pearson", "plan_ms_p99", "compute_s"):
        assert column in local
    assert (local["ticks"] > 5).all()
    assert "best configurations" in text
    assert "sensitivity" in text
    assert "Pareto front" in text
    dask_out = tmp_path / "dask"
    address = dask_workers.cluster.scheduler_address
    result = cli("sweep", *sweep_args(dask_out, extra=("--scheduler", address, "--jobs", "2")))
    assert result.exit_code == 0, result.output
    assert "best configurations" in result.stdout
    assert "sensitivity" in result.stdout
    remote = pd.read_parquet(dask_out / RESULTS)
    pd.testing.assert_frame_equal(behaviour(local), behaviour(remote))
    # The same folder read again from its files alone.
    again = cli("sweep-report", out)
    assert again.exit_code == 0, again.output
    assert "best configurations" in again.stdout


def test_a_killed_dask_worker_costs_only_its_unfinished_runs(local_sweep, dask_workers, tmp_path):
    spec = SweepSpec(
        (PlannerChoice("dwa", (str(PROFILE),)),), ((str(BAG),),), GRID, options=OPTIONS
    )
    sweep = plan_sweep(spec)
    out = tmp_path / "dask-kill"
    client = dask_workers.client
    killed = []

    def kill_one_worker():
        while len(_parts(out)) < 2:
            time.sleep(0.02)
        pids = client.run(os.getpid)
        pid = next(iter(pids.values()))
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    killer = threading.Thread(target=kill_one_worker, daemon=True)
    killer.start()
    # Through the scheduler's address, as --scheduler tcp://... runs (its nanny restarts the
    # killed worker).
    outcome = run_sweep(sweep, out, jobs=2, scheduler=dask_workers.cluster.scheduler_address)
    killer.join(timeout=60)
    assert killed
    assert outcome.ran == 9
    assert outcome.failed == 0
    log = read_log(out)
    assert sorted(line["run"] for line in log) == sorted(t.run_id for t in sweep.tasks)
    reference = pd.read_parquet(local_sweep[0] / RESULTS)
    reference = reference[reference["recording"] == "door_ridgeback.bag"]
    pd.testing.assert_frame_equal(behaviour(read_results(out)), behaviour(reference))


def test_the_sweep_s_local_cluster_runs_its_workers_without_dask_s_diagnostics(dask_workers):
    client = dask_workers.client
    for key, value in LOCAL_CLUSTER_CONFIG.items():
        assert set(client.run(dask.config.get, key).values()) == {value}


def test_the_local_cluster_forks_its_workers_from_a_preloaded_server(dask_workers):
    client = dask_workers.client
    # Spawned, a worker is a child of its nanny, which lives in this process; forked, a child
    # of the fork server, which imported distributed and dwatune once for all of them.
    assert os.getpid() not in set(client.run(os.getppid).values())


# Allocates and frees a 1 MiB array 50 times (256 pages each, too few for a huge page) and
# prints the page faults.
_FAULTS = """
import resource, sys
import numpy as np
from dwatune.sweep.executors import _allocate_as_local
if sys.argv[1] == "fixed":
    _allocate_as_local()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(50):
    np.ones(1 << 17).sum()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's malloc settings")
def test_a_dask_worker_s_malloc_trim_setting_no_longer_faults_in_every_array():
    # A remote cluster's nanny starts its workers with this setting (distributed's default).
    env = {**os.environ, "MALLOC_TRIM_THRESHOLD_": "65536"}
    faults = {}
    for how in ("as-dask-sets-it", "fixed"):
        done = subprocess.run(
            [sys.executable, "-c", _FAULTS, how], env=env, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr
        faults[how] = int(done.stdout)
    assert faults["as-dask-sets-it"] > 40 * 256  # each array's pages faulted in anew
    assert faults["fixed"] < 4 * 256  # the first array's, then reused
