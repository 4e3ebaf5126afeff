"""stdout that survives its reader going away (``becca run ... | head -1``)."""

from __future__ import annotations

import io
import os


class PipeSafeStdout(io.TextIOBase):
    """stdout that, once its reader has gone (``becca run ... | head -1``), drops what follows quietly."""

    def __init__(self, stream) -> None:
        self.stream = stream
        self.broken = False

    def writable(self) -> bool:
        return True

    @property
    def closed(self) -> bool:
        return getattr(self.stream, "closed", False)

    def isatty(self) -> bool:
        try:
            return self.stream.isatty()
        except ValueError:  # the stream was closed (e.g. a test's capture, read at exit)
            return False

    def fileno(self) -> int:
        return self.stream.fileno()

    @property
    def encoding(self) -> str:
        return getattr(self.stream, "encoding", "utf-8")

    def write(self, text: str) -> int:
        if not self.broken:
            try:
                self.stream.write(text)
                if "\n" in text:
                    self.stream.flush()  # find a closed pipe now, not at exit
            except BrokenPipeError:
                self._drop()
        return len(text)

    def flush(self) -> None:
        if not self.broken:
            try:
                self.stream.flush()
            except BrokenPipeError:
                self._drop()

    def _drop(self) -> None:
        self.broken = True
        try:  # so that the interpreter's last flush at exit finds nothing to complain about
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self.stream.fileno())
            os.close(devnull)
        except (OSError, ValueError, io.UnsupportedOperation):
            pass
