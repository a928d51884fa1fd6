"""``hcsp bench record``: the library measurement, the CLI run, bad input.

Gate case only (200 and 100 iterations), so the whole file stays fast; the
pick and place case is skipped with ``pick_repeats=0`` / ``--pick-repeats 0``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from hcsp.bench import recording
from hcsp.bench.recording import (
    TARGET_OVERHEAD,
    RecordBenchConfig,
    RecordBenchResult,
    TreeMismatch,
    run_record_bench,
)
from hcsp.record import load_run
from hcsp.scene import load_scene
from tests.cli_runner import run_hcsp as hcsp

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
FIGURES = ("overhead", "min_overhead", "baseline_median_s", "baseline_min_s",
           "recorded_median_s", "recorded_min_s", "setup_median_s", "setup_min_s")
LISTS = ("ratios", "baseline_s", "recorded_s", "setup_s", "file_bytes_each")


@pytest.fixture(scope="module")
def lib(tmp_path_factory: pytest.TempPathFactory) -> tuple[RecordBenchResult, Path]:
    keep = tmp_path_factory.mktemp("keep")
    calls: list[tuple[str, int]] = []
    config = RecordBenchConfig(gate_iterations=200, repeats=2, pick_repeats=0)
    result = run_record_bench(config, keep=keep, progress=lambda n, k: calls.append((n, k)))
    assert calls == [("gates", 1)] * recording.case_runs(config)["gates"]
    return result, keep


def test_library_measures_the_gate_case(lib: tuple[RecordBenchResult, Path]) -> None:
    result, _ = lib
    assert list(result.cases) == ["gates"]  # pick and place skipped
    case = result.cases["gates"]
    assert (case.iterations, case.nodes, case.stopped_by) == (200, 201, "budget")
    assert len(case.baseline_s) == len(case.recorded_s) == len(case.setup_s) == 2
    assert all(t > 0 for t in (*case.baseline_s, *case.recorded_s, *case.setup_s))
    assert all(size > 0 for size in case.file_bytes)
    data = case.to_json()
    for key in FIGURES:
        assert math.isfinite(data[key]), key
    assert data["overhead"] == pytest.approx(sum(case.ratios) / 2)  # median of two
    assert case.ratios == pytest.approx([(r - b) / b for b, r in
                                         zip(case.baseline_s, case.recorded_s, strict=True)])
    assert data["min_overhead"] == pytest.approx(
        min(case.recorded_s) / min(case.baseline_s) - 1)
    assert data["passed"] == (data["overhead"] <= TARGET_OVERHEAD)


def test_kept_file_is_a_complete_recording(lib: tuple[RecordBenchResult, Path]) -> None:
    result, keep = lib
    kept = keep / "gates.rrd"
    assert result.cases["gates"].kept == str(kept)
    assert kept.stat().st_size == result.cases["gates"].file_bytes[-1]
    run = load_run(kept)
    assert run.complete, run.why_incomplete()
    baseline = load_scene(recording.GATES_SCENE).planner(strategy="mcts", seed=0)
    baseline.run(budget=200, until_solved=False)
    assert run.signature() == baseline.tree.signature()  # recorded tree = unrecorded tree


def test_a_different_tree_fails_loudly(monkeypatch: pytest.MonkeyPatch) -> None:
    run_once = recording._run_once

    def other_seed_when_recorded(scene, spec, seed, path, flush_every_s):
        return run_once(scene, spec, seed + (path is not None), path, flush_every_s)

    monkeypatch.setattr(recording, "_run_once", other_seed_when_recorded)
    with pytest.raises(TreeMismatch, match="gates: a recorded run grew a different tree"):
        run_record_bench(RecordBenchConfig(gate_iterations=30, repeats=1, pick_repeats=0))


def test_cli_json_and_plot(tmp_path: Path) -> None:
    out, png = tmp_path / "out.json", tmp_path / "fig.png"
    res = hcsp("bench", "record", "--gate-iterations", "100", "--repeats", "1",
               "--pick-repeats", "0", "-q", "--json", out, "--plot", png, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    data = json.loads(out.read_text())
    assert data["target"] == 0.05
    assert set(data["machine"]) == {"cpus", "python", "platform"}
    assert list(data["cases"]) == ["gates"]
    gates = data["cases"]["gates"]
    assert (gates["iterations"], gates["nodes"], gates["repeats"]) == (100, 101, 1)
    assert gates["file_bytes"] > 0 and gates["kept"] is None
    for key in FIGURES:
        assert math.isfinite(gates[key]), key
    for key in LISTS:
        assert len(gates[key]) == 1, key
    assert png.read_bytes()[:8] == PNG_MAGIC
    assert "gates" in res.stdout and ("PASS" in res.stdout or "FAIL" in res.stdout)


@pytest.mark.parametrize(("args", "message"), [
    (("--repeats", "0"), "--repeats must be >= 1 (got 0)"),
    (("--pick-repeats", "-1"), "--pick-repeats must be >= 0 (got -1)"),
    (("--keep", "no/such/dir"), "--keep no/such/dir: not a directory"),
    (("--plot", "fig.svg"), "fig.svg: expected a .png file name"),
])
def test_cli_bad_input(tmp_path: Path, args: tuple[str, ...], message: str) -> None:
    res = hcsp("bench", "record", *args, cwd=tmp_path)
    assert res.returncode == 2
    assert res.stderr.strip() == f"hcsp: error: {message}"
    assert res.stdout == ""


def test_missing_backend_is_one_sentence(monkeypatch: pytest.MonkeyPatch) -> None:
    real = recording.importlib.import_module

    def no_ompl(name: str):
        if name == "hcsp.domains.manipulation.ompl_backend":
            raise ModuleNotFoundError("No module named 'ompl'")
        return real(name)

    monkeypatch.setattr(recording.importlib, "import_module", no_ompl)
    with pytest.raises(recording.BackendUnavailable,
                       match=r"^the pick_place case cannot run: No module named 'ompl'; "
                       r"--pick-repeats 0 skips that case$"):
        run_record_bench(RecordBenchConfig(gate_iterations=10, repeats=1, pick_repeats=1))
