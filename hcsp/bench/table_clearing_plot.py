"""PNG figure of the table-clearing benchmark (thesis §4.3).

Takes the plain data :func:`hcsp.bench.table_clearing.run_table_clearing`
returns. Imports matplotlib (Agg backend, through :mod:`hcsp.bench.plot`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from hcsp.bench.plot import COLORS, bar_label, plain_log, plt, strip_plot


def plot_table_clearing(data: dict[str, Any], path: str | Path, *, dpi: int = 120) -> Path:
    """Three panels; returns the written path.

    Left: share of trials solved within a planning time, per layout. Middle:
    planning time per trial (s, log y; unsolved trials as red crosses at the
    time they stopped). Right: glass moves in each solved trial's solution
    (dots, jittered) against the number of glasses in the plate's way (the
    dashed bar), and how many of the moves moved such a glass (diamonds).
    """
    keys = list(data["variants"])
    fig, (ax_rate, ax_t, ax_m) = plt.subplots(1, 3, figsize=(15, 4.6),
                                               gridspec_kw={"width_ratios": [1.2, 1, 1]})
    limit = data["time_limit_s"]
    for k, key in enumerate(keys):
        v = data["variants"][key]
        color = COLORS[k % len(COLORS)]
        col = v["trials"]
        times = np.asarray(col["planning_time_s"], dtype=float)
        solved = np.asarray(col["solved"], dtype=bool)
        grid = np.sort(times[solved])
        rates = np.arange(1, len(grid) + 1) / len(times)
        ax_rate.step(np.concatenate([[0.0], grid, [limit]]),
                     np.concatenate([[0.0], rates, [rates[-1] if len(rates) else 0.0]]),
                     where="post", color=color,
                     label=f"{v['blocking']} blocking ({v['solved']}/{v['n']} solved)")

        strip_plot(ax_t, k, list(times), color, unsolved=list(~solved))
        bar_label(ax_t, k + 0.33, v["planning_time_s"]["median"])

        rng = np.random.default_rng(k)  # fixed jitter: the same figure for the same data
        moves = np.asarray(col["moves"], dtype=float)[solved]
        blocking = np.asarray(col["blocking_moves"], dtype=float)[solved]
        x = k + rng.uniform(-0.18, 0.18, size=len(moves))
        ax_m.scatter(x, moves, s=22, color=color, alpha=0.7, zorder=3,
                     label="glass moves" if k == 0 else None)
        ax_m.scatter(x + 0.02, blocking, s=26, marker="D", facecolor="white", edgecolor=color,
                     zorder=4, label="of them, glasses in the way" if k == 0 else None)
        ax_m.hlines(v["blocking"], k - 0.35, k + 0.35, colors="black", linestyles="dashed",
                    label="glasses in the plate's way" if k == 0 else None)

    ax_rate.set_xscale("symlog", linthresh=1.0)
    ax_rate.set_xlim(0.0, limit)
    ax_rate.set_ylim(0.0, 1.02)
    ax_rate.set_xlabel("planning time (s)")
    ax_rate.set_ylabel("share of trials solved")
    ax_rate.set_title(f"Solved within a planning time ({data['trials']} trials each)",
                      fontsize=11)
    ax_rate.grid(True, which="both", alpha=0.3)
    ax_rate.legend(loc="lower right", fontsize=9)

    labels = [f"{data['variants'][key]['blocking']} blocking" for key in keys]
    ax_t.set_xticks(range(len(keys)), labels)
    ax_t.set_xlim(-0.5, len(keys) - 0.3)
    plain_log(ax_t)
    ax_t.set_ylabel("planning time per trial (s)")
    ax_t.set_title("Planning time per trial (median labelled)", fontsize=11)
    ax_t.grid(True, axis="y", which="both", alpha=0.3)

    ax_m.set_xticks(range(len(keys)), labels)
    ax_m.set_xlim(-0.6, len(keys) - 0.4)
    ax_m.set_ylim(-0.4, max(5, ax_m.get_ylim()[1]))
    ax_m.set_ylabel("glass moves in the solution")
    ax_m.set_title("Repetitions: glass moves before the slide", fontsize=11)
    ax_m.grid(True, axis="y", alpha=0.3)
    ax_m.legend(loc="upper left", fontsize=8)

    fig.suptitle(f"Table clearing (thesis §4.3): {data['strategy']}, budget "
                 f"{data['budget']:,} iterations, time limit {limit:g} s, seed {data['seed']}",
                 fontsize=11)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
