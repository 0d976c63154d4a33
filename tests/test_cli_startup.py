"""What ``dwatune info`` imports: none of the heavy libraries, and no distro typestore for a
recording that carries its own definitions (each case a fresh interpreter)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests import scenario

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = [ROOT / "recordings" / n for n in ("door_ridgeback.bag", "door_ridgeback.mcap")]
SHIPPED.append(ROOT / "recordings" / "door_ridgeback_ros2")
HEAVY = ("numba", "matplotlib", "pandas", "numpy.ma", "dwatune.recording.ticks")
STORES = "rosbags.typesys.stores."


def _info_modules(path):
    """The modules loaded by ``dwatune info --json PATH`` run as the console script does, and
    what it printed."""
    code = (
        "import json, sys\n"
        "from dwatune.cli.app import main\n"
        f"sys.argv = ['dwatune', 'info', '--json', {str(path)!r}]\n"
        "try:\n"
        "    main()\n"
        "except SystemExit as e:\n"
        "    assert e.code in (0, None), e.code\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, cwd=ROOT)  # fmt: skip
    *printed, modules = proc.stdout.splitlines()
    return set(json.loads(modules)), json.loads("\n".join(printed))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_info_on_a_recording_with_definitions_imports_no_typestore_nor_heavy_library(path):
    modules, infos = _info_modules(path)
    assert infos[0]["definitions"] == "recording"
    assert sorted(m for m in HEAVY if m in modules) == []
    assert sorted(m for m in modules if m.startswith(STORES)) == [f"{STORES}empty"]


def test_info_on_a_recording_without_definitions_uses_the_distro(tmp_path):
    path = scenario.write(tmp_path / "nodefs", "ros2-sqlite3", with_definitions=False)
    modules, infos = _info_modules(path)
    assert infos[0]["definitions"] == "distro"
    assert f"{STORES}ros2_humble" in modules
    assert all(t["decodes"] for t in infos[0]["topics"])
    assert sorted(m for m in HEAVY if m in modules) == []
