"""Re-planning a recorded run and comparing the trees node by node (``hcsp replay --check``)."""

from __future__ import annotations

from dataclasses import dataclass

from hcsp.record.reader import RecordedRun
from hcsp.scene.files import parse_scene_text
from hcsp.scene.loader import scene_from_dict

#: the fields of a node signature, in order (see :meth:`hcsp.core.tree.Node.signature`).
SIGNATURE_FIELDS = ("id", "parent", "status", "action path", "state digest", "reason", "goal")


@dataclass(frozen=True)
class CheckResult:
    """The outcome of re-planning a recording.

    Attributes:
        identical: every node matched and the node counts agree.
        compared: nodes compared.
        difference: the first difference, one sentence ("" when identical).
        seed: the seed the re-run used.
        iterations: iterations the re-run planned.
    """

    identical: bool
    compared: int
    difference: str
    seed: int
    iterations: int


def _node_text(sig: tuple) -> str:
    path = "/".join(sig[3]) or "start"
    return f"{path} {sig[2]}"


def first_difference(recorded: list[tuple], replanned: list[tuple]) -> str:
    """The first node where two signature lists differ, in a sentence ("" if none)."""
    for rec, new in zip(recorded, replanned, strict=False):
        if rec != new:
            k = next(i for i, (a, b) in enumerate(zip(rec, new, strict=True)) if a != b)
            return (f"node {rec[0]} differs in its {SIGNATURE_FIELDS[k]}: recorded {rec[k]!r} "
                    f"({_node_text(rec)}), re-run {new[k]!r} ({_node_text(new)})")
    if len(recorded) != len(replanned):
        return (f"the recorded tree has {len(recorded)} nodes, the re-run's {len(replanned)} "
                f"(the first {min(len(recorded), len(replanned))} match)")
    return ""


def check_run(run: RecordedRun, *, seed: int | None = None) -> CheckResult:
    """Re-plan ``run``'s embedded scene for its recorded iterations and compare the trees.

    Args:
        run: a complete recording.
        seed: force another planner seed (None: the recorded one).

    Raises:
        SceneError: the embedded scene no longer loads (e.g. a mesh it names is gone).
        ValueError: ``run`` is incomplete.
    """
    if not run.complete:
        raise ValueError(f"cannot verify an incomplete recording: {run.why_incomplete()}")
    meta = run.meta
    source = str(meta.get("scene_source", "<recording>"))
    scene = scene_from_dict(parse_scene_text(meta["scene_text"], source), source=source)
    use_seed = int(meta["seed"]) if seed is None else int(seed)
    planner = scene.planner(strategy=meta["strategy"], seed=use_seed)
    iterations = run.committed
    planner.run(budget=iterations, until_solved=bool(meta.get("until_solved", True)))
    replanned = planner.tree.signature()
    recorded = run.signature()
    difference = first_difference(recorded, replanned)
    close = getattr(scene.world, "close", None)
    if close is not None:
        close()
    return CheckResult(identical=not difference, compared=min(len(recorded), len(replanned)),
                       difference=difference, seed=use_seed, iterations=planner.iteration)
