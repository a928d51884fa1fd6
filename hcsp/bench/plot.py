"""PNG figures of benchmark results (matplotlib, Agg backend; no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter

from hcsp.bench.gates import GatesResult
from hcsp.bench.scaling import ScalingResult

COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def bar_label(ax, x: float, value: float) -> None:
    """The bar's mean, boxed so its error bar doesn't strike through it."""
    ax.annotate(f"{value:.1f}", (x, value), ha="center", va="bottom", fontsize=8,
                xytext=(0, 3), textcoords="offset points",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.85})


def _leading(v: float) -> bool:
    """Label minor log ticks 2x and 5x a power of ten only (keeps the axis readable)."""
    if v <= 0:
        return False
    mantissa = v / 10 ** np.floor(np.log10(v))
    return bool(np.isclose(mantissa, 2.0) or np.isclose(mantissa, 5.0))


def plain_log(ax) -> None:
    """Log y with plain tick labels (1, 2, 5, 10, ...) instead of powers of ten."""
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}" if _leading(v) else ""))


def strip_plot(ax, k: int, values: list[float], color: str, *, unsolved: list[bool]) -> None:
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


def plot_gates(result: GatesResult, path: str | Path, *, dpi: int = 120) -> Path:
    """Two panels like thesis Figs. 5.3 and 5.4; returns the written path.

    Left: success rate vs iteration budget (log x) per strategy. Right: mean
    iterations per trial ± one standard deviation per strategy, with the
    thesis's values (hatched) beside ours where the thesis reports them.
    """
    cfg = result.config
    fig, (ax_rate, ax_bar) = plt.subplots(1, 2, figsize=(11, 4.2))
    for k, (name, r) in enumerate(result.strategies.items()):
        budgets = [b for b, _ in r.success_by_budget]
        rates = [rate for _, rate in r.success_by_budget]
        ax_rate.step(budgets, rates, where="post", color=COLORS[k % len(COLORS)], label=name)
    ax_rate.set_xscale("log")
    ax_rate.set_ylim(0.0, 1.02)
    ax_rate.set_xlabel("iteration budget")
    ax_rate.set_ylabel("success rate")
    ax_rate.set_title(f"Success rate vs budget ({cfg.walls} walls, {cfg.worlds} worlds)")
    ax_rate.grid(True, which="both", alpha=0.3)
    ax_rate.legend(loc="lower right")

    thesis = result.thesis.get("strategies", {}) if result.thesis else {}
    names = list(result.strategies)
    width = 0.38 if thesis else 0.6
    for k, name in enumerate(names):
        s = result.strategies[name].summary
        color = COLORS[k % len(COLORS)]
        x = k - width / 2 if thesis else k
        ax_bar.bar(x, s.mean, width, yerr=s.std, capsize=4, color=color,
                   label="ours" if k == 0 else None)
        bar_label(ax_bar, x, s.mean)
        if name in thesis:
            t = thesis[name]
            xt = k + width / 2
            ax_bar.bar(xt, t["mean_iterations"], width, yerr=t["std_iterations"], capsize=4,
                       color=color, alpha=0.45, hatch="//", edgecolor="black",
                       label="thesis" if k == 0 else None)
            bar_label(ax_bar, xt, t["mean_iterations"])
    ax_bar.set_xticks(range(len(names)), names)
    ax_bar.set_ylim(bottom=0.0)
    ax_bar.set_ylabel("iterations per trial (mean ± std)")
    ax_bar.set_title("Iterations per trial (unsolved = budget + 1)")
    if thesis:
        ax_bar.legend(loc="upper left")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def plot_scaling(result: ScalingResult, path: str | Path, *, dpi: int = 120) -> Path:
    """MCTS select + observe µs per iteration vs tree size (log x), stacked."""
    sizes = [p.size for p in result.points]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(sizes, [p.us_per_iteration for p in result.points], "o-", label="select + observe")
    ax.plot(sizes, [p.select_us for p in result.points], "s--", label="select")
    ax.plot(sizes, [p.observe_us for p in result.points], "^--", label="observe")
    ax.axhline(3 * result.points[0].us_per_iteration, color="gray", ls=":",
               label="3 × smallest (target)")
    ax.set_xscale("log")
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("tree size (nodes)")
    ax.set_ylabel("µs per iteration")
    ax.set_title(f"MCTS policy cost per iteration (ratio {result.ratio:.2f})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
