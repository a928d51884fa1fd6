"""Layers point inward: the core plans with every heavy backend blocked."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
BLOCKED = ["pybullet", "ompl", "viser", "rerun", "yourdfpy", "trimesh", "unified_planning",
           "up_fast_downward"]

SCRIPT = textwrap.dedent(
    """
    import json, sys
    BLOCKED = {blocked!r}
    for name in BLOCKED:
        sys.modules[name] = None  # any `import name` now raises ImportError

    # the check itself works: a blocked module cannot be imported
    for name in BLOCKED:
        try:
            __import__(name)
        except ImportError:
            pass
        else:
            raise SystemExit(f"blocking {{name}} did not work")

    import hcsp
    import hcsp.core.search
    import hcsp.domains.gates
    import hcsp.policies
    loaded = lambda: {{m.split(".")[0] for m, mod in sys.modules.items() if mod is not None}}
    core_tops = loaded()
    import hcsp.scene

    out = {{}}
    scene = hcsp.scene.load_scene({scene!r})
    for strategy in hcsp.policies.POLICIES:
        planner = scene.planner(strategy=strategy, seed=1)
        result = planner.run(budget=25, until_solved=False)
        out[strategy] = [result.iterations, len(planner.tree)]
    tops = loaded()
    third_party = lambda names: sorted(
        n for n in names
        if n not in sys.stdlib_module_names and not n.startswith("_") and n != "cython_runtime"
    )
    print(json.dumps({{
        "runs": out,
        "core_third_party": third_party(core_tops),
        "all_third_party": third_party(tops),
        "loaded_blocked": sorted(n for n in BLOCKED if sys.modules.get(n) is not None),
    }}))
    """
)


def run_blocked() -> dict:
    script = SCRIPT.format(blocked=BLOCKED, scene=str(REPO / "scenes" / "gates_3.yaml"))
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=REPO, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_core_and_scene_plan_with_heavy_packages_blocked() -> None:
    report = run_blocked()
    assert report["loaded_blocked"] == []
    assert set(report["runs"]) == {"mcts", "normalized", "random", "backtracking"}
    for strategy, (iterations, nodes) in report["runs"].items():
        assert iterations >= 1, strategy
        assert nodes == iterations + 1, strategy  # every iteration added one node
    # the core (state, tree, actions, policies, search, gates) needs only numpy
    assert report["core_third_party"] == ["hcsp", "numpy"]
    # scene files add PyYAML, nothing else
    assert report["all_third_party"] == ["hcsp", "numpy", "yaml"]
