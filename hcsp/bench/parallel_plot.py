"""PNG figure of the parallel-search benchmark (thesis §7.1.1).

Takes the plain data :func:`hcsp.bench.parallel.run_parallel_bench` returns.
Imports matplotlib (Agg backend, through :mod:`hcsp.bench.plot`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hcsp.bench.plot import COLORS, plt


def plot_parallel(data: dict[str, Any], path: str | Path, *, dpi: int = 120) -> Path:
    """Three panels; returns the written path.

    Left: wall time to a solution per trial (s, log y; dots, the median as a
    bar) per backend and worker count, the in-process planner first. Middle:
    speed-up of the median wall time over the same backend's 1 worker, and
    right: of expansions per second, each against the linear ideal (dashed).
    """
    fig, (ax_t, ax_w, ax_e) = plt.subplots(1, 3, figsize=(15, 4.6),
                                           gridspec_kw={"width_ratios": [1.4, 1, 1]})
    labels: list[str] = []
    columns: list[tuple[list[float], list[bool], str]] = []
    if data.get("inprocess"):
        t = data["inprocess"]["trials"]
        labels.append("in-process")
        columns.append((t["wall_s"], t["solved"], "0.4"))
    for b, (name, per) in enumerate(data["backends"].items()):
        for n, s in per.items():
            labels.append(f"{name}\n{n} worker{'s' if n != '1' else ''}")
            columns.append((s["trials"]["wall_s"], s["trials"]["solved"],
                            COLORS[b % len(COLORS)]))
    rng = np.random.default_rng(0)  # fixed jitter: the same figure for the same data
    for x, (walls, solved, color) in enumerate(columns):
        w = np.asarray(walls, dtype=float)
        ok = np.asarray(solved, dtype=bool)
        jitter = x + rng.uniform(-0.15, 0.15, size=len(w))
        ax_t.scatter(jitter[ok], w[ok], s=14, color=color, alpha=0.8)
        ax_t.scatter(jitter[~ok], w[~ok], s=30, color="tab:red", marker="x")
        med = float(np.median(w))
        ax_t.hlines(med, x - 0.3, x + 0.3, color=color, lw=2.5)
        ax_t.annotate(f"{med:.1f} s", (x + 0.32, med), fontsize=8, va="center")
    ax_t.set_xticks(range(len(labels)), labels, fontsize=8)
    ax_t.set_yscale("log")
    ax_t.set_ylabel("wall time to a solution (s)")
    mode = ("one tree per worker" if data.get("trees") else
            "pipelined" if data.get("pipeline") else "one shared tree")
    if data.get("defer_shortening"):
        mode = "pipelined, shortening deferred" if data.get("pipeline") else "shortening deferred"
    ax_t.set_title(f"{Path(data['scene']).name}: {data['trials']} trials, {data['strategy']}, "
                   f"{mode}")
    for ax, key, title in ((ax_w, "speedup_wall", "speed-up, median wall time to a solution"),
                           (ax_e, "speedup_expansions_per_s", "speed-up, expansions per second")):
        top = 1
        for b, (name, per) in enumerate(data["backends"].items()):
            ns = [int(n) for n in per if key in per[n]]
            if not ns:
                continue
            ys = [per[str(n)][key] for n in ns]
            ax.plot(ns, ys, "o-", color=COLORS[b % len(COLORS)], label=name)
            for n, y in zip(ns, ys, strict=True):
                ax.annotate(f"{y:.2f}×", (n, y), xytext=(4, -10 - 10 * b),  # one line each
                            textcoords="offset points", fontsize=8,
                            color=COLORS[b % len(COLORS)])
            top = max(top, *ns)
        ax.plot([1, top], [1, top], "--", color="0.6", label="linear")
        ax.set_xlabel("workers")
        ax.set_xticks(range(1, top + 1))
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=8, loc="upper left")
    load = data.get("load_before", [0, 0, 0])
    fig.suptitle(f"Parallel search (§7.1.1) on {data['cpu_count']} cores; load average "
                 f"{load[0]:.2f} before, {data.get('load_after', [0])[0]:.2f} after", fontsize=10)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
