"""``hcsp replay RUN.rrd``: read a recorded run back headless, summarise it, re-check it."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

from hcsp.cli import UserError, one_line_errors
from hcsp.core.failure_summary import FailureSummary

DESCRIPTION = """\
Read a planning run recorded with `hcsp plan SCENE --record RUN.rrd` (rerun's
own reader, no viewer, no planner), rebuild its trajectory tree and print a
summary: iterations, nodes, failures, whether and how it was solved.

--to N shows the tree as it was after iteration N. --check re-plans the
embedded scene with the recorded strategy and seed for the recorded number of
iterations and verifies the re-run grows the identical tree, node by node;
--seed forces another seed for that re-run.

A recording cut short (a killed run, a truncated copy) replays up to its last
complete iteration and says so. To look at a run in Rerun's viewer:
`rerun RUN.rrd`.
"""

EPILOG = """\
examples:
  hcsp plan scenes/gates_8.yaml --budget 2000 --record run.rrd
  hcsp replay run.rrd
  hcsp replay run.rrd --to 100
  hcsp replay run.rrd --check
  hcsp replay run.rrd --check --seed 2      # a different seed: expect a difference

exit status: 0 read (and, with --check, identical); 1 --check found a
difference (the first one is named); 2 the file cannot be read (missing,
corrupt, not an hcsp run, another Rerun version) or, with --check, cannot be
verified (an incomplete recording).
"""


def register(sub: argparse._SubParsersAction) -> None:
    from hcsp.cli.arguments import add_plugin_argument, int_at_least

    parser = sub.add_parser(
        "replay",
        help="read a recorded run (.rrd) back headless; --check re-plans and compares",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("recording", metavar="RUN.rrd", help="a file from hcsp plan --record")
    parser.add_argument("--to", type=int_at_least(0), metavar="N",
                        help="the tree as it was after iteration N")
    parser.add_argument("--check", action="store_true",
                        help="re-plan and verify the identical tree (exit 1 if not)")
    parser.add_argument("--seed", type=int_at_least(0), metavar="N",
                        help="with --check: re-plan with this seed instead of the recorded one")
    parser.add_argument("--json", type=Path, metavar="FILE", help="also write the summary as JSON")
    add_plugin_argument(parser)
    one_line_errors(parser)
    parser.set_defaults(func=run)


def _size(path: str) -> str:
    n = os.path.getsize(path)
    return f"{n / 1e6:.1f} MB" if n >= 1e5 else f"{n / 1e3:.1f} kB"


def run(args: argparse.Namespace) -> int:
    from hcsp.record import RecordingError, load_run
    from hcsp.record.reader import describe_version

    if args.seed is not None and not args.check:
        raise UserError("--seed only applies with --check")
    try:
        recorded = load_run(args.recording)
    except RecordingError as exc:
        raise UserError(str(exc)) from None
    meta = recorded.meta
    summary = recorded.summary(args.to)
    lines = [
        f"recording   {args.recording} ({_size(args.recording)}, {describe_version(recorded)})",
        f"scene       {meta.get('scene_name')} ({meta.get('scene_source')}), "
        f"{meta.get('strategy')}, seed {meta.get('seed')}",
    ]
    if not recorded.complete:
        lines.append(f"incomplete  {recorded.why_incomplete()}")
    result = recorded.result or {}
    stopped = f", stopped: {result['stopped_by']}" if result else ""
    if args.to is not None:
        lines.append(f"at          iteration {summary['iteration']} of {recorded.committed}")
    else:
        lines.append(f"iterations  {recorded.committed}{stopped}")
    lines += [
        f"nodes       {summary['nodes']} ({summary['edges']} edges: {summary['succeeded']} "
        f"succeeded, {summary['failed']} failed)",
        "solved      " + (f"yes, {summary['solution_steps']} steps: nodes "
                          + " -> ".join(map(str, summary["solution"]))
                          if summary["solved"] else "no"),
    ]
    lines += FailureSummary.from_json(summary["failure_summary"]).lines()
    out: dict[str, Any] = {"recording": args.recording, "complete": recorded.complete,
                           "committed": recorded.committed, **summary}
    code = 0
    if args.check:
        code = _check(recorded, args.seed, lines, out)
    print("\n".join(lines))
    if args.json is not None:
        try:
            args.json.write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")
        except OSError as exc:
            raise UserError(f"{args.json}: cannot write: {exc.strerror or exc}") from None
    return code


def _check(recorded, seed: int | None, lines: list[str], out: dict[str, Any]) -> int:
    from hcsp.record.check import check_run
    from hcsp.scene import SceneError

    if not recorded.complete:
        print("\n".join(lines))
        raise UserError(f"{recorded.path}: cannot verify an incomplete recording: "
                        f"{recorded.why_incomplete()}")
    try:
        checked = check_run(recorded, seed=seed)
    except SceneError as exc:
        raise UserError(f"{recorded.path}: the embedded scene no longer loads: {exc}") from None
    out["check"] = {"identical": checked.identical, "difference": checked.difference,
                    "seed": checked.seed, "iterations": checked.iterations}
    if checked.identical:
        lines.append(f"check       identical: re-planned {checked.iterations} iterations "
                     f"(seed {checked.seed}), all {checked.compared} nodes match")
        return 0
    lines.append(f"check       DIFFERENT (re-planned with seed {checked.seed}): "
                 f"{checked.difference}")
    return 1
