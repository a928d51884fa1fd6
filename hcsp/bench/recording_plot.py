"""The PNG figure of ``hcsp bench record`` (matplotlib, Agg backend; no display needed)."""

from __future__ import annotations

import statistics
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

from hcsp.bench.recording import STRATEGY, TARGET_OVERHEAD, RecordBenchResult


def plot_record_overhead(result: RecordBenchResult, path: str | Path, *,
                         dpi: int = 120) -> Path:
    """A PNG bar chart: baseline vs recorded median wall time per case, overhead annotated.

    Each case gets its own panel (their times differ by orders of magnitude);
    the bars are the medians, the ticks on them the minima. Returns the path.
    """
    cases = list(result.cases.values())
    fig, axes = plt.subplots(1, max(1, len(cases)), figsize=(4.2 * max(1, len(cases)), 4.0),
                             squeeze=False)
    for ax, case in zip(axes[0], cases, strict=False):
        medians = [statistics.median(case.baseline_s), statistics.median(case.recorded_s)]
        mins = [min(case.baseline_s), min(case.recorded_s)]
        bars = ax.bar([0, 1], medians, width=0.6, color=["tab:blue", "tab:orange"])
        ax.scatter([0, 1], mins, marker="_", s=400, color="black", zorder=3, label="min")
        for bar, value in zip(bars, medians, strict=True):
            ax.annotate(f"{value:.3g} s", (bar.get_x() + bar.get_width() / 2, value),
                        ha="center", va="bottom", fontsize=8, xytext=(0, 3),
                        textcoords="offset points")
        verdict = "≤" if case.passed else ">"
        ax.set_title(f"{case.name}: {case.iterations:,} it, {case.nodes:,} nodes\n"
                     f"overhead {100 * case.overhead:+.1f} % (min-based "
                     f"{100 * case.min_overhead:+.1f} %) {verdict} "
                     f"{100 * TARGET_OVERHEAD:.0f} %", fontsize=9,
                     color="black" if case.passed else "tab:red")
        ax.set_xticks([0, 1], ["baseline", "recorded"])
        ax.set_ylabel("wall time per run (s)")
        ax.set_ylim(0.0, max(medians + mins) * 1.18)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
        ax.text(0.02, 0.98, f"{len(case.baseline_s)} repeat(s)\n"
                f"file {case.file_bytes[-1] / 1e6:.2f} MB\n"
                f"setup {statistics.median(case.setup_s):.3g} s (not counted)",
                transform=ax.transAxes, ha="left", va="top", fontsize=8)
    fig.suptitle(f"Recording overhead ({STRATEGY}, seed {result.config.seed}; median of "
                 f"(recorded − baseline) / baseline)", fontsize=10)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
