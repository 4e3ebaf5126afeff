"""``becca replay``: render a recorded run (MCAP) to a video."""

from __future__ import annotations

import argparse

from .common import existing_log, writable


def add_parser(commands) -> None:
    """Add ``replay`` to the subcommands ``commands``."""
    p = commands.add_parser("replay", help="render a recorded run to a video")
    p.add_argument("log", help="MCAP file written by 'becca run --record'")
    p.add_argument("--video", required=True, metavar="MP4", help="the video to write (overwritten)")
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    log = existing_log(args.log)
    video = writable(args.video, "--video", suffixes=(".mp4",))
    from ..replay import replay_video

    frames = replay_video(log, video)
    print(f"video: {video} ({frames} frames)")
    return 0
