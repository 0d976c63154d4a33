"""Deterministic sample recordings: a Ridgeback-sized holonomic robot driving through a door.

:func:`simulate_door_run` scripts the run and returns its messages; :func:`make_door_samples`
writes them as a ROS 1 bag, a ROS 2 bag (mcap storage) and a plain MCAP file, plus a
``MANIFEST.md``. The only randomness is the scan noise and the latency jitter, drawn from a
generator seeded by the caller.
"""

from __future__ import annotations

import hashlib
import logging
import math
import shutil
from collections import Counter
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np

from dwatune.errors import RecordingError
from dwatune.recording.writer import Format, RecordingWriter
from dwatune.samples.door_run import (
    ACC_CMD,
    ACC_ROT_CMD,
    GOAL,
    HOLD_S,
    LOOKAHEAD,
    START,
    START_NS,
    STEP_NS,
    TOPICS,
    V_MAX,
    W_MAX,
    DoorRun,
    Message,
    map_to_odom,
    simulate_door_run,
)
from dwatune.samples.world import (
    ANGLE_INCREMENT,
    ANGLE_MIN,
    DOOR_X,
    DOOR_Y,
    FOOTPRINT,
    LASER_MOUNT,
    MAP_RESOLUTION,
    RANGE_MAX,
    RANGE_MIN,
    RANGE_NOISE,
    SCAN_BEAMS,
    footprint_clearance,
    occupancy,
    ray_cast,
)

__all__ = [
    "DEFAULT_SEED",
    "OUTPUTS",
    "DoorRun",
    "Message",
    "SampleFile",
    "footprint_clearance",
    "make_door_samples",
    "map_to_odom",
    "occupancy",
    "ray_cast",
    "simulate_door_run",
]

log = logging.getLogger(__name__)

DEFAULT_SEED = 1
OUTPUTS: tuple[tuple[str, Format, str], ...] = (
    ("door_ridgeback.bag", "ros1", "ROS 1 bag v2.0, bz2 chunks, noetic definitions"),
    ("door_ridgeback_ros2", "ros2-mcap", "ROS 2 bag (metadata v9), mcap storage, zstd chunks"),
    ("door_ridgeback.mcap", "mcap", "plain MCAP, ros2 profile, cdr, ros2msg schemas, zstd"),
)


@dataclass(frozen=True)
class SampleFile:
    """A file written by :func:`make_door_samples`, relative to the output folder."""

    path: Path
    size: int
    sha256: str


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def make_door_samples(out: Path, *, seed: int = DEFAULT_SEED) -> list[SampleFile]:
    """Write the door run into ``out`` in three formats and a MANIFEST.md; replace old copies.

    The same seed and library versions give byte-identical files. Returns the recording files
    (a ROS 2 bag folder contributes each of its files) with sizes and sha256. Raises
    RecordingError if ``out`` is a file.
    """
    run = simulate_door_run(np.random.default_rng(seed))
    clearance = footprint_clearance(run.map_pose[::4])
    if clearance <= 0.0:
        raise RuntimeError("the scripted run collides with the world")
    if out.exists() and not out.is_dir():
        raise RecordingError(f"{out} is a file; --out must be a folder")
    out.mkdir(parents=True, exist_ok=True)
    files: list[SampleFile] = []
    for name, fmt, _ in OUTPUTS:
        target = out / name
        if target.is_dir():
            shutil.rmtree(target)
        elif target.exists():
            target.unlink()
        with RecordingWriter(target, fmt) as writer:
            for msg in run.messages:
                msg.write(writer)
        written = sorted(target.iterdir()) if target.is_dir() else [target]
        for path in written:
            rel = path.relative_to(out)
            files.append(SampleFile(rel, path.stat().st_size, _sha256(path)))
            log.info("wrote %s", path)
    manifest = _manifest(run, files, seed, clearance)
    (out / "MANIFEST.md").write_text(manifest, encoding="utf-8")
    return files


def _manifest(run: DoorRun, files: list[SampleFile], seed: int, clearance: float) -> str:
    counts = Counter(m.topic for m in run.messages)
    origin, cells = occupancy()
    cells_h, cells_w = cells.shape
    duration = (run.messages[-1].t_ns - run.messages[0].t_ns) / 1e9
    seed_arg = "" if seed == DEFAULT_SEED else f" --seed {seed}"
    libs = ", ".join(
        f"{p} {version(p)}" for p in ("rosbags", "mcap", "zstandard", "backports.zstd", "numpy")
    )
    lines = [
        "# Sample recordings",
        "",
        "Generated, do not edit: regenerate from the repository root with",
        "",
        f"    dwatune make-sample --out recordings{seed_arg}",
        "",
        "which writes the three recordings and this file (dwatune.samples.make_door_samples, "
        f"seed {seed}). The same command gives byte-identical files as long as the libraries "
        f"are the same versions (here: {libs}): compressed chunks come from zstd and bz2, and "
        "the ROS 2 bag's mcap header names the rosbags version. No wall-clock time is written.",
        "",
        "## Scenario",
        "",
        f"A holonomic robot with a Ridgeback-sized footprint ({FOOTPRINT[0]} m x "
        f"{FOOTPRINT[1]} m) in two rooms, [0, 8] m x [0, 5] m, split at x = {DOOR_X} m by a "
        f"wall with a doorway y = {DOOR_Y[0]}..{DOOR_Y[1]} m; one cabinet in each room. It starts "
        f"at {_fmt_pose(START)} (map) and a carrot follower (lookahead {LOOKAHEAD} m, at most "
        f"{V_MAX} m/s and {W_MAX} rad/s, accelerations {ACC_CMD} m/s^2 and {ACC_ROT_CMD} rad/s^2) "
        f"drives it through the door to the goal {_fmt_pose(GOAL)}, using vx, vy and wz. "
        f"Integrated at {1e9 / STEP_NS:.0f} Hz; goal reached after {run.reached_ns / 1e9:.2f} s, "
        f"then held {HOLD_S} s. Smallest footprint clearance to a wall: {clearance:.3f} m.",
        "",
        f"Header stamps are simulated time from {START_NS // 1_000_000_000} s; receive (bag) "
        "times are stamp + a per-topic latency + up to 0.5 ms of seeded jitter. The duration "
        f"is {duration:.2f} s. Scans are ray-cast against the walls with gaussian noise "
        f"(sigma {RANGE_NOISE} m) and rounded to 1 mm, {SCAN_BEAMS} beams from "
        f"{math.degrees(ANGLE_MIN):.0f} deg in {math.degrees(ANGLE_INCREMENT)} deg steps, "
        f"range {RANGE_MIN}..{RANGE_MAX} m, "
        "+inf beyond. map -> odom drifts by about 5 cm and 1 deg over the run, so map != odom. "
        f"The map is {cells_w} x {cells_h} cells of {MAP_RESOLUTION} m from "
        f"{_fmt_pose(origin)}, 100 where a cell centre is in a wall or cabinet, else 0.",
        "",
        "## Topics",
        "",
        "| topic | type | frame | rate | messages |",
        "| --- | --- | --- | --- | --- |",
        *(f"| {n} | {t} | {f} | {r} | {counts[n]} |" for n, t, f, r, _ in TOPICS),
        "",
        "Frames: map -> odom (/tf), odom -> base_link (/tf, same as /odom), base_link -> laser "
        f"(/tf_static, {_fmt_pose(LASER_MOUNT)}). /odom's twist is in base_link.",
        "",
        "## Files",
        "",
        *(f"- {name}: {about}" for name, _, about in OUTPUTS),
        "",
        "| file | bytes | sha256 |",
        "| --- | --- | --- |",
        *(f"| {f.path.as_posix()} | {f.size} | {f.sha256} |" for f in files),
    ]
    return "\n".join([*lines, ""])


def _fmt_pose(pose: tuple[float, float, float]) -> str:
    return f"(x {pose[0]:g} m, y {pose[1]:g} m, yaw {math.degrees(pose[2]):g} deg)"
