"""Write rgb_array frames as an MP4 (if ffmpeg is installed) or a GIF (Pillow), with matplotlib."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np


def write_video(frames: Sequence[np.ndarray], stem: Path, fps: int, captions: Sequence[str] | None = None) -> Path:
    """Save ``frames`` ((H, W, 3) uint8) to ``stem``.mp4 or ``stem``.gif, each with its line
    of ``captions`` drawn over its top left corner if given; return the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    if not frames:
        raise ValueError("frames must not be empty")
    if captions is not None and len(captions) != len(frames):
        raise ValueError(f"captions: {len(captions)} for {len(frames)} frames")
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
    text = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", family="monospace", fontsize=9,
                   bbox=dict(facecolor="white", alpha=0.7, edgecolor="none"))
    with writer.saving(fig, str(path), dpi=100):
        for i, frame in enumerate(frames):
            image.set_data(frame)
            text.set_text("" if captions is None else captions[i])
            writer.grab_frame()
    plt.close(fig)
    return path
