"""Serving the workbench: ``hcsp app`` (:func:`serve_command`) and, from Python, on a
planner built in a script (:func:`serve`).

::

    from hcsp import api
    import hcsp_app

    planner = api.plan("scenes/gates_3.yaml", seed=1)
    planner.run(budget=5)                       # plan a little in Python first
    bench = hcsp_app.serve(planner, port=0)     # 127.0.0.1, a free port
    print(bench.url)
    bench.serve_forever()                       # until Ctrl-C

Once served, the workbench's planner thread steps the planner (Run, Step in the
browser); a script should not step it at the same time (take
``bench.session.lock`` to read it consistently).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

from hcsp.scene import Scene, SceneError
from hcsp_app.workbench import Workbench


def serve(target: Any, *, host: str = "127.0.0.1", port: int = 8080,
          **kwargs: Any) -> Workbench:
    """Start the workbench on ``target`` and return it (serving in the background;
    :meth:`Workbench.serve_forever` blocks, :meth:`Workbench.close` stops it).

    Args:
        target: a :class:`hcsp.api.ScenePlanner` (its scene and planner: the
            workbench steps that planner, with its tree so far and its observers),
            a loaded :class:`~hcsp.scene.Scene` (a fresh planner of the scene's
            defaults), or a scene file.
        host: the address to listen on; 127.0.0.1 is this machine only.
        port: 0 picks a free port (``bench.port``, ``bench.url``).
        kwargs: the other keyword arguments of :class:`Workbench` (``scenes_dir``,
            ``fps``, ``workers``, ...).

    Raises:
        SceneError: a scene file with errors. ValueError: a bad setting.
        OSError: the address cannot be listened on.
    """
    scene, planner = None, None
    if isinstance(target, Scene):
        scene = target
    elif isinstance(getattr(target, "scene", None), Scene) and hasattr(target, "planner"):
        scene, planner = target.scene, target.planner
    elif not isinstance(target, (str, os.PathLike)):
        raise TypeError(f"serve() takes a ScenePlanner, a Scene or a scene file, "
                        f"got {type(target).__name__}")
    path = Path(scene.source) if scene is not None else Path(target)
    return Workbench(path, host=host, port=port, scene=scene, planner=planner, **kwargs)


def serve_command(args: argparse.Namespace) -> int:
    """``hcsp app``: serve the workbench until Ctrl-C (one line with the URL on stdout)."""
    from hcsp.cli import UserError
    from hcsp_app.paths import DEFAULT_SCENE

    scene = args.scene if args.scene is not None else DEFAULT_SCENE
    try:
        bench = Workbench(scene, host=args.host, port=args.port, seed=args.seed,
                          strategy=args.strategy, scenes_dir=args.scenes,
                          allow_save_anywhere=getattr(args, "allow_save_anywhere", False),
                          replay=getattr(args, "replay", None),
                          workers=getattr(args, "workers", None) or 0,
                          ray=getattr(args, "ray", None),
                          schedule=getattr(args, "schedule", None),
                          expansion_timeout_s=getattr(args, "expansion_timeout", 300.0))
    except (SceneError, ValueError, OSError) as exc:
        raise UserError(str(exc).splitlines()[0] if str(exc) else type(exc).__name__) from None
    print(f"hcsp workbench: {bench.url}", flush=True)
    bench.serve_forever()
    return 0
