"""Episode videos from ``rgb_array`` frames with imageio (gif, or mp4 through imageio-ffmpeg)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np


def write_video(frames: Sequence[np.ndarray], path: str | Path, fps: float = 20.0) -> Path:
    """Write ``frames`` (H x W x 3 uint8) to ``path``; the suffix picks the format."""
    import imageio.v2 as imageio

    p = Path(path)
    if not np.isfinite(fps) or fps <= 0:
        raise ValueError(f"fps must be finite and > 0, got {fps!r}")
    if not frames:
        raise ValueError("write_video needs at least one frame")
    p.parent.mkdir(parents=True, exist_ok=True)
    suffix = p.suffix.lower()
    if suffix == ".gif":
        # imageio's pillow plugin takes the per-frame duration in milliseconds.
        imageio.mimsave(
            p, [np.asarray(f, dtype=np.uint8) for f in frames], duration=1000.0 / fps, loop=0
        )
    elif suffix == ".mp4":
        # (not `with ... as w`: imageio's stub types Writer.__enter__ as the base class)
        w = imageio.get_writer(p, fps=fps, codec="libx264", macro_block_size=2)
        with w:
            for f in frames:
                w.append_data(np.asarray(f, dtype=np.uint8))
    else:
        raise ValueError(f"video path must end in .gif or .mp4, got {p.name!r}")
    return p
