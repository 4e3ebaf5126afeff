"""Recorded episode logs: every run as one MCAP file, read back as numpy arrays.

- :class:`Recorder` (a :class:`becca.Callback`) writes the log:
  ``becca.run(agent, world, steps, callbacks=[Recorder(PATH)])``.
- :func:`read` loads a log into an :class:`Episode`; :func:`iter_steps` streams it
  step by step; :func:`read_metadata` reads only its metadata record.
- :func:`load_snapshot` extracts an attached agent snapshot for ``becca.Agent.load``.

The files open in Foxglove: every topic is protobuf with its schema embedded, and
the camera and pixel-view topics are ``foxglove.RawImage``.

This is the one import path for logs (``from testbed import logs``; ``logs.read(path)``).
It used to be ``becca.logs``; that name is gone rather than kept as an
alias, because the agent package (``becca``) imports numpy alone and never the
testbed, and recording is not part of the agent. See :mod:`testbed.logs.recorder`
for the topics and the time base.
"""

from . import reader
from .reader import (  # noqa: F401 (re-exported: reader.__all__ names them)
    Episode,
    Snapshot,
    StepRecord,
    iter_steps,
    load_snapshot,
    read,
    read_metadata,
)
from .recorder import Recorder

__all__ = ["Recorder", *reader.__all__]
