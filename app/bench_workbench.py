"""``hcsp bench workbench``: how the live view keeps up, measured in headless chromium.

An in-process :class:`~hcsp_app.workbench.Workbench` is opened in Debian's chromium
(playwright, software WebGL) and measured where a user would feel it:

* **Step latency**: on ``gates_8`` with openings of a millionth of each wall (nothing ever
  solves, so every Step advances; strategy ``normalized``) and one iteration per Step, the
  time from a click on *Step* to the new ``Iteration:`` text in the page
  (``performance.now()`` in the page, :func:`hcsp_app.page_probe.click_latency`),
  ``clicks`` times;
* **status updates per second**: on the same scene, running, while the tree grows past
  ``nodes`` nodes, the distinct ``Updates:`` values the page shows in ``sample_s``
  seconds (:func:`hcsp_app.page_probe.sample_changes`);
* **drawn-tree lag** (server side): just before every redraw of the tree layers, how long
  ago the planner's tree had as many nodes as the page then showed (its size polled every
  2 ms): the oldest the drawn tree gets; over the same window at ``nodes`` and again once
  the tree passes ``big_nodes``;
* the planner's nodes per second over each window (what the drawing costs it).

Nothing here prints; the CLI (:func:`register`) shows the figures and writes JSON and PNG.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import threading
import time
from bisect import bisect_left
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from typing import Any

SCENES = Path(__file__).resolve().parents[1] / "scenes"
#: the targets of the acceptance (issue: the live view keeps up)
TARGETS = {"step_latency_median_ms": 50.0, "status_updates_per_s": 30.0,
           "tree_lag_ms_at_nodes": 200.0, "tree_lag_ms_at_big_nodes": 1000.0}


@dataclass
class TreeTimeline:
    """The planner tree's size over time, and when each tree redraw went out."""

    sizes: list[tuple[float, int]] = field(default_factory=list)
    draws: list[tuple[float, int]] = field(default_factory=list)

    def lag_ms(self, since: float, until: float) -> list[float]:
        """How far behind the drawn tree is just before each redraw in ``[since, until]``:
        the redraw's time minus the first time the planner's tree had as many nodes as the
        redraw before it showed (ms): the oldest the tree on the page gets."""
        times = [t for t, _ in self.sizes]
        counts = [n for _, n in self.sizes]
        out = []
        for (_, shown), (t, _) in pairwise(self.draws):
            if not since <= t <= until:
                continue
            i = bisect_left(counts, shown)
            if i < len(times):
                out.append(max(0.0, (t - times[i]) * 1e3))
        return out


def never_solving_scene(folder: Path) -> Path:
    """``gates_8`` whose openings are a millionth of each wall: every move fails."""
    import yaml

    data = yaml.safe_load((SCENES / "gates_8.yaml").read_text())
    data["name"] = "gates_8_closed"
    data["domain"]["params"]["gate_fraction"] = 0.000001
    data["defaults"].update(strategy="normalized", budget=10_000_000)
    path = folder / "gates_8_closed.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _open(page: Any, url: str) -> None:
    from hcsp_app.page_probe import settle

    page.goto(url)
    page.wait_for_function("() => /Iteration:\\s*\\d+/.test(document.body.textContent)",
                           timeout=60_000, polling=50)
    page.evaluate("""() => document.querySelectorAll(
        '.mantine-Notification-root .mantine-Notification-closeButton').forEach(b => b.click())""")
    settle(page, r"(Updates: \d+)", quiet_ms=400)


def measure_step_latency(page: Any, scene: Path, *, clicks: int) -> list[float]:
    """Step click -> new ``Iteration:`` in the page (ms), one iteration each."""
    from hcsp_app.page_probe import click_latency, settle
    from hcsp_app.workbench import Workbench

    bench = Workbench(scene, host="127.0.0.1", port=0, seed=0)
    try:
        bench.controls.step_iterations.value = 1
        _open(page, bench.url)
        out = []
        for k in range(1, clicks + 1):
            lat = click_latency(page, "Step", r"Iteration: (\d+)", str(k))
            out.append(lat.ms)
            settle(page, r"(Updates: \d+)", quiet_ms=150)
        return out
    finally:
        bench.session.pause()
        bench.close()


def _poll_sizes(tree_len: Any, timeline: TreeTimeline, stop: threading.Event) -> None:
    last = -1
    while not stop.wait(0.002):
        n = tree_len()
        if n != last:
            timeline.sizes.append((time.perf_counter(), n))
            last = n


def measure_growth(page: Any, scene: Path, *, nodes: int, big_nodes: int, sample_s: float,
                   timeout_s: float) -> dict[str, Any]:
    """Status updates per second, drawn-tree lag and planner nodes/s while a never-solving
    tree grows past ``nodes`` and (when reached within ``timeout_s``) ``big_nodes``."""
    from hcsp_app.page_probe import sample_changes
    from hcsp_app.workbench import Workbench

    bench = Workbench(scene, host="127.0.0.1", port=0, seed=0)
    timeline = TreeTimeline()
    update = bench.tree_view.update

    def timed_update(snap: Any, **kwargs: Any) -> bool:
        sent = update(snap, **kwargs)
        if sent:
            timeline.draws.append((time.perf_counter(), len(snap)))
        return sent

    bench.tree_view.update = timed_update  # type: ignore[method-assign]
    stop = threading.Event()
    poller = threading.Thread(target=_poll_sizes, daemon=True, name="tree-size-poll",
                              args=(lambda: len(bench.session.planner.tree), timeline, stop))
    try:
        _open(page, bench.url)
        poller.start()
        bench.session.run()
        out: dict[str, Any] = {}
        for key, target in (("at_nodes", nodes), ("at_big_nodes", big_nodes)):
            deadline = time.monotonic() + timeout_s
            while len(bench.session.planner.tree) < target and time.monotonic() < deadline:
                time.sleep(0.05)
            if len(bench.session.planner.tree) < target:
                out[key] = {"reached": False, "nodes": len(bench.session.planner.tree),
                            "timeout_s": timeout_s}
                continue
            n0, t0 = len(bench.session.planner.tree), time.perf_counter()
            samples = sample_changes(page, r"Updates: (\d+)", sample_s)
            n1, t1 = len(bench.session.planner.tree), time.perf_counter()
            lags = timeline.lag_ms(t0, t1)
            out[key] = {
                "nodes_start": n0, "nodes_end": n1,
                "planner_nodes_per_s": (n1 - n0) / (t1 - t0),
                "status_updates_per_s": samples.rate,
                "tree_redraws": len(lags),
                "tree_lag_ms_median": statistics.median(lags) if lags else None,
                "tree_lag_ms_max": max(lags) if lags else None,
            }
        return out
    finally:
        stop.set()
        bench.session.pause()
        bench.close()


def run_workbench_bench(*, clicks: int, nodes: int, big_nodes: int, sample_s: float,
                        timeout_s: float, progress: Any = None) -> dict[str, Any]:
    """Every measurement of the module docstring, in one headless chromium."""
    from playwright.sync_api import sync_playwright

    from hcsp_app.page_probe import CHROMIUM_ARGS, find_chromium

    chromium = find_chromium()
    if chromium is None:
        raise RuntimeError("chromium is not installed (apt-get install chromium)")
    started = time.perf_counter()
    with sync_playwright() as driver, tempfile.TemporaryDirectory() as tmp:
        scene = never_solving_scene(Path(tmp))
        profile = str(Path(tmp) / "profile")
        context = driver.chromium.launch_persistent_context(
            profile, executable_path=chromium, headless=True, args=list(CHROMIUM_ARGS),
            viewport={"width": 1400, "height": 900})
        try:
            page = context.new_page()
            if progress:
                progress("Step latency")
            steps = measure_step_latency(page, scene, clicks=clicks)
            if progress:
                progress(f"growing a never-solving tree past {nodes:,} and {big_nodes:,} nodes")
            growth = measure_growth(page, scene, nodes=nodes, big_nodes=big_nodes,
                                    sample_s=sample_s, timeout_s=timeout_s)
        finally:
            context.close()
    return {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "platform": platform.platform()},
        "config": {"clicks": clicks, "nodes": nodes, "big_nodes": big_nodes,
                   "sample_s": sample_s, "timeout_s": timeout_s,
                   "viewport": [1400, 900], "webgl": "software (swiftshader)"},
        "targets": TARGETS,
        "step_latency_ms": {"median": statistics.median(steps), "max": max(steps),
                            "all": steps},
        "growth": growth,
        "wall_time_s": time.perf_counter() - started,
    }


def plot_workbench(data: dict[str, Any], path: Path) -> None:
    """Measured vs target, one panel per figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = data["growth"]
    panels = [
        ("Step latency median (ms)", data["step_latency_ms"]["median"],
         TARGETS["step_latency_median_ms"], "≤"),
        (f"status updates/s at {g['at_nodes'].get('nodes_start', 0):,} nodes",
         g["at_nodes"].get("status_updates_per_s"), TARGETS["status_updates_per_s"], "≥"),
        (f"tree lag median (ms) at {g['at_nodes'].get('nodes_start', 0):,}",
         g["at_nodes"].get("tree_lag_ms_median"), TARGETS["tree_lag_ms_at_nodes"], "≤"),
        (f"tree lag median (ms) at {g['at_big_nodes'].get('nodes_start', 0):,}",
         g["at_big_nodes"].get("tree_lag_ms_median"), TARGETS["tree_lag_ms_at_big_nodes"], "≤"),
    ]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 3.2))
    for ax, (title, value, target, sense) in zip(axes, panels, strict=True):
        ok = value is not None and (value <= target if sense == "≤" else value >= target)
        ax.bar([0], [value or 0.0], color="#2ca02c" if ok else "#d62728", width=0.5)
        ax.axhline(target, color="k", ls="--", lw=1, label=f"target {sense} {target:g}")
        ax.set_xticks([])
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# -- the command -------------------------------------------------------------------------

EPILOG = """\
what is measured (in-process workbench, headless chromium, software WebGL, 1400 x 900):
  scene          gates_8 with openings of a millionth of each wall (strategy
                 normalized): nothing ever solves, the tree only grows
  Step latency   one iteration per Step: click -> new 'Iteration:' in the page
                 (timed in the page), --clicks times; median and max
  updates/s      running, once the tree has grown past --nodes: distinct 'Updates:'
                 values the page shows in --sample-s seconds
  tree lag       server side: just before each redraw of the tree layers, how long ago
                 the planner's tree had as many nodes as the page showed (the oldest
                 the drawn tree gets); over the same window,
                 at --nodes and again past --big-nodes (skipped if not reached within
                 --timeout-s)
  nodes/s        the planner's growth over each window (what drawing costs it)
  The exit code is 0 whenever the bench ran: it reports, it does not gate.

needs: playwright (pip install -e '.[test]') and chromium (apt-get install chromium).

example:
  hcsp bench workbench --json docs/figures/workbench_live.json \\
      --plot docs/figures/workbench_live.png
"""


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``hcsp bench workbench`` (entry point group ``hcsp.benchmarks``)."""
    from hcsp.cli import one_line_errors

    p = sub.add_parser(
        "workbench",
        help="how the live view keeps up: Step latency, status updates/s, tree lag",
        description="Measure the web workbench in headless chromium: Step latency, status "
                    "updates per second and drawn-tree lag while a tree grows.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--clicks", type=int, default=20, metavar="N", help="Step clicks timed")
    p.add_argument("--nodes", type=int, default=10_000, metavar="N",
                   help="first measuring window once the tree has N nodes (default 10000)")
    p.add_argument("--big-nodes", type=int, default=100_000, metavar="N",
                   help="second window once it has N nodes (default 100000)")
    p.add_argument("--sample-s", type=float, default=3.0, metavar="S",
                   help="seconds each window samples the page (default 3)")
    p.add_argument("--timeout-s", type=float, default=300.0, metavar="S",
                   help="most seconds to wait for the tree to reach each size (default 300)")
    p.add_argument("--json", metavar="FILE", help="write the figures as JSON")
    p.add_argument("--plot", metavar="FILE.png", help="write a PNG")
    one_line_errors(p)
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from hcsp.cli import UserError
    from hcsp.cli.bench_common import check_output, make_console, write_results

    json_path, plot_path = check_output(args.json, ".json"), check_output(args.plot, ".png")
    try:
        import playwright  # noqa: F401
    except ImportError:
        raise UserError("hcsp bench workbench: playwright is not installed "
                        "(pip install -e '.[test]')") from None
    console = make_console()
    try:
        data = run_workbench_bench(clicks=args.clicks, nodes=args.nodes,
                                   big_nodes=args.big_nodes, sample_s=args.sample_s,
                                   timeout_s=args.timeout_s,
                                   progress=lambda what: console.print(f"measuring {what} ..."))
    except (RuntimeError, AssertionError) as exc:  # no chromium; the page did not answer
        raise UserError(f"hcsp bench workbench: {exc}") from None
    s = data["step_latency_ms"]
    console.print(f"Step latency: median {s['median']:.1f} ms, max {s['max']:.1f} ms "
                  f"({len(s['all'])} clicks; target median ≤ 50 ms)")

    def ms(value: float | None) -> str:
        return "-" if value is None else f"{value:.0f}"

    for key, label in (("at_nodes", "--nodes"), ("at_big_nodes", "--big-nodes")):
        w = data["growth"][key]
        if "nodes_start" not in w:
            console.print(f"{label}: not reached within {w['timeout_s']:g} s ({w['nodes']:,} "
                          f"nodes)")
            continue
        console.print(
            f"{w['nodes_start']:,} → {w['nodes_end']:,} nodes: status "
            f"{w['status_updates_per_s']:.1f} updates/s (target ≥ 30), tree lag median "
            f"{ms(w['tree_lag_ms_median'])} ms, max {ms(w['tree_lag_ms_max'])} ms over "
            f"{w['tree_redraws']} redraws, planner {w['planner_nodes_per_s']:,.0f} nodes/s")
    write_results(data, json_path, plot_path, plot_workbench)
    return 0
