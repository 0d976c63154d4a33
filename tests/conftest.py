from pathlib import Path

import pytest

from tests import scenario


@pytest.fixture(params=scenario.FORMATS)
def fmt(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture
def recording(tmp_path: Path, fmt: str) -> Path:
    """The scenario written in every format."""
    return scenario.write(tmp_path / f"scenario{scenario.SUFFIX[fmt]}", fmt)
