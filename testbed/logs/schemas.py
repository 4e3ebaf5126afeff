"""Protobuf schemas of a BECCA log, built from descriptors at import time.

Every topic of a log is protobuf-encoded; the MCAP file carries each schema as a
``FileDescriptorSet`` so any protobuf reader (Foxglove included) decodes it. The
fixed messages live in the ``becca`` package (``becca/logs.proto``); image topics
use Foxglove's own ``foxglove.RawImage``; the world's state gets a message built for
each run from the first ``world.state()`` (:func:`state_message_class`). The functions
below the schemas build the messages of a step from what a world returns (timestamps,
images, the camera's pose) and encode the metadata record's values as JSON.

Every message starts with ``timestamp`` (google.protobuf.Timestamp, the log time)
and ``step`` (the runner's 0-based step index), so Foxglove can plot any field
against time and a reader can group messages by step.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from google.protobuf import descriptor_pb2, descriptor_pool, timestamp_pb2
from google.protobuf.message_factory import GetMessageClass

from worlds.state import StateField, flatten_state, state_fields

__all__ = [
    "Vector",
    "Scalar",
    "AgentState",
    "RawImage",
    "FrameTransform",
    "StateField",
    "flatten_state",
    "state_fields",
    "state_message_class",
    "FORMAT",
    "FORMAT_VERSION",
    "stamp",
    "pose_message",
    "image_message",
    "view_image",
    "to_json",
]

FORMAT = "becca-log"
FORMAT_VERSION = 2
"""The log format's name and version, in the ``becca`` metadata record as ``format`` and
``format_version``; a reader refuses a later version. Version 2 names the seed ``world.reset``
got ``world_seed`` (version 1: ``seed``, beside the caller's ``run_seed``); the reader reads
version 1 logs with their ``seed`` as ``world_seed``."""

_F = descriptor_pb2.FieldDescriptorProto
_TIMESTAMP_FILE = timestamp_pb2.DESCRIPTOR.name  # "google/protobuf/timestamp.proto"

# Field kinds of the world-state message: (protobuf type, repeated).
_KINDS = {
    "double": (_F.TYPE_DOUBLE, False),
    "int": (_F.TYPE_SINT64, False),
    "bool": (_F.TYPE_BOOL, False),
    "string": (_F.TYPE_STRING, False),
    "doubles": (_F.TYPE_DOUBLE, True),
    "strings": (_F.TYPE_STRING, True),
}


def _message(name: str, fields: Iterable[tuple[str, str, bool]]) -> descriptor_pb2.DescriptorProto:
    """A DescriptorProto with ``timestamp`` and ``step`` first, then ``fields`` as (name, kind, repeated)."""
    message = descriptor_pb2.DescriptorProto(name=name)
    message.field.add(
        name="timestamp",
        number=1,
        type=_F.TYPE_MESSAGE,
        type_name=".google.protobuf.Timestamp",
        label=_F.LABEL_OPTIONAL,
    )
    message.field.add(name="step", number=2, type=_F.TYPE_UINT64, label=_F.LABEL_OPTIONAL)
    for number, (field_name, proto_type, repeated) in enumerate(fields, start=3):
        message.field.add(
            name=field_name,
            number=number,
            type=proto_type,
            label=_F.LABEL_REPEATED if repeated else _F.LABEL_OPTIONAL,
        )
    return message


def _build(
    file_name: str, messages: list[descriptor_pb2.DescriptorProto]
) -> descriptor_pool.DescriptorPool:
    """A fresh descriptor pool holding google's Timestamp and the file ``file_name`` with ``messages``."""
    pool = descriptor_pool.DescriptorPool()
    timestamp_file = descriptor_pb2.FileDescriptorProto()
    timestamp_pb2.DESCRIPTOR.CopyToProto(timestamp_file)
    pool.Add(timestamp_file)
    proto = descriptor_pb2.FileDescriptorProto(
        name=file_name, package="becca", syntax="proto3", dependency=[_TIMESTAMP_FILE]
    )
    proto.message_type.extend(messages)
    pool.Add(proto)
    return pool


_POOL = _build(
    "becca/logs.proto",
    [
        # /observation and /action: the vector the runner saw, elements in [0, 1].
        _message("Vector", [("values", _F.TYPE_DOUBLE, True)]),
        # /reward: the reward in [-1, 1].
        _message("Scalar", [("value", _F.TYPE_DOUBLE, False)]),
        # /agent: what the agent attends to and how big its model is.
        _message(
            "AgentState",
            [
                ("attended_feature", _F.TYPE_SINT32, False),  # -1 when nothing is attended
                ("n_groups", _F.TYPE_UINT32, False),
                ("n_features", _F.TYPE_UINT32, False),
                ("n_pairs", _F.TYPE_UINT32, False),
                (
                    "active_features",
                    _F.TYPE_UINT32,
                    True,
                ),  # indices of features with nonzero activity
                ("activity", _F.TYPE_DOUBLE, True),  # their activities, same order
            ],
        ),
    ],
)
Vector = GetMessageClass(_POOL.FindMessageTypeByName("becca.Vector"))
Scalar = GetMessageClass(_POOL.FindMessageTypeByName("becca.Scalar"))
AgentState = GetMessageClass(_POOL.FindMessageTypeByName("becca.AgentState"))


def state_message_class(fields: list[StateField]):
    """A protobuf message class ``becca.WorldState`` with ``timestamp``, ``step`` and ``fields``."""
    spec = [(f.field, *_KINDS[f.kind]) for f in fields]
    pool = _build("becca/world_state.proto", [_message("WorldState", spec)])
    return GetMessageClass(pool.FindMessageTypeByName("becca.WorldState"))


_ENCODINGS = {1: "mono8", 3: "rgb8", 4: "rgba8"}  # channels -> Foxglove RawImage encoding


def stamp(log_time: int) -> dict[str, int]:
    """A google.protobuf.Timestamp initializer for ``log_time`` ns (a dict, so it fits every descriptor pool)."""
    seconds, nanos = divmod(log_time, 1_000_000_000)
    return {"seconds": seconds, "nanos": nanos}


def pose_message(pose, time_stamp: dict[str, int]):
    """A foxglove.FrameTransform of the frame ``camera`` in ``world`` from ``(position, rotation (w, x, y, z))``."""
    position, rotation = (np.asarray(v, dtype=np.float64).ravel() for v in pose)
    w, x, y, z = rotation
    return FrameTransform(
        timestamp=time_stamp,
        parent_frame_id="world",
        child_frame_id="camera",
        translation={"x": position[0], "y": position[1], "z": position[2]},
        rotation={"x": x, "y": y, "z": z, "w": w},
    )


def image_message(image: np.ndarray, frame_id: str, log_time: int, what: str):
    """A foxglove.RawImage of a uint8 image (H, W), (H, W, 1), (H, W, 3) or (H, W, 4)."""
    image = np.asarray(image)
    if (
        image.dtype != np.uint8
        or image.ndim not in (2, 3)
        or (image.ndim == 3 and image.shape[2] not in _ENCODINGS)
    ):
        raise ValueError(
            f"{what}: expected a uint8 image of shape (H, W), (H, W, 3) or (H, W, 4), got {image.dtype} {image.shape}"
        )
    height, width = image.shape[:2]
    channels = 1 if image.ndim == 2 else image.shape[2]
    return RawImage(
        timestamp=stamp(log_time),
        frame_id=frame_id,
        width=width,
        height=height,
        encoding=_ENCODINGS[channels],
        step=width * channels,
        data=image.tobytes(),
    )


def view_image(view: Any, world_name: str) -> np.ndarray:
    """``world.pixel_view()`` (an (n, n) array in [0, 1]) as a mono8 image."""
    view = np.asarray(view, dtype=np.float64)
    if view.ndim != 2:
        raise ValueError(
            f"pixel_view() of world {world_name!r}: expected a 2-D array in [0, 1], got shape {view.shape}"
        )
    return (np.clip(view, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def to_json(value: Any) -> str:
    """``value`` as JSON, with numpy values, paths, dataclasses and sets converted; anything else as its repr."""

    def default(obj: Any) -> Any:
        if isinstance(obj, np.ndarray):
            return obj.tolist()
        if isinstance(obj, np.generic):
            return obj.item()
        if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
            return dataclasses.asdict(obj)
        if isinstance(obj, (set, frozenset)):
            return sorted(obj, key=repr)
        if isinstance(obj, Path):
            return str(obj)
        return repr(obj)

    return json.dumps(value, default=default)
