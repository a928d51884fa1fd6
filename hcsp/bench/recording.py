"""What recording a run to a Rerun file costs (``hcsp bench record``).

Each case plans one scene with one strategy and seed, alternately without and
with a :class:`~hcsp.record.recorder.RunRecorder` attached, in this process:
baseline, recorded, baseline, recorded, ... so slow drifts of the machine hit
both kinds alike. A run's wall time is

* baseline: ``planner.run(...)``;
* recorded: ``planner.run(...)`` plus ``recorder.close(result)`` (the final
  flush to disk is recording cost).

The recorder's construction and ``attach`` (opening the file, logging the
static scene data: meshes for manipulation scenes) happen before planning
starts; that *setup* time is measured and reported apart, not counted in the
overhead. Per case the overhead is the median over repeats of
``(recorded - baseline) / baseline`` of the repeat's two runs; the min-based
ratio ``min(recorded) / min(baseline) - 1`` is reported beside it.

The planner is deterministic, so every run of a case must grow the same tree
(:meth:`~hcsp.core.tree.TrajectoryTree.signature`); a difference raises
:class:`TreeMismatch`. Nothing here prints.
"""

from __future__ import annotations

import gc
import importlib
import math
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

REPO_ROOT = Path(__file__).resolve().parents[2]
GATES_SCENE = REPO_ROOT / "scenes" / "gates_8.yaml"
"""The gate case's scene (8 walls)."""
PICK_PLACE_SCENE = REPO_ROOT / "scenes" / "pick_and_place.yaml"
"""The pick and place case's scene (thesis §4.1)."""

TARGET_OVERHEAD = 0.05
"""The acceptance target: recording adds at most 5 % to planning wall time."""
STRATEGY = "mcts"
"""The strategy every case plans with."""
CASES = ("gates", "pick_place")
"""Case names, in run order; also the kept files' stems (``DIR/<case>.rrd``)."""

ProgressFn = Callable[[str, int], None]
"""``progress(case, runs_just_finished)``; :func:`case_runs` gives each case's total."""


class TreeMismatch(RuntimeError):
    """Two runs of one case grew different trees: the measurement compares unequal work."""


class BackendUnavailable(RuntimeError):
    """A case needs a backend (pybullet, OMPL, rerun) that cannot be imported."""


@dataclass(frozen=True)
class RecordBenchConfig:
    """What to measure.

    Attributes:
        seed: the planner seed of every run.
        gate_iterations: iterations of each gate run (run to the end, never
            stopped by a solution).
        repeats: baseline/recorded pairs of the gate case (after one untimed
            warm-up run of each kind).
        pick_repeats: baseline/recorded pairs of the pick and place case
            (0 skips the case).
        pick_budget: iteration budget of a pick and place run (it stops at its
            first solution).
        flush_every_s: the recorder's wall seconds between flushes to disk.
    """

    seed: int = 0
    gate_iterations: int = 2000
    repeats: int = 7
    pick_repeats: int = 3
    pick_budget: int = 2000
    flush_every_s: float = 0.25

    def validate(self) -> None:
        """Raise ValueError with a one-line message on a bad setting."""
        for flag, value, low in (("--seed", self.seed, 0),
                                 ("--gate-iterations", self.gate_iterations, 1),
                                 ("--repeats", self.repeats, 1),
                                 ("--pick-repeats", self.pick_repeats, 0),
                                 ("--pick-budget", self.pick_budget, 1)):
            if value < low:
                raise ValueError(f"{flag} must be >= {low} (got {value})")
        if not self.flush_every_s > 0.0:
            raise ValueError(f"flush_every_s must be > 0 (got {self.flush_every_s})")


@dataclass(frozen=True)
class CaseSpec:
    """One case: a scene planned with :data:`STRATEGY` from one seed."""

    name: str
    scene: Path
    budget: int
    until_solved: bool
    repeats: int
    warmup: bool


def case_specs(config: RecordBenchConfig) -> list[CaseSpec]:
    """The cases ``config`` asks for, in run order (pick and place only if repeats > 0)."""
    specs = [CaseSpec("gates", GATES_SCENE, config.gate_iterations, until_solved=False,
                      repeats=config.repeats, warmup=True)]
    if config.pick_repeats > 0:
        specs.append(CaseSpec("pick_place", PICK_PLACE_SCENE, config.pick_budget,
                              until_solved=True, repeats=config.pick_repeats, warmup=False))
    return specs


def case_runs(config: RecordBenchConfig) -> dict[str, int]:
    """Planner runs per case, warm-ups included (the totals :data:`ProgressFn` counts to)."""
    return {s.name: 2 * s.repeats + (2 if s.warmup else 0) for s in case_specs(config)}


@dataclass(frozen=True)
class CaseResult:
    """The measurements of one case (times in seconds, sizes in bytes).

    Attributes:
        name: the case's name (:data:`CASES`).
        scene: the scene file, relative to the repository when inside it.
        seed, budget, until_solved: how each run was planned.
        baseline_s: wall time of each baseline run, in run order.
        recorded_s: wall time of each recorded run (planning + final flush).
        setup_s: recorder construction + attach of each recorded run.
        file_bytes: size of each recorded file after closing.
        iterations, nodes, solved, stopped_by: the (identical) outcome of every run.
        kept: where the last recorded file was copied, if anywhere.
    """

    name: str
    scene: str
    seed: int
    budget: int
    until_solved: bool
    baseline_s: tuple[float, ...]
    recorded_s: tuple[float, ...]
    setup_s: tuple[float, ...]
    file_bytes: tuple[int, ...]
    iterations: int
    nodes: int
    solved: bool
    stopped_by: str
    kept: str | None = None

    @property
    def ratios(self) -> tuple[float, ...]:
        """``(recorded - baseline) / baseline`` of each repeat's pair."""
        return tuple((r - b) / b for b, r in zip(self.baseline_s, self.recorded_s, strict=True))

    @property
    def overhead(self) -> float:
        """The overhead: median over repeats of :attr:`ratios` (0.15 = 15 %)."""
        return statistics.median(self.ratios)

    @property
    def min_overhead(self) -> float:
        """``min(recorded_s) / min(baseline_s) - 1``."""
        return min(self.recorded_s) / min(self.baseline_s) - 1.0

    @property
    def passed(self) -> bool:
        """Whether :attr:`overhead` meets :data:`TARGET_OVERHEAD`."""
        return self.overhead <= TARGET_OVERHEAD

    def to_json(self) -> dict[str, Any]:
        """Plain data: the configuration, every derived figure and the raw lists."""
        return {
            "scene": self.scene, "strategy": STRATEGY, "seed": self.seed,
            "budget": self.budget, "until_solved": self.until_solved,
            "repeats": len(self.baseline_s), "iterations": self.iterations,
            "nodes": self.nodes, "solved": self.solved, "stopped_by": self.stopped_by,
            "overhead": self.overhead, "min_overhead": self.min_overhead,
            "passed": self.passed,
            "baseline_median_s": statistics.median(self.baseline_s),
            "baseline_min_s": min(self.baseline_s),
            "recorded_median_s": statistics.median(self.recorded_s),
            "recorded_min_s": min(self.recorded_s),
            "setup_median_s": statistics.median(self.setup_s),
            "setup_min_s": min(self.setup_s),
            "file_bytes": self.file_bytes[-1],
            "kept": self.kept,
            "ratios": list(self.ratios),
            "baseline_s": list(self.baseline_s),
            "recorded_s": list(self.recorded_s),
            "setup_s": list(self.setup_s),
            "file_bytes_each": list(self.file_bytes),
        }


@dataclass(frozen=True)
class RecordBenchResult:
    """All cases of one ``hcsp bench record`` run."""

    config: RecordBenchConfig
    cases: dict[str, CaseResult] = field(default_factory=dict)
    wall_time_s: float = math.nan

    def to_json(self) -> dict[str, Any]:
        """``{"target", "machine", "config", "wall_time_s", "cases": {name: ...}}``."""
        return {
            "target": TARGET_OVERHEAD,
            "machine": machine_info(),
            "config": {k: getattr(self.config, k) for k in self.config.__dataclass_fields__},
            "wall_time_s": self.wall_time_s,
            "cases": {name: case.to_json() for name, case in self.cases.items()},
        }


def machine_info() -> dict[str, Any]:
    """The machine the figures were measured on."""
    return {"cpus": os.cpu_count(), "python": sys.version.split()[0],
            "platform": platform.platform()}


def _load(spec: CaseSpec) -> Any:
    """The case's scene; :class:`BackendUnavailable` when its backends can't be imported."""
    from hcsp.scene import load_scene

    needed = ["hcsp.record.recorder"]  # rerun
    if spec.name == "pick_place":
        needed += ["hcsp.domains.manipulation.quiet_pybullet",
                   "hcsp.domains.manipulation.ompl_backend"]
    try:
        for module in needed:
            importlib.import_module(module)
    except ImportError as exc:
        hint = "; --pick-repeats 0 skips that case" if spec.name == "pick_place" else ""
        raise BackendUnavailable(f"the {spec.name} case cannot run: {exc}{hint}") from None
    return load_scene(spec.scene)


def _relative(path: Path) -> str:
    try:
        return str(path.relative_to(REPO_ROOT))
    except ValueError:
        return str(path)


def _run_once(scene: Any, spec: CaseSpec, seed: int, path: Path | None,
              flush_every_s: float) -> tuple[Any, Any, float, float]:
    """One run: ``(planner, result, wall_s, setup_s)``; recorded to ``path`` unless None."""
    from hcsp.record.recorder import RunInfo, RunRecorder

    planner = scene.planner(strategy=STRATEGY, seed=seed)
    gc.collect()  # the previous run's garbage is not this run's cost
    recorder, setup_s = None, 0.0
    if path is not None:
        t_setup = time.perf_counter()
        recorder = RunRecorder(path, scene, RunInfo(STRATEGY, seed, spec.budget, None,
                                                    spec.until_solved),
                               flush_every_s=flush_every_s)
        recorder.attach(planner)
        setup_s = time.perf_counter() - t_setup
    t0 = time.perf_counter()
    result = planner.run(budget=spec.budget, until_solved=spec.until_solved)
    if recorder is not None:
        recorder.close(result)
    wall_s = time.perf_counter() - t0
    return planner, result, wall_s, setup_s


def measure_case(scene: Any, spec: CaseSpec, *, seed: int, workdir: Path,
                 keep: Path | None = None, flush_every_s: float = 0.25,
                 progress: ProgressFn | None = None) -> CaseResult:
    """Interleaved baseline/recorded runs of ``spec`` on the loaded ``scene``.

    Args:
        scene: ``spec.scene`` loaded (reused by every run).
        spec: the case.
        seed: the planner seed.
        workdir: where the recorded file is written (``workdir/<case>.rrd``, each
            run overwriting the last).
        keep: a directory to copy the last recorded file to (``keep/<case>.rrd``).
        flush_every_s: the recorder's wall seconds between flushes to disk.
        progress: called with ``(spec.name, 1)`` after every run, warm-ups included.

    Raises:
        TreeMismatch: a run grew a different tree than the first baseline run.
    """
    path = workdir / f"{spec.name}.rrd"
    reference: list[tuple] | None = None

    def run(recorded: bool) -> tuple[Any, float, float]:
        nonlocal reference
        planner, result, wall, setup = _run_once(scene, spec, seed,
                                                 path if recorded else None, flush_every_s)
        signature = planner.tree.signature()
        if reference is None:
            reference = signature
        elif signature != reference:
            kind = "recorded" if recorded else "baseline"
            raise TreeMismatch(
                f"{spec.name}: a {kind} run grew a different tree ({len(signature)} nodes) "
                f"than the first baseline run ({len(reference)} nodes) from the same scene, "
                f"strategy and seed; the planner is not deterministic here and the overhead "
                f"would compare unequal work")
        if progress is not None:
            progress(spec.name, 1)
        return result, wall, setup

    if spec.warmup:
        run(False)
        run(True)
    baseline, recorded, setups, sizes = [], [], [], []
    result = None
    for _ in range(spec.repeats):
        result, wall, _setup = run(False)
        baseline.append(wall)
        _, wall, setup = run(True)
        recorded.append(wall)
        setups.append(setup)
        sizes.append(path.stat().st_size)
    kept = None
    if keep is not None:
        kept_path = keep / f"{spec.name}.rrd"
        shutil.copyfile(path, kept_path)
        kept = str(kept_path)
    assert result is not None and reference is not None
    return CaseResult(
        name=spec.name, scene=_relative(spec.scene), seed=seed, budget=spec.budget,
        until_solved=spec.until_solved, baseline_s=tuple(baseline),
        recorded_s=tuple(recorded), setup_s=tuple(setups), file_bytes=tuple(sizes),
        iterations=result.iterations, nodes=len(reference), solved=result.solved,
        stopped_by=result.stopped_by, kept=kept)


def run_record_bench(config: RecordBenchConfig, *, keep: str | Path | None = None,
                     progress: ProgressFn | None = None) -> RecordBenchResult:
    """Measure every case of ``config`` (see the module docstring).

    All scenes are loaded first, so a missing backend fails before any timing.

    Args:
        config: what to run (validated here).
        keep: a directory for the last recorded file of each case
            (``<case>.rrd``); None keeps nothing (files go to a temporary directory).
        progress: see :data:`ProgressFn`.

    Raises:
        ValueError: a bad setting, or ``keep`` is not a directory.
        BackendUnavailable: a case's backend cannot be imported.
        TreeMismatch: two runs of a case grew different trees.
    """
    config.validate()
    keep_dir = None if keep is None else Path(keep)
    if keep_dir is not None and not keep_dir.is_dir():
        raise ValueError(f"--keep {keep}: not a directory")
    t0 = time.perf_counter()
    specs = case_specs(config)
    scenes = [_load(spec) for spec in specs]
    cases: dict[str, CaseResult] = {}
    with tempfile.TemporaryDirectory(prefix="hcsp-bench-record-") as tmp:
        for spec, scene in zip(specs, scenes, strict=True):
            cases[spec.name] = measure_case(scene, spec, seed=config.seed, workdir=Path(tmp),
                                            keep=keep_dir, flush_every_s=config.flush_every_s,
                                            progress=progress)
    return RecordBenchResult(config, cases, wall_time_s=time.perf_counter() - t0)

