"""Animations of one episode (ROS-free): GIF through Pillow, MP4 through ffmpeg where one is installed.

Input is plain arrays (:class:`EpisodeFrames`): positions per recorded step, chi(t), the
obstacles and, where known, which herders are active and which target each herder chose.
Each frame shows the obstacles, the goal disc, the targets and herders with short trails
(herders coloured active / inactive), a line from each active herder to its chosen target and,
in the upper-left corner, the time and chi(t). The episode is subsampled to at most
``max_frames`` frames (first and last step included), so the file size does not grow with the
episode length: a 30 s episode (3000 steps) gives a GIF of a few MB with the defaults.

The GIF is written with Pillow on one palette shared by all frames (the scene's own colours plus
a median cut of sample frames, no dithering; unchanged pixels transparent), which keeps it small
and the agents' colours exact; matplotlib's PillowWriter offers no control over the palette. The MP4 (H.264, yuv420p)
is piped to the ffmpeg binary of the pinned ``imageio-ffmpeg`` wheel, or an ``ffmpeg`` on PATH;
without either it is skipped with a note. Units: positions in a.u., times in s.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shepherd_core.params import Params
from shepherd_core.plotting import COLORS, draw_goal, draw_obstacles, pyplot
from shepherd_core.selection import select_targets

DPI = 100  # the frame size in pixels is size x size; DPI only scales the fonts and markers
INACTIVE = "tab:red"  # herders marked inactive (herder_active false in the SwarmState)
BACKGROUND = "white"
LINK = "0.25"  # line from a herder to its chosen target
TRAIL_POINTS = 40  # at most this many points per trail (the trail is subsampled beyond)
LAST_FRAME_HOLD_MS = 1500  # the GIF lingers on the final state before it loops


@dataclass(frozen=True)
class AnimationOptions:
    """Length, frame rate and size of an animation.

    fps: frames per second of the output; max_frames: at most this many frames (the episode is
    subsampled evenly, first and last step kept), so the video lasts at most max_frames / fps s;
    trail: s of simulated time behind each agent; size: frame width = height in pixels (a
    multiple of 16, as H.264 wants); colors: GIF palette size.
    """

    fps: float = 10.0
    max_frames: int = 150
    trail: float = 3.0
    size: int = 480
    colors: int = 64

    def __post_init__(self) -> None:
        if not (self.fps > 0 and self.fps <= 100):
            raise ValueError(f"fps must be in (0, 100], got {self.fps}")
        if self.max_frames < 2:
            raise ValueError(f"max_frames must be >= 2, got {self.max_frames}")
        if not self.trail >= 0:
            raise ValueError(f"trail must be >= 0 s, got {self.trail}")
        if self.size < 160 or self.size % 16:
            raise ValueError(f"size must be a multiple of 16 and >= 160 px, got {self.size}")
        if not 16 <= self.colors <= 256:
            raise ValueError(f"colors must be in [16, 256], got {self.colors}")


@dataclass(frozen=True)
class EpisodeFrames:
    """One episode as arrays over T recorded steps, N herders, M targets, C obstacles.

    t: (T,) s, increasing; herders: (T, N, 2) a.u.; targets: (T, M, 2) a.u.; chi: (T,) fraction
    of targets in the goal; centers: (C, 2) a.u.; yaw: (C,) rad; active: (T, N) bool or None
    (all active); chosen: (T, N) target index per herder, -1 for none, or None (not drawn);
    title: first line of the corner text.
    """

    t: np.ndarray
    herders: np.ndarray
    targets: np.ndarray
    chi: np.ndarray
    centers: np.ndarray
    yaw: np.ndarray
    active: np.ndarray | None = None
    chosen: np.ndarray | None = None
    title: str = ""
    t_g: float | None = None  # s; an episode run past t_g (a hold) says so in its corner text

    def __post_init__(self) -> None:
        T = len(self.t)
        if (
            T < 1
            or self.herders.ndim != 3
            or self.targets.ndim != 3
            or self.herders.shape[0] != T
            or self.targets.shape[0] != T
            or len(self.chi) != T
        ):
            raise ValueError(
                f"episode arrays disagree: t {np.shape(self.t)}, herders {np.shape(self.herders)}, targets "
                f"{np.shape(self.targets)}, chi {np.shape(self.chi)}"
            )
        for name in ("active", "chosen"):
            v = getattr(self, name)
            if v is not None and np.shape(v) != self.herders.shape[:2]:
                raise ValueError(f"{name} has shape {np.shape(v)}, expected {self.herders.shape[:2]} (steps, herders)")


def chosen_targets(
    herders: np.ndarray,
    targets: np.ndarray,
    params: Params,
    sensing_radius: float | None = None,
    active: np.ndarray | None = None,
) -> np.ndarray:
    """Each herder's chosen target at every step, (T, N) indices (-1: none), by the herders' own rule.

    herders (T, N, 2), targets (T, M, 2) a.u.: :func:`shepherd_core.selection.select_targets`
    with the steps as a batch; selection draws no random numbers, so this is what the herders
    computed from the same states.
    """
    return select_targets(herders, targets, params, sensing_radius, active)[0]


def frame_steps(num_steps: int, max_frames: int) -> np.ndarray:
    """Indices of the recorded steps shown as frames: at most ``max_frames``, evenly spread, first and last included."""
    return np.unique(np.linspace(0, num_steps - 1, min(num_steps, max_frames)).round().astype(int))


def arena_limit(ep: EpisodeFrames, params: Params) -> float:
    """Half-width in a.u. of the square view: the initial disc R with a margin, wider if an agent strays beyond."""
    reach = max(float(np.abs(ep.herders).max(initial=0.0)), float(np.abs(ep.targets).max(initial=0.0)))
    return max(1.1 * params.domain_radius, reach + 1.0)


class FrameRenderer:
    """Draws any step of an episode into a fixed matplotlib figure and returns its pixels.

    The static scene (goal, obstacles, legend) is drawn once; :meth:`render` updates the agents.
    """

    def __init__(self, ep: EpisodeFrames, params: Params, options: AnimationOptions) -> None:
        from matplotlib.collections import LineCollection
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch

        self.ep, self.options = ep, options
        plt = pyplot()
        self.fig = plt.figure(figsize=(options.size / DPI, options.size / DPI), dpi=DPI, facecolor=BACKGROUND)
        ax = self.ax = self.fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_facecolor(BACKGROUND)
        ax.set_axis_off()
        lim = arena_limit(ep, params)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        draw_goal(ax, params)
        draw_obstacles(ax, ep.centers, ep.yaw, params)
        # Lines are not antialiased: the GIF gets a third smaller (fewer blended colours to encode).
        lines = {"antialiaseds": False}
        self.target_trails = ax.add_collection(
            LineCollection([], colors=COLORS["targets"], linewidths=0.5, alpha=0.35, zorder=3, **lines)
        )
        self.herder_trails = ax.add_collection(
            LineCollection([], colors=COLORS["herders"], linewidths=1.0, alpha=0.5, zorder=4, **lines)
        )
        self.links = ax.add_collection(LineCollection([], colors=LINK, linewidths=0.7, zorder=5, **lines))
        (self.targets,) = ax.plot([], [], "o", ms=2.6, mew=0, color=COLORS["targets"], zorder=6)
        (self.active,) = ax.plot([], [], "o", ms=5.5, mew=0.6, mec="black", color=COLORS["herders"], zorder=7)
        (self.inactive,) = ax.plot([], [], "X", ms=6.5, mew=0.6, mec="black", color=INACTIVE, zorder=7)
        self.text = ax.text(
            0.02,
            0.98,
            "",
            transform=ax.transAxes,
            ha="left",
            va="top",
            fontsize=7,
            family="monospace",
            zorder=8,
            bbox={"facecolor": BACKGROUND, "edgecolor": "0.7", "alpha": 0.85, "boxstyle": "round,pad=0.3"},
        )
        handles = [
            Line2D([], [], ls="", marker="o", ms=3, color=COLORS["targets"], label="target"),
            Line2D(
                [], [], ls="", marker="o", ms=5, mec="black", mew=0.6, color=COLORS["herders"], label="herder (active)"
            ),
        ]
        if ep.active is not None:
            handles.append(
                Line2D([], [], ls="", marker="X", ms=6, mec="black", mew=0.6, color=INACTIVE, label="herder (inactive)")
            )
        if ep.chosen is not None:
            handles.append(Line2D([], [], color=LINK, lw=0.8, label="herder - chosen target"))
        handles += [
            Patch(facecolor=(0.2, 0.7, 0.3, 0.25), edgecolor="tab:green", label="goal"),
            Patch(facecolor="0.55", edgecolor="0.2", label="obstacle"),
        ]
        ax.legend(handles=handles, loc="lower right", fontsize=6, framealpha=0.85, borderpad=0.4, handlelength=1.4)

    def _trail(self, points: np.ndarray, k: int) -> np.ndarray:
        """Trail segments (P, L, 2) of the P agents in ``points`` (T, P, 2) ending at step k."""
        start = int(np.searchsorted(self.ep.t, self.ep.t[k] - self.options.trail, side="left"))
        stride = max(1, (k - start) // TRAIL_POINTS)
        idx = np.unique(np.r_[np.arange(start, k + 1, stride), k])
        return np.swapaxes(points[idx], 0, 1)

    def draw(self, k: int) -> None:
        """Put the figure in the state of recorded step ``k``."""
        ep = self.ep
        h, tg = ep.herders[k], ep.targets[k]
        active = np.ones(h.shape[0], dtype=bool) if ep.active is None else np.asarray(ep.active[k], dtype=bool)
        self.targets.set_data(tg[:, 0], tg[:, 1])
        self.active.set_data(h[active, 0], h[active, 1])
        self.inactive.set_data(h[~active, 0], h[~active, 1])
        self.target_trails.set_segments(list(self._trail(ep.targets, k)))
        self.herder_trails.set_segments(list(self._trail(ep.herders, k)))
        if ep.chosen is not None:
            chosen = np.asarray(ep.chosen[k])
            show = active & (chosen >= 0)
            self.links.set_segments([np.stack((h[j], tg[chosen[j]])) for j in np.flatnonzero(show)])
        lines = [ep.title] if ep.title else []
        lines.append(f"t = {ep.t[k]:7.2f} s   chi = {ep.chi[k]:.2f}")
        if ep.t_g is not None and ep.t[k] > ep.t_g:
            held = ep.chi[(ep.t > ep.t_g) & (ep.t <= ep.t[k])]
            lines.append(f"hold: {ep.t[k] - ep.t_g:5.1f} s past t_g, min chi {held.min():.2f}")
        self.text.set_text("\n".join(lines))

    def render(self, k: int) -> np.ndarray:
        """Pixels (size, size, 3) uint8 of recorded step ``k``."""
        self.draw(k)
        self.fig.canvas.draw()
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

    def pixel(self, points: np.ndarray) -> np.ndarray:
        """(P, 2) a.u. -> (P, 2) integer (row, column) of those points in a rendered frame."""
        xy = self.ax.transData.transform(np.asarray(points, dtype=float).reshape(-1, 2))
        height = self.fig.canvas.get_width_height()[1]
        return np.stack((height - 1 - np.floor(xy[:, 1]), np.floor(xy[:, 0])), axis=-1).astype(int)

    def close(self) -> None:
        pyplot().close(self.fig)


def scene_colors() -> list[tuple[int, int, int]]:
    """The RGB colours the scene is drawn in (fills, markers, text), kept exact in the GIF palette."""
    from matplotlib.colors import to_rgb

    names = [
        BACKGROUND,
        "black",
        "0.2",
        LINK,
        "0.55",
        "0.7",
        COLORS["targets"],
        COLORS["herders"],
        INACTIVE,
        "tab:green",
    ]
    out = [tuple(int(round(255 * c)) for c in to_rgb(n)) for n in names]
    goal_fill = np.array([0.2, 0.7, 0.3]) * 0.25 + 0.75  # the goal's 25 % fill over white
    return out + [tuple(int(round(255 * c)) for c in goal_fill)]


def gif_palette(samples: list[np.ndarray], colors: int) -> np.ndarray:
    """Palette (colors, 3) uint8: :func:`scene_colors` plus a median cut (Pillow) of ``samples`` (frames (H, W, 3)
    uint8)."""
    from PIL import Image

    fixed = np.array(scene_colors(), dtype=np.uint8)
    n = colors - len(fixed)
    cut = Image.fromarray(np.concatenate(samples, axis=0)).quantize(colors=n, method=Image.Quantize.MEDIANCUT)
    rest = np.asarray(cut.getpalette()[: 3 * n], dtype=np.uint8).reshape(-1, 3)
    return np.concatenate((fixed, rest))


def palette_indices(frame: np.ndarray, palette: np.ndarray) -> np.ndarray:
    """(H, W) uint8 index of the nearest (Euclidean RGB) palette colour of every pixel of ``frame`` (H, W, 3) uint8.

    Exact nearest colours: Pillow's own mapping onto a given palette goes through a coarse colour
    cache and shifts even pure white.
    """
    codes = (frame[..., 0].astype(np.int32) << 16) | (frame[..., 1].astype(np.int32) << 8) | frame[..., 2]
    unique, inverse = np.unique(codes.ravel(), return_inverse=True)
    rgb = np.stack((unique >> 16, (unique >> 8) & 255, unique & 255), axis=-1).astype(np.int32)
    nearest = ((rgb[:, None, :] - palette[None, :, :].astype(np.int32)) ** 2).sum(axis=-1).argmin(axis=1)
    return nearest.astype(np.uint8)[inverse].reshape(frame.shape[:2])


def write_gif(frames: list[np.ndarray], path: Path, options: AnimationOptions) -> Path:
    """Frames (H, W, 3) uint8 -> looping GIF at ``options.fps`` on one shared palette (Pillow)."""
    from PIL import Image

    palette = gif_palette([frames[0], frames[len(frames) // 2], frames[-1]], options.colors)
    images = []
    for f in frames:
        im = Image.fromarray(palette_indices(f, palette), mode="P")
        im.putpalette(palette.ravel().tolist())
        images.append(im)
    frame_ms = int(round(1000.0 / options.fps))
    durations = [frame_ms] * (len(images) - 1) + [max(frame_ms, LAST_FRAME_HOLD_MS)]
    images[0].save(path, save_all=True, append_images=images[1:], duration=durations, loop=0, optimize=True, disposal=1)
    return path


def ffmpeg_exe() -> str | None:
    """The ffmpeg binary: imageio-ffmpeg's (pinned wheel), else ``ffmpeg`` on PATH, else None."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return shutil.which("ffmpeg")


def write_mp4(frames: list[np.ndarray], path: Path, options: AnimationOptions, exe: str) -> Path:
    """Frames (H, W, 3) uint8 -> H.264 MP4 (yuv420p, CRF 28) at ``options.fps``, piped to ffmpeg ``exe``."""
    h, w = frames[0].shape[:2]
    cmd = [
        exe,
        "-y",
        "-loglevel",
        "error",
        "-f",
        "rawvideo",
        "-pix_fmt",
        "rgb24",
        "-s",
        f"{w}x{h}",
        "-r",
        f"{options.fps:g}",
        "-i",
        "-",
        "-c:v",
        "libx264",
        "-pix_fmt",
        "yuv420p",
        "-crf",
        "28",
        "-preset",
        "medium",
        "-movflags",
        "+faststart",
        str(path),
    ]
    res = subprocess.run(cmd, input=b"".join(np.ascontiguousarray(f).tobytes() for f in frames), capture_output=True)
    if res.returncode != 0:
        raise OSError(
            f"ffmpeg failed on {path} (exit {res.returncode}): {res.stderr.decode(errors='replace').strip()[-300:]}"
        )
    return path


def render_frames(ep: EpisodeFrames, params: Params, options: AnimationOptions) -> list[np.ndarray]:
    """The frames (H, W, 3) uint8 of the subsampled steps (:func:`frame_steps`)."""
    renderer = FrameRenderer(ep, params, options)
    try:
        return [renderer.render(int(k)) for k in frame_steps(len(ep.t), options.max_frames)]
    finally:
        renderer.close()


def write_animation(
    ep: EpisodeFrames,
    params: Params,
    stem: Path,
    options: AnimationOptions = AnimationOptions(),
    formats: tuple[str, ...] = ("gif", "mp4"),
) -> tuple[list[Path], list[str]]:
    """Write ``<stem>.gif`` and/or ``<stem>.mp4``; returns (paths written, notes on what was skipped)."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    frames = render_frames(ep, params, options)
    written, notes = [], []
    if "gif" in formats:
        written.append(write_gif(frames, stem.with_name(stem.name + ".gif"), options))
    if "mp4" in formats:
        exe = ffmpeg_exe()
        if exe is None:
            notes.append("MP4 skipped: no ffmpeg (the pinned imageio-ffmpeg wheel provides one: scripts/setup)")
        else:
            written.append(write_mp4(frames, stem.with_name(stem.name + ".mp4"), options, exe))
    return written, notes


def add_animation_arguments(parser: argparse.ArgumentParser) -> None:
    """The animation options of the command-line tools (--fps, --max-frames, --trail, --size, --gif-colors)."""
    d = AnimationOptions()
    g = parser.add_argument_group("animation")
    g.add_argument("--fps", type=float, default=d.fps, help=f"animation frames per second (default {d.fps:g})")
    g.add_argument(
        "--max-frames",
        type=int,
        default=d.max_frames,
        help=f"at most this many frames, spread evenly over the episode (default {d.max_frames})",
    )
    g.add_argument(
        "--trail", type=float, default=d.trail, help=f"trail length, s of simulated time (default {d.trail:g})"
    )
    g.add_argument(
        "--size", type=int, default=d.size, help=f"frame width = height, px, multiple of 16 (default {d.size})"
    )
    g.add_argument("--gif-colors", type=int, default=d.colors, help=f"GIF palette size (default {d.colors})")


def animation_options(args: argparse.Namespace) -> AnimationOptions:
    """:class:`AnimationOptions` from the arguments of :func:`add_animation_arguments` (ValueError if out of range)."""
    return AnimationOptions(
        fps=args.fps, max_frames=args.max_frames, trail=args.trail, size=args.size, colors=args.gif_colors
    )
