"""The hcsp web workbench (viser): watch, step, inspect and scrub the planner in a browser.

Public surface (imported lazily, so ``hcsp`` commands that never open the
workbench do not pay for viser)::

    from hcsp_app import Workbench
    with Workbench("scenes/gates_3.yaml", port=0) as bench:
        print(bench.url)

    bench = hcsp_app.serve(hcsp.api.plan("scenes/gates_3.yaml"), port=0)  # a script's planner

* :class:`Workbench` — the viser server, its GUI and render loop, on one
  :class:`PlanningSession`; :func:`serve` starts one on a planner, a scene or a
  file (:mod:`hcsp_app.serving`, which also holds ``hcsp app``).
* :class:`PlanningSession` — a scene's planner stepped on a worker thread.

See ``docs/workbench.md`` for the modules and the GUI's parts.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hcsp_app.serving import serve
    from hcsp_app.session import PlanningSession
    from hcsp_app.workbench import Workbench

__all__ = ["PlanningSession", "Workbench", "serve"]

_HOMES = {"PlanningSession": "hcsp_app.session", "Workbench": "hcsp_app.workbench",
          "serve": "hcsp_app.serving"}


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        import importlib

        return getattr(importlib.import_module(_HOMES[name]), name)
    raise AttributeError(f"module 'app' has no attribute {name!r}")
