"""What Foxglove reads from a log: wall-clock log times, the head's pose as foxglove.FrameTransform, element names."""

from __future__ import annotations

import json
import time

import numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

import becca
import worlds
from testbed import logs


def test_mural_log_has_the_head_pose_names_and_wall_clock_times(tmp_path):
    path = tmp_path / "mural.mcap"
    world = worlds.make("mural")
    before = time.time_ns()
    # Pan right with the largest step for 10 steps: the camera turns.
    actions = iter(np.eye(world.n_actions)[[0] * 10 + [4] * 10])

    class Pan(becca.Agent):
        def step(self, observation, reward):
            super().step(observation, reward)
            return next(actions)

    agent = Pan(world.n_observations, world.n_actions, seed=0)
    poses = []

    class Poses(becca.Callback):
        def on_step(self, step, agent, world):
            poses.append(world.camera_pose())

    becca.run(agent, world, 20, seed=0, callbacks=[logs.Recorder(str(path)), Poses()])
    world.close()

    meta = logs.read_metadata(path)
    assert meta["observation_names"][:2] == ["pixel[0,0]", "pixel[0,1]"]
    assert meta["observation_names"][24:26] == ["pixel[4,4]", "complement[0,0]"]
    assert (
        len(meta["observation_names"]) == 50 and meta["observation_names"][-1] == "complement[4,4]"
    )
    assert meta["action_names"] == [f"action[{i}]" for i in range(8)]
    assert before <= meta["start_ns"] <= time.time_ns()

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        tf = next(c for c in summary.channels.values() if c.topic == "/tf")
        assert summary.schemas[tf.schema_id].name == "foxglove.FrameTransform"
        transforms = [
            (message, decoded)
            for _, channel, message, decoded in reader.iter_decoded_messages(topics=["/tf"])
        ]
    assert [m.sequence for m, _ in transforms] == list(range(20))  # the step index
    for (message, decoded), (position, rotation) in zip(transforms, poses):
        assert decoded.parent_frame_id == "world" and decoded.child_frame_id == "camera"
        assert (
            message.log_time
            == decoded.timestamp.ToNanoseconds()
            == meta["start_ns"] + (message.sequence + 1) * meta["step_ns"]
        )
        got = [decoded.rotation.w, decoded.rotation.x, decoded.rotation.y, decoded.rotation.z]
        np.testing.assert_allclose(got, rotation, atol=1e-12)
        np.testing.assert_allclose(
            [decoded.translation.x, decoded.translation.y, decoded.translation.z], position
        )
        assert abs(np.linalg.norm(got) - 1) < 1e-9
    first, last = transforms[0][1].rotation, transforms[-1][1].rotation
    turned = abs(first.x * last.x + first.y * last.y + first.z * last.z + first.w * last.w)
    assert turned < 1 - 1e-6  # the head panned, so the frame turned


def test_worlds_without_a_camera_have_no_tf_and_default_names(tmp_path):
    path = tmp_path / "grid.mcap"
    world = worlds.make("grid_1D")
    becca.run(
        becca.Agent(world.n_observations, world.n_actions, seed=0),
        world,
        10,
        seed=0,
        callbacks=[logs.Recorder(str(path))],
    )
    with open(path, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert "/tf" not in topics
    meta = logs.read_metadata(path)
    assert meta["observation_names"] == [f"observation[{i}]" for i in range(world.n_observations)]
    assert json.dumps(meta["action_names"])  # plain JSON for any reader


def _panels(node) -> list[str]:
    """The panel ids of a Foxglove layout tree (a panel id, or a split with first and second)."""
    if isinstance(node, str):
        return [node]
    return _panels(node["first"]) + _panels(node["second"])


def test_the_foxglove_layout_shows_what_a_mural_log_holds(tmp_path):
    layout = json.loads(logs.FOXGLOVE_LAYOUT.read_text())
    config = layout["configById"]
    assert sorted(_panels(layout["layout"])) == sorted(config)  # every panel placed, none missing
    path = tmp_path / "mural.mcap"
    with worlds.make("mural") as world:
        agent = becca.Agent(world.n_observations, world.n_actions, seed=0)
        becca.run(agent, world, 5, seed=0, callbacks=[logs.Recorder(str(path))])
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        schemas = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        messages = {}
        for _, channel, _, message in reader.iter_decoded_messages():
            messages.setdefault(channel.topic, message)
    images = {p["imageMode"]["imageTopic"] for k, p in config.items() if k.startswith("Image!")}
    assert images == {"/camera", "/view"}
    assert all(schemas[topic] == "foxglove.RawImage" for topic in images)
    (plot,) = [p for k, p in config.items() if k.startswith("Plot!")]
    for entry in plot["paths"]:
        topic, _, field = entry["value"].partition(".")
        assert hasattr(messages[topic], field), entry["value"]  # /reward.value
    (three_d,) = [p for k, p in config.items() if k.startswith("3D!")]
    assert schemas["/tf"] == "foxglove.FrameTransform" and three_d["topics"]["/tf"]["visible"]
    frames = {messages["/tf"].parent_frame_id, messages["/tf"].child_frame_id}
    assert three_d["followTf"] in frames and {f"frame:{f}" for f in frames} == set(
        three_d["transforms"]
    )
