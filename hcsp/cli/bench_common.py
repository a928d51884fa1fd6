"""What every ``hcsp bench`` subcommand shares: the registry of benchmarks, rich
consoles and progress bars, checked outputs, compact JSON, list flags, number
formatting."""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from pathlib import Path

from hcsp.cli import UserError

Register = Callable[[argparse._SubParsersAction], None]
BENCHMARKS: list[Register] = []
"""Functions adding one ``hcsp bench`` subcommand each, in ``--help`` order."""


def benchmark(fn: Register) -> Register:
    """Register ``fn(bench_subparsers)`` as a ``hcsp bench`` subcommand."""
    BENCHMARKS.append(fn)
    return fn



def make_console(*, stderr: bool = False):
    from rich.console import Console

    console = Console(stderr=stderr)
    if not console.is_terminal:  # piped: don't squeeze tables into 80 columns
        console = Console(stderr=stderr, width=120)
    return console


def make_progress(quiet: bool):
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=make_console(stderr=True),
        disable=quiet,
        transient=False,
    )


def check_output(path: str | None, suffix: str | None = None) -> Path | None:
    """Fail before a long run, not after it, when an output can't be written."""
    if path is None:
        return None
    out = Path(path)
    if not out.parent.exists():
        raise UserError(f"cannot write {path}: directory {out.parent} does not exist")
    if suffix and out.suffix.lower() != suffix:
        raise UserError(f"{path}: expected a {suffix} file name")
    return out


def dumps_json(data, indent: int = 0) -> str:
    """JSON with one key per line but every list on one line (long per-world lists)."""
    if isinstance(data, dict) and data:
        pad = "  " * (indent + 1)
        items = [f"{pad}{json.dumps(k)}: {dumps_json(v, indent + 1)}" for k, v in data.items()]
        return "{\n" + ",\n".join(items) + "\n" + "  " * indent + "}"
    return json.dumps(data, allow_nan=False)


def write_json(path: Path, data: dict) -> None:
    try:
        path.write_text(dumps_json(data) + "\n")
    except OSError as exc:
        raise UserError(f"cannot write {path}: {exc.strerror or exc}") from exc


def csv_list(text: str, *, what: str) -> list[str]:
    items = [t.strip() for t in text.split(",")]
    if not items or any(not t for t in items):
        raise UserError(f"{what}: expected a comma-separated list, got {text!r}")
    return items


def int_list(text: str, *, what: str) -> list[int]:
    try:
        return [int(t.replace("_", "")) for t in csv_list(text, what=what)]
    except ValueError:
        raise UserError(f"{what}: expected comma-separated integers, got {text!r}") from None


def fmt(x: float | None, digits: int = 1) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return f"{x:,.{digits}f}"


def fmt_p(p: float) -> str:
    """``p = 0.0123`` or ``p < 0.0001``."""
    return f"= {p:.3g}" if p >= 1e-4 else "< 0.0001"


def add_strategies(p: argparse.ArgumentParser) -> None:
    """The ``--strategies A,B,...`` flag (parse it with :func:`csv_list`)."""
    from hcsp.policies import POLICIES

    p.add_argument("--strategies", default="mcts,normalized", metavar="A,B,...",
                   help=f"comma-separated strategies, any of {', '.join(POLICIES)}; the "
                   "z-test and ratio compare the first two (default mcts,normalized)")


def validated(config):
    """``config`` after ``config.validate()``; its ValueError becomes a one-line UserError."""
    try:
        config.validate()
    except ValueError as exc:
        raise UserError(str(exc)) from None
    return config


def print_z_test(out, names: list[str], z: float | None, p: float, ratio: float | None,
                  thesis: dict, *, n_key: str) -> None:
    """The z-test of the first two strategies, and the thesis's (``thesis[n_key]`` = its N)."""
    z_text = "inf" if z is None else f"{z:.3f}"
    out.print(f"z-test {names[0]} vs {names[1]}: z = {z_text}, p {fmt_p(p)}; "
              f"ratio mean({names[1]}) / mean({names[0]}) = {fmt(ratio, 2)}")
    tm = {k: v["mean_iterations"] for k, v in thesis.get("strategies", {}).items()}
    if names[0] in tm and names[1] in tm:
        out.print(f"thesis (N = {thesis[n_key]}): "
                  f"ratio {tm[names[1]] / tm[names[0]]:.2f}, p {thesis['p']}")


def write_results(data: dict, json_path: Path | None, plot_path: Path | None,
                  plot: Callable[[dict, Path], object]) -> None:
    """Write ``data`` as JSON to ``json_path`` and ``plot(data, plot_path)`` (each when
    given), saying so on stdout."""
    out = make_console()
    if json_path is not None:
        write_json(json_path, data)
        out.print(f"wrote {json_path}")
    if plot_path is not None:
        plot(data, plot_path)
        out.print(f"wrote {plot_path}")
