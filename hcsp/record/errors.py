"""The one error a recording can raise: a file that cannot be read as a run."""

from __future__ import annotations


class RecordingError(Exception):
    """A ``.rrd`` file that is missing, corrupt, foreign or from another version.

    The message is one line naming the file.
    """

    def __init__(self, path: str, message: str) -> None:
        super().__init__(f"{path}: {message}")
        self.path = path
        self.message = message
