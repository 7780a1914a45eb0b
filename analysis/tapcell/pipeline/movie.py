"""`tapcell movie RUN`: the jammed states of a run as PNG frames and an MP4 (the paper's
SM movie): the grains in the x-z plane, dark on the front wall and light on the rear as
in the paper's photos (or coloured by group), the halves of a coupled cell marked, each
frame with its tap and rho_a.

The sides and groups are the compute's, from the dump (nothing is classified again).
Frames are drawn into a fixed layout (`FrameLayout`): the cell fills a known rectangle
of the image, so a grain's pixel follows from its position (the tests read it back).
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..dem.runfolder import RunFolder, RunFolderError, taps_between
from ..files import save_figure
from .plots import GROUP_COLOURS, pyplot

FRONT, REAR = "#303030", "#c8c8c8"        # the paper's photos: dark front, light rear
COLOURS = ("sides", "group")
DPI = 100
SCALE = 0.1                                # inches per d_p
TITLE_INCHES = 0.45


@dataclass(frozen=True)
class FrameLayout:
    """Where the cell sits in a frame: x from 0 to length, z from 0 to height (d_p),
    drawn into the image's pixels [0, width) x [title, title + cell_height)."""

    length: float
    height: float

    @property
    def size_inches(self) -> tuple[float, float]:
        return SCALE * self.length, SCALE * self.height + TITLE_INCHES

    @property
    def pixels(self) -> tuple[int, int]:
        w, h = self.size_inches
        return int(round(w * DPI)), int(round(h * DPI))

    def axes_rect(self) -> list[float]:
        """The cell's axes in figure fractions (left, bottom, width, height)."""
        _, h = self.size_inches
        return [0.0, 0.0, 1.0, 1.0 - TITLE_INCHES / h]

    def pixel(self, x, z) -> tuple[int, int]:
        """(column, row) of the image pixel at x, z (d_p)."""
        width, height = self.pixels
        title = TITLE_INCHES * DPI
        col = int(np.floor(x / self.length * width))
        row = int(np.floor(title + (1.0 - z / self.height) * (height - title)))
        return col, row


def frame_states(run: RunFolder, first: int | None = None, last: int | None = None) -> list:
    """(tap, positions in d_p, group, side) of every jammed state in the dump from tap
    first to last (None: the dump's own ends), with its compute's sides; RunFolderError
    for a dump without them or a selection outside them (taps_between)."""
    dp = run.cell["dp"]
    everything = run.jammed_states
    chosen = set(taps_between([tap for tap, *_ in everything], first, last,
                              str(run.path / "jammed.dump")))
    states = [(tap, pos / dp, group, side) for tap, pos, group, side in everything
              if tap in chosen]
    if any(side is None for _, _, _, side in states):
        raise RunFolderError(f"{run.path / 'jammed.dump'} has no side column (c_cg[3])")
    return states


def draw_frame(path, layout: FrameLayout, positions, side, group, title: str,
               color: str = "sides", halves=None) -> None:
    """One frame: the grains as discs of d_p, coloured by side or group; halves: the
    x of the coupled cell's steps (d_p) and the halves' labels."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle
    plt = pyplot()
    fig = plt.figure(figsize=layout.size_inches, dpi=DPI)
    ax = fig.add_axes(layout.axes_rect())
    ax.set_xlim(0, layout.length)
    ax.set_ylim(0, layout.height)
    ax.set_axis_off()
    if color == "group":
        faces = np.array(["#ffffff"] + GROUP_COLOURS)[np.asarray(group, dtype=int)]
    else:
        faces = np.where(np.asarray(side) == 1, REAR, FRONT)
    x = np.mod(positions[:, 0], layout.length)
    discs = [Circle((xi, zi), 0.5) for xi, zi in zip(x, positions[:, 2])]
    ax.add_collection(PatchCollection(discs, facecolors=faces, edgecolors="none"))
    if halves:
        steps, labels = halves
        for xs in steps:
            ax.axvline(xs, color="#1f77b4", lw=1.2, ls="--")
        for xl, text in labels:
            ax.text(xl, layout.height - 0.3, text, ha="center", va="top", fontsize=9,
                    color="#1f77b4")
    fig.text(0.01, 1.0 - 0.5 * TITLE_INCHES / layout.size_inches[1], title, va="center",
             fontsize=10)
    save_figure(fig, path)
    plt.close(fig)


def make_movie(run, out: Path, color: str = "sides", fps: float = 4.0, mp4: bool = True,
               first: int | None = None, last: int | None = None, echo=None) -> dict:
    """Frames out/frame_NNNN.png of every jammed state (tap first..last; None: the dump's
    own ends) and, with mp4,
    out/movie.mp4 through ffmpeg; echo(text) after each frame.  Returns the frames,
    their taps and the movie's path."""
    if color not in COLOURS:
        raise ValueError(f"color must be one of {', '.join(COLOURS)}, got '{color}'")
    if not fps > 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    ffmpeg = shutil.which("ffmpeg")
    if mp4 and ffmpeg is None:
        raise RuntimeError("ffmpeg is not on PATH (Debian: apt-get install ffmpeg; "
                           "bash scripts/setup.sh installs it): --frames-only writes the "
                           "PNG frames alone")
    run = RunFolder.of(run)
    cell = run.cell
    states = frame_states(run, first, last)
    rho = run.stats["rho"][:, 0]
    taps = run.stats["tap"]
    L = cell["length"]
    top = max(float(pos[:, 2].max()) for _, pos, _, _ in states)
    layout = FrameLayout(L, np.ceil(top + 3.5))         # room for the halves' labels
    halves = None
    if cell.kind == "coupled":
        steps = (0.25 * L, 0.75 * L)
        halves = (steps, [(0.5 * L, f"delta = {cell['delta1']:g}"),
                          (0.125 * L, f"delta = {cell['delta2']:g}"),
                          (0.875 * L, f"delta = {cell['delta2']:g}")])
        ranges = run.stats["range_rho"]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.glob("frame_*.png"):      # an earlier movie's frames
        stale.unlink()
    frames = []
    for k, (tap, pos, group, side) in enumerate(states):
        row = int(np.flatnonzero(taps == tap)[0])
        if cell.kind == "coupled":
            order = (f"rho_a {ranges[0][row, 0]:.3f} (narrow) | {ranges[1][row, 0]:.3f} "
                     "(wide)")
        else:
            order = f"rho_a {rho[row]:.3f}"
        label = "settled filling" if tap == 0 else f"tap {tap}"
        path = out / f"frame_{k:04d}.png"
        draw_frame(path, layout, pos, side, group, f"{label}: {order}", color, halves)
        frames.append(str(path))
        if echo:
            echo(f"frame {k + 1}/{len(states)} (tap {tap})")
    movie = None
    if mp4:
        movie = out / "movie.mp4"
        partial = out / "movie.partial.mp4"
        done = subprocess.run([ffmpeg, "-y", "-loglevel", "error", "-framerate", f"{fps:g}",
                               "-i", str(out / "frame_%04d.png"), "-c:v", "libx264",
                               "-pix_fmt", "yuv420p", "-vf",
                               "pad=ceil(iw/2)*2:ceil(ih/2)*2", str(partial)],
                              capture_output=True, text=True, stdin=subprocess.DEVNULL)
        if done.returncode != 0 or not partial.exists():
            partial.unlink(missing_ok=True)
            raise RuntimeError(f"ffmpeg failed ({done.returncode}): "
                               f"{done.stderr.strip().splitlines()[-1:] or 'no output'}")
        partial.replace(movie)
    return {"run": str(run.path), "frames": frames, "taps": [int(s[0]) for s in states],
            "movie": None if movie is None else str(movie), "layout": layout}
