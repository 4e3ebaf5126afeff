"""Protobuf schemas of a BECCA log, built from descriptors at import time.

Every topic of a log is protobuf-encoded; the MCAP file carries each schema as a
``FileDescriptorSet`` so any protobuf reader (Foxglove included) decodes it. The
fixed messages live in the ``becca`` package (``becca/logs.proto``); image topics
use Foxglove's own ``foxglove.RawImage``; the world's state gets a message built for
each run from the first ``world.state()`` (:func:`state_message_class`).

Every message starts with ``timestamp`` (google.protobuf.Timestamp, the log time)
and ``step`` (the runner's 0-based step index), so Foxglove can plot any field
against time and a reader can group messages by step.
"""

from __future__ import annotations

from typing import Iterable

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
]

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
