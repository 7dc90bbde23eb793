"""The arm in motion: matplotlib animations for reports, GIF and MP4 files.

Animations are built with :class:`matplotlib.animation.FuncAnimation` and
kept short (a few dozen small frames), so that making one costs a fraction of
the command's run. For a report, the frames are collected as PNG by a small
movie writer and played by a self-contained HTML player (a few lines of
JavaScript, no external stylesheet or font: matplotlib's own ``to_jshtml``
loads its icons from a CDN, which a report must not). ``.gif`` files need
only Pillow (a matplotlib dependency); ``.mp4`` files need ffmpeg, taken from
the ``imageio-ffmpeg`` wheel (the ``report`` extra) or from the PATH.
"""

from __future__ import annotations

import base64
import html
import io
import itertools
import json
import shutil
from pathlib import Path

import numpy as np

from repetita.errors import InputError, needs_extra

__all__ = [
    "ANIMATION_SUFFIXES",
    "animation_html",
    "arm_animation",
    "check_animation_path",
    "cycle_animation",
    "ilc_animation",
    "repetitive_animation",
    "save_animation",
    "write_animation_html",
]

#: File types ``--animation`` writes.
ANIMATION_SUFFIXES = (".gif", ".mp4")
#: Frames per second of motion, played in real time: a 3.2 s cycle has 32 frames. Fixed
#: in time, so that a slow move looks slow; 10 rather than 25 keeps the three players of
#: ``repetita demo`` under a second to draw and a page with three open-loop cycles
#: (96 frames) under 1 MB.
FRAMES_PER_SECOND = 10
_ids = itertools.count(1)


def _ffmpeg() -> str | None:
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return shutil.which("ffmpeg")


def check_animation_path(path) -> Path:
    """Check an ``--animation FILE`` before any work starts.

    Parameters
    ----------
    path : path-like
        ``.gif`` or ``.mp4``.

    Returns
    -------
    Path

    Raises
    ------
    InputError
        For another suffix, a folder, a missing parent folder, or ``.mp4``
        without ffmpeg.
    """
    from repetita.outputs import check_output_file

    # The suffix, a folder in the way, a file above it, the right to write.
    path = check_output_file(path, "--animation", ANIMATION_SUFFIXES)
    if not path.parent.is_dir():
        raise InputError(f"--animation {path}: folder {path.parent} does not exist")
    if path.suffix.lower() == ".mp4" and _ffmpeg() is None:
        raise InputError(
            f"--animation {path}: {needs_extra('MP4', 'ffmpeg', 'report')}, or write a .gif instead"
        )
    return path


def _arm_animation_class():
    from matplotlib.animation import FuncAnimation

    class ArmAnimation(FuncAnimation):
        """A FuncAnimation that keeps what the HTML player needs in the open.

        ``draw_frame(k)`` draws frame ``k`` and returns the artists that change;
        ``n_frames``, ``interval_ms`` and ``figure`` are what they say.
        """

        def __init__(self, fig, draw_frame, n_frames, interval_ms):
            self.draw_frame, self.n_frames, self.interval_ms = draw_frame, n_frames, interval_ms
            self.figure = fig
            super().__init__(fig, draw_frame, frames=n_frames, interval=interval_ms, blit=False)

    return ArmAnimation


def _axes(arm_points):
    import matplotlib.pyplot as plt

    spatial = np.asarray(arm_points).shape[-1] == 3
    # Fixed margins: a layout engine would re-measure every tick label on every frame.
    fig = plt.figure(figsize=(5.6, 4.0), dpi=64)
    ax = fig.add_subplot(projection="3d" if spatial else None)
    # Room above the axes for a two-line title.
    fig.subplots_adjust(left=0.13, right=0.70, bottom=0.12, top=0.86)
    return fig, ax, spatial


def arm_animation(
    arm,
    q_frames,
    *,
    desired=None,
    marks=(),
    trace=None,
    title="",
    frame_labels=None,
    interval_ms=120,
    keep_traces=False,
):
    """Animate a stick-figure arm through joint configurations.

    Planar arms are drawn in the plane, arms whose
    :meth:`~repetita.models.Arm.link_points` are 3-D in a 3-D axes.

    Parameters
    ----------
    arm : Arm
        Provides ``link_points(q)``: shape (n+1, 2) or (n+1, 3), m.
    q_frames : ndarray, shape (F, n)
        Joint coordinates of each frame, rad.
    desired : ndarray, shape (K, 2) or (K, 3), optional
        The desired end-effector path, m (drawn dashed red).
    marks : sequence of (str, ndarray (2,) or (3,))
        Named points such as pick and place, m.
    trace : ndarray, shape (F, K, 2 or 3), optional
        A path drawn per frame (e.g. the trial's end-effector path), m.
    title : str
        Figure title.
    frame_labels : sequence of str, optional
        A label per frame, shown in the corner.
    interval_ms : int
        Delay between frames, ms.
    keep_traces : bool
        Keep the traces of earlier frames, faint (ILC: the earlier trials).

    Returns
    -------
    matplotlib.animation.FuncAnimation
        With ``draw_frame``, ``n_frames``, ``interval_ms`` and ``figure``
        attributes, which :func:`animation_html` uses to render frames by
        blitting.
    """
    q_frames = np.atleast_2d(np.asarray(q_frames, float))
    pts = np.asarray(arm.link_points(q_frames)).reshape(
        len(q_frames), -1, arm.link_points(q_frames[0]).shape[-1]
    )
    fig, ax, spatial = _axes(pts)
    everything = [pts.reshape(-1, pts.shape[-1])]
    if desired is not None:
        d = np.asarray(desired)
        ax.plot(*d.T, "--", color="tab:red", lw=1.2, label="desired path")
        everything.append(d)
    for k, (name, xy) in enumerate(marks):
        xy = np.asarray(xy, float)
        ax.plot(*xy[:, None], "o*"[k % 2], color="tab:green", ms=9, label=name)
        everything.append(xy[None])
    if trace is not None:
        trace = np.asarray(trace)
        everything.append(trace.reshape(-1, trace.shape[-1]))
    allpts = np.vstack(everything)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    pad = 0.08 * float(np.max(hi - lo)) + 1e-3
    (links,) = ax.plot(
        [], [], *([[]] if spatial else []), "-o", color="0.25", lw=3, ms=5, label="arm"
    )
    (path_line,) = ax.plot(
        [],
        [],
        *([[]] if spatial else []),
        "-",
        color="tab:blue",
        lw=1.2,
        label="end effector" if trace is not None else None,
    )
    if spatial:
        for setter, a, b in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), lo, hi):
            setter(a - pad, b + pad)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        label = fig.text(0.72, 0.12, "", fontsize=8)
    else:
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.grid(True, alpha=0.3)
        # Beside the axes, under the legend: it never covers the drawing.
        label = fig.text(0.72, 0.12, "", fontsize=8)
    ax.set_title(title, fontsize=9)
    # Outside the axes, so that it never covers the arm or the path.
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)

    ghosts = []
    if trace is not None and keep_traces:
        for tr in trace:
            (g,) = ax.plot(*tr.T, "-", color="tab:blue", lw=0.7, alpha=0.3)
            g.set_visible(False)
            ghosts.append(g)

    def draw(k):
        for j, g in enumerate(ghosts):
            g.set_visible(j < k)
        p = pts[k]
        links.set_data(p[:, 0], p[:, 1])
        if spatial:
            links.set_3d_properties(p[:, 2])
        if trace is not None:
            tr = trace[k]
            path_line.set_data(tr[:, 0], tr[:, 1])
            if spatial:
                path_line.set_3d_properties(tr[:, 2])
        label.set_text(frame_labels[k] if frame_labels is not None else "")
        return links, path_line, label

    for artist in (links, path_line, label, *ghosts):
        artist.set_animated(True)  # drawn per frame over the static background
    return _arm_animation_class()(fig, lambda k: (*draw(k), *ghosts), len(pts), interval_ms)


def cycle_animation(cycle, *, fps=FRAMES_PER_SECOND, marks=None, title=None):
    """The arm performing one period of a cycle, with its path and the pick and place.

    Parameters
    ----------
    cycle : Cycle
    fps : float
        Frames per second of motion (:data:`FRAMES_PER_SECOND`), played in real time.
    marks : sequence of (str, ndarray), optional
        Named points; default the end effector in the middle of each rest
        interval, named pick and place for two of them.
    title : str, optional
        Default names the arm and the period.

    Returns
    -------
    matplotlib.animation.FuncAnimation
    """
    frames = max(2, round(cycle.period * fps))
    t = np.arange(frames) / fps
    q, _, _ = cycle.joint_at(t)
    path = cycle.end_effector()
    if marks is None:
        mids = [0.5 * (a + b) for a, b in cycle.rest]
        names = (
            ("pick", "place")
            if len(mids) == 2
            else tuple(f"rest {k + 1}" for k in range(len(mids)))
        )
        marks = [
            (name, cycle.arm.end_effector(cycle.joint_at([m])[0])[0])
            for name, m in zip(names, mids)
        ]
    name = getattr(cycle.arm.params, "name", "arm")
    return arm_animation(
        cycle.arm,
        q,
        desired=np.vstack([path, path[:1]]),
        marks=marks,
        title=title or f"{name}: one period of the cycle ({cycle.period:.2f} s)",
        frame_labels=[f"t = {x:.2f} s" for x in t],
        interval_ms=1000.0 / fps,
    )


def repetitive_animation(result, cycle, *, cycles=3, fps=FRAMES_PER_SECOND):
    """The arm running the learned input open-loop from the knocked start.

    Parameters
    ----------
    result : RepetitiveResult
        With ``open_loop`` trials holding ``extras["q"]`` and ``end_effector``.
    cycle : Cycle
        The desired cycle (its arm draws the stick figure; its dwells give
        the pick and the place).
    cycles : int
        Open-loop cycles shown.
    fps : float
        Frames per second of motion (:data:`FRAMES_PER_SECOND`), played in real time.

    Returns
    -------
    matplotlib.animation.FuncAnimation
    """
    from repetita.cycle_samples import pick_place_indices

    q, trace, labels = [], [], []
    for k, tr in enumerate(result.open_loop[:cycles]):
        ee = tr.extras["end_effector"]
        t = np.asarray(tr.t) - tr.t[0]
        # Samples nearest to every 1/fps s of the cycle: frames equally spaced in time.
        # The end of a cycle is the start of the next: not drawn twice.
        times = np.arange(0.0, t[-1], 1.0 / fps)
        for i in np.unique(np.searchsorted(t, times).clip(0, len(t) - 1)):
            q.append(tr.extras["q"][i])
            trace.append(ee[: i + 1][:: max(1, len(ee) // 200)])
            # Two short lines: the label stays inside the figure beside the axes.
            labels.append(f"open-loop cycle {k + 1}\nt = {t[i]:.2f} s")
    # Traces of different lengths: pad each with its last point.
    width = max(len(x) for x in trace)
    trace = np.array([np.vstack([x, np.repeat(x[-1:], width - len(x), axis=0)]) for x in trace])
    ref = result.reference_end_effector
    ipick, iplace = pick_place_indices(cycle, result.t)
    return arm_animation(
        cycle.arm,
        np.array(q),
        desired=np.vstack([ref, ref[:1]]),
        marks=[("pick", ref[ipick]), ("place", ref[iplace])],
        trace=trace,
        title=f"{getattr(cycle.arm.params, 'name', 'arm')}, {result.law} law:\n"
        "the learned input open-loop after the knock",
        frame_labels=labels,
        interval_ms=1000.0 / fps,
    )


def ilc_animation(history, arm, *, title="ILC"):
    """The end effector converging trial by trial, the arm at the end of each trial.

    Parameters
    ----------
    history : LearningHistory
        Trials with ``y`` and ``y_ref`` (N, 2), m, and ``extras["q"]`` (N, n).
    arm : Arm
    title : str
        Names the example and the law.

    Returns
    -------
    matplotlib.animation.FuncAnimation
    """
    trials = history.trials
    ref = trials[0].y_ref
    q = np.array([tr.extras["q"][-1] for tr in trials])
    trace = np.array([tr.y for tr in trials])
    rms = [tr.rms_error for tr in trials]
    return arm_animation(
        arm,
        q,
        desired=ref,
        marks=[("start", ref[0]), ("end", ref[-1])],
        trace=trace,
        title=title,
        frame_labels=[
            f"trial {tr.index + 1}\nRMS error {1e3 * r:.3g} mm" for tr, r in zip(trials, rms)
        ],
        interval_ms=500,
        keep_traces=True,
    )


def _png_b64(rgba) -> str:
    """A frame buffer as a base64 PNG with a 64-colour palette.

    The palette keeps the PNG of a line drawing at about a third of its RGB size.
    """
    from PIL import Image

    img = Image.fromarray(np.asarray(rgba)[..., :3]).quantize(64, method=Image.Quantize.FASTOCTREE)
    buf = io.BytesIO()
    img.save(buf, format="png")
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _frames(anim) -> list[str]:
    """Every frame of an :func:`arm_animation` as base64 PNG, by blitting.

    The static part (axes, grid, legend, desired path, marks) is drawn once;
    each frame restores it and draws only the artists that move. That is the
    blitting matplotlib's own interactive animations use, and it is several
    times cheaper than a full draw per frame (which ``Animation.save`` does).
    """
    fig = anim.figure
    canvas = fig.canvas
    canvas.draw()  # animated artists are left out of this draw
    background = canvas.copy_from_bbox(fig.bbox)
    frames = []
    for k in range(anim.n_frames):
        canvas.restore_region(background)
        for artist in anim.draw_frame(k):
            if artist.get_visible():
                fig.draw_artist(artist)
        frames.append(_png_b64(canvas.buffer_rgba()))
    return frames


_PLAYER = """<div class="anim" id="anim{n}">
<img class="anim-frame" alt="{alt}" src="data:image/png;base64,{first}">
<div class="anim-controls"><button type="button" class="anim-play">pause</button>
<input type="range" class="anim-slider" min="0" max="{last}" value="0" aria-label="frame">
<span class="anim-count">1 / {count}</span></div>
<script type="application/json" class="anim-data">{frames}</script>
<script>(function () {{
  var root = document.getElementById("anim{n}");
  var frames = JSON.parse(root.querySelector(".anim-data").textContent);
  var img = root.querySelector(".anim-frame"), slider = root.querySelector(".anim-slider");
  var count = root.querySelector(".anim-count"), button = root.querySelector(".anim-play");
  var k = 0, timer = null;
  function show(i) {{
    k = (i + frames.length) % frames.length;
    img.src = "data:image/png;base64," + frames[k];
    slider.value = k; count.textContent = (k + 1) + " / " + frames.length;
    root.dataset.frame = k;
  }}
  function play() {{ timer = setInterval(function () {{ show(k + 1); }}, {interval}); }}
  button.addEventListener("click", function () {{
    if (timer) {{ clearInterval(timer); timer = null; button.textContent = "play"; }}
    else {{ play(); button.textContent = "pause"; }}
  }});
  slider.addEventListener("input", function () {{ show(parseInt(slider.value, 10)); }});
  root.dataset.frame = 0; play();
}})();</script></div>
"""


def animation_html(anim, *, dpi=80, alt="animation") -> str:
    """A self-contained HTML player of an animation (PNG frames, inline script).

    Parameters
    ----------
    anim : matplotlib.animation.FuncAnimation
        From :func:`arm_animation` (or the functions built on it); its figure
        is closed afterwards.
    dpi : int
        Frame resolution (the 5.6 × 4 in figure at 80 dpi is 448 × 320 px).
    alt : str
        Alternative text of the frame image.

    Returns
    -------
    str
        One ``<div class="anim">``; the data-frame attribute holds the frame shown.
    """
    import matplotlib.pyplot as plt

    try:
        anim.figure.set_dpi(dpi)
        frames = _frames(anim)
    finally:
        plt.close(anim.figure)
    interval = round(anim.interval_ms)
    return _PLAYER.format(
        n=next(_ids),
        alt=html.escape(alt),
        first=frames[0],
        last=len(frames) - 1,
        count=len(frames),
        frames=json.dumps(frames),
        interval=interval,
    )


def save_animation(anim, path, *, dpi=80) -> Path:
    """Write an animation as GIF (Pillow) or MP4 (ffmpeg), atomically.

    Parameters
    ----------
    anim : matplotlib.animation.FuncAnimation
        From :func:`arm_animation`; its figure is closed afterwards.
    path : path-like
        ``.gif`` or ``.mp4`` (checked by :func:`check_animation_path`).
    dpi : int
        Frame resolution.

    Returns
    -------
    Path
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, PillowWriter

    from repetita.io import atomic_write

    path = check_animation_path(path)
    # Animation.save draws whole figures: the moving artists must be ordinary ones
    # (figure-level animated artists, such as the frame label, would be left out).
    for artist in anim.draw_frame(0):
        artist.set_animated(False)
    fps = max(1, round(1000 / anim.interval_ms))
    if path.suffix.lower() == ".gif":
        writer = PillowWriter(fps=fps)
    else:
        import matplotlib as mpl

        mpl.rcParams["animation.ffmpeg_path"] = _ffmpeg()
        writer = FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    try:
        return atomic_write(path, lambda p: anim.save(str(p), writer=writer, dpi=dpi))
    finally:
        plt.close(anim.figure)


def write_animation_html(anim, path, *, alt="animation") -> Path:
    """Write the HTML player of an animation (:func:`animation_html`) atomically.

    A report embeds the file (``animation.html`` or ``STEM.animation.html``)
    found in its folder.

    Parameters
    ----------
    anim : matplotlib.animation.Animation
    path : path-like
        The file to write.
    alt : str
        Alternative text of the frame image.

    Returns
    -------
    Path
    """
    from repetita.io import atomic_write_text

    return atomic_write_text(path, animation_html(anim, alt=alt))
