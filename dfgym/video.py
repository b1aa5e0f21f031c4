"""Write rgb_array frames as an MP4 (if ffmpeg is installed) or a GIF (Pillow), with matplotlib."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np


def write_video(frames: Sequence[np.ndarray], stem: Path, fps: int) -> Path:
    """Save ``frames`` ((H, W, 3) uint8) to ``stem``.mp4 or ``stem``.gif; return the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    if not frames:
        raise ValueError("frames must not be empty")
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    if animation.writers.is_available("ffmpeg"):
        path, writer = stem.with_suffix(".mp4"), animation.FFMpegWriter(fps=fps)
    else:
        path, writer = stem.with_suffix(".gif"), animation.PillowWriter(fps=fps)
    height, width = frames[0].shape[:2]
    fig = plt.figure(figsize=(width / 100, height / 100), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.axis("off")
    image = ax.imshow(frames[0])
    with writer.saving(fig, str(path), dpi=100):
        for frame in frames:
            image.set_data(frame)
            writer.grab_frame()
    plt.close(fig)
    return path
