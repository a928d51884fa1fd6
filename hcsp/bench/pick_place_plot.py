"""PNG figure of the pick and place benchmark (thesis Figs. 5.6 and 5.7).

Takes the plain data :func:`hcsp.bench.pick_place.run_pick_place` returns.
Imports matplotlib (Agg backend, through :mod:`hcsp.bench.plot`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hcsp.bench.plot import COLORS, bar_label, plain_log, plt, strip_plot


def _log_err(s: dict[str, float]) -> list[list[float]]:
    """± std as errorbar ``yerr``, the lower arm clipped to stay above 0 (log axis)."""
    mean, std = s["mean_iterations"], s["std_iterations"]
    return [[min(std, 0.95 * mean)], [std]]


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
        color = COLORS[k % len(COLORS)]
        budgets = [b for b, _ in s["success_by_budget"]]
        rates = [r for _, r in s["success_by_budget"]]
        ax_rate.step(budgets, rates, where="post", color=color,
                     label=f"{name} ({s['solved']}/{s['n']} solved)")

        unsolved = [not x for x in s["trials"]["solved"]]
        strip_plot(ax_it, k, s["iterations"], color, unsolved=unsolved)
        ax_it.errorbar(k + 0.33, s["mean_iterations"], yerr=_log_err(s), fmt="o",
                       color=color, capsize=4, label="ours: mean ± std" if k == 0 else None)
        bar_label(ax_it, k + 0.33, s["mean_iterations"])
        if name in thesis:
            t = thesis[name]
            ax_it.errorbar(k - 0.33, t["mean_iterations"], yerr=_log_err(t), fmt="o",
                           mfc="white", color=color, capsize=4, ls="none",
                           label="thesis: mean ± std" if k == 0 else None)
            bar_label(ax_it, k - 0.33, t["mean_iterations"])

        strip_plot(ax_t, k, s["trials"]["planning_time_s"], color, unsolved=unsolved)
        bar_label(ax_t, k + 0.33, s["planning_time_s"]["median"])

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
    plain_log(ax_it)
    ax_it.set_ylabel("iterations per trial")
    ax_it.set_title("Iterations per trial, Fig. 5.7 (unsolved = budget + 1)", fontsize=11)
    ax_it.grid(True, axis="y", alpha=0.3)
    handles, labels = ax_it.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    ax_it.legend(unique.values(), unique.keys(), loc="upper right", fontsize=8)

    ax_t.set_xticks(range(len(names)), names)
    ax_t.set_xlim(-0.5, len(names) - 0.3)
    plain_log(ax_t)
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
