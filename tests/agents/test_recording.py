"""Video writing: GIF frame timing follows the requested fps."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from agents.evaluation.recording import write_video


@pytest.mark.parametrize("fps", [20.0, 10.0])
def test_gif_frame_duration_matches_fps(tmp_path, fps):
    # Distinct frames, so the GIF encoder cannot merge them into one.
    frames = [np.full((8, 8, 3), 40 * i, dtype=np.uint8) for i in range(4)]
    path = write_video(frames, tmp_path / "clip.gif", fps=fps)
    durations = []
    with Image.open(path) as im:
        assert im.n_frames == len(frames)
        for i in range(im.n_frames):
            im.seek(i)
            durations.append(im.info.get("duration"))
    # GIF stores centiseconds, so allow one centisecond of rounding.
    assert all(d is not None and abs(d - 1000.0 / fps) <= 10 for d in durations), durations


def test_write_video_rejects_bad_input(tmp_path):
    frame = np.zeros((4, 4, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match="fps"):
        write_video([frame], tmp_path / "a.gif", fps=0.0)
    with pytest.raises(ValueError, match="frame"):
        write_video([], tmp_path / "a.gif")
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        write_video([frame], tmp_path / "a.avi")
