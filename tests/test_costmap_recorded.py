import math
from pathlib import Path

import numpy as np
import pytest

from dwatune.costmap import RecordedCostmaps, cost_to_occupancy, grid_to_costmap, occupancy_to_cost
from dwatune.costmap.recorded import COST_TO_OCCUPANCY
from dwatune.errors import RecordingError
from dwatune.recording import ReadOptions, open_recording
from dwatune.recording.streams import GridMessage
from dwatune.recording.writer import RecordingWriter

S = 1_000_000_000


def _grid(data, origin=(0.0, 0.0, 0.0), frame="odom", res=0.5, stamp=0) -> GridMessage:
    cells = np.asarray(data, dtype=np.int8)
    return GridMessage(stamp, stamp, frame, res, np.asarray(origin, dtype=np.float64), cells)


def test_publisher_table() -> None:
    assert COST_TO_OCCUPANCY[[0, 253, 254, 255]].tolist() == [0, 99, 100, -1]
    assert COST_TO_OCCUPANCY[[1, 2, 3, 4, 128, 251, 252]].tolist() == [1, 1, 1, 2, 50, 97, 98]
    assert set(COST_TO_OCCUPANCY[1:253].tolist()) == set(range(1, 99))


def test_translation_round_trip() -> None:
    costs = np.arange(256, dtype=np.uint8)
    occupancy = cost_to_occupancy(costs)
    back = occupancy_to_cost(occupancy)
    np.testing.assert_array_equal(cost_to_occupancy(back), occupancy)  # same published value
    assert back[[0, 253, 254, 255]].tolist() == [0, 253, 254, 255]  # the exact ones
    assert back[[1, 2, 3, 4, 130, 250, 251, 252]].tolist() == [1, 1, 1, 4, 128, 250, 250, 252]
    lowest = {int(v): int(np.flatnonzero(occupancy == v)[0]) for v in range(1, 99)}
    assert occupancy_to_cost(np.arange(1, 99, dtype=np.int8)).tolist() == list(lowest.values())


def test_values_the_publisher_never_writes() -> None:
    values = np.array([-1, -2, -128, 101, 127], dtype=np.int8)
    assert occupancy_to_cost(values).tolist() == [255, 255, 255, 254, 254]


def test_grid_in_odom() -> None:
    data = [[0, 99, 100], [-1, 50, 1]]
    cm = grid_to_costmap(_grid(data, origin=(1.0, -2.0, 0.0)))
    assert (cm.origin_x, cm.origin_y, cm.resolution, cm.frame_id) == (1.0, -2.0, 0.5, "odom")
    assert cm.data.tolist() == [[0, 253, 254], [255, 128, 1]]
    assert cm.world_to_cell(2.3, -1.6) == (2, 0)  # row 0 at the origin's y


def test_grid_in_a_shifted_frame() -> None:
    cm = grid_to_costmap(
        _grid([[100, 0]], origin=(1.0, 0.0, 0.0), frame="map"), np.array([2.0, 3.0, 0.0])
    )
    assert (cm.origin_x, cm.origin_y) == (3.0, 3.0)
    assert cm.data.tolist() == [[254, 0]]


def test_turned_grid_is_resampled() -> None:
    # a 2 x 3 grid turned by 90 degrees: its x axis is odom's y
    data = np.array([[0, 100, 99], [-1, 0, 0]], dtype=np.int8)
    cm = grid_to_costmap(_grid(data, origin=(0.0, 0.0, math.pi / 2)))
    assert (cm.size_x, cm.size_y) == (2, 3)
    assert cm.origin_x == pytest.approx(-1.0)
    assert cm.origin_y == pytest.approx(0.0, abs=1e-12)
    # grid cell (mx, my) now lies at odom x = -(my + 0.5) * 0.5, y = (mx + 0.5) * 0.5
    for my in range(2):
        for mx in range(3):
            cell = cm.world_to_cell(-(my + 0.5) * 0.5, (mx + 0.5) * 0.5)
            assert cell is not None
            assert cm.data[cell[1], cell[0]] == occupancy_to_cost(data[my, mx : mx + 1])[0]


def test_latest_grid_at_each_time() -> None:
    grids = [_grid([[0]], stamp=2), _grid([[100]], stamp=1)]
    costmaps = RecordedCostmaps.from_grids(grids, np.array([20, 10]))
    assert costmaps.costmap is None
    with pytest.raises(RecordingError, match="no local costmap recorded yet"):
        costmaps.at(5)
    first = costmaps.at(10)
    assert first.data.tolist() == [[254]]
    assert costmaps.at(19) is first
    assert costmaps.update(np.zeros(3), [], 25).data.tolist() == [[0]]
    with pytest.raises(RecordingError, match="no local costmap"):
        RecordedCostmaps.from_grids([], np.zeros(0, dtype=np.int64))
    other = RecordedCostmaps.from_grids([_grid([[0]], frame="map")], np.array([0]))
    with pytest.raises(RecordingError, match="'map'"):
        other.at(0)


def _write(path: Path) -> Path:
    with RecordingWriter(path, "ros1") as w:
        for k in range(11):
            t = 100 * S + k * S // 10
            w.odometry(
                "/odom", t, stamp_ns=t, frame_id="odom", child_frame_id="base_link",
                pose=(0.1 * k, 0.0, 0.0), twist=(1.0, 0.0, 0.0),
            )  # fmt: skip
            w.tf("/tf", t, [(t, "map", "odom", (1.0, 2.0, 0.0))])
            if k % 5 == 0:
                data = np.zeros((4, 6), dtype=np.int8)
                data[1, k // 5] = 100
                frame = "odom" if k < 10 else "map"
                w.occupancy_grid(
                    "/move_base/local_costmap/costmap", t + S // 100, stamp_ns=t, frame_id=frame,
                    resolution=0.05, origin=(0.1 * k, -0.1, 0.0), data=data,
                )  # fmt: skip
    return path


def test_from_a_recording(tmp_path: Path) -> None:
    rec = open_recording([_write(tmp_path / "costmap.bag")], ReadOptions(read_costmap=True))
    costmaps = RecordedCostmaps(rec)
    assert costmaps.times.tolist() == [100 * S, 100 * S + S // 2, 101 * S]  # header stamps
    cm = costmaps.at(100 * S + S // 4)
    assert (cm.origin_x, cm.origin_y) == (0.0, -0.1)
    assert cm.data[1].tolist() == [254, 0, 0, 0, 0, 0]
    cm = costmaps.at(100 * S + S // 2)
    assert cm.origin_x == pytest.approx(0.5)
    assert cm.data[1].tolist() == [0, 254, 0, 0, 0, 0]
    cm = costmaps.at(101 * S)  # in map: moved into odom with map -> odom = (1, 2, 0)
    assert (cm.origin_x, cm.origin_y) == pytest.approx((0.0, -2.1))
    assert cm.data[1].tolist() == [0, 0, 254, 0, 0, 0]
    empty = open_recording([tmp_path / "costmap.bag"])
    with pytest.raises(RecordingError, match="no local costmap"):
        RecordedCostmaps(empty)
