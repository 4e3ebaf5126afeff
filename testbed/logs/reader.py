"""Read a BECCA log (an MCAP file written by :class:`testbed.logs.Recorder`).

- :func:`read` loads a whole run into an :class:`Episode` of numpy arrays.
- :func:`iter_steps` streams it one :class:`StepRecord` at a time, for logs larger
  than memory (memory use is bounded by one chunk, a few hundred steps).
- :func:`read_metadata` reads only the metadata record at the start of the file.
- :func:`load_snapshot` writes an attached agent snapshot to a file for ``becca.Agent.load``.

A log whose writer was killed reads up to its last complete chunk, with a warning.
A file that is not MCAP, or an MCAP file that is not a BECCA log, raises
``ValueError`` naming the file.
"""

from __future__ import annotations

import json
import struct
import warnings
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Attachment, Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import CRCValidationError, StreamReader
from mcap.writer import MCAP0_MAGIC
from mcap_protobuf.decoder import DecoderFactory
from zstandard import ZstdError

from becca.files import open_regular

from ..scratch import scratch_dir
from .episodes import Episode, Snapshot, StepRecord, stack_values, step_record
from .schemas import FORMAT, FORMAT_VERSION, StateField

__all__ = [
    "Episode",
    "StepRecord",
    "Snapshot",
    "read",
    "iter_steps",
    "read_metadata",
    "load_snapshot",
    "has_steps",
    "no_steps_error",
]

_STEP_TOPICS = ("/observation", "/action", "/reward", "/agent", "/world/state")
_IMAGE_TOPICS = ("/camera", "/view")
# What the mcap package raises on a cut-off or damaged stream.
_STREAM_ERRORS = (McapError, struct.error, CRCValidationError, ZstdError, UnicodeDecodeError)


class _Scanner:
    """One pass over a log's records: validates the start, then yields (topic, step, log_time, message)."""

    def __init__(
        self,
        path: str | Path,
        *,
        images: bool = True,
        messages: bool = True,
        attachments: bool = False,
    ) -> None:
        self.path = Path(path)
        self.images = images
        self.end: dict[str, Any] | None = None
        self.snapshots: list[Snapshot] = []
        self.attachments: list[
            Attachment
        ] = []  # snapshot records with their data, when ``attachments``
        self.keep_attachment_data = attachments
        self.truncated = False
        self.damage: str | None = None
        """Where and how the file is damaged when it is not merely cut off (see :meth:`_where`)."""
        self._record_start = 0
        self._previous_start = 0
        self.corrupt_attachments: dict[str, int] = {}
        """Attachments whose data fails their CRC, by name: the byte their record starts at."""
        self._file = open_regular(self.path, "log")  # never a device or a FIFO
        try:
            self._records = self._tracked(
                StreamReader(self._file, emit_chunks=not messages, validate_crcs=True).records
            )
            self.metadata = self._read_start()
        except BaseException:
            self._file.close()
            raise
        self.step_ns = int(self.metadata["step_ns"])
        self.state_fields = [StateField.from_dict(d) for d in self.metadata["state_fields"]]

    def _read_start(self) -> dict[str, Any]:
        name = str(self.path)
        magic = self._file.read(len(MCAP0_MAGIC))
        self._file.seek(0)
        if magic != MCAP0_MAGIC:
            raise ValueError(
                f"{name!r} is not an MCAP file (it does not start with the MCAP magic bytes); expected a BECCA log written by testbed.logs.Recorder"
            )
        try:
            first = next(self._records)
        except _STREAM_ERRORS as error:
            raise self._start_error(error) from None
        if not isinstance(first, Header):
            raise ValueError(
                f"{name!r} is not a valid MCAP file (no header after the magic bytes); expected a BECCA log"
            )
        meta = None
        try:
            for record in self._records:
                if isinstance(record, Metadata) and record.name == "becca":
                    try:
                        meta = {k: json.loads(v) for k, v in record.metadata.items()}
                    except json.JSONDecodeError:
                        raise ValueError(
                            f"{name!r} is an MCAP file but not a BECCA log (its 'becca' metadata is not JSON)"
                        ) from None
                    break
                if isinstance(record, (Schema, Channel, Message, Chunk, Footer)):
                    break
        except _STREAM_ERRORS as error:
            raise self._start_error(error) from None
        if meta is None:
            raise ValueError(
                f"{name!r} is an MCAP file but not a BECCA log (no 'becca' metadata record before its data)"
            )
        if meta.get("format") != FORMAT:
            raise ValueError(
                f"{name!r} is an MCAP file but not a BECCA log (metadata format is {meta.get('format')!r}, expected {FORMAT!r})"
            )
        if int(meta.get("format_version", 0)) > FORMAT_VERSION:
            raise ValueError(
                f"{name!r} is a BECCA log of format version {meta['format_version']}; this reader knows versions up to {FORMAT_VERSION}"
            )
        if int(meta.get("format_version", 0)) < 2 and "world_seed" not in meta and "seed" in meta:
            meta["world_seed"] = meta.pop("seed")  # version 1's name for it
        _check_metadata(name, meta)
        return meta

    def _tracked(self, records: Iterator[Any]) -> Iterator[Any]:
        """``records``, noting the file offset each read starts at (a record's, or a chunk's)."""
        while True:
            start = self._file.tell() or len(MCAP0_MAGIC)  # the first read takes the magic too
            self._previous_start, self._record_start = self._record_start, start
            try:
                record = next(records)
            except StopIteration:
                return
            yield record

    def _crc_holds(self, start: int) -> bool:
        """Whether the record at byte ``start`` (an attachment, whose last 4 bytes are the CRC
        of what precedes them after its opcode and length; 0: none) matches its CRC. The mcap
        reader skips this CRC, so it is read here, from a second handle on the file."""
        with open(self.path, "rb") as f:
            f.seek(start + 1)
            (length,) = struct.unpack("<Q", f.read(8))
            body = f.read(length)
        if len(body) < 4:
            return False
        (crc,) = struct.unpack("<I", body[-4:])
        return crc == 0 or zlib.crc32(body[:-4]) == crc

    def _where(self, error: BaseException) -> str | None:
        """'corrupt at byte N (...)' when the stream broke before the file's end or in a file
        that was finished (it ends with the MCAP magic); None when it was merely cut off."""
        try:
            size = self.path.stat().st_size
            with open(self.path, "rb") as f:
                f.seek(max(size - len(MCAP0_MAGIC), 0))
                finished = f.read() == MCAP0_MAGIC
            at_end = self._file.closed or self._file.tell() >= size
        except (OSError, ValueError):
            return None
        if isinstance(error, (EndOfFile, struct.error)) and at_end:
            if not finished:
                return None  # cut off
            # A finished file read past its end: the record read before claimed too much.
            return (
                f"corrupt at byte {self._previous_start} (the record there runs past the end "
                "of the file)"
            )
        return f"corrupt at byte {self._record_start} ({type(error).__name__}: {error})"

    def _start_error(self, error: BaseException) -> ValueError:
        name = str(self.path)
        damage = self._where(error)
        if damage is not None:
            return ValueError(f"{name!r} is {damage}, before its BECCA metadata record")
        return ValueError(
            f"{name!r} ends before its BECCA metadata record ({type(error).__name__}); the recording was cut off at its very start"
        )

    def __iter__(self) -> Iterator[tuple[str, int, int, Any]]:
        """Each step message as (topic, step, log time, decoded message); a message that does not
        decode as its topic's schema raises ``ValueError`` naming the file and the topic."""
        for topic, step, log_time, message in self._messages():
            expected = _FIELDS.get(topic)
            if expected is not None and not all(hasattr(message, f) for f in expected):
                raise ValueError(
                    f"{str(self.path)!r}: the message on {topic} at step {step} is a "
                    f"{type(message).__name__}, not what a BECCA log writes there (fields {', '.join(expected)})"
                )
            yield topic, step, log_time, message

    def _messages(self) -> Iterator[tuple[str, int, int, Any]]:
        schemas: dict[int, Schema] = {}
        decoders: dict[int, Any] = {}
        topics: dict[int, str] = {}
        factory = DecoderFactory()
        try:
            for record in self._records:
                if isinstance(record, Message):
                    topic = topics.get(record.channel_id)
                    decode = decoders.get(record.channel_id)
                    if decode is None or (not self.images and topic in _IMAGE_TOPICS):
                        continue
                    yield topic, record.sequence, record.log_time, decode(record.data)
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    topics[record.id] = record.topic
                    decoders[record.id] = factory.decoder_for(
                        record.message_encoding, schemas.get(record.schema_id)
                    )
                elif isinstance(record, Attachment):
                    if not self._crc_holds(self._record_start):
                        self.corrupt_attachments[record.name] = self._record_start
                    if record.name.startswith("snapshot/"):
                        self.snapshots.append(
                            Snapshot(int(record.name.split("/")[1]), record.name, len(record.data))
                        )
                        if self.keep_attachment_data:
                            self.attachments.append(record)
                elif isinstance(record, Metadata) and record.name == "becca.end":
                    try:
                        self.end = {k: json.loads(v) for k, v in record.metadata.items()}
                    except json.JSONDecodeError:
                        raise ValueError(
                            f"{str(self.path)!r}: its end record ('becca.end') is not JSON"
                        ) from None
        except _STREAM_ERRORS as error:
            self.truncated = True
            self.damage = self._where(error)
        finally:
            self._file.close()


_AGENT_FIELDS = (
    "attended_feature",
    "n_groups",
    "n_features",
    "n_pairs",
    "active_features",
    "activity",
)
# The fields the reader takes from each step topic's messages.
_FIELDS = {
    "/observation": ("values",),
    "/action": ("values",),
    "/reward": ("value",),
    "/agent": _AGENT_FIELDS,
    "/camera": ("encoding", "height", "width", "data"),
    "/view": ("encoding", "height", "width", "data"),
}


def _is_int(value: Any, low: int = 0) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= low


# What the reader, report and replay take from the start record: key -> (check, expected).
_METADATA = {
    "world": (lambda v: isinstance(v, str), "a world name"),
    "world_seed": (lambda v: v is None or _is_int(v), "null or an integer >= 0"),
    "n_observations": (lambda v: _is_int(v, 1), "an integer >= 1"),
    "n_actions": (lambda v: _is_int(v, 1), "an integer >= 1"),
    "step_ns": (lambda v: _is_int(v, 1), "an integer >= 1"),
    "state_fields": (
        lambda v: (
            isinstance(v, list)
            and all(
                isinstance(f, dict)
                and all(isinstance(f.get(k), str) for k in ("key", "field", "kind"))
                and isinstance(f.get("shape"), list)
                and all(_is_int(n) for n in f["shape"])
                for f in v
            )
        ),
        "a list of {key, field, kind, shape}",
    ),
    "camera": (lambda v: v is None or isinstance(v, dict), "null or a table"),
    "view": (lambda v: v is None or isinstance(v, dict), "null or a table"),
    "initial_observation": (
        lambda v: isinstance(v, list) and all(isinstance(x, (int, float)) for x in v),
        "a list of numbers",
    ),
}


def _check_metadata(name: str, meta: dict[str, Any]) -> None:
    """``ValueError`` naming the file and the key when the start record lacks what the readers use."""
    for key, (check, expected) in _METADATA.items():
        if key not in meta:
            raise ValueError(f"{name!r}: its BECCA metadata has no {key!r} (expected {expected})")
        if not check(meta[key]):
            raise ValueError(
                f"{name!r}: its BECCA metadata {key!r} is {str(meta[key])[:60]}, expected {expected}"
            )


def _iter_steps(scanner: _Scanner) -> Iterator[StepRecord]:
    current, messages = -1, {}
    count = 0
    for topic, step, _, message in scanner:
        if step != current:
            if messages and all(t in messages for t in _STEP_TOPICS):
                count += 1
                yield step_record(current, messages, scanner.state_fields, scanner.step_ns)
            current, messages = step, {}
        messages[topic] = message
    if messages and all(t in messages for t in _STEP_TOPICS):
        count += 1
        yield step_record(current, messages, scanner.state_fields, scanner.step_ns)
    if scanner.truncated:
        warnings.warn(
            f"{str(scanner.path)!r} is {scanner.damage}; read the {count} complete steps before it"
            if scanner.damage
            else f"{str(scanner.path)!r} ends early (the recording was killed or the file was cut); read {count} complete steps",
            RuntimeWarning,
            stacklevel=3,
        )


def no_steps_error(path: str | Path) -> ValueError:
    """The error of report, replay and export alike for a log that holds no step."""
    return ValueError(f"{str(path)!r} holds no steps: none was completed and recorded")


def has_steps(path: str | Path) -> bool:
    """Whether the log at ``path`` holds at least one complete step (read up to the first)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a cut log's warning: not asked here
        return next(iter(iter_steps(path, images=False)), None) is not None


def iter_steps(path: str | Path, *, images: bool = True) -> Iterator[StepRecord]:
    """Yield the steps of the log at ``path`` in order, one :class:`StepRecord` each.

    ``images=False`` skips decoding the camera and view images. A truncated log
    yields its complete steps and then warns (``RuntimeWarning``).
    """
    return _iter_steps(_Scanner(path, images=images))


def read_metadata(path: str | Path) -> dict[str, Any]:
    """The ``becca`` metadata record of the log at ``path`` (world, options, world_seed, config, versions, ...)."""
    scanner = _Scanner(path, messages=False)
    scanner._file.close()
    return scanner.metadata


def read(path: str | Path, *, images: bool = False) -> Episode:
    """Read the log at ``path`` into an :class:`Episode` (``images=True`` also loads frames and views).

    A truncated log reads up to its last complete chunk and warns (``RuntimeWarning``).
    Raises ``ValueError`` naming the file when it is not MCAP or not a BECCA log.
    """
    scanner = _Scanner(path, images=images)
    meta = scanner.metadata
    columns: dict[str, list] = {
        k: [] for k in ("steps", "observations", "actions", "rewards", *_AGENT_FIELDS)
    }
    states: dict[str, list] = {f.key: [] for f in scanner.state_fields}
    frames: list[np.ndarray] = []
    frame_steps: list[int] = []
    views: list[np.ndarray] = []
    view_steps: list[int] = []
    for record in _iter_steps(scanner):
        columns["steps"].append(record.step)
        columns["observations"].append(record.observation)
        columns["actions"].append(record.action)
        columns["rewards"].append(record.reward)
        for key in _AGENT_FIELDS:
            columns[key].append(record.agent[key])
        for key, value in record.state.items():
            states[key].append(value)
        if record.frame is not None:
            frames.append(record.frame)
            frame_steps.append(record.step)
        if record.view is not None:
            views.append(record.view)
            view_steps.append(record.step)
    steps = np.array(columns["steps"], dtype=np.int64)
    return Episode(
        path=Path(path),
        metadata=meta,
        end=scanner.end,
        steps=steps,
        times=(steps + 1) * scanner.step_ns * 1e-9,
        observations=np.array(columns["observations"], dtype=np.float64).reshape(
            len(steps), int(meta["n_observations"])
        ),
        actions=np.array(columns["actions"], dtype=np.float64).reshape(
            len(steps), int(meta["n_actions"])
        ),
        rewards=np.array(columns["rewards"], dtype=np.float64),
        states={f.key: stack_values(states[f.key], f.kind) for f in scanner.state_fields},
        agent={
            **{
                k: np.array(columns[k], dtype=np.int64)
                for k in ("attended_feature", "n_groups", "n_features", "n_pairs")
            },
            "active_features": columns["active_features"],
            "activity": columns["activity"],
        },
        snapshots=scanner.snapshots,
        frames=np.stack(frames) if frames else None,
        frame_steps=np.array(frame_steps, dtype=np.int64) if frames else None,
        views=np.stack(views) if views else None,
        view_steps=np.array(view_steps, dtype=np.int64) if views else None,
    )


def load_snapshot(path: str | Path, index: int = -1, *, out: str | Path | None = None) -> Path:
    """Write agent snapshot ``index`` (default: the last) of the log at ``path`` to a file and return its path.

    The file is what ``agent.save`` wrote, so ``becca.Agent.load(load_snapshot(log))``
    resumes the agent. ``out`` names the file to write; by default it goes to a new
    temporary directory under the snapshot's own file name (:func:`testbed.scratch.scratch_dir`:
    removed after this process has gone, by the next one that makes such a directory). Raises ``ValueError``
    when the log has no snapshots or ``index`` is out of range.
    """
    scanner = _Scanner(path, messages=False, attachments=True)
    for _ in scanner:
        pass
    found = scanner.attachments
    if not found:
        raise ValueError(
            f"{str(path)!r} has no agent snapshots (recorded with snapshot_every=0, or the agent has no save())"
        )
    if not -len(found) <= index < len(found):
        raise ValueError(
            f"snapshot index {index} is out of range: {str(path)!r} has {len(found)} snapshots (index -{len(found)} to {len(found) - 1})"
        )
    attachment = found[index]
    if attachment.name in scanner.corrupt_attachments:
        raise ValueError(
            f"{str(path)!r}: agent snapshot {attachment.name!r} is corrupt at byte "
            f"{scanner.corrupt_attachments[attachment.name]} (its data fails its CRC)"
        )
    target = (
        Path(out)
        if out is not None
        else scratch_dir("snapshot", keep=True) / attachment.name.rsplit("/", 1)[-1]
    )
    target.write_bytes(attachment.data)
    return target
