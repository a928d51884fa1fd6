"""``hcsp plan --record`` and ``hcsp replay``: the real command line, real files."""

from __future__ import annotations

import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hcsp.record.rrd_file import HEADER_BYTES, MESSAGE_HEADER_BYTES
from tests.cli_runner import REPO, run_hcsp

GATES = REPO / "scenes" / "gates_3.yaml"


def _payload_at(data: bytes, byte: int) -> int:
    """Where the payload of the Rerun message holding ``byte`` of an .rrd file starts.

    Rerun files carry no checksums: garbage in the middle of a payload can decode
    to other numbers, which in the tree's data only ``hcsp replay --check``
    (re-planning, compared node for node) notices; garbage over a message's
    framing is what a reader can always tell."""
    pos = HEADER_BYTES
    while True:
        _, length = struct.unpack_from("<QQ", data, pos)
        end = pos + MESSAGE_HEADER_BYTES + length
        if end > byte:
            return pos + MESSAGE_HEADER_BYTES
        pos = end


def _one_line_error(proc: subprocess.CompletedProcess[str], *fragments: str) -> None:
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


@pytest.fixture(scope="module")
def gate_run(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "gates.rrd"
    proc = run_hcsp("plan", GATES, "--seed", "3", "--budget", "400", "--keep-going",
                    "--record", path)
    assert proc.returncode == 0, proc.stderr
    assert f"recorded {path}" in proc.stdout
    return path


def test_replay_summarises_and_checks(gate_run: Path) -> None:
    proc = run_hcsp("replay", gate_run)
    assert proc.returncode == 0, proc.stderr
    assert "iterations  400, stopped: budget" in proc.stdout
    assert re.search(r"nodes\s+401 \(400 edges: \d+ succeeded, \d+ failed\)", proc.stdout)
    assert "incomplete" not in proc.stdout
    check = run_hcsp("replay", gate_run, "--check")
    assert check.returncode == 0, check.stdout + check.stderr
    assert "identical: re-planned 400 iterations (seed 3), all 401 nodes match" in check.stdout


def test_check_with_another_seed_names_the_first_difference(gate_run: Path) -> None:
    proc = run_hcsp("replay", gate_run, "--check", "--seed", "2")
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert re.search(r"DIFFERENT \(re-planned with seed 2\): node \d+ differs in its", proc.stdout)


def test_to_gives_the_tree_at_an_iteration(gate_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "at.json"
    proc = run_hcsp("replay", gate_run, "--to", "25", "--json", out)
    assert proc.returncode == 0, proc.stderr
    assert "at          iteration 25 of 400" in proc.stdout
    import json

    data = json.loads(out.read_text())
    assert data["iteration"] == 25 and data["nodes"] == 26


def test_rerun_verifies_the_file(gate_run: Path) -> None:
    rerun = Path(sys.executable).with_name("rerun")
    assert rerun.exists(), "rerun-sdk installs the rerun CLI next to python"
    env = {**os.environ, "RERUN_ANALYTICS": "false"}
    proc = subprocess.run([str(rerun), "rrd", "verify", str(gate_run)], capture_output=True,
                          text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.parametrize("fraction", [0.35, 0.6, 0.97])
def test_truncated_file_replays_its_complete_iterations(gate_run: Path, tmp_path: Path,
                                                        fraction: float) -> None:
    data = gate_run.read_bytes()
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(data[: int(len(data) * fraction)])
    proc = run_hcsp("replay", cut)
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("incomplete")]
    assert len(lines) == 1
    assert "the file is truncated" in lines[0]
    assert re.search(r"replays up to iteration \d+, its last complete one", lines[0])
    check = run_hcsp("replay", cut, "--check")
    _one_line_error(check, "cannot verify an incomplete recording")



@pytest.mark.slow
def test_killed_run_replays_up_to_nearly_the_kill(tmp_path: Path) -> None:
    path = tmp_path / "killed.rrd"
    proc = subprocess.Popen(
        [sys.executable, "-m", "hcsp", "plan", str(REPO / "scenes" / "gates_8.yaml"),
         "--strategy", "random", "--budget", "100000000", "--keep-going", "--record",
         str(path)],
        cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )
    deadline = time.time() + 60
    while time.time() < deadline and (not path.exists() or path.stat().st_size < 400_000):
        time.sleep(0.1)
    time.sleep(0.6)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    replay = run_hcsp("replay", path)
    assert replay.returncode == 0, replay.stderr
    m = re.search(r"the run did not finish recording \(killed or crashed\); it replays up to "
                  r"iteration (\d+)", replay.stdout)
    assert m, replay.stdout
    assert int(m.group(1)) > 1000
    nodes = int(re.search(r"nodes\s+(\d+)", replay.stdout).group(1))
    assert nodes == int(m.group(1)) + 1
    _one_line_error(run_hcsp("replay", path, "--check"), "cannot verify an incomplete")


@pytest.mark.slow
def test_bad_files_give_one_line(tmp_path: Path, gate_run: Path) -> None:
    import rerun as rr

    foreign = tmp_path / "foreign.rrd"
    rec = rr.RecordingStream("some_other_program")
    rec.save(str(foreign))
    rec.log("points", rr.Points3D([[0.0, 0.0, 0.0]]))
    rec.flush()
    rec.disconnect()
    _one_line_error(run_hcsp("replay", foreign), "not an hcsp planning run")

    other = tmp_path / "old.rrd"
    data = bytearray(gate_run.read_bytes())
    data[5] = 40  # the header's minor version: a file of Rerun 0.40
    other.write_bytes(bytes(data))
    _one_line_error(run_hcsp("replay", other), "written by Rerun 0.40.0", "rrd migrate")

    corrupt = tmp_path / "corrupt.rrd"
    data = bytearray(gate_run.read_bytes())
    start = _payload_at(data, len(data) // 2)  # garbage over the framing of a middle message
    data[start: start + 64] = bytes(range(64))
    corrupt.write_bytes(bytes(data))
    _one_line_error(run_hcsp("replay", corrupt), "corrupt")
    data = bytearray(gate_run.read_bytes())
    data[start - MESSAGE_HEADER_BYTES: start] = bytes(range(16))  # and over its header
    corrupt.write_bytes(bytes(data))
    _one_line_error(run_hcsp("replay", corrupt), "corrupt Rerun file: bad message header")

    png = tmp_path / "picture.rrd"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(200))
    _one_line_error(run_hcsp("replay", png), "not a Rerun .rrd file")
    empty = tmp_path / "empty.rrd"
    empty.write_bytes(b"")
    _one_line_error(run_hcsp("replay", empty), "not a Rerun .rrd file (empty)")
    _one_line_error(run_hcsp("replay", tmp_path / "missing.rrd"), "file not found")
    _one_line_error(run_hcsp("replay", gate_run, "--seed", "2"), "--seed only applies")


def test_record_into_a_missing_folder_is_a_clear_error(tmp_path: Path) -> None:
    proc = run_hcsp("plan", GATES, "--record", tmp_path / "nope" / "x.rrd")
    _one_line_error(proc, "cannot write a recording there")


def test_check_notices_an_edited_embedded_scene(gate_run: Path, tmp_path: Path) -> None:
    """The re-run uses the scene embedded in the file, not the file on disk."""
    moved = tmp_path / "scenes"
    moved.mkdir()
    copy = moved / "gates_3.yaml"
    shutil.copy(GATES, copy)
    path = tmp_path / "copy.rrd"
    assert run_hcsp("plan", copy, "--budget", "50", "--keep-going", "--record", path)\
        .returncode == 0
    copy.write_text(copy.read_text().replace("walls: 3", "walls: 5"))
    check = run_hcsp("replay", path, "--check")
    assert check.returncode == 0, check.stdout + check.stderr
