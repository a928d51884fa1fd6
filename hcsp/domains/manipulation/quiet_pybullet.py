"""``import pybullet`` without its banner, and :func:`silenced` for its chatty calls.

pybullet's C extension prints ``pybullet build time: ...`` on the process's
standard output when first imported, which would break the one-line error
messages of the CLI and JSON on stdout. :data:`pb` is the module, imported
once with file descriptors 1 and 2 pointed at ``/dev/null``; :func:`silenced`
does the same around any call (V-HACD prints its progress).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType


@contextmanager
def silenced() -> Iterator[None]:
    """File descriptors 1 and 2 on ``/dev/null`` for the ``with`` block (C code's
    prints included)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


def _import_quietly() -> ModuleType:
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    with silenced():
        import pybullet

    return pybullet


pb = _import_quietly()
