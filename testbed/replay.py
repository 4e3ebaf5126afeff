"""Replay a recorded run (a BECCA log, :mod:`testbed.logs`) as a video.

Each video frame shows the camera frame and the pixel view side by side, scaled to
``height`` pixels with nearest-neighbour interpolation (so superpixels stay
square), under a caption with the step, the reward and the attended feature.
Logs without a camera show the view alone, and logs without a view the camera
alone. The video is H.264 (``libx264``, ``yuv420p``) in MP4, written by the ffmpeg
that the ``imageio-ffmpeg`` wheel ships: browsers, notebooks
(``IPython.display.Video``), common players and ``cv2.VideoCapture`` play it.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from testbed.logs import has_steps, iter_steps, no_steps_error, read_metadata
from testbed.logs.reader import StepRecord

__all__ = ["replay_video", "compose_frame"]

CAPTION = 28  # pixels of caption band above the images
GAP = 6  # pixels of grey between the two panels
MAX_FPS = 30.0


def _panel(image: np.ndarray, height: int) -> np.ndarray:
    """``image`` (H, W) or (H, W, C) uint8 RGB(A)/grey, as BGR scaled to ``height`` rows, nearest neighbour."""
    if image.ndim == 2:
        image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
    elif image.shape[2] == 4:
        image = cv2.cvtColor(image, cv2.COLOR_RGBA2BGR)
    else:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2BGR)
    width = max(1, round(image.shape[1] * height / image.shape[0]))
    return cv2.resize(image, (width, height), interpolation=cv2.INTER_NEAREST)


def compose_frame(record: StepRecord, height: int = 256) -> np.ndarray:
    """One BGR video frame for a step: camera | view under a caption (step, reward, attended feature)."""
    panels = [_panel(image, height) for image in (record.frame, record.view) if image is not None]
    if not panels:
        raise ValueError(f"step {record.step} has neither a camera frame nor a pixel view to draw")
    gap = np.full((height, GAP, 3), 128, np.uint8)
    body = panels[0] if len(panels) == 1 else np.hstack([panels[0], gap, panels[1]])
    # H.264 in yuv420p wants even sizes.
    width = body.shape[1] + body.shape[1] % 2
    frame = np.full((CAPTION + height + height % 2, width, 3), 255, np.uint8)
    frame[CAPTION : CAPTION + height, : body.shape[1]] = body
    attended = record.agent["attended_feature"]
    text = f"step {record.step}   reward {record.reward:+.2f}   feature {attended if attended >= 0 else '-'}"
    scale = 0.5 if width >= 300 else 0.35
    cv2.putText(
        frame, text, (6, CAPTION - 9), cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), 1, cv2.LINE_AA
    )
    return frame


def replay_video(
    log_path: str | Path,
    video_path: str | Path,
    *,
    fps: float | None = None,
    height: int = 256,
    start: int = 0,
    stop: int | None = None,
    every: int = 1,
) -> int:
    """Write the steps ``start <= step < stop`` (every ``every``-th) of a log as a video; return the number of frames.

    Args:
        log_path: a BECCA log (MCAP) with a camera or a pixel-view topic.
        video_path: the .mp4 file to write (overwritten; its directory is created).
        fps: frames per second; default real time (one step per ``step`` of log
            time, times ``every``), at most 30.
        height: panel height in pixels, in [16, 2048].
        start, stop: the range of step indices (0-based; ``stop`` None for all).
        every: draw one of every ``every`` steps (>= 1).

    A frame is drawn at each step that has a camera frame (at each step with a view
    when the log has no camera). Raises ``ValueError`` for a log with no images,
    a range with no frames, or bad options.
    """
    if not isinstance(height, (int, np.integer)) or not 16 <= height <= 2048:
        raise ValueError(
            f"replay_video: height must be an integer in [16, 2048] pixels, got {height!r}"
        )
    if not isinstance(every, (int, np.integer)) or every < 1:
        raise ValueError(f"replay_video: every must be an integer >= 1, got {every!r}")
    if (
        not isinstance(start, (int, np.integer))
        or start < 0
        or (stop is not None and (not isinstance(stop, (int, np.integer)) or stop < start))
    ):
        raise ValueError(
            f"replay_video: need integers 0 <= start <= stop, got start={start!r}, stop={stop!r}"
        )
    if fps is not None and not (np.isfinite(fps) and 0 < fps <= 1000):
        raise ValueError(f"replay_video: fps must be in (0, 1000], got {fps!r}")
    meta = read_metadata(log_path)
    if not has_steps(log_path):
        raise no_steps_error(log_path)
    if meta.get("camera") is None and meta.get("view") is None:
        raise ValueError(
            f"{str(log_path)!r} has no camera or pixel-view images to replay (world {meta['world']!r} does not render, or it was recorded with camera=False)"
        )
    key = "frame" if meta.get("camera") is not None else "view"
    if fps is None:
        fps = min(
            MAX_FPS, 1e9 / (float(meta["step_ns"]) * every * (meta["camera"] or {}).get("every", 1))
        )

    video_path = Path(video_path)
    video_path.parent.mkdir(parents=True, exist_ok=True)
    writer = None
    frames = 0
    try:
        for record in iter_steps(log_path, images=True):
            if stop is not None and record.step >= stop:
                break
            if record.step < start or getattr(record, key) is None or (record.step - start) % every:
                continue
            image = cv2.cvtColor(compose_frame(record, height), cv2.COLOR_BGR2RGB)
            if writer is None:
                writer = _h264_writer(video_path, (image.shape[1], image.shape[0]), float(fps))
            writer.send(np.ascontiguousarray(image).tobytes())
            frames += 1
    finally:
        if writer is not None:
            writer.close()
    if frames == 0:
        raise ValueError(
            f"{str(log_path)!r}: no frames in steps [{start}, {stop if stop is not None else 'end'}) to replay"
        )
    return frames


def _h264_writer(path: Path, size: tuple[int, int], fps: float):
    """A started imageio-ffmpeg writer of RGB frames of ``size`` (width, height) to an H.264 MP4."""
    import imageio_ffmpeg

    writer = imageio_ffmpeg.write_frames(
        str(path),
        size,
        fps=fps,
        codec="libx264",
        pix_fmt_in="rgb24",
        pix_fmt_out="yuv420p",
        quality=8,  # imageio's 0-10 scale; 8 keeps the 5x5 view's cells sharp
        macro_block_size=2,  # frames are padded to even sizes already; no resizing
        ffmpeg_log_level="error",
        output_params=["-movflags", "+faststart"],  # playable while it downloads
    )
    writer.send(None)  # start ffmpeg
    return writer
