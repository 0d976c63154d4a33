"""The command line's own coercion of plain values (str, Path, lists of them, flags) gives what
typer's pydantic-based coercion gives, for every parameter of every command it takes over."""

import stat

import pytest
import typer
import typer.main

from dwatune.cli._common import _PlainValues
from dwatune.cli.app import app

_coercion = pytest.importorskip("typer._coercion", reason="typer without pydantic coercion")


def _params():
    """(command, parameter) of every command whose parameter the plain coercion takes."""
    root = typer.main.get_command(app)
    out = []

    def walk(command, ctx):
        for param in command.get_params(ctx):
            if isinstance(param._runtime_param, _PlainValues):
                out.append((command, param, ctx))
        for name, sub in getattr(command, "commands", {}).items():
            walk(sub, typer.Context(sub, info_name=name, parent=ctx))

    walk(root, typer.Context(root, info_name="dwatune"))
    return out


def _outcome(coerce, value, param, ctx):
    try:
        result = coerce(value, param=param, ctx=ctx)
    except typer.BadParameter as err:
        return ("error", err.format_message())
    return ("value", type(result), result)


@pytest.fixture(scope="module")
def values(tmp_path_factory):
    """Texts, paths that exist (a file, a folder, one not readable) or not, and lists."""
    root = tmp_path_factory.mktemp("values")
    (root / "file.bag").write_bytes(b"x")
    (root / "dir").mkdir()
    locked = root / "locked"
    locked.write_bytes(b"x")
    locked.chmod(0)
    strings = ["x", "", " a b ", "ü/ß", "3", "-", "~/x", str(root / "file.bag")]
    strings += [str(root / "dir"), str(root / "missing"), str(locked)]
    yield [*strings, ("a", "b"), [str(root / "file.bag"), str(root / "dir")], (), None]
    locked.chmod(stat.S_IRUSR | stat.S_IWUSR)


def test_plain_coercion_takes_the_common_parameters():
    kinds = {str(p.type_descriptor.annotation) for _, p, _ in _params()}
    expected = {"<class 'str'>", "<class 'pathlib.Path'>", "list[pathlib.Path]", "list[str]"}
    assert expected | {"<class 'bool'>"} <= kinds


def test_plain_coercion_gives_what_typer_gives(values):
    compared = 0
    for _, param, ctx in _params():
        typers = _coercion.build_runtime_param(param.type_descriptor)
        mine = param._runtime_param
        flag = param.type_descriptor.annotation is bool
        # a flag's text (from an environment variable) goes to typer's coercion itself
        for value in [True, False, None, "true", "no"] if flag else values:
            expected = _outcome(typers.coerce, value, param, ctx)
            assert _outcome(mine.coerce, value, param, ctx) == expected, (param.name, value)
            compared += 1
    assert compared > 500
