"""Drawing the re-played robot from above, frame by frame, into a GIF, an MP4 or a PNG still.

:class:`Scene` builds one matplotlib figure (no pyplot state) with the plane on the left and a panel on the
right, and redraws it for each frame of a :class:`~stickslip.report.animate.replay.Replay`: the leg triangle with
the legs coloured by the fraction of the frame's interval they slipped, the two motors with their eccentric masses
at the frame instant (and a short tail behind each mass, pointing back along its spin), the heading, the reference
(the line x = x_d of eq 21 and the heading φ_d, or the path of a guidance run), the trace of the centre, and a
clock. :func:`write_animation` writes the file whole or not at all.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import secrets
import shutil
import textwrap
from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LinearSegmentedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrow, Polygon
from numpy.typing import NDArray

from stickslip.common.atomic import TEMP_MARK, fsync_folder, write_bytes
from stickslip.report.animate import geometry as geo
from stickslip.report.animate.replay import RecordedRun, Replay

__all__ = ["ECCENTRIC_SCALE", "FORMATS", "Scene", "figure_height", "write_animation"]

FORMATS = (".gif", ".mp4", ".png")
"""Output formats by file suffix: animated GIF, H.264 MP4 (needs ffmpeg on PATH), one PNG still."""
ECCENTRIC_SCALE = 3.0
"""The eccentric masses' radii are drawn this many times larger than r_e, r_d (1 mm would be a dot)."""
TAIL = math.radians(70.0)
"""Angle [rad] of the tail drawn behind each eccentric mass, back along its spin."""
_ASPECT = 0.625
_SLIP_CMAP = LinearSegmentedColormap.from_list("stick_slip", ["#1a9850", "#fee08b", "#d73027"])
_STATE_COLOURS = ("#1a9850", "#d73027", "#bbbbbb")


def figure_height(width: int) -> int:
    """Height [px] of a frame ``width`` px wide (5:8, rounded to even for video encoders)."""
    return 2 * round(width * _ASPECT / 2)


def _wrap(text: str, width: int) -> str:
    return "\n".join(textwrap.wrap(text, width)) or text


class Scene:
    """The figure of one animation and its per-frame update.

    Args:
        run: the recorded run; rp: its re-play at the frame instants; speed: playback speed (1 = real time);
        width: frame width [px] (height :func:`figure_height`).
    """

    def __init__(self, run: RecordedRun, rp: Replay, speed: float, width: int) -> None:
        self.run, self.rp, self.speed = run, rp, speed
        self.width, self.height = width, figure_height(width)
        self.fig = Figure(figsize=(self.width / 100.0, self.height / 100.0), dpi=100)
        self.canvas = FigureCanvasAgg(self.fig)
        self._fs = 8.5 * width / 640.0
        self._build()

    # -- building ---------------------------------------------------------------------------------------------
    def _limits(self) -> tuple[float, float, float, float]:
        run, rp = self.run, self.rp
        t = run.signals["t"]
        sel = (t >= rp.times[0] - run.ts) & (t <= rp.times[-1])
        pts = [np.column_stack([run.signals["X"][sel], run.signals["Y"][sel]]), rp.states[:, :2]]
        reach = run.params.l / math.sqrt(3.0) + ECCENTRIC_SCALE * max(run.params.r_e, run.params.r_d)
        ring = reach * np.array([[1, 0], [-1, 0], [0, 1], [0, -1]], dtype=float)
        pts.append((rp.states[:, None, :2] + ring[None]).reshape(-1, 2))
        if run.path is not None:
            pts.append(run.path)
        else:
            x_d = run.signals["x_d"][sel]
            phi = run.signals["phi_raw"][sel]
            pts.append(np.column_stack([x_d * np.cos(phi), x_d * np.sin(phi)]))
        box = self._ax_box
        aspect = (box[2] * self.width) / (box[3] * self.height)
        return geo.view_limits(np.concatenate(pts), margin=0.1 * run.params.l, aspect=aspect)

    def _build(self) -> None:
        run, fs, p = self.run, self._fs, self.run.params
        self._ax_box = (0.085, 0.10, 0.56, 0.86)
        ax = self.fig.add_axes(self._ax_box)
        self.ax = ax
        x0, x1, y0, y1 = (v * 1e3 for v in self._limits())
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("X [mm]", fontsize=fs)
        ax.set_ylabel("Y [mm]", fontsize=fs)
        ax.tick_params(labelsize=0.9 * fs)
        ax.grid(True, alpha=0.25, lw=0.6)
        reference = []
        if run.path is not None:
            v = run.path * 1e3
            reference += ax.plot(v[:, 0], v[:, 1], color="0.2", lw=1.1, ls="--", zorder=4, label="path")
            reference += ax.plot(v[-1, 0], v[-1, 1], marker="*", color="0.2", ms=1.2 * fs, zorder=4)
            self.target = None
            self.target_dot = None
        else:
            (self.target,) = ax.plot([], [], color="#7b3294", lw=1.4, ls="--", zorder=4, label="x = x_d")
            (self.target_dot,) = ax.plot([], [], "+", color="#7b3294", ms=fs, mew=1.5, zorder=4)
            reference += [self.target, self.target_dot]
        (self.trace,) = ax.plot([], [], color="#2166ac", lw=1.3, zorder=4, label="centre trace")
        self.body = Polygon(np.zeros((3, 2)), closed=True, facecolor="#d9d9d9", edgecolor="0.25", lw=1.0,
                            alpha=0.6, zorder=3)  # fmt: skip
        ax.add_patch(self.body)
        leg_r = 0.05 * p.l * 1e3
        self.legs = [Circle((0, 0), leg_r, lw=1.0, edgecolor="0.1", zorder=6) for _ in range(3)]
        self.leg_labels = [ax.text(0, 0, n, fontsize=0.85 * fs, ha="center", va="center", zorder=7)
                           for n in "abc"]  # fmt: skip
        rr = ECCENTRIC_SCALE * 1e3 * np.array([p.r_e, p.r_d])
        self.rotors = [Circle((0, 0), r, fill=False, lw=0.8, edgecolor="0.3", zorder=4) for r in rr]
        self.tails = [ax.plot([], [], color=c, lw=2.2, alpha=0.45, solid_capstyle="round", zorder=5)[0]
                      for c in ("#e66101", "#5e3c99")]  # fmt: skip
        self.masses = [ax.plot([], [], "o", color=c, ms=0.75 * fs, zorder=5)[0] for c in ("#e66101", "#5e3c99")]
        self.rods = [ax.plot([], [], color="0.3", lw=0.8, zorder=4)[0] for _ in range(2)]
        self.motor_labels = [ax.text(0, 0, n, fontsize=0.75 * fs, ha="center", va="center", color=c, zorder=7)
                             for n, c in (("e", "#e66101"), ("d", "#5e3c99"))]  # fmt: skip
        self.heading: FancyArrow | None = None
        self.heading_d: FancyArrow | None = None
        for patch in self.legs + self.rotors:
            ax.add_patch(patch)
        ax.plot([], [], color="0.1", lw=2.0, label="heading φ")
        ax.plot([], [], color="#7b3294", lw=1.0, ls="--", label="φ_d")
        ax.legend(loc="upper left", fontsize=0.75 * fs, framealpha=0.8)
        self._build_panel()
        # Blitting: the moving artists are drawn over a background rendered once, in this order.
        self._plane = [self.body, *reference, self.trace, *self.rotors, *self.rods, *self.tails, *self.masses,
                       *self.legs, *self.leg_labels, *self.motor_labels]  # fmt: skip
        self._panel = [self.clock, self.readout, *(r for bars in self.bars for r in bars), self.bars_title]
        for a in self._plane + self._panel:
            a.set_animated(True)
        self.speed_text.set_text("real time" if self.speed == 1.0 else f"played ×{self.speed:g}")
        self._background = None

    def _build_panel(self) -> None:
        run, fs = self.run, self._fs
        left = 0.69
        t = self.fig.text
        t(left, 0.955, f"{run.scenario} · {run.controller} PID", fontsize=1.15 * fs, weight="bold", va="top")
        t(left, 0.905, _wrap(run.summary, 38), fontsize=0.8 * fs, va="top", color="0.3")
        self.clock = t(left, 0.79, "", fontsize=1.9 * fs, va="top", family="monospace")
        self.speed_text = t(left, 0.70, "", fontsize=0.85 * fs, va="top", color="0.3")
        self.readout = t(left, 0.645, "", fontsize=0.85 * fs, va="top", family="monospace", linespacing=1.35)
        bars = self.fig.add_axes((left + 0.035, 0.19, 0.245, 0.2))
        self.bars_ax = bars
        y = np.arange(3)[::-1]
        self.bars = [bars.barh(y, np.zeros(3), left=np.zeros(3), height=0.7, color=c, label=s)
                     for c, s in zip(_STATE_COLOURS, ("stick", "slip", "lifted"), strict=True)]  # fmt: skip
        bars.set_xlim(0, 1)
        bars.set_ylim(-0.6, 2.6)
        bars.set_yticks(y, ["a", "b", "c"], fontsize=0.85 * fs)
        bars.set_xticks([0, 0.5, 1], ["0", "0.5", "1"], fontsize=0.75 * fs)
        bars.tick_params(length=2)
        self.bars_title = bars.set_title("", fontsize=0.8 * fs, loc="left")
        bars.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=3, fontsize=0.7 * fs, frameon=False,
                    handlelength=1.0, columnspacing=0.8)  # fmt: skip
        t(left, 0.035, f"eccentrics ×{ECCENTRIC_SCALE:g}, laid flat (up = outward)", fontsize=0.7 * fs,
          color="0.35")  # fmt: skip

    # -- one frame --------------------------------------------------------------------------------------------
    def draw(self, i: int) -> None:
        """Update every artist to frame ``i`` of the re-play."""
        run, rp, p = self.run, self.rp, self.run.params
        tf = float(rp.times[i])
        X, Y, phi, th_e, th_d, w_e, w_d = (float(v) for v in rp.states[i, :7])
        sig = run.signals
        # The sample whose voltages drove the plant up to tf (the state's motor speeds are theirs).
        k = min(run.n - 1, max(0, math.ceil(tf / run.ts - 1e-9) - 1))
        mm = 1e3
        shown = sig["t"] <= tf + 1e-12
        self.trace.set_data(np.append(sig["X"][shown], X) * mm, np.append(sig["Y"][shown], Y) * mm)
        legs = geo.leg_points(p, X, Y, phi)
        self.body.set_xy(legs * mm)
        frac = rp.leg_fractions[i]
        for j, (circle, label) in enumerate(zip(self.legs, self.leg_labels, strict=True)):
            circle.center = tuple(legs[j] * mm)
            lifted = frac[j, 2] >= 0.5
            circle.set_facecolor("white" if lifted else _SLIP_CMAP(frac[j, 1]))
            circle.set_linestyle("--" if lifted else "-")
            out = legs[j] + 0.09 * p.l * (legs[j] - (X, Y)) / np.hypot(*(legs[j] - (X, Y)))
            label.set_position(tuple(out * mm))
        motors = geo.motor_points(p, X, Y, phi)
        mass_e, mass_d = geo.eccentric_points(p, X, Y, phi, th_e, th_d, ECCENTRIC_SCALE)
        tail_e, tail_d = geo.eccentric_points(
            p, X, Y, phi, th_e - math.copysign(1.0, w_e) * np.linspace(0.0, TAIL, 12),
            th_d - math.copysign(1.0, w_d) * np.linspace(0.0, TAIL, 12), ECCENTRIC_SCALE,
        )  # fmt: skip
        for j, (m, tail, w) in enumerate(((mass_e, tail_e, w_e), (mass_d, tail_d, w_d))):
            self.rotors[j].center = tuple(motors[j] * mm)
            self.masses[j].set_data([m[0, 0] * mm], [m[0, 1] * mm])
            self.rods[j].set_data([motors[j, 0] * mm, m[0, 0] * mm], [motors[j, 1] * mm, m[0, 1] * mm])
            self.tails[j].set_data(tail[:, 0] * mm, tail[:, 1] * mm)
            self.tails[j].set_visible(w != 0.0)
            inner = geo.body_to_world(X, Y, phi, [(0.0, (0.55 if j else -0.55) * p.d1)])[0]
            self.motor_labels[j].set_position(tuple(inner * mm))
        self._arrows(X, Y, phi, float(sig["phi_d"][k]))
        if self.target is not None:
            x_d = float(sig["x_d"][k])
            line = geo.target_line(x_d, phi, 0.25 * p.l) * mm
            self.target.set_data(line[:, 0], line[:, 1])
            self.target_dot.set_data([x_d * math.cos(phi) * mm], [x_d * math.sin(phi) * mm])  # type: ignore[union-attr]
        self.clock.set_text(f"t = {tf:6.2f} s")
        self.readout.set_text(
            f"V_e {sig['V_e'][k]:+5.2f} V  V_d {sig['V_d'][k]:+5.2f} V\n"
            f"ω_e {w_e:+6.1f}  ω_d {w_d:+6.1f} rad/s\n"
            f"x   {sig['x'][k] * mm:6.2f} mm  x_d {sig['x_d'][k] * mm:6.2f}\n"
            f"φ   {sig['phi'][k]:+6.3f} rad φ_d {sig['phi_d'][k]:+6.3f}"
        )
        lefts = np.zeros(3)
        for state in range(3):
            for j, rect in enumerate(self.bars[state]):
                rect.set_x(lefts[j])
                rect.set_width(frac[j, state])
            lefts += frac[:, state]
        window = rp.window if i > 0 or rp.times[0] > 0 else 0.0
        self.bars_title.set_text(f"legs: share of the last {window * 1e3:.0f} ms" if window > 0
                                 else "legs at t = 0")  # fmt: skip

    def _arrows(self, X: float, Y: float, phi: float, phi_d: float) -> None:
        p, mm = self.run.params, 1e3
        for old in (self.heading, self.heading_d):
            if old is not None:
                old.remove()
        width = 0.012 * p.l * mm
        hd = geo.heading_arrow(p, X, Y, phi_d) * mm
        self.heading_d = FancyArrow(hd[0, 0], hd[0, 1], hd[1, 0] - hd[0, 0], hd[1, 1] - hd[0, 1], width=width,
                                    head_width=5 * width, length_includes_head=True, fill=False, ls="--",
                                    ec="#7b3294", lw=0.9, zorder=6)  # fmt: skip
        h = geo.heading_arrow(p, X, Y, phi) * mm
        self.heading = FancyArrow(h[0, 0], h[0, 1], h[1, 0] - h[0, 0], h[1, 1] - h[0, 1], width=width,
                                  head_width=5 * width, length_includes_head=True, color="0.1",
                                  zorder=6)  # fmt: skip
        for arrow in (self.heading_d, self.heading):
            arrow.set_animated(True)
            self.ax.add_patch(arrow)

    def rgba(self) -> NDArray[np.uint8]:
        """The current frame as an (height, width, 4) RGBA array (a view into the canvas, valid until the next
        frame): the static background, rendered once, with the moving artists drawn over it."""
        if self._background is None:
            self.canvas.draw()
            self._background = self.canvas.copy_from_bbox(self.fig.bbox)
        else:
            self.canvas.restore_region(self._background)
        for a in (*self._plane, self.heading_d, self.heading):
            if a is not None:
                self.ax.draw_artist(a)
        for a in self._panel:
            if a.axes is not None:
                a.axes.draw_artist(a)
            else:
                self.fig.draw_artist(a)
        return np.asarray(self.canvas.buffer_rgba())


def _gif_bytes(scene: Scene, fps: float, tick: Callable[[], None]) -> bytes:
    """Every frame of ``scene`` as one looping GIF. Each frame is reduced to a 256-colour palette as it is
    drawn (one byte a pixel held, instead of four in matplotlib's PillowWriter)."""
    from PIL import Image

    frames = []
    for i in range(scene.rp.times.size):
        scene.draw(i)
        img = Image.fromarray(scene.rgba(), "RGBA").convert("RGB")
        frames.append(img.quantize(colors=255, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE))
        tick()
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=1000.0 / fps, loop=0,
                   optimize=False)  # fmt: skip
    return buf.getvalue()


def _write_mp4(scene: Scene, fps: float, out: Path, tick: Callable[[], None]) -> None:
    """Pipe every frame of ``scene`` as raw RGBA into ffmpeg (H.264, yuv420p), into a temporary name that is
    renamed to ``out`` when ffmpeg has finished; on any error or Ctrl-C it is removed."""
    import subprocess

    tmp = out.with_name(f".{out.name}{TEMP_MARK}{os.getpid()}-{secrets.token_hex(4)}{out.suffix}")
    cmd = ["ffmpeg", "-nostdin", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgba", "-s",
           f"{scene.width}x{scene.height}", "-r", f"{fps:g}", "-i", "-", "-an", "-c:v", "libx264", "-pix_fmt",
           "yuv420p", "-movflags", "+faststart", str(tmp)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert proc.stdin is not None
        for i in range(scene.rp.times.size):
            scene.draw(i)
            proc.stdin.write(scene.rgba().tobytes())
            tick()
        proc.stdin.close()
        err = proc.stderr.read().decode(errors="replace") if proc.stderr is not None else ""
        if proc.wait() != 0:
            raise RuntimeError(f"ffmpeg failed (exit {proc.returncode}): {err.strip().splitlines()[-1:]}")
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, out)
    except BaseException:
        with contextlib.suppress(OSError):
            proc.kill()
        with contextlib.suppress(Exception):
            proc.wait(timeout=5)
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    fsync_folder(out.parent)


def ffmpeg_available() -> bool:
    """Whether an ``ffmpeg`` executable is on PATH (needed for .mp4)."""
    return shutil.which("ffmpeg") is not None


def write_animation(run: RecordedRun, rp: Replay, out: str | Path, *, speed: float, fps: float, width: int,
                    tick: Callable[[], None] = lambda: None) -> Path:  # fmt: skip
    """Draw every frame of ``rp`` and write ``out`` (.gif, .mp4, or a .png still of the first frame) whole or
    not at all (a temporary name in the same folder, renamed into place; removed on any error or Ctrl-C).
    ``tick`` is called after each frame."""
    out = Path(out)
    suffix = out.suffix.lower()
    scene = Scene(run, rp, speed, width)
    if suffix == ".gif":
        return write_bytes(out, _gif_bytes(scene, fps, tick))
    if suffix == ".mp4":
        _write_mp4(scene, fps, out, tick)
        return out
    if suffix == ".png":
        from PIL import Image

        scene.draw(0)
        img = Image.fromarray(scene.rgba(), "RGBA").convert("RGB")
        buf = io.BytesIO()
        img.quantize(colors=255, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE).save(
            buf, format="PNG", optimize=True)  # fmt: skip
        tick()
        return write_bytes(out, buf.getvalue())
    raise ValueError(f"unknown format {suffix!r}")  # pragma: no cover - the CLI checks the suffix
