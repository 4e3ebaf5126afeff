"""testbed.logs: a recorded run reads back bit for bit; schemas; crash safety; bad files; no overwrite."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from google.protobuf.descriptor_pb2 import FileDescriptorSet
from mcap.reader import make_reader
from mcap.writer import Writer
from mcap_protobuf.decoder import DecoderFactory

import becca
from becca import Callback, World
from testbed import logs
from testbed.logs.recorder import STEP_RATE_HZ, STEPS_PER_CHUNK
from worlds.encoders import pixelize, with_complements

SLIDER_XML = """
<mujoco model="slider">
  <option timestep="0.01"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="32" offheight="32"/>
    <headlight active="0"/>
  </visual>
  <worldbody>
    <light directional="true" pos="0 0 3" dir="0 0 -1" castshadow="false" diffuse="1 1 1" ambient="0.2 0.2 0.2"/>
    <geom type="plane" size="1 1 0.1" rgba="1 1 1 1"/>
    <body name="block" pos="0 0 0.05">
      <joint name="x" type="slide" axis="1 0 0" range="-0.8 0.8" limited="true"/>
      <geom type="box" size="0.15 0.4 0.05" rgba="0 0 0 1"/>
    </body>
    <camera name="top" pos="0 0 2.5" xyaxes="1 0 0 0 1 0" fovy="40"/>
  </worldbody>
</mujoco>
"""


class Slider(World):
    """A black block on a white floor seen from above by a MuJoCo camera (32x32, rendered offscreen).

    Actions (2): move the block right / left by 0.1 m (plus noise). Observation: the
    frame pixelized to 5x5 with complements (50). Reward 1 while |x| < 0.2 m.
    Each step is 5 physics steps of 10 ms, so ``timestep`` is 0.05 s.
    """

    name = "slider"
    n_observations = 50
    n_actions = 2
    timestep = 0.05
    reward_band = (-0.2, 0.2)

    def __init__(self, **options) -> None:
        import mujoco

        from worlds.render import OffscreenCamera

        super().__init__(**options)
        self._mujoco = mujoco
        self.model = mujoco.MjModel.from_xml_string(SLIDER_XML)
        self.data = mujoco.MjData(self.model)
        self.camera = OffscreenCamera(self.model, self.data, "top", 32, 32)

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)
        self._mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[0] = self.rng.uniform(-0.7, 0.7)
        return self._observe()

    def step(self, action):
        self.data.qpos[0] = np.clip(
            self.data.qpos[0] + 0.1 * (action[0] - action[1]) + self.rng.normal(0, 0.02), -0.8, 0.8
        )
        self._mujoco.mj_step(self.model, self.data, nstep=5)
        return self._observe(), float(abs(self.data.qpos[0]) < 0.2)

    def _observe(self):
        self._mujoco.mj_forward(self.model, self.data)
        self.frame = self.camera.frame()
        self.pixels = pixelize(self.frame, 5)
        return with_complements(self.pixels)

    def render(self):
        return self.frame

    def pixel_view(self):
        return self.pixels

    def state(self):
        return {"x": float(self.data.qpos[0]), "in_band": bool(abs(self.data.qpos[0]) < 0.2)}

    def close(self):
        self.camera.close()


class Walk(World):
    """A numpy random walk on 10 cells without a clock or a camera; its state has every recordable kind.

    ``fault`` plants a fault at step ``at`` (1-based): "interrupt" (Ctrl-C),
    "crash" (RuntimeError), "new_key" or "lost_key" (state keys change).
    """

    name = "walk"
    n_observations = 10
    n_actions = 2

    def __init__(self, fault: str | None = None, at: int = 0) -> None:
        super().__init__(fault=fault, at=at)
        self.fault, self.at = fault, at

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)
        self.t, self.cell = 0, 5
        return self._observe()

    def step(self, action):
        self.t += 1
        if self.t == self.at and self.fault == "interrupt":
            raise KeyboardInterrupt
        if self.t == self.at and self.fault == "crash":
            raise RuntimeError("planted crash")
        move = int(action[0] > 0.5) - int(action[1] > 0.5) + int(self.rng.integers(-1, 2))
        self.cell = int(np.clip(self.cell + move, 0, 9))
        return self._observe(), 1.0 if self.cell == 7 else (-0.5 if self.cell == 2 else 0.0)

    def _observe(self):
        obs = self.rng.random(10) * 0.1
        obs[self.cell] = 1.0
        return obs

    def state(self):
        state = {
            "cell": self.cell,
            "position": self.cell / 9,
            "goal": self.cell == 7,
            "zone": "goal" if self.cell == 7 else "other",
            "grid": np.arange(4.0).reshape(2, 2) * self.cell,
            "tags": ["a", str(self.t)],
            "step": self.t,  # clashes with the message's own field: recorded as state_step
            "joint": {"angle": self.cell * 0.1, "speed": -self.cell * 0.01},
        }
        if self.fault == "new_key" and self.t >= self.at:
            state["surprise"] = 1.0
        if self.fault == "lost_key" and self.t >= self.at:
            del state["zone"]
        return state


class Store(Callback):
    """Keeps what the runner saw: observations, states and the initial observation."""

    def on_start(self, agent, world, observation, steps, seed):
        self.initial = observation.copy()
        self.observations, self.states = [], []

    def on_step(self, step, agent, world):
        self.observations.append(step.observation.copy())
        self.states.append(world.state())


@pytest.fixture(scope="module")
def slider_log(tmp_path_factory):
    """A 300-step Slider run recorded with snapshots every 100 steps, and what the runner saw."""
    path = tmp_path_factory.mktemp("logs") / "slider.mcap"
    store = Store()
    with Slider() as world:
        agent = becca.Agent(world.n_observations, world.n_actions, seed=3)
        result = becca.run(
            agent,
            world,
            300,
            seed=4,
            callbacks=[
                store,
                logs.Recorder(str(path), snapshot_every=100, metadata={'purpose': 'test'}),
            ],
        )
    return path, result, store, agent


@pytest.mark.slow
def test_recorded_run_reads_back_bit_for_bit(slider_log):
    path, result, store, agent = slider_log
    episode = logs.read(path, images=True)
    assert episode.complete and len(episode) == 300
    assert np.array_equal(episode.rewards, result.rewards)
    assert np.array_equal(episode.actions, result.actions)
    assert np.array_equal(episode.observations, np.array(store.observations))
    assert np.array_equal(episode.initial_observation, store.initial)
    assert np.array_equal(episode.steps, np.arange(300))
    assert np.allclose(episode.times, 0.05 * np.arange(1, 301))
    assert np.array_equal(episode.states["x"], [s["x"] for s in store.states])
    assert episode.states["in_band"].dtype == bool and np.array_equal(
        episode.states["in_band"], [s["in_band"] for s in store.states]
    )
    # The view is the observation's first 25 elements at 8 bits; the camera frame is what pixelize averaged.
    assert episode.views.shape == (300, 5, 5) and episode.frames.shape == (300, 32, 32, 3)
    assert (
        np.abs(episode.views.reshape(300, 25) / 255 - episode.observations[:, :25]).max()
        <= 0.5 / 255 + 1e-12
    )
    assert np.allclose(pixelize(episode.frames[-1], 5).ravel(), episode.observations[-1, :25])
    # Agent fields are the agent's own at the last step.
    assert (
        episode.agent["n_features"][-1] == agent.n_features
        and episode.agent["n_pairs"][-1] == agent.n_pairs
    )
    last_active = np.flatnonzero(agent.feature_activity)
    assert np.array_equal(episode.agent["active_features"][-1], last_active)
    assert np.array_equal(episode.agent["activity"][-1], agent.feature_activity[last_active])
    expected_attended = -1 if agent.attended_feature is None else agent.attended_feature
    assert episode.agent["attended_feature"][-1] == expected_attended

    meta = episode.metadata
    assert meta["world"] == "slider" and meta["world_seed"] == 4 and meta["steps_requested"] == 300
    assert "seed" not in meta and episode.world_seed == 4 and episode.run_seed is None
    assert meta["agent_config"] == agent.config.to_dict()
    assert meta["reward_band"] == [-0.2, 0.2] and meta["time_base"] == "simulation"
    assert meta["argv"] == sys.argv and {"numpy", "mcap", "protobuf", "python"} <= set(
        meta["versions"]
    )
    assert meta["purpose"] == "test"
    assert (
        episode.end["steps"] == 300
        and episode.end["interrupted"] is False
        and episode.end["error"] is None
    )


@pytest.mark.slow
def test_iter_steps_matches_read(slider_log):
    path = slider_log[0]
    episode = logs.read(path, images=True)
    records = list(logs.iter_steps(path))
    assert [r.step for r in records] == list(range(300))
    assert np.array_equal([r.observation for r in records], episode.observations)
    assert np.array_equal([r.reward for r in records], episode.rewards)
    assert np.array_equal([r.frame for r in records], episode.frames)
    assert all(r.state["x"] == x for r, x in zip(records, episode.states["x"]))


def test_schemas_are_valid_and_images_have_foxglove_fields(slider_log):
    path = slider_log[0]
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == {
            "/observation",
            "/action",
            "/reward",
            "/agent",
            "/world/state",
            "/camera",
            "/view",
        }
        for channel in topics.values():
            schema = summary.schemas[channel.schema_id]
            assert channel.message_encoding == "protobuf" and schema.encoding == "protobuf"
            names = {fd.name for fd in FileDescriptorSet.FromString(schema.data).file}
            assert "google/protobuf/timestamp.proto" in names
            assert summary.statistics.channel_message_counts[channel.id] == 300
        for topic in ("/camera", "/view"):
            schema = summary.schemas[topics[topic].schema_id]
            assert schema.name == "foxglove.RawImage"
        counts = {}
        # Log times: the run's wall-clock start, plus the simulated time after the step.
        start_ns = json.loads(next(reader.iter_metadata()).metadata["start_ns"])
        assert abs(start_ns / 1e9 - time.time()) < 3600
        for _, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            assert (
                decoded.timestamp.ToNanoseconds()
                == message.log_time
                == start_ns + (message.sequence + 1) * 50_000_000
            )
            if channel.topic in ("/camera", "/view"):
                fields = [f.name for f in decoded.DESCRIPTOR.fields]
                assert fields == [
                    "timestamp",
                    "frame_id",
                    "width",
                    "height",
                    "encoding",
                    "step",
                    "data",
                ]
                channels = {"rgb8": 3, "mono8": 1}[decoded.encoding]
                assert decoded.frame_id == channel.topic[1:]
                assert (
                    decoded.step == decoded.width * channels
                    and len(decoded.data) == decoded.height * decoded.step
                )
            else:
                assert decoded.step == message.sequence
        assert set(counts.values()) == {300}
        attachments = list(reader.iter_attachments())
    assert [a.name for a in attachments] == [
        "snapshot/100/agent",
        "snapshot/200/agent",
        "snapshot/300/agent",
    ]


def test_snapshots_resume_the_agent(slider_log, tmp_path):
    path, _, _, agent = slider_log
    episode = logs.read(path)
    assert [(s.steps, s.name) for s in episode.snapshots] == [
        (100, "snapshot/100/agent"),
        (200, "snapshot/200/agent"),
        (300, "snapshot/300/agent"),
    ]
    final = becca.Agent.load(logs.load_snapshot(path, out=tmp_path / "final.npz"))
    assert final.steps == 300 and final.n_features == agent.n_features
    assert all(
        np.array_equal(a, b) for a, b in zip(final.feature_vectors(), agent.feature_vectors())
    )
    middle = becca.Agent.load(logs.load_snapshot(path, 1))
    assert middle.steps == 200
    with pytest.raises(ValueError, match="index 3 is out of range.*3 snapshots"):
        logs.load_snapshot(path, 3)


def test_world_without_clock_or_camera_and_every_state_kind(tmp_path):
    path = tmp_path / "walk.mcap"
    store = Store()
    world = Walk()
    becca.run(
        becca.Agent(10, 2, seed=0),
        world,
        120,
        seed=1,
        callbacks=[store, logs.Recorder(str(path), snapshot_every=0)],
    )
    episode = logs.read(path, images=True)
    assert np.allclose(episode.times, np.arange(1, 121) / STEP_RATE_HZ)
    assert episode.metadata["time_base"] == "step index at 100 Hz"
    assert episode.frames is None and episode.views is None and episode.snapshots == []
    assert np.array_equal(episode.observations, np.array(store.observations))
    s = episode.states
    assert s["cell"].dtype == np.int64 and np.array_equal(
        s["cell"], [x["cell"] for x in store.states]
    )
    assert np.array_equal(s["position"], [x["position"] for x in store.states])
    assert np.array_equal(s["goal"], [x["goal"] for x in store.states])
    assert list(s["zone"]) == [x["zone"] for x in store.states]
    assert s["grid"].shape == (120, 2, 2) and np.array_equal(
        s["grid"], [x["grid"] for x in store.states]
    )
    assert s["tags"] == [x["tags"] for x in store.states]
    assert np.array_equal(s["step"], np.arange(1, 121))
    assert np.array_equal(s["joint.angle"], [x["joint"]["angle"] for x in store.states])
    fields = {f["key"]: f["field"] for f in episode.metadata["state_fields"]}
    assert fields["step"] == "state_step" and fields["joint.angle"] == "joint_angle"
    with pytest.raises(ValueError, match="has no agent snapshots"):
        logs.load_snapshot(path)


def test_camera_every_k_steps_and_off(tmp_path):
    with Slider() as world:
        becca.run(
            becca.Agent(50, 2, seed=0),
            world,
            20,
            seed=0,
            callbacks=[logs.Recorder(str(tmp_path / "k.mcap"), camera=3)],
        )
        becca.run(
            becca.Agent(50, 2, seed=0),
            world,
            20,
            seed=0,
            callbacks=[logs.Recorder(str(tmp_path / "off.mcap"), camera=False)],
        )
    every = logs.read(tmp_path / "k.mcap", images=True)
    assert np.array_equal(every.frame_steps, np.arange(0, 20, 3)) and len(every.views) == 20
    off = logs.read(tmp_path / "off.mcap", images=True)
    assert off.frames is None and off.metadata["camera"] is None and len(off.views) == 20


def test_ctrl_c_and_exceptions_close_the_file(tmp_path):
    result = becca.run(
        becca.Agent(10, 2, seed=0),
        Walk("interrupt", at=51),
        200,
        seed=0,
        callbacks=[logs.Recorder(str(tmp_path / "int.mcap"))],
    )
    episode = logs.read(tmp_path / "int.mcap")
    assert result.interrupted and len(episode) == 50 and episode.end["interrupted"] is True
    assert np.array_equal(episode.rewards, result.rewards)

    with pytest.raises(RuntimeError, match="planted crash"):
        becca.run(
            becca.Agent(10, 2, seed=0),
            Walk("crash", at=31),
            200,
            seed=0,
            callbacks=[logs.Recorder(str(tmp_path / "crash.mcap"))],
        )
    episode = logs.read(tmp_path / "crash.mcap")
    assert len(episode) == 30 and episode.complete and "planted crash" in episode.end["error"]


@pytest.mark.parametrize(
    "fault,match",
    [
        ("new_key", "key 'surprise' at step 9 that was not in the first state"),
        ("lost_key", "lacks key 'zone' at step 9"),
    ],
)
def test_state_keys_must_not_change(tmp_path, fault, match):
    path = tmp_path / "changed.mcap"
    with pytest.raises(ValueError, match=match):
        becca.run(
            becca.Agent(10, 2, seed=0),
            Walk(fault, at=10),
            50,
            seed=0,
            callbacks=[logs.Recorder(str(path))],
        )
    episode = logs.read(path)  # still a complete file, up to the step before
    assert len(episode) == 9 and "ValueError" in episode.end["error"]


def test_existing_file_is_not_overwritten_without_force(tmp_path):
    path = tmp_path / "taken.mcap"
    path.write_bytes(b"precious")
    with pytest.raises(FileExistsError, match="already exists; not overwriting.*force=True"):
        becca.run(becca.Agent(10, 2, seed=0), Walk(), 10, callbacks=[logs.Recorder(str(path))])
    assert path.read_bytes() == b"precious"
    becca.run(
        becca.Agent(10, 2, seed=0), Walk(), 10, callbacks=[logs.Recorder(str(path), force=True)]
    )
    assert len(logs.read(path)) == 10


@pytest.mark.parametrize(
    "options,match",
    [
        ({"snapshot_every": -1}, "snapshot_every must be None or an integer >= 0"),
        ({"snapshot_every": 2.5}, "snapshot_every must be None or an integer >= 0"),
        ({"camera": "yes"}, "camera must be True, False or an integer >= 0"),
        ({"metadata": {"format": "mine"}}, "metadata key 'format' is reserved"),
    ],
)
def test_bad_recorder_options(tmp_path, options, match):
    with pytest.raises(ValueError, match=match):
        logs.Recorder(tmp_path / "x.mcap", **options)
    assert not (tmp_path / "x.mcap").exists()


@pytest.mark.slow
def test_truncated_file_reads_its_complete_chunks_with_a_warning(tmp_path):
    full = tmp_path / "full.mcap"
    becca.run(
        becca.Agent(10, 2, seed=0), Walk(), 1000, seed=0, callbacks=[logs.Recorder(str(full))]
    )
    data = full.read_bytes()
    whole = logs.read(full)
    with open(full, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert len(chunks) == 5
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(
        data[: chunks[2].chunk_start_offset + chunks[2].chunk_length // 2]
    )  # in the middle of the third chunk
    with pytest.warns(RuntimeWarning, match="ends early.*read 400 complete steps"):
        part = logs.read(cut)
    assert len(part) == 400 and part.end is None and not part.complete
    assert np.array_equal(part.observations, whole.observations[:400])
    assert np.array_equal(part.rewards, whole.rewards[:400])
    with pytest.warns(RuntimeWarning, match="ends early"):
        assert len(list(logs.iter_steps(cut))) == 400

    for size in (30, 300):  # inside the header, inside the metadata record
        cut.write_bytes(data[:size])
        with pytest.raises(ValueError, match="cut.mcap' ends before its BECCA metadata record"):
            logs.read(cut)


def test_files_that_are_not_becca_logs(tmp_path):
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(np.random.default_rng(0).bytes(5000))
    with pytest.raises(ValueError, match="garbage.mcap' is not an MCAP file"):
        logs.read(garbage)
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    with pytest.raises(ValueError, match="empty.mcap' is not an MCAP file"):
        logs.read(empty)
    foreign = tmp_path / "foreign.mcap"
    with open(foreign, "wb") as f:
        writer = Writer(f)
        writer.start()
        channel = writer.register_channel(
            "/chatter", "json", writer.register_schema("s", "jsonschema", b"{}")
        )
        writer.add_message(channel, 1, b"{}", 1)
        writer.finish()
    with pytest.raises(ValueError, match="foreign.mcap' is an MCAP file but not a BECCA log"):
        logs.read(foreign)
    with pytest.raises(ValueError, match="not a BECCA log"):
        logs.read_metadata(foreign)


KILLED_RUN = """
import sys
sys.path.insert(0, {tests!r})
import becca
from becca import Callback
from testbed import logs
from test_logs import Walk

class Tell(Callback):
    def on_step(self, step, agent, world):
        if (step.index + 1) % 100 == 0:
            print(step.index + 1, flush=True)

becca.run(becca.Agent(10, 2, seed=5), Walk(), 10**7, seed=6, callbacks=[Tell(), logs.Recorder({path!r})])
"""


@pytest.mark.slow
def test_sigkill_leaves_a_readable_prefix(tmp_path):
    path = tmp_path / "killed.mcap"
    script = KILLED_RUN.format(tests=str(Path(__file__).parent), path=str(path))
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        for line in child.stdout:
            if int(line) >= 5 * STEPS_PER_CHUNK or time.monotonic() > deadline:
                break
        child.send_signal(signal.SIGKILL)
        child.wait(30)
    finally:
        child.kill()
        child.stdout.close()
    assert child.returncode == -signal.SIGKILL
    with pytest.warns(RuntimeWarning, match="ends early"):
        episode = logs.read(path)
    assert (
        episode.end is None
        and len(episode) % STEPS_PER_CHUNK == 0
        and len(episode) >= 4 * STEPS_PER_CHUNK
    )
    # Every step that was kept is the step the run made: rerun it with the same seeds.
    rerun = becca.run(becca.Agent(10, 2, seed=5), Walk(), len(episode), seed=6)
    assert np.array_equal(episode.rewards, rerun.rewards) and np.array_equal(
        episode.actions, rerun.actions
    )


def test_import_becca_does_not_import_mcap():
    code = "import sys, becca; bad = [m for m in ('mcap', 'mcap_protobuf', 'google.protobuf', 'testbed.logs') if m in sys.modules]; print(bad)"
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env=dict(os.environ),
    )
    assert out.stdout.strip() == "[]"


def test_baselines_record_without_introspection_or_snapshots(tmp_path):
    from becca.baselines import make_agent

    world = Walk()
    agent = make_agent("qlearning", world, seed=0)
    result = becca.run(
        agent,
        world,
        50,
        seed=0,
        callbacks=[logs.Recorder(str(tmp_path / "q.mcap"), snapshot_every=10)],
    )
    episode = logs.read(tmp_path / "q.mcap")
    assert np.array_equal(episode.actions, result.actions) and episode.snapshots == []
    assert episode.metadata["agent_class"] == "becca.baselines.QLearningAgent"
    assert set(episode.agent["attended_feature"]) == {-1} and not episode.agent["n_features"].any()


class FailingSave(becca.Agent):
    def save(self, path):
        raise OSError("disk full")


def test_a_failed_final_snapshot_still_finishes_the_log(tmp_path):
    with pytest.warns(
        RuntimeWarning, match="no final agent snapshot, agent.save failed.*disk full"
    ):
        becca.run(
            FailingSave(10, 2, seed=0),
            Walk(),
            30,
            seed=0,
            callbacks=[logs.Recorder(str(tmp_path / "f.mcap"))],
        )
    episode = logs.read(tmp_path / "f.mcap")
    assert episode.complete and len(episode) == 30 and episode.snapshots == []


def test_a_version_1_log_reads_its_seed_as_world_seed(tmp_path, monkeypatch):
    """Version 1 logs named the seed world.reset got ``seed``; the reader calls it world_seed."""
    import worlds
    from testbed.logs import recorder

    class Version1Writer(Writer):
        def add_metadata(self, name, data):
            if name == "becca":
                data = {("seed" if k == "world_seed" else k): v for k, v in data.items()}
                data["format_version"] = "1"
            super().add_metadata(name, data)

    monkeypatch.setattr(recorder, "Writer", Version1Writer)
    path = tmp_path / "v1.mcap"
    with worlds.make("grid_1D") as world:
        agent = becca.Agent(world.n_observations, world.n_actions, seed=0)
        becca.run(agent, world, 20, seed=5, callbacks=[logs.Recorder(str(path))])
    monkeypatch.undo()
    episode = logs.read(path)
    assert episode.metadata["format_version"] == 1 and "seed" not in episode.metadata
    assert episode.world_seed == 5 and len(episode) == 20
