"""testbed.replay and testbed.report on real recorded runs of the MuJoCo mural and a classic world."""

from __future__ import annotations

import cv2
import imageio_ffmpeg
import numpy as np
import pytest

import becca
import worlds
from testbed import logs
from testbed.replay import CAPTION, replay_video
from testbed.report import _bands, feature_images, moving_average, report_figure, write_report

STEPS = 400


@pytest.fixture(scope="module")
def mural_log(tmp_path_factory):
    """A recorded mural run (64x64 camera, 5x5 view) with BECCA and its final snapshot."""
    path = tmp_path_factory.mktemp("replay") / "mural.mcap"
    with worlds.make("mural") as world:
        agent = becca.Agent(world.n_observations, world.n_actions, seed=1)
        becca.run(agent, world, STEPS, seed=2, callbacks=[logs.Recorder(str(path))])
    return path, agent


def record(name: str, steps: int, path):
    world = worlds.make(name)
    becca.run(
        becca.Agent(world.n_observations, world.n_actions, seed=0),
        world,
        steps,
        seed=0,
        callbacks=[logs.Recorder(str(path))],
    )
    return path


@pytest.fixture(scope="module")
def fruit_log(tmp_path_factory):
    """A recorded fruit run: no camera, no pixel view, no clock."""
    return record("fruit", 300, tmp_path_factory.mktemp("replay") / "fruit.mcap")


@pytest.mark.slow
def test_replay_writes_a_playable_video_with_one_frame_per_step(mural_log, tmp_path):
    path, _ = mural_log
    video = tmp_path / "out" / "mural.mp4"
    assert replay_video(path, video, height=128) == STEPS
    capture = cv2.VideoCapture(str(video))
    try:
        assert capture.isOpened()
        assert capture.get(cv2.CAP_PROP_FPS) == pytest.approx(
            10.0
        )  # real time: 0.1 s of simulation per step
        frames = []
        while True:
            ok, frame = capture.read()
            if not ok:
                break
            frames.append(frame)
    finally:
        capture.release()
    assert len(frames) == STEPS
    # H.264 (what browsers and notebooks play), as ffmpeg itself reads the file.
    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    reader.close()
    assert meta["codec"].startswith("h264") and meta["size"] == (128 + 6 + 128, CAPTION + 128)
    height, width = frames[0].shape[:2]
    assert height == CAPTION + 128 and width == 128 + 6 + 128
    # The left panel is the camera frame, the right one the 5x5 view, up to H.264 compression.
    episode = logs.read(path, images=True)
    for k in (0, STEPS // 2, STEPS - 1):
        left = cv2.cvtColor(frames[k][CAPTION:, :128], cv2.COLOR_BGR2RGB)
        assert (
            np.abs(
                cv2.resize(left, (64, 64), interpolation=cv2.INTER_AREA).astype(float)
                - episode.frames[k]
            ).mean()
            < 12
        )
        right = cv2.cvtColor(frames[k][CAPTION:, 134:], cv2.COLOR_BGR2GRAY)
        assert (
            np.abs(
                cv2.resize(right, (5, 5), interpolation=cv2.INTER_AREA).astype(float)
                - episode.views[k]
            ).mean()
            < 12
        )


@pytest.mark.slow
def test_replay_of_a_camera_without_a_view(tmp_path):
    path = record("grid_1D", 30, tmp_path / "grid.mcap")  # grid_1D renders a picture of its cells
    assert replay_video(path, tmp_path / "grid.mp4") == 30
    capture = cv2.VideoCapture(str(tmp_path / "grid.mp4"))
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == 30 and capture.get(cv2.CAP_PROP_FPS) == 30
    capture.release()


@pytest.mark.slow
def test_replay_range_and_bad_input(mural_log, fruit_log, tmp_path):
    path, _ = mural_log
    assert replay_video(path, tmp_path / "part.mp4", start=100, stop=200, every=10, fps=5) == 10
    capture = cv2.VideoCapture(str(tmp_path / "part.mp4"))
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == 10
    capture.release()
    with pytest.raises(ValueError, match="fruit.mcap' has no camera or pixel-view images"):
        replay_video(fruit_log, tmp_path / "fruit.mp4")
    with pytest.raises(ValueError, match="no frames in steps"):
        replay_video(path, tmp_path / "none.mp4", start=STEPS + 10)
    with pytest.raises(ValueError, match="height must be an integer in"):
        replay_video(path, tmp_path / "x.mp4", height=4)
    with pytest.raises(ValueError, match="every must be an integer >= 1"):
        replay_video(path, tmp_path / "x.mp4", every=0)


@pytest.mark.slow
def test_report_writes_a_png_with_features_of_the_last_snapshot(mural_log, tmp_path):
    path, agent = mural_log
    episode = logs.read(path)
    images, reason = feature_images(episode, path)
    assert reason is None and len(images) == agent.n_features > 0
    vectors = agent.feature_vectors()
    for index, image in images:
        assert image.shape == (5, 5)
        v = vectors[index]
        if not np.any(v[58:]):  # a feature of pixels alone: pixel weight minus complement weight
            assert np.allclose(image.ravel(), v[:25] - v[25:50])
    out = write_report(path, tmp_path / "figs" / "report.png")
    picture = cv2.imread(str(out))
    assert picture is not None and picture.shape == (850, 1300, 3)
    assert picture.std() > 10  # something was drawn


@pytest.mark.slow
def test_report_of_a_world_without_pixels(fruit_log, tmp_path):
    episode = logs.read(fruit_log)
    assert feature_images(episode, fruit_log) == ([], "the observation is not pixels")
    out = write_report(fruit_log, tmp_path / "fruit.png", window=10)
    assert cv2.imread(str(out)) is not None
    with pytest.raises(ValueError, match="window must be an integer >= 1"):
        write_report(fruit_log, tmp_path / "bad.png", window=0)


@pytest.mark.slow
def test_report_figure_is_a_figure_the_caller_saves(fruit_log, tmp_path):
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    fig = report_figure(fruit_log, window=10)
    assert isinstance(fig, Figure) and not plt.get_fignums()  # nothing left open in pyplot
    assert fig.get_size_inches().tolist() == [13.0, 8.5]
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    assert any("reward" in title.lower() for title in titles), titles
    assert fig._suptitle.get_text().startswith("fruit")
    assert not list(tmp_path.iterdir())  # nothing written until the caller saves it
    fig.savefig(tmp_path / "fruit.svg")
    assert (tmp_path / "fruit.svg").read_text().lstrip().startswith("<?xml")


def test_moving_average_and_reward_bands():
    values = np.random.default_rng(0).random(50)
    expected = [values[i : i + 7].mean() for i in range(44)]
    assert np.allclose(moving_average(values, 7), expected)
    assert moving_average(values[:3], 7).size == 0
    assert _bands((0.4, 0.6), ["pan", "gaze_x"]) == {"gaze_x": (0.4, 0.6)}
    assert _bands(((0.4, 0.6), (0.3, 0.7)), ["pan", "gaze_x", "tilt", "gaze_y"]) == {
        "gaze_x": (0.4, 0.6),
        "gaze_y": (0.3, 0.7),
    }
    assert _bands({"x": [1, 2]}, ["x", "y"]) == {"x": (1.0, 2.0)}
    assert _bands(None, ["x"]) == {}


@pytest.mark.slow
def test_report_draws_the_relevance_of_the_snapshot_agent(tmp_path):
    """The relevance panel reads the log's last agent: real sensors count, coin flips do not."""
    world = worlds.make("grid_1D_noise", n_distractors=12)
    agent = becca.Agent(world.n_observations, world.n_actions, seed=0)
    path = tmp_path / "noise.mcap"
    becca.run(agent, world, 3000, seed=0, callbacks=[logs.Recorder(path, snapshot_every=1000)])
    from testbed.report import snapshot_agent

    loaded, reason = snapshot_agent(logs.read(path), path)
    assert reason is None
    weights = loaded.relevance()["observation"]
    assert weights[:3].min() > 0.5 and weights[3:].max() == 0.0
    out = write_report(path, tmp_path / "noise.png")
    assert out.stat().st_size > 10_000
