"""The recording package's modules import one way: load -> ticks -> timed, no loop."""

import ast
from pathlib import Path

import dwatune.recording

PACKAGE = Path(dwatune.recording.__file__).parent


def _imports(module: str) -> set[str]:
    """Every module ``module``'s file imports, wherever the import stands."""
    tree = ast.parse((PACKAGE / f"{module}.py").read_text())
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def test_ticks_and_timed_do_not_import_the_reader() -> None:
    for module in ("ticks", "timed"):
        assert "dwatune.recording.load" not in _imports(module), module
    assert "dwatune.recording.ticks" not in _imports("timed")


def test_the_reader_imports_the_tick_stream_at_the_top() -> None:
    tree = ast.parse((PACKAGE / "load.py").read_text())
    top = {n.module for n in tree.body if isinstance(n, ast.ImportFrom)}
    assert "dwatune.recording.ticks" in top
    nested = [
        n.module
        for f in ast.walk(tree)
        if isinstance(f, ast.FunctionDef)
        for n in ast.walk(f)
        if isinstance(n, ast.ImportFrom)
    ]
    assert "dwatune.recording.ticks" not in nested
