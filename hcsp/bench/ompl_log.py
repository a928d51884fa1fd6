"""Benchmark logs in OMPL's text format, for ``ompl_benchmark_statistics.py`` and Planner Arena.

One file holds one experiment (one problem instance): a header (software version,
experiment name, host, date, setup, seed, limits, total time), then per planner
(here: a search strategy) its run properties with their types and one line per run
(here: a trial), values separated by ``"; "``, ended by a ``.`` line. OMPL's script
turns such files into an SQLite database with one ``runs`` column per property; it
then builds views on the ``time`` (s) and ``solved`` columns, so both must be present.
"""

from __future__ import annotations

import math
import platform
import re
import socket
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from hcsp import __version__

KINDS = ("REAL", "INTEGER", "BOOLEAN")
REQUIRED = {"time": "REAL", "solved": "BOOLEAN"}
"""Properties OMPL's script needs: its views read ``runs.time`` and ``runs.solved``."""
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_RESERVED = {"id", "experimentid", "plannerid"}  # the runs table's own columns


@dataclass(frozen=True)
class RunProperty:
    """A per-run measurement: an SQL column name and its type (REAL, INTEGER or BOOLEAN)."""

    name: str
    kind: str


@dataclass
class PlannerRuns:
    """One planner's (search strategy's) runs: one dict per run, keyed by property name.

    A missing key or ``None`` (or a non-finite REAL) is written as an empty field,
    which OMPL's script stores as NULL.
    """

    name: str
    runs: list[dict[str, float | int | bool | None]]


def _token(what: str, value: str) -> str:
    """``value`` if it is one whitespace-free token (the parser keeps only the last token)."""
    if not value or len(value.split()) != 1:
        raise ValueError(f"{what} must be one non-empty token without whitespace: {value!r}")
    return value


def _field(value: float | int | bool | None, kind: str) -> str:
    """One run value as the parser reads it: BOOLEAN 0/1, INTEGER digits, REAL repr."""
    if value is None:
        return ""
    if kind == "BOOLEAN":
        return "1" if value else "0"
    if kind == "INTEGER":
        return str(int(value))
    f = float(value)
    return repr(f) if math.isfinite(f) else ""


def _check(planners: Sequence[PlannerRuns], properties: Sequence[RunProperty]) -> None:
    names = [p.name for p in properties]
    for p in properties:
        if not _IDENT.fullmatch(p.name) or p.name.lower() in _RESERVED:
            raise ValueError(f"property name must be an SQL identifier: {p.name!r}")
        if p.kind not in KINDS:
            raise ValueError(f"property {p.name!r}: kind must be one of {KINDS}, not {p.kind!r}")
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate property names: {names}")
    kinds = {p.name: p.kind for p in properties}
    for name, kind in REQUIRED.items():
        if kinds.get(name) != kind:
            raise ValueError(f"OMPL's statistics script needs the property {name} {kind}")
    for pl in planners:
        if not pl.name or "\n" in pl.name:
            raise ValueError(f"planner name must be one non-empty line: {pl.name!r}")
        for run in pl.runs:
            if unknown := set(run) - set(names):
                raise ValueError(f"planner {pl.name!r}: unknown properties {sorted(unknown)}")


def write_ompl_log(
    path: str | Path,
    *,
    experiment: str,
    planners: Sequence[PlannerRuns],
    properties: Sequence[RunProperty],
    time_limit_s: float,
    memory_limit_mb: float = 0.0,
    host: str | None = None,
    seed: int = 0,
    total_time_s: float = 0.0,
    version: str = "hcsp",
) -> Path:
    """Write one experiment as an OMPL benchmark log at ``path``; return the path.

    Args:
        experiment: the experiment's (instance's) name, one token without whitespace.
        planners: the planners (search strategies) with their runs (trials).
        properties: the per-run properties, in column order; must include
            ``time REAL`` (planning time, s) and ``solved BOOLEAN``.
        time_limit_s: the time limit per run, in seconds.
        memory_limit_mb: the memory limit per run, in MB (0: none).
        host: the machine's name (default: this host's name).
        seed: the random seed of the experiment.
        total_time_s: the wall time spent on the whole experiment, in seconds.
        version: the software that wrote the log, ``"NAME VERSION"``; a bare
            ``NAME`` gets hcsp's version number.
    """
    _check(planners, properties)
    lib, _, number = version.partition(" ")
    counts = {len(pl.runs) for pl in planners}
    lines = [
        f"{_token('version name', lib)} version {_token('version', number.strip() or __version__)}",
        f"Experiment {_token('experiment', experiment)}",
        "0 experiment properties",
        f"Running on {_token('host', host or socket.gethostname())}",
        f"Starting at {datetime.now().isoformat(sep=' ', timespec='seconds')}",
        "<<<|",
        f"hcsp benchmark {experiment}: {len(planners)} planners",
        "|>>>",
        "<<<|",
        platform.platform(),
        "|>>>",
        f"{int(seed)} is the random seed",
        f"{float(time_limit_s)!r} seconds per run",
        f"{float(memory_limit_mb)!r} MB per run",
        *([f"{counts.pop()} runs per planner"] if len(counts) == 1 else []),
        f"{float(total_time_s)!r} seconds spent to collect the data",
        f"{len(planners)} planners",
    ]
    for pl in planners:
        lines += [pl.name, "0 common properties", f"{len(properties)} properties for each run"]
        lines += [f"{p.name} {p.kind}" for p in properties]
        lines.append(f"{len(pl.runs)} runs")
        # every value, the last one too, is followed by "; " (the parser drops the rest)
        lines += ["".join(_field(r.get(p.name), p.kind) + "; " for p in properties)
                  for r in pl.runs]
        lines.append(".")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n", encoding="utf-8", newline="\n")
    return out


def log_path_for(path: Path, instance: str, n_instances: int) -> Path:
    """``path`` for a single instance, else ``path`` with ``.instance`` before its suffix.

    ``out.log`` becomes ``out.hanoi3.log`` when there are several instances, one
    file (experiment) per instance.
    """
    path = Path(path)
    if n_instances <= 1:
        return path
    return path.with_name(f"{path.stem}.{instance}{path.suffix}")
