"""``dwatune tick FILE.yaml``: one planning cycle from a file of inputs, the decision printed."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from dwatune.cli._common import print_table, stderr, stdout, user_errors
from dwatune.errors import UsageError

PlannerOpt = Annotated[
    str, typer.Option("--planner", help="Planner name (see `dwatune planners`) or module:Class.")
]
ProfileOpt = Annotated[
    list[Path] | None,
    typer.Option("--profile", help="Parameter file in move_base layout; repeat to merge in order."),
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", help="Override one key, e.g. DWAPlannerROS.sim_time=2.0; repeatable."),
]


def _read_state(path: Path | None) -> dict[str, Any] | None:
    if path is None or not path.exists():
        return None
    try:
        state = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        msg = f"cannot read planner state {path}: {err}"
        raise UsageError(msg) from err
    if not isinstance(state, dict):
        msg = f"planner state {path} must hold a JSON object"
        raise UsageError(msg)
    return state


def command(
    ctx: typer.Context,
    tick_file: Annotated[
        Path, typer.Argument(help="The tick's inputs: a YAML file (see the README).")
    ],
    planner: PlannerOpt,
    profile: ProfileOpt = None,
    set_: SetOpt = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the decision as JSON.")] = False,
    samples: Annotated[
        bool, typer.Option("--samples", help="Add the whole sample set to the output.")
    ] = False,
    rollouts: Annotated[
        bool, typer.Option("--rollouts", help="With --json --samples: every rolled-out trajectory.")
    ] = False,
    state: Annotated[
        Path | None,
        typer.Option(help="Planner state JSON: read if it exists, written back after the tick."),
    ] = None,
) -> None:
    """Run one planning cycle on inputs given directly and print the decision."""
    from dwatune.decisions import decision_to_dict
    from dwatune.tickfile import load_tick_file, run_tick

    with user_errors(ctx):
        tick = load_tick_file(tick_file)
        decision, new_state, resolved = run_tick(
            tick, planner, profile or (), set_ or (), _read_state(state), keep_rollouts=rollouts
        )
        for warning in resolved.warnings:
            stderr.print(f"[yellow]warning:[/yellow] {escape(warning)}")
        if state is not None:
            try:
                state.write_text(json.dumps(new_state, indent=2) + "\n")
            except OSError as err:
                msg = f"cannot write planner state {state}: {err.strerror or err}"
                raise UsageError(msg) from err
    data = decision_to_dict(decision, samples=samples, rollouts=rollouts)
    if json_out:
        typer.echo(json.dumps(data, indent=2))
        return
    _print(data)


def _print(data: dict[str, Any]) -> None:
    c = data["command"]
    stdout.print(
        f"[bold]command[/bold] vx {c['vx']:+.4f} m/s  vy {c['vy']:+.4f} m/s  "
        f"omega {c['omega']:+.4f} rad/s"
    )
    cost = "-" if data["cost"] is None else f"{data['cost']:.4f}"
    plan_ms = 1e3 * sum(data["timings_s"].values())
    stdout.print(f"status {data['status']} ({data['mode']}), cost {cost}, {plan_ms:.2f} ms")
    if "sample_counts" in data:
        counts = ", ".join(f"{k} {v}" for k, v in data["sample_counts"].items() if v)
        stdout.print(f"samples tried {data['samples_tried']}: {counts}")
    if data.get("cost_terms"):
        table = Table("term", "value", "scale", "scaled", show_edge=False, pad_edge=False)
        for name, t in data["cost_terms"].items():
            table.add_row(
                name,
                *("-" if t[k] is None else f"{t[k]:.4f}" for k in ("value", "scale", "scaled")),
            )
        print_table(table)
    if "samples" in data:
        s = data["samples"]
        table = Table("#", "vx", "vy", "omega", "group", "status", "total", show_edge=False)
        for i in range(len(s["vx"])):
            total = "-" if s["total"][i] is None else f"{s['total'][i]:.4f}"
            mark = "*" if i == s["chosen"] else ""
            table.add_row(
                f"{i}{mark}",
                f"{s['vx'][i]:+.4f}",
                f"{s['vy'][i]:+.4f}",
                f"{s['omega'][i]:+.4f}",
                s["group"][i],
                s["status"][i],
                total,
            )
        print_table(table)
    if "extras" in data and "bubbles" in data["extras"]:
        stdout.print(f"band: {len(data['extras']['bubbles'])} bubbles")
