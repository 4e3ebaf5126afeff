"""Record a run to an MCAP file, one message per topic per step.

:class:`Recorder` is a :class:`becca.Callback`: ``becca.run(..., callbacks=[Recorder(PATH)])``
records a run. Topics (all protobuf, schemas in :mod:`testbed.logs.schemas`):

========================  ======================  ==============================================
topic                     schema                  content
========================  ======================  ==============================================
``/observation``          ``becca.Vector``        the observation the world returned, in [0, 1]
``/action``               ``becca.Vector``        the agent's action, in [0, 1]
``/reward``               ``becca.Scalar``        the reward, in [-1, 1]
``/agent``                ``becca.AgentState``    attended feature, active features, model sizes
``/world/state``          ``becca.WorldState``    ``world.state()``, one field per key
``/camera``               ``foxglove.RawImage``   ``world.render()`` (worlds that render)
``/view``                 ``foxglove.RawImage``   ``world.pixel_view()`` as mono8 (pixel worlds)
``/tf``                   ``foxglove.FrameTransform``  ``world.camera_pose()``: frame ``camera`` in
                                                  ``world`` (worlds with a camera)
========================  ======================  ==============================================

Every message of step ``i`` (0-based) has MCAP sequence number ``i``, and the
``becca.*`` messages also a field ``step`` = ``i``. Its log time is
``start_ns + (i + 1) * step_ns``: the wall clock at the run's start (``start_ns``, ns
since the Unix epoch, in the metadata), so Foxglove's timeline shows when the run was
made, plus the simulated time after the step when the world has a clock (``step_ns``
= ``world.timestep`` in ns), else the step count at :data:`STEP_RATE_HZ`. A metadata
record ``becca`` written before the first message holds the world, its options, the
seed, the agent's config, package versions, the command line, the observation
``world.reset`` returned and the names of the observation and action elements
(``observation_names``, ``action_names``: ``world.observation_names()``, e.g.
``pixel[r,c]`` then ``complement[r,c]``, and ``action[i]``); a record ``becca.end``
written at the end holds how the run ended. In Foxglove, plot e.g.
``/reward.value``, ``/world/state.gaze_x`` or ``/observation.values[3]``, show
``/camera`` and ``/view`` in Image panels and ``/tf`` in a 3D panel (where the camera
looks). Agent snapshots (``agent.save``) are attachments named
``snapshot/<steps done>/<file name>``.

Crash safety: the writer closes a chunk every :data:`STEPS_PER_CHUNK` steps (or at
:data:`MAX_CHUNK_BYTES`), so a run killed outright loses at most that many steps;
Ctrl-C and exceptions reach :meth:`Recorder.on_end`, which finishes the file.
"""

from __future__ import annotations

import dataclasses
import datetime
import sys
import time
import warnings
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

import numpy as np
from mcap.well_known import MessageEncoding
from mcap.writer import CompressionType, Writer
from mcap_protobuf.schema import register_schema

from becca import Agent, __version__
from becca.runner import Callback, RunResult, Step

from ..scratch import scratch_dir
from . import schemas
from .schemas import (
    FORMAT,
    FORMAT_VERSION,
    image_message,
    pose_message,
    stamp,
    to_json,
    view_image,
)

__all__ = [
    "Recorder",
    "FORMAT",
    "FORMAT_VERSION",
    "STEP_RATE_HZ",
    "STEPS_PER_CHUNK",
    "MAX_CHUNK_BYTES",
]

STEP_RATE_HZ = 100.0
"""Log-time rate of worlds without a clock: step ``i`` is logged at ``(i + 1) / 100`` s."""
STEPS_PER_CHUNK = 200
"""Steps per MCAP chunk: the most a run killed with SIGKILL can lose."""
MAX_CHUNK_BYTES = 4 << 20
"""A chunk is also closed when it holds this many uncompressed bytes (bounds memory for big frames)."""

_RESERVED = {
    "world_seed",
    "format",
    "format_version",
    "state_fields",
    "step_ns",
    "start_ns",
    "time_base",
    "observation_names",
    "action_names",
    "camera",
    "view",
    "initial_observation",
}
_VERSIONED = [
    "becca-testbed", "numpy", "mujoco", "dm-control", "gymnasium", "mcap", "mcap-protobuf-support",
    "foxglove-schemas-protobuf", "protobuf", "opencv-python-headless",
]  # fmt: skip


def package_versions() -> dict[str, str]:
    """Installed versions of the packages a run depends on, plus Python's."""
    versions = {"python": sys.version.split()[0]}
    for name in _VERSIONED:
        try:
            versions[name] = importlib_metadata.version(name)
        except importlib_metadata.PackageNotFoundError:
            pass
    return versions


def element_names(names, size: int, what: str) -> list[str]:
    """``names`` as a list of ``size`` strings; ``ValueError`` naming ``what`` otherwise."""
    names = [str(name) for name in names]
    if len(names) != size:
        raise ValueError(f"{what} gave {len(names)} names for {size} elements")
    return names


class Recorder(Callback):
    """Record a run to the MCAP file ``path`` (see the module docstring for its layout).

    Args:
        path: the file to write; its parent directories are created.
        force: overwrite ``path`` if it exists. Without it an existing file raises
            ``FileExistsError`` here, before the run starts.
        snapshot_every: attach an agent snapshot (``agent.save``) every this many
            steps and at the end; ``None`` (default) attaches only the final one; 0
            attaches none. Agents other than :class:`becca.Agent` record no snapshots.
        metadata: extra JSON-serializable entries for the ``becca`` metadata record
            (they replace the recorder's own entries of the same name, except the
            format entries).
        camera: record ``world.render()`` on ``/camera`` every step (True), every
            ``camera`` steps (an int), or never (False or 0).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        force: bool = False,
        snapshot_every: int | None = None,
        metadata: dict[str, Any] | None = None,
        camera: bool | int = True,
    ) -> None:
        self.path = Path(path)
        if snapshot_every is not None and (
            not isinstance(snapshot_every, (int, np.integer))
            or isinstance(snapshot_every, bool)
            or snapshot_every < 0
        ):
            raise ValueError(
                f"snapshot_every must be None or an integer >= 0 (steps), got {snapshot_every!r}"
            )
        if not isinstance(camera, (bool, int, np.integer)) or camera < 0:
            raise ValueError(
                f"camera must be True, False or an integer >= 0 (record a frame every that many steps), got {camera!r}"
            )
        metadata = dict(metadata or {})
        reserved = sorted(_RESERVED.intersection(metadata))
        if reserved:
            raise ValueError(
                f"metadata key {reserved[0]!r} is reserved for the log format; reserved keys: {', '.join(sorted(_RESERVED))}"
            )
        self.user_metadata = {str(k): to_json(v) for k, v in metadata.items()}
        if self.path.is_dir():
            raise IsADirectoryError(
                f"cannot record to {str(self.path)!r}: it is a directory; give a file name such as run.mcap"
            )
        if self.path.exists() and not force:
            raise FileExistsError(
                f"{str(self.path)!r} already exists; not overwriting a recorded log (pass force=True, or --force on the command line)"
            )
        self.force = force
        self.snapshot_every = snapshot_every
        self.camera_every = int(camera)
        self._writer: Writer | None = None
        self._stream = None

    # Callback hooks -----------------------------------------------------------------------------

    def on_start(self, agent, world, observation: np.ndarray, steps: int, seed: int | None) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._stream = open(self.path, "wb" if self.force else "xb")
        except FileExistsError:
            raise FileExistsError(
                f"{str(self.path)!r} already exists; not overwriting a recorded log (pass force=True, or --force on the command line)"
            ) from None
        try:
            self._start(agent, world, observation, steps, seed)
        except BaseException:
            self._stream.close()
            self._stream = None
            self.path.unlink(missing_ok=True)
            raise

    def on_step(self, step: Step, agent, world) -> None:
        if self._writer is None:
            return
        index = step.index
        log_time = self.start_ns + (index + 1) * self.step_ns
        write = self._write

        time_stamp = stamp(log_time)
        write(
            "/observation",
            schemas.Vector(timestamp=time_stamp, step=index, values=step.observation.tolist()),
            log_time,
            index,
        )
        write(
            "/action",
            schemas.Vector(timestamp=time_stamp, step=index, values=step.action.tolist()),
            log_time,
            index,
        )
        write(
            "/reward",
            schemas.Scalar(timestamp=time_stamp, step=index, value=step.reward),
            log_time,
            index,
        )
        write("/agent", self._agent_message(agent, index, time_stamp), log_time, index)
        write("/world/state", self._state_message(world, index, time_stamp), log_time, index)
        if self._camera is not None and index % self.camera_every == 0:
            frame = world.render()
            if frame is not None:
                write(
                    "/camera",
                    image_message(frame, "camera", log_time, f"render() of world {world.name!r}"),
                    log_time,
                    index,
                )
        if self._view is not None:
            view = view_image(self._view(), world.name)
            write(
                "/view",
                image_message(view, "view", log_time, f"pixel_view() of world {world.name!r}"),
                log_time,
                index,
            )
        if self._pose:
            write("/tf", pose_message(world.camera_pose(), time_stamp), log_time, index)

        done = index + 1
        if done % STEPS_PER_CHUNK == 0:
            self._writer.flush()
        if self.snapshot_every and done % self.snapshot_every == 0:
            self._snapshot(agent, done, log_time)

    def on_end(self, result: RunResult, agent, world) -> None:
        if self._writer is None:
            return
        try:
            done = result.steps
            if self.snapshot_every != 0 and done != self._last_snapshot:
                try:
                    self._snapshot(agent, done, self.start_ns + done * self.step_ns)
                except Exception as error:  # the log itself must still be finished
                    warnings.warn(
                        f"{self.path}: no final agent snapshot, agent.save failed ({type(error).__name__}: {error})",
                        RuntimeWarning,
                        stacklevel=2,
                    )
            end = {
                "steps": done,
                "interrupted": result.interrupted,
                "error": result.error,
                "mean_reward": result.mean_reward if done else None,
                "ms_per_step": result.ms_per_step if done else None,
                "wall_seconds": time.perf_counter() - self._t0,
                "ended": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            }
            self._writer.add_metadata("becca.end", {k: to_json(v) for k, v in end.items()})
            self._writer.finish()
        finally:
            self._writer = None
            self._stream.close()
            self._stream = None

    def abandon(self) -> None:
        """Close the file without finishing it, after writing to it failed (a full disk): it
        reads up to its last complete chunk, as the log of a killed run does."""
        self._writer = None
        if self._stream is not None:
            stream, self._stream = self._stream, None
            try:
                stream.close()
            except OSError:  # what was still buffered cannot be written either
                pass

    # Internals ----------------------------------------------------------------------------------

    def _start(self, agent, world, observation, steps, seed) -> None:
        timestep = world.timestep
        self.step_ns = int(round(timestep * 1e9)) if timestep else int(round(1e9 / STEP_RATE_HZ))
        if self.step_ns <= 0:
            raise ValueError(
                f"world {world.name!r}: timestep {timestep!r} s is too small to log (need >= 1 ns)"
            )
        self.start_ns = time.time_ns()
        observation_names = element_names(
            world.observation_names(),
            world.n_observations,
            f"world {world.name!r}: observation_names()",
        )
        action_names = element_names(
            world.action_names(), world.n_actions, f"world {world.name!r}: action_names()"
        )
        self._pose = world.camera_pose() is not None

        self._camera = None
        if self.camera_every:
            frame = world.render()
            if frame is not None:
                probe = image_message(frame, "camera", 0, f"render() of world {world.name!r}")
                self._camera = {
                    "width": probe.width,
                    "height": probe.height,
                    "encoding": probe.encoding,
                    "every": self.camera_every,
                }
        first_view = world.pixel_view()
        self._view = world.pixel_view if first_view is not None else None
        view_info = None
        if first_view is not None:
            view = view_image(first_view, world.name)
            view_info = {"height": view.shape[0], "width": view.shape[1]}

        first_state = world.state()
        self._nested = any(isinstance(v, dict) for v in first_state.values())
        self._fields = schemas.state_fields(first_state)
        self._plan = [(f.key, f.field, f.kind) for f in self._fields]
        self._state_class = schemas.state_message_class(self._fields)
        self._last_snapshot = -1
        self._becca = isinstance(agent, Agent)  # snapshots, config and features are BECCA's
        self._summary = getattr(
            agent, "summary", None
        )  # any agent may offer one (becca.Agent.summary)
        self._snapshot_ok = self._becca

        config = agent.config if self._becca else None
        band = world.reward_band
        if band is None:
            band = world.options.get("reward_band")
        meta = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "world": world.name,
            "world_class": f"{type(world).__module__}.{type(world).__qualname__}",
            "world_options": dict(world.options),
            # The seed world.reset got; a caller that derived it from a run's seed (becca run,
            # sweeps) records that one as run_seed.
            "world_seed": seed,
            "steps_requested": steps,
            "n_observations": int(world.n_observations),
            "n_actions": int(world.n_actions),
            "timestep": timestep,
            # What the offset from start_ns counts: simulated time, or steps at a fixed rate.
            "time_base": "simulation" if timestep else f"step index at {STEP_RATE_HZ:g} Hz",
            "step_ns": self.step_ns,
            "start_ns": self.start_ns,
            "observation_names": observation_names,
            "action_names": action_names,
            "agent_class": f"{type(agent).__module__}.{type(agent).__qualname__}",
            "agent_config": dataclasses.asdict(config)
            if dataclasses.is_dataclass(config) and not isinstance(config, type)
            else config,
            "versions": package_versions(),
            "argv": list(sys.argv),
            "started": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "state_fields": [f.as_dict() for f in self._fields],
            "camera": self._camera,
            "view": view_info,
            "reward_band": band,
            "snapshot_every": self.snapshot_every,
            "initial_observation": np.asarray(observation, dtype=np.float64),
        }
        entries = {k: to_json(v) for k, v in meta.items()}
        entries.update(self.user_metadata)

        writer = Writer(self._stream, chunk_size=MAX_CHUNK_BYTES, compression=CompressionType.ZSTD)
        writer.start(profile="becca", library=f"becca/{__version__}")
        writer.add_metadata("becca", entries)
        classes = {
            "/observation": schemas.Vector,
            "/action": schemas.Vector,
            "/reward": schemas.Scalar,
            "/agent": schemas.AgentState,
            "/world/state": self._state_class,
        }
        if self._camera is not None:
            classes["/camera"] = schemas.RawImage
        if self._view is not None:
            classes["/view"] = schemas.RawImage
        if self._pose:
            classes["/tf"] = schemas.FrameTransform
        schema_ids: dict[Any, int] = {}
        self._channels = {}
        for topic, cls in classes.items():
            if cls not in schema_ids:
                schema_ids[cls] = register_schema(writer, cls)
            self._channels[topic] = writer.register_channel(
                topic, MessageEncoding.Protobuf, schema_ids[cls]
            )
        writer.flush()
        self._writer = writer
        self._t0 = time.perf_counter()

    def _write(self, topic: str, message, log_time: int, index: int) -> None:
        self._writer.add_message(
            self._channels[topic], log_time, message.SerializeToString(), log_time, index
        )

    def _agent_message(self, agent, index: int, time_stamp: dict[str, int]):
        counts = self._summary() if self._summary is not None else {}
        attended = agent.attended_feature if self._becca else None
        message = schemas.AgentState(
            timestamp=time_stamp,
            step=index,
            attended_feature=-1 if attended is None else int(attended),
            n_groups=int(counts.get("groups", 0)),
            n_features=int(counts.get("features", 0)),
            n_pairs=int(counts.get("pairs", 0)),
        )
        if self._becca:
            activity = agent.feature_activity
            activity = np.asarray(activity, dtype=np.float64).ravel()
            active = np.flatnonzero(activity)
            message.active_features.extend(active.tolist())
            message.activity.extend(activity[active].tolist())
        return message

    def _state_message(self, world, index: int, time_stamp: dict[str, int]):
        state = world.state()
        if self._nested:
            state = schemas.flatten_state(state)
        if len(state) != len(self._fields):
            extra = sorted(set(state) - {f.key for f in self._fields})
            if extra:
                raise ValueError(
                    f"world {world.name!r}: state() has key {extra[0]!r} at step {index} that was not in the first state; state() must return the same keys every step"
                )
        values = {}
        for key, field, kind in self._plan:
            try:
                value = state[key]
            except KeyError:
                raise ValueError(
                    f"world {world.name!r}: state() lacks key {key!r} at step {index}; state() must return the same keys every step"
                ) from None
            if kind == "double":
                values[field] = np.nan if value is None else float(value)
            elif kind == "doubles":
                values[field] = np.asarray(value, dtype=np.float64).ravel().tolist()
            elif kind == "int":
                if value != int(value):
                    raise ValueError(
                        f"world {world.name!r}: state {key!r} was an integer in the first state but is {value!r} at step {index}"
                    )
                values[field] = int(value)
            elif kind == "bool":
                values[field] = bool(value)
            elif kind == "strings":
                values[field] = [str(v) for v in value]
            else:
                values[field] = str(value)
        return self._state_class(timestamp=time_stamp, step=index, **values)

    def _snapshot(self, agent, done: int, log_time: int) -> None:
        if not self._snapshot_ok:
            return
        with scratch_dir("snapshot") as tmp:
            agent.save(Path(tmp) / "agent")
            files = [p for p in Path(tmp).rglob("*") if p.is_file()]
            if len(files) != 1:
                warnings.warn(
                    f"agent.save wrote {len(files)} files, expected one; not recording snapshots in {self.path}",
                    stacklevel=2,
                )
                self._snapshot_ok = False
                return
            data = files[0].read_bytes()
            name = f"snapshot/{done}/{files[0].name}"
        self._writer.add_attachment(
            time.time_ns(), log_time, name, "application/octet-stream", data
        )
        self._last_snapshot = done
