"""Writing and showing videos without a system ffmpeg.

mediapy encodes through an ``ffmpeg`` program. Where none is on ``PATH`` we hand it the
binary that the PyPI package ``imageio-ffmpeg`` ships (installed by ``requirements.txt``),
so ``pip install -r requirements.txt`` is enough for videos.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from husls_lib.writes import atomic_path


def ensure_ffmpeg() -> str:
    """Point mediapy at an ffmpeg (the system one, else imageio-ffmpeg's); returns its path.
    ``RuntimeError`` naming both options if neither exists."""
    import mediapy

    found = shutil.which("ffmpeg")
    if found is None:
        try:
            import imageio_ffmpeg
            found = imageio_ffmpeg.get_ffmpeg_exe()
        except (ImportError, RuntimeError) as err:
            raise RuntimeError("no ffmpeg for videos: `pip install imageio-ffmpeg` (in requirements.txt) "
                               f"or install a system ffmpeg ({err})") from err
    mediapy.set_ffmpeg(found)
    return found


def write_mp4(path, frames: np.ndarray, fps: int) -> Path:
    """Write ``frames`` (T, H, W, 3) uint8 as an H.264 mp4 at ``fps``; returns the path."""
    import mediapy

    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or len(frames) == 0:
        raise ValueError(f"frames must be (T>0, H, W, 3), got {frames.shape}")
    ensure_ffmpeg()

    path = Path(path)
    with atomic_path(path) as tmp:  # a killed or failed encode leaves no truncated video
        mediapy.write_video(str(tmp), frames, fps=int(fps))
    return path
