"""Episode videos: rgb_array frames with an overlay of the simulated time, the total danger field
and any contact force, written as MP4 (H.264, through the ffmpeg binary of imageio-ffmpeg:
``pip install 'dfgym[video]'``, or an ffmpeg on the PATH) or else as a GIF (Pillow)."""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path

import numpy as np

VIDEO_FPS = 25
"""Frames per second of simulated time in videos."""
FORMATS = ("mp4", "gif")


def caption(time: float, info: dict) -> str:
    """A frame's overlay: simulated time, the total danger field and any contact force."""
    text = f"t = {time:6.2f} s   DF = {info['danger_field']:8.3g}"
    forces = [f"{key.removeprefix('contact_force_')} {info[key]:.0f} N" for key in sorted(info)
              if key.startswith("contact_force_") and info[key] > 0.0]
    return text + ("\ncontact: " + ", ".join(forces) if forces else "")


class EpisodeVideo:
    """The frames of one episode of ``env`` (made with ``render_mode="rgb_array"``), one per
    1/VIDEO_FPS s of simulated time, each with its :func:`caption`."""

    def __init__(self, env, info: dict) -> None:
        self._env = env
        self._dt = env.unwrapped.contract.control_dt
        self._every = max(1, round(1.0 / (VIDEO_FPS * self._dt)))
        self.frames, self.captions = [env.render()], [caption(0.0, info)]

    def step(self, steps: int, info: dict) -> None:
        """After the env's ``steps``-th step, whose info is ``info``."""
        if steps % self._every == 0:
            self.frames.append(self._env.render())
            self.captions.append(caption(steps * self._dt, info))

    def write(self, stem: Path) -> Path:
        return write_video(self.frames, stem, VIDEO_FPS, self.captions)


def ffmpeg_binary() -> str | None:
    """The ffmpeg executable: imageio-ffmpeg's, or one on the PATH; None if neither."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):  # not installed, or its binary missing for this platform
        return shutil.which("ffmpeg")


def write_video(frames: Sequence[np.ndarray], stem: Path, fps: int, captions: Sequence[str] | None = None,
                fmt: str | None = None) -> Path:
    """Save ``frames`` ((H, W, 3) uint8) to ``stem``.mp4 or ``stem``.gif, each with its line
    of ``captions`` drawn over its top left corner if given; return the path. ``fmt``: "mp4"
    or "gif" (default: MP4 where an ffmpeg exists, else GIF)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    if not frames:
        raise ValueError("frames must not be empty")
    if captions is not None and len(captions) != len(frames):
        raise ValueError(f"captions: {len(captions)} for {len(frames)} frames")
    if fmt is not None and fmt not in FORMATS:
        raise ValueError(f"fmt must be one of {FORMATS} or None, got {fmt!r}")
    ffmpeg = ffmpeg_binary() if fmt != "gif" else None
    if fmt == "mp4" and ffmpeg is None:
        raise ValueError("fmt 'mp4' needs ffmpeg: pip install 'dfgym[video]'")
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    if ffmpeg is not None:  # H.264 in yuv420p, which browsers play (matplotlib makes the frame size even)
        path, writer = stem.with_suffix(".mp4"), animation.FFMpegWriter(
            fps=fps, codec="h264", extra_args=["-pix_fmt", "yuv420p", "-movflags", "+faststart"])
    else:
        path, writer = stem.with_suffix(".gif"), animation.PillowWriter(fps=fps)
    height, width = frames[0].shape[:2]
    fig = plt.figure(figsize=(width / 100, height / 100), dpi=100)
    try:
        ax = fig.add_axes((0, 0, 1, 1))
        ax.axis("off")
        image = ax.imshow(frames[0])
        text = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", family="monospace", fontsize=9,
                       bbox=dict(facecolor="white", alpha=0.7, edgecolor="none"))
        with matplotlib.rc_context({"animation.ffmpeg_path": ffmpeg or "ffmpeg"}), writer.saving(fig, str(path), dpi=100):
            for i, frame in enumerate(frames):
                image.set_data(frame)
                text.set_text("" if captions is None else captions[i])
                writer.grab_frame()
    finally:
        plt.close(fig)
    return path
