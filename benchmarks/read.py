"""Decode rate of dwatune's recording reader against rosbags' own iteration, in one process.

Writes a synthetic robot recording of about ``--size-mb`` MB with dwatune's ``RecordingWriter``
(/odom 50 Hz, /scan 15 Hz x 1080 beams, /tf 50 Hz, /tf_static, /plan 1 Hz x 200 poses, /cmd_vel
20 Hz, and an unused /camera/depth_scan), then times, best of ``--repeat``:

* rosbags raw: ``AnyReader.messages()`` over every connection, bytes only;
* rosbags deserialize: the same, deserializing every message of the topics dwatune uses;
* dwatune info: ``dwatune.recording.describe``;
* dwatune open, ticks, and open + ticks: ``open_recording`` then ``rec.ticks(20.0)``.

Rates are the recording's messages and bytes on disk per second. The aim: open + ticks within
2x of rosbags raw. Run::

    /work/venv/bin/python benchmarks/read.py [--size-mb 100] [--format ros1|ros2-mcap|mcap|all]
        [--repeat 3] [--keep DIR]
"""

from __future__ import annotations

import argparse
import gc
import math
import resource
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table
from rosbags.highlevel import AnyReader

from dwatune.geometry import compose
from dwatune.recording import describe, open_recording
from dwatune.recording.writer import Format, RecordingWriter

SUFFIX: dict[str, str] = {"ros1": ".bag", "ros2-mcap": "", "mcap": ".mcap"}
USED = frozenset({"/odom", "/scan", "/tf", "/tf_static", "/plan", "/cmd_vel"})
# topic -> (rate in Hz, phase in ms) so that topics do not all arrive at the same instant
RATES: dict[str, tuple[float, int]] = {
    "/odom": (50, 1), "/tf": (50, 3), "/scan": (15, 7), "/camera/depth_scan": (15, 11),
    "/cmd_vel": (20, 13), "/plan": (1, 17),
}  # fmt: skip
ROOM = (20.0, 10.0)  # the robot drives an ellipse inside this box of walls (m)
T0 = 1_700_000_000 * 10**9


@dataclass(frozen=True, slots=True)
class Result:
    """The best time of one measurement and what it yielded."""

    name: str
    seconds: float
    count: int
    rss_mb: float


def ellipse(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poses (N, 3) and base-frame twists (N, 3) at times ``t`` (s) on a 60 s ellipse in odom."""
    w = 2 * math.pi / 60
    dx, dy = -6 * w * np.sin(w * t), 3 * w * np.cos(w * t)
    ddx, ddy = -6 * w * w * np.cos(w * t), -3 * w * w * np.sin(w * t)
    pose = np.stack([10 + 6 * np.cos(w * t), 5 + 3 * np.sin(w * t), np.arctan2(dy, dx)], -1)
    speed = np.hypot(dx, dy)
    twist = np.stack([speed, 0 * speed, (dx * ddy - dy * ddx) / speed**2], -1)
    return pose, twist


def ranges(origin: np.ndarray, angles: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Noisy beam lengths (float32) from ``origin`` (x, y, yaw) to the room's walls."""
    a = origin[2] + angles
    c, s = np.cos(a), np.sin(a)
    with np.errstate(divide="ignore"):
        tx = np.where(c > 0, (ROOM[0] - origin[0]) / c, np.where(c < 0, -origin[0] / c, np.inf))
        ty = np.where(s > 0, (ROOM[1] - origin[1]) / s, np.where(s < 0, -origin[1] / s, np.inf))
    r: np.ndarray = np.minimum(tx, ty) + rng.normal(0.0, 0.01, a.shape)
    r[rng.random(a.shape) < 0.02] = np.inf
    return r.astype(np.float32)


def write(path: Path, fmt: Format, seconds: float, seed: int = 0) -> None:
    """Write ``seconds`` of the synthetic robot to ``path``."""
    rng = np.random.default_rng(seed)
    scan_a = -0.75 * math.pi + 1.5 * math.pi / 1080 * np.arange(1080)
    depth_a = np.radians(-29.0) + np.radians(58.0) / 640 * np.arange(640)
    events = sorted(
        (T0 + round(k * 1e9 / hz) + ms * 1_000_000, topic)
        for topic, (hz, ms) in RATES.items()
        for k in range(int(seconds * hz))
    )
    with RecordingWriter(path, fmt) as w:
        w.tf("/tf_static", T0, [(T0, "base_link", "laser", (0.2, 0.0, 0.0))])
        for t, topic in events:
            s = (t - T0) / 1e9
            stamp = t - 2_000_000
            drift = np.array([0.05 * math.sin(s / 50), 0.03 * math.sin(s / 70), 0.01])
            (odom,), (twist,) = ellipse(np.array([s]))
            in_map = compose(drift, odom)
            if topic == "/odom":
                w.odometry(topic, t, stamp_ns=stamp, frame_id="odom",
                           child_frame_id="base_link", pose=odom, twist=twist)  # fmt: skip
            elif topic == "/tf":
                w.tf(topic, t, [(stamp, "map", "odom", drift), (stamp, "odom", "base_link", odom)])
            elif topic == "/scan":
                beams = ranges(compose(in_map, (0.2, 0.0, 0.0)), scan_a, rng)
                w.laser_scan(topic, t, stamp_ns=stamp, frame_id="laser", angle_min=scan_a[0],
                             angle_increment=scan_a[1] - scan_a[0], range_min=0.05,
                             range_max=30.0, ranges=beams)  # fmt: skip
            elif topic == "/camera/depth_scan":
                beams = ranges(compose(in_map, (0.25, 0.0, 0.0)), depth_a, rng)
                w.laser_scan(topic, t, stamp_ns=stamp, frame_id="camera_depth_frame",
                             angle_min=depth_a[0], angle_increment=depth_a[1] - depth_a[0],
                             range_min=0.3, range_max=10.0, ranges=beams)  # fmt: skip
            elif topic == "/cmd_vel":
                w.twist(topic, t, twist)
            else:
                ahead = compose(drift, ellipse(s + 0.1 * np.arange(200))[0])
                w.path(topic, t, stamp_ns=stamp, frame_id="map", poses=ahead)


def disk_bytes(path: Path) -> int:
    """Bytes of a recording file, or of every file in a bag folder."""
    if path.is_dir():
        return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())
    return path.stat().st_size


def generate(folder: Path, fmt: Format, size_mb: float, console: Console) -> Path:
    """Write a recording of about ``size_mb`` MB into ``folder`` (reused if it is there)."""
    path = folder / f"bench_{fmt}_{size_mb:g}mb{SUFFIX[fmt]}"
    if path.exists():
        console.print(f"[{fmt}] reusing {path} ({disk_bytes(path) / 1e6:.1f} MB)")
        return path
    start = time.perf_counter()
    pilot = folder / f"pilot_{fmt}{SUFFIX[fmt]}"
    write(pilot, fmt, 20.0)
    seconds = max(10.0, 20.0 * size_mb * 1e6 / disk_bytes(pilot))
    if pilot.is_dir():
        shutil.rmtree(pilot)
    else:
        pilot.unlink()
    write(path, fmt, seconds)
    took = time.perf_counter() - start
    console.print(f"[{fmt}] generated {path.name}: {seconds:.0f} s of robot, "
                  f"{disk_bytes(path) / 1e6:.1f} MB in {took:.1f} s (not measured)")  # fmt: skip
    return path


def peak_rss_mb() -> float:
    """The process's peak resident set size so far (MB; ru_maxrss is KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def measure(
    names: list[str], steps: list[Callable[[Any], Any]], runs: int, con: Console
) -> list[Result]:
    """Run ``steps`` in turn ``runs`` times, each given the previous one's result; return the best
    time of each step and, for several steps, of their sum. The last step returns a count."""
    times: list[list[float]] = [[] for _ in steps]
    rss0, count = peak_rss_mb(), 0
    for _ in range(runs):
        gc.collect()
        value: Any = None
        for step, seconds in zip(steps, times, strict=True):
            start = time.perf_counter()
            value = step(value)
            seconds.append(time.perf_counter() - start)
        count, value = int(value), None
    rss = peak_rss_mb() - rss0
    if len(steps) > 1:
        names = [*names, " + ".join(names)]
        times.append([sum(run) for run in zip(*times, strict=True)])
    for name, seconds in zip(names, times, strict=True):
        runs_text = " ".join(f"{x:7.3f}" for x in seconds)
        con.print(f"  {name:<28} runs {runs_text}  best {min(seconds):7.3f} s")
    return [Result(n, min(s), count, rss) for n, s in zip(names, times, strict=True)]


def rosbags_raw(path: Path) -> int:
    """Iterate every message's bytes with rosbags; return the bytes seen."""
    with AnyReader([path]) as reader:
        return sum(len(raw) for _, _, raw in reader.messages())


def rosbags_deserialize(path: Path) -> int:
    """Iterate every message with rosbags, deserializing those of the topics dwatune uses."""
    n = 0
    with AnyReader([path]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic in USED:
                reader.deserialize(raw, conn.msgtype)
                n += 1
    return n


def bench(path: Path, fmt: str, runs: int, con: Console) -> list[Result]:
    """All the measurements of one recording."""
    con.print(f"[{fmt}] measuring, best of {runs}")
    return [
        *measure(["rosbags raw"], [lambda _: rosbags_raw(path)], runs, con),
        *measure(["rosbags deserialize"], [lambda _: rosbags_deserialize(path)], runs, con),
        *measure(["dwatune info"], [lambda _: describe([path]).messages], runs, con),
        *measure(
            ["dwatune open", "ticks"],
            [lambda _: open_recording([path]), lambda rec: sum(1 for _ in rec.ticks(20.0))],
            runs,
            con,
        ),
    ]


def report(fmt: str, size: int, messages: int, results: list[Result], con: Console) -> bool:
    """Print the table of one format; return whether open + ticks is within 2x of raw."""
    raw, deser = results[0].seconds, results[1].seconds
    table = Table(title=f"{fmt}: {size / 1e6:.1f} MB, {messages:,} messages")
    for col in ("measurement", "best s", "msg/s", "MB/s", "x raw", "x deser", "peak RSS +MB"):
        table.add_column(col, justify="left" if col == "measurement" else "right")
    for r in results:
        table.add_row(r.name, f"{r.seconds:.3f}", f"{messages / r.seconds:,.0f}",
                      f"{size / 1e6 / r.seconds:.1f}", f"{r.seconds / raw:.2f}x",
                      f"{r.seconds / deser:.2f}x", f"{r.rss_mb:.0f}")  # fmt: skip
    con.print(table)
    total = results[-1]
    met = total.seconds <= 2 * raw
    con.print(f"{fmt}: tick stream (open + ticks, {total.count:,} ticks) takes "
              f"{total.seconds / raw:.2f}x rosbags raw, {total.seconds / deser:.2f}x rosbags "
              f"deserialize: aim (within 2x of raw) {'MET' if met else 'NOT met'}")  # fmt: skip
    return met


def main() -> None:
    """Parse the arguments, generate the recordings and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size-mb", type=float, default=100.0, help="recording size (MB)")
    parser.add_argument("--format", choices=[*SUFFIX, "all"], default="ros1")
    parser.add_argument("--repeat", type=int, default=3, help="runs per measurement (best of)")
    parser.add_argument("--keep", type=Path, help="write (and reuse) recordings in this folder")
    args = parser.parse_args()
    formats: list[Format] = ["ros1", "ros2-mcap", "mcap"] if args.format == "all" else [args.format]
    con = Console(highlight=False, markup=False, width=100)
    with tempfile.TemporaryDirectory(prefix="dwatune-bench-") as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        for fmt in formats:
            path = generate(folder, fmt, args.size_mb, con)
            with AnyReader([path]) as reader:
                messages = reader.message_count
            report(fmt, disk_bytes(path), messages, bench(path, fmt, args.repeat, con), con)


if __name__ == "__main__":
    main()
