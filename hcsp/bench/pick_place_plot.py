"""PNG figure of the pick and place benchmark (thesis Figs. 5.6 and 5.7).

Takes the plain data :func:`hcsp.bench.pick_place.run_pick_place` returns.
Imports matplotlib (Agg backend, through :mod:`hcsp.bench.plot`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.ticker import FuncFormatter

from hcsp.bench.plot import _COLORS, _label, plt


def _leading(v: float) -> bool:
    """Label minor log ticks 2x and 5x a power of ten only (keeps the axis readable)."""
    if v <= 0:
        return False
    mantissa = v / 10 ** np.floor(np.log10(v))
    return bool(np.isclose(mantissa, 2.0) or np.isclose(mantissa, 5.0))


def _plain_log(ax) -> None:
    """Log y with plain tick labels (1, 2, 5, 10, ...) instead of powers of ten."""
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}" if _leading(v) else ""))


def _log_err(s: dict[str, float]) -> list[list[float]]:
    """± std as errorbar ``yerr``, the lower arm clipped to stay above 0 (log axis)."""
    mean, std = s["mean_iterations"], s["std_iterations"]
    return [[min(std, 0.95 * mean)], [std]]


def _strip(ax, k: int, values: list[float], color: str, *, unsolved: list[bool]) -> None:
    """A box of ``values`` at x = ``k`` with every trial as a jittered dot (x: unsolved)."""
    ax.boxplot([values], positions=[k], widths=0.45, showfliers=False,
               medianprops={"color": "black"}, boxprops={"color": color},
               whiskerprops={"color": color}, capprops={"color": color})
    rng = np.random.default_rng(k)  # fixed jitter: the same figure for the same data
    x = k + rng.uniform(-0.15, 0.15, size=len(values))
    v = np.asarray(values, dtype=float)
    bad = np.asarray(unsolved, dtype=bool)
    ax.scatter(x[~bad], v[~bad], s=14, color=color, alpha=0.6, zorder=3)
    if bad.any():
        ax.scatter(x[bad], v[bad], s=30, marker="x", color="tab:red", zorder=4,
                   label="unsolved")


def plot_pick_place(data: dict[str, Any], path: str | Path, *, dpi: int = 120) -> Path:
    """Three panels; returns the written path.

    Left (Fig. 5.6): success rate vs iteration budget (log x) per strategy.
    Middle (Fig. 5.7): iterations per trial (unsolved = budget + 1) as a box
    with every trial, our mean ± std beside it (filled) and the thesis's
    (hollow), log y (a lower arm reaching 0 is clipped). Right: planning time
    per trial (s, log y).
    """
    names = list(data["strategies"])
    thesis = data.get("thesis", {}).get("strategies", {})
    fig, (ax_rate, ax_it, ax_t) = plt.subplots(1, 3, figsize=(15, 4.6),
                                                gridspec_kw={"width_ratios": [1.25, 1, 1]})
    for k, name in enumerate(names):
        s = data["strategies"][name]
        color = _COLORS[k % len(_COLORS)]
        budgets = [b for b, _ in s["success_by_budget"]]
        rates = [r for _, r in s["success_by_budget"]]
        ax_rate.step(budgets, rates, where="post", color=color,
                     label=f"{name} ({s['solved']}/{s['n']} solved)")

        unsolved = [not x for x in s["trials"]["solved"]]
        _strip(ax_it, k, s["iterations"], color, unsolved=unsolved)
        ax_it.errorbar(k + 0.33, s["mean_iterations"], yerr=_log_err(s), fmt="o",
                       color=color, capsize=4, label="ours: mean ± std" if k == 0 else None)
        _label(ax_it, k + 0.33, s["mean_iterations"])
        if name in thesis:
            t = thesis[name]
            ax_it.errorbar(k - 0.33, t["mean_iterations"], yerr=_log_err(t), fmt="o",
                           mfc="white", color=color, capsize=4, ls="none",
                           label="thesis: mean ± std" if k == 0 else None)
            _label(ax_it, k - 0.33, t["mean_iterations"])

        _strip(ax_t, k, s["trials"]["planning_time_s"], color, unsolved=unsolved)
        _label(ax_t, k + 0.33, s["planning_time_s"]["median"])

    ax_rate.set_xscale("log")
    ax_rate.set_xlim(1, data["budget"])
    ax_rate.set_ylim(0.0, 1.02)
    ax_rate.set_xlabel("iteration budget")
    ax_rate.set_ylabel("success rate")
    ax_rate.set_title(f"Success rate vs budget, Fig. 5.6 ({data['trials']} trials)", fontsize=11)
    ax_rate.grid(True, which="both", alpha=0.3)
    ax_rate.legend(loc="lower right")

    ax_it.set_xticks(range(len(names)), names)
    ax_it.set_xlim(-0.7, len(names) - 0.3)
    _plain_log(ax_it)
    ax_it.set_ylabel("iterations per trial")
    ax_it.set_title("Iterations per trial, Fig. 5.7 (unsolved = budget + 1)", fontsize=11)
    ax_it.grid(True, axis="y", alpha=0.3)
    handles, labels = ax_it.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    ax_it.legend(unique.values(), unique.keys(), loc="upper right", fontsize=8)

    ax_t.set_xticks(range(len(names)), names)
    ax_t.set_xlim(-0.5, len(names) - 0.3)
    _plain_log(ax_t)
    ax_t.set_ylabel("planning time per trial (s)")
    ax_t.set_title("Planning time per trial (median labelled)", fontsize=11)
    ax_t.grid(True, axis="y", which="both", alpha=0.3)

    fig.suptitle(f"Pick and place (thesis §5.4): budget {data['budget']:,} iterations, "
                 f"time limit {data['time_limit_s']:g} s, seed {data['seed']}", fontsize=11)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
