"""PNG figure of the interleaving benchmark (thesis Fig. 6.3).

Takes the plain data :func:`hcsp.bench.interleave.run_interleave` returns.
Imports matplotlib (Agg backend, through :mod:`hcsp.bench.plot`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hcsp.bench.plot import COLORS, bar_label, plt


def plot_interleave(data: dict[str, Any], path: str | Path, *, dpi: int = 120) -> Path:
    """Two panels; returns the written path.

    Left (Fig. 6.3): per traversal policy the distribution of execution time
    after planning (s) over the solved trials: a violin, every trial as a dot,
    the mean (labelled) and the median. Right: how often dynamic b took each
    value (rounded to 0.1) over all decisions of all trials, when it ran.
    """
    names = list(data["strategies"])
    dynamic = data["strategies"].get("dynamic")
    fig, axes = plt.subplots(1, 2 if dynamic else 1, figsize=(12 if dynamic else 7.5, 4.6),
                             gridspec_kw={"width_ratios": [1.6, 1]} if dynamic else None,
                             squeeze=False)
    ax = axes[0][0]
    for k, name in enumerate(names):
        s = data["strategies"][name]
        color = COLORS[k % len(COLORS)]
        values = np.asarray(s["samples"], dtype=float)
        if len(values) == 0:
            continue
        if len(values) > 1 and np.ptp(values) > 0:
            parts = ax.violinplot([values], positions=[k], widths=0.7, showextrema=False)
            for body in parts["bodies"]:
                body.set_facecolor(color)
                body.set_alpha(0.25)
        rng = np.random.default_rng(k)  # fixed jitter: the same figure for the same data
        ax.scatter(k + rng.uniform(-0.12, 0.12, len(values)), values, s=14, color=color,
                   alpha=0.75, zorder=3)
        ax.plot([k - 0.25, k + 0.25], [s["median"]] * 2, color="black", lw=1.2,
                label="median" if k == 0 else None)
        ax.plot(k + 0.33, s["mean"], "D", color=color, label="mean" if k == 0 else None)
        bar_label(ax, k + 0.33, s["mean"])
    ax.set_xticks(range(len(names)),
                  [f"{n}\n(b = {data['strategies'][n]['b']})" for n in names])
    ax.set_xlim(-0.7, len(names) - 0.3)
    ax.set_ylabel("execution time after planning (s)")
    solved = data["trials"] - data["unsolved"]
    ax.set_title(f"Execution time after planning, Fig. 6.3 ({solved} solved trials)",
                 fontsize=11)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    if dynamic:
        ax_b = axes[0][1]
        counts = dynamic["b_observed"]["counts"]
        keys = list(counts)
        total = max(sum(counts.values()), 1)
        ax_b.bar(range(len(keys)), [counts[k] / total for k in keys], color=COLORS[2])
        ax_b.set_xticks(range(len(keys)), keys)
        ax_b.set_xlabel("dynamic b (average branching factor, rounded to 0.1)")
        ax_b.set_ylabel("share of decisions")
        ax_b.set_title(f"Dynamic b over {dynamic['b_observed']['decisions']:,} decisions "
                       "(thesis: 1 to 1.3, mode 1.1)", fontsize=10)
        ax_b.grid(True, axis="y", alpha=0.3)
    fig.suptitle(f"Interleaved planning and execution (thesis §6.2): {data['trials']} trials, "
                 f"{data['strategy']}, seed {data['seed']}, iteration time "
                 f"{data['iteration_time'].split(':')[0]}"
                 + ("" if data["iteration_time_s"] is None
                    else f" {data['iteration_time_s']:g} s"), fontsize=11)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
