"""``stickslip animate RESULT_DIR --out robot.gif``: the robot of a closed-loop result drawn from above.

Every option is checked (one line naming the option, the value and what is allowed; exit 2) before the run is
re-played (:mod:`stickslip.report.animate.replay`) and drawn (:mod:`stickslip.report.animate.render`).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from stickslip.cli.arguments import out_path
from stickslip.common import progress
from stickslip.common.validation import ParameterError, check_real

__all__ = ["GIF_FPS", "add_parser", "check_options", "cmd_animate"]

GIF_FPS = (1, 2, 4, 5, 10, 20, 25, 50)
"""Frame rates a GIF plays exactly: its frame delays are whole hundredths of a second (and browsers slow
delays below 0.02 s down)."""
SPEED = (0.1, 100.0)
FPS = (1, 60)
SIZE = (320, 1920)
DEVIATION_WARN = 1e-9
"""Re-play deviation from the log [m] above which a warning is printed."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add the ``animate`` subcommand to the CLI's subparsers."""
    an = sub.add_parser("animate", help="draw a closed-loop result's robot from above as a GIF/MP4 (or a PNG)")
    an.add_argument("folder", type=Path, metavar="RESULT_DIR", help="folder of one closed-loop scenario's run")
    an.add_argument(
        "--out", required=True, type=out_path, metavar="FILE", help="robot.gif, robot.mp4 or frame.png"
    )
    an.add_argument("--controller", default="neural", help="neural (default) or fixed")
    an.add_argument("--speed", type=float, default=2.0,
                    help="robot seconds per second of playback (1: real time; default 2)")  # fmt: skip
    an.add_argument("--fps", type=float, default=20.0,
                    help="frames per second (default 20; a GIF: 1, 2, 4, 5, 10, 20, 25 or 50)")  # fmt: skip
    an.add_argument("--start", type=float, default=0.0, metavar="S",
                    help="robot time of the first frame [s] (default 0; the .png still's time)")  # fmt: skip
    an.add_argument("--end", type=float, default=None, metavar="S",
                    help="robot time of the last frame [s] (default: the end of the run)")  # fmt: skip
    an.add_argument("--size", type=float, default=640, metavar="PX",
                    help="frame width [px], even (default 640; height 5/8 of it)")  # fmt: skip


def check_options(args: argparse.Namespace, t_end: float) -> tuple[float, float, float, float, int]:
    """(speed, fps, start, end, width) from the parsed ``args`` for a run that lasts ``t_end`` [s], or
    :class:`ParameterError` naming the first bad one."""
    suffix = args.out.suffix.lower()
    speed = check_real("--speed", args.speed, low=SPEED[0], high=SPEED[1])
    fps = check_real("--fps", args.fps, low=FPS[0], high=FPS[1])
    if suffix == ".gif" and fps not in GIF_FPS:
        raise ParameterError(
            f"--fps = {args.fps:g} for a GIF; allowed: {', '.join(map(str, GIF_FPS))} (its frame delays are "
            f"whole hundredths of a second; any {FPS[0]} … {FPS[1]} for .mp4)"
        )
    size = check_real("--size", args.size, low=SIZE[0], high=SIZE[1])
    if size != math.floor(size) or int(size) % 2:
        raise ParameterError(f"--size = {args.size:g}; allowed: an even whole number of pixels, {SIZE[0]} … "
                             f"{SIZE[1]} (video encoders need even sizes)")  # fmt: skip
    start = check_real("--start", args.start, low=0.0, high=t_end, high_open=True)
    end = t_end if args.end is None else check_real("--end", args.end, low=start, low_open=True, high=t_end)
    return speed, fps, start, end, int(size)


def _check_out(out: Path) -> None:
    from stickslip.report.animate.render import FORMATS, ffmpeg_available

    suffix = out.suffix.lower()
    if out.is_dir():
        raise ParameterError(f"--out {out} is a folder; allowed: a file name ending in .gif, .mp4 or .png")
    if suffix not in FORMATS:
        raise ParameterError(f"--out {out}: unknown format {suffix or '(none)'!r}; allowed: .gif, .mp4 (needs "
                             "ffmpeg), .png (one still)")  # fmt: skip
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise ParameterError(f"--out {out}: folder {parent} does not exist; allowed: a file in an existing folder")
    import os
    import tempfile

    writable = os.access(parent, os.W_OK | os.X_OK)
    if writable:  # os.access says yes to root everywhere (even /proc): try a file there before any work
        try:
            with tempfile.NamedTemporaryFile(dir=parent, prefix=".stickslip-probe-"):
                pass
        except OSError:
            writable = False
    if not writable:
        raise ParameterError(f"--out {out}: folder {parent} cannot be written; allowed: a writable folder")
    if suffix == ".mp4" and not ffmpeg_available():
        raise ParameterError(f"--out {out}: .mp4 needs ffmpeg, which is not on PATH; allowed: install ffmpeg, or "
                             f"--out {out.with_suffix('.gif')}")  # fmt: skip


def cmd_animate(args: argparse.Namespace) -> int:
    """Run ``stickslip animate``; returns the exit code (ParameterError propagates to the CLI: exit 2)."""
    from stickslip.common.budget import format_bytes, memory_limit
    from stickslip.report.animate.geometry import frame_times
    from stickslip.report.animate.replay import load_run, replay

    _check_out(args.out)
    run = load_run(args.folder, args.controller)
    speed, fps, start, end, width = check_options(args, run.t_end)
    times = frame_times(start, end, speed, fps)
    if args.out.suffix.lower() == ".png":
        times = times[:1]
    from stickslip.report.animate.render import figure_height, write_animation

    height = figure_height(width)
    # A GIF is assembled in memory: measured 0.59 MB a 640×400 frame (its palette image and the encoder's
    # copies, 2.3 bytes a pixel) over about 270 MB for Python, matplotlib and the compiled plant.
    need = times.size * width * height * 2.5 + 300e6
    if args.out.suffix.lower() == ".gif" and need > memory_limit():
        raise ParameterError(
            f"animate: {times.size} frames of {width}×{height} px need about {format_bytes(need)}, more than the "
            f"limit {format_bytes(memory_limit())}; allowed: fewer frames (a larger --speed, a lower --fps, "
            "--start/--end) or a smaller --size"
        )
    t0 = time.perf_counter()
    rp = replay(run, times, window=speed / fps)
    t_replay = time.perf_counter() - t0
    print(f"animate: re-played {run.scenario} ({run.controller}) to {rp.times[-1]:.3g} s in {t_replay:.2f} s; "
          f"largest deviation from the log: {rp.max_deviation:.3g} m in X/Y, {rp.max_deviation_phi:.3g} rad in "
          "phi", flush=True)  # fmt: skip
    if rp.max_deviation > DEVIATION_WARN:
        print(f"stickslip: warning: the re-play departs from the logged trajectory by {rp.max_deviation:.3g} m "
              "(a result from another version?); the robot drawn is the re-play, the trace the log",
              file=sys.stderr)  # fmt: skip
    t1 = time.perf_counter()
    with progress.bar("[animate]", float(times.size), enabled=times.size > 20) as _:
        out = write_animation(run, rp, args.out, speed=speed, fps=fps, width=width,
                              tick=lambda: progress.advance(1.0))  # fmt: skip
    progress.clear()
    elapsed = time.perf_counter() - t1
    robot_time = float(times[-1] - times[0]) if times.size > 1 else 0.0
    if out.suffix.lower() == ".png":
        print(f"animate: wrote {out}: the frame at t = {times[0]:.3g} s, {width}×{height} px")
    else:
        per = f", {elapsed / robot_time:.2f} s per robot second" if robot_time > 0 else ""
        print(f"animate: wrote {out}: {times.size} frames, {width}×{height} px, t = {times[0]:.3g} … "
              f"{times[-1]:.3g} s played ×{speed:g} at {fps:g} fps ({times.size / fps:.1f} s), drawn in "
              f"{elapsed:.1f} s{per}")  # fmt: skip
    return 0
