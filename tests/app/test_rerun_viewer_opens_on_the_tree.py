"""A recording opened in Rerun's own web viewer shows the trajectory tree at once (issue 27).

``rerun --serve-web run.rrd`` serves the viewer and the file; headless chromium opens it
with the WebGL renderer (software rasterizer here). The blueprint the recorder sends
selects the ``iteration`` timeline with its cursor following the newest data, so the
trajectory-tree view (the right column's upper view) draws the whole tree: its node
labels are in the recorder's colours — green for reached nodes, red for failed ones —
which nothing else in the viewer uses. The test counts those pixels in the view's part
of the window; on the ``solution_time`` timeline (the viewer's pick without a
blueprint), that part is empty.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pytest

from tests.app import browser as b
from tests.cli_runner import REPO, run_hcsp

if TYPE_CHECKING:
    from playwright.sync_api import Page

pytestmark = pytest.mark.slow

WINDOW = {"width": 1600, "height": 1000}


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _serve(path: Path, log: Path) -> tuple[subprocess.Popen, str]:
    """Start ``rerun --serve-web path``; the viewer's URL once it is hosted."""
    rerun = Path(sys.executable).with_name("rerun")
    grpc, web = _free_port(), _free_port()
    out = log.open("w")
    proc = subprocess.Popen(  # its own process group: the `rerun` script runs a binary
        [str(rerun), "--serve-web", str(path), "--port", str(grpc), "--web-viewer-port",
         str(web)], stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
        env={**os.environ, "RERUN_ANALYTICS": "false"})
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if re.search(r"Hosting a web-viewer", log.read_text()):
            url = (f"http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}"
                   "%2Fproxy&renderer=webgl")
            return proc, url
        if proc.poll() is not None:
            break
        time.sleep(0.2)
    _stop(proc)
    raise AssertionError(f"rerun --serve-web did not start: {log.read_text()[-2000:]}")


def _stop(proc: subprocess.Popen) -> None:
    """Kill the server and the viewer binary it started (the whole process group)."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)


def tree_pixels(shot: np.ndarray) -> tuple[int, int]:
    """(green, red) label pixels in the trajectory tree's part of the window: the right
    column (x 47–81 %), above the tabs (y 5–50 %)."""
    h, w = shot.shape[:2]
    view = shot[int(0.05 * h):int(0.50 * h), int(0.47 * w):int(0.81 * w)].astype(int)
    r, g, bl = view[..., 0], view[..., 1], view[..., 2]
    green = (g > r + 50) & (g > bl + 30)
    red = (r > g + 80) & (r > bl + 80)
    return int(green.sum()), int(red.sum())


def test_a_recording_opens_on_the_whole_tree(page: Page, tmp_path: Path) -> None:
    run = tmp_path / "pick.rrd"
    proc = run_hcsp("plan", REPO / "scenes" / "pick_and_place.yaml", "--seed", "6",
                    "--record", run)
    assert proc.returncode == 0, proc.stderr
    server, url = _serve(run, tmp_path / "rerun.log")
    try:
        page.set_viewport_size(WINDOW)  # type: ignore[arg-type]
        page.goto(url)
        deadline, counts, shot = time.monotonic() + 90, (0, 0), None
        while time.monotonic() < deadline:  # the wasm viewer loads, then draws the data
            page.wait_for_timeout(2000)
            shot = b.screenshot(page, "rerun_web_viewer", timeout_s=60)  # a wasm app
            counts = tree_pixels(shot)
            if counts[0] > 300 and counts[1] > 20:
                break
        green, red = counts
        assert green > 300, f"the tree view shows no reached nodes ({green} green pixels)"
        assert red > 20, f"the tree view shows no failed nodes ({red} red pixels)"
    finally:
        _stop(server)
