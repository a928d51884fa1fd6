"""Checking a ``.rrd`` file before rerun's reader sees it: what it is, which
version wrote it, and where it stops.

A Rerun file is a 12-byte header — the magic ``RRF2``, the writer's version
as four bytes (major, minor, patch, 0) and four bytes of encoding options —
followed by messages, each a 16-byte header (kind and payload length, two
little-endian u64) and its payload. A file cut short ends inside a message;
:func:`inspect_rrd` finds the last complete one so the reader can be given
the complete prefix (rerun's reader refuses the whole file otherwise).
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass

from hcsp.record.errors import RecordingError

MAGIC = b"RRF2"
HEADER_BYTES = 12
MESSAGE_HEADER_BYTES = 16
#: message kinds: end of stream, store info, arrow data, blueprint activation.
END, SET_STORE_INFO, ARROW, BLUEPRINT_ACTIVATION = 0, 1, 2, 3
_KINDS = {END, SET_STORE_INFO, ARROW, BLUEPRINT_ACTIVATION}
#: no single message of ours comes near this; a larger length is corruption.
MAX_MESSAGE_BYTES = 1 << 32


@dataclass(frozen=True)
class RrdLayout:
    """What :func:`inspect_rrd` found.

    Attributes:
        version: the writing Rerun's version, e.g. ``(0, 41, 0)``.
        complete_bytes: length of the prefix holding only complete messages.
        size: the file's size in bytes.
        ended: the writer closed the stream (an end-of-stream message).
    """

    version: tuple[int, int, int]
    complete_bytes: int
    size: int
    ended: bool

    @property
    def truncated(self) -> bool:
        """The file ends inside a message."""
        return self.complete_bytes < self.size and not self.ended


def version_text(version: tuple[int, int, int]) -> str:
    return ".".join(str(v) for v in version)


def sdk_version() -> tuple[int, int, int]:
    """The installed rerun-sdk's (major, minor, patch)."""
    from importlib.metadata import version

    digits = ["".join(c for c in p if c.isdigit()) or "0" for p in version("rerun-sdk").split(".")]
    major, minor, patch = [*map(int, digits), 0, 0][:3]
    return major, minor, patch


def inspect_rrd(path: str | os.PathLike[str]) -> RrdLayout:
    """Check ``path`` is a Rerun file this rerun-sdk reads and find its complete part.

    Raises:
        RecordingError: not found, not a Rerun file, written by another Rerun
            version, or corrupt framing.
    """
    name = os.fspath(path)
    try:
        with open(name, "rb") as fh:
            data = fh.read()
    except FileNotFoundError:
        raise RecordingError(name, "file not found") from None
    except IsADirectoryError:
        raise RecordingError(name, "is a directory, not a .rrd file") from None
    except OSError as exc:
        raise RecordingError(name, f"cannot read: {exc.strerror or exc}") from None
    if len(data) < HEADER_BYTES or data[:4] != MAGIC:
        what = "empty" if not data else f"starts with {data[:8]!r}"
        raise RecordingError(name, f"not a Rerun .rrd file ({what})")
    version = (data[4], data[5], data[6])
    ours = sdk_version()
    if version[:2] != ours[:2]:
        raise RecordingError(
            name,
            f"written by Rerun {version_text(version)}; this hcsp reads files of Rerun "
            f"{version_text(ours)} (rerun-sdk is pinned) - convert it with "
            f"`rerun rrd migrate {name}`",
        )
    pos, ended = HEADER_BYTES, False
    while pos + MESSAGE_HEADER_BYTES <= len(data):
        kind, length = struct.unpack_from("<QQ", data, pos)
        if kind not in _KINDS or length >= MAX_MESSAGE_BYTES:
            raise RecordingError(name, f"corrupt Rerun file: bad message header at byte {pos}")
        end = pos + MESSAGE_HEADER_BYTES + length
        if end > len(data):
            break
        pos = end
        if kind == END:
            ended = True
            break
    return RrdLayout(version=version, complete_bytes=pos, size=len(data), ended=ended)
