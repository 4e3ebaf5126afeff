"""Recorded episode logs: every run as one MCAP file, read back as numpy arrays.

- :class:`Recorder` (a :class:`becca.Callback`) writes the log:
  ``becca.run(agent, world, steps, callbacks=[Recorder(PATH)])``.
- :func:`read` loads a log into an :class:`Episode`; :func:`iter_steps` streams it
  step by step; :func:`read_metadata` reads only its metadata record.
- :func:`load_snapshot` extracts an attached agent snapshot for ``becca.Agent.load``.

The files open in Foxglove: every topic is protobuf with its schema embedded, and
the camera and pixel-view topics are ``foxglove.RawImage``. :data:`FOXGLOVE_LAYOUT` is a
Foxglove layout (Layouts > Import from file) with the camera, the 5x5 view, the head's
frame in 3D and the reward.

This is the one import path for logs (``from testbed import logs``; ``logs.read(path)``);
the agent package (``becca``) imports numpy alone and never the testbed. Its modules, one job
each: :mod:`~testbed.logs.schemas` (the protobuf schemas, the format's name and version, and
the messages built on them), :mod:`~testbed.logs.recorder` (writing; its docstring lists the
topics and the time base), :mod:`~testbed.logs.reader` (reading) and
:mod:`~testbed.logs.episodes` (what reading gives: episodes, steps, snapshots).
"""

from pathlib import Path

from . import reader
from .reader import (  # noqa: F401 (re-exported: reader.__all__ names them)
    Episode,
    Snapshot,
    StepRecord,
    has_steps,
    iter_steps,
    load_snapshot,
    no_steps_error,
    read,
    read_metadata,
)
from .recorder import Recorder

#: A Foxglove layout for BECCA logs: the camera, the 5x5 view, the head's frame and the reward.
FOXGLOVE_LAYOUT = Path(__file__).resolve().parent / "foxglove_layout.json"

__all__ = ["FOXGLOVE_LAYOUT", "Recorder", *reader.__all__]
