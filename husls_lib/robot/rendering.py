"""Offscreen rendering of a robot (images and video frames)."""
from __future__ import annotations

import mujoco
import numpy as np

from husls_lib import constants as C
from husls_lib.robot.assembly import build_robot
from husls_lib.robot.model import Robot
from husls_lib.video import ensure_ffmpeg


# ---------------------------------------------------------------------- rendering --
VIEWS: dict[str, tuple[float, float]] = {  # name -> (azimuth, elevation), deg; robot faces +x
    "front": (180.0, -10.0), "side": (90.0, -10.0), "back": (0.0, -10.0),
    "three_quarter": (145.0, -20.0),
}


def render(robot: Robot, qpos: np.ndarray | None = None, view: str = "front",
           width: int = 480, height: int = 480, distance: float = 3.0) -> np.ndarray:
    """RGB image (height, width, 3) uint8 of the robot at ``qpos`` (default: standing).

    Offscreen; on a headless Linux machine set ``MUJOCO_GL=egl`` (husls_lib does when no
    display is present).
    """
    q = robot.stand_qpos() if qpos is None else np.asarray(qpos)
    return render_frames(robot, q[None], view, width, height, distance)[0]


def render_frames(robot: Robot, qpos: np.ndarray, view: str = "side", width: int = 480,
                  height: int = 360, distance: float = 3.0, fast: bool | None = None,
                  progress: bool | None = None) -> np.ndarray:
    """Frames (T, height, width, 3) uint8 of a configuration sequence ``qpos`` (T, nq), with
    the camera following the robot's CoM (for videos: ``mediapy.show_video(frames, fps=...)``).

    ``fast`` (default: for more than one frame) turns shadows, reflections and multisampling
    off: on a CPU renderer (Mesa llvmpipe) they cost ~95 % of a frame (1 -> ~20 frames/s at
    480 x 360, ``bench/render_speed.py``).
    ``progress`` (default: above 50 frames) shows a progress bar."""
    if view not in VIEWS:
        raise ValueError(f"unknown view {view!r}; allowed: {list(VIEWS)}")
    qpos = np.asarray(qpos)
    if qpos.ndim != 2 or qpos.shape[1] != robot.model.nq:
        raise ValueError(f"qpos must be (T, {robot.model.nq}), got {qpos.shape}")

    ensure_ffmpeg()  # frames are usually shown or written as a video next
    model = robot.model
    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    cam.distance = distance
    cam.azimuth, cam.elevation = VIEWS[view]
    fast = len(qpos) > 1 if fast is None else fast
    rows = range(len(qpos))
    if (len(qpos) > 50 if progress is None else progress):
        from tqdm.auto import tqdm
        rows = tqdm(rows, desc="rendering", unit="frame", leave=False)
    frames = np.empty((len(qpos), height, width, 3), dtype=np.uint8)
    samples = model.vis.quality.offsamples
    if fast:  # no multisampling either (the context is made with the model's setting)
        model.vis.quality.offsamples = 0
    try:
        renderer = mujoco.Renderer(model, height, width)
    finally:
        model.vis.quality.offsamples = samples
    with renderer:
        for i in rows:
            data.qpos[:] = qpos[i]
            mujoco.mj_forward(model, data)
            cam.lookat[:] = data.subtree_com[robot.idx.pelvis_body]
            renderer.update_scene(data, camera=cam)
            if fast:
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
            frames[i] = renderer.render()
    return frames


def overview_figure(size: int = 360):
    """The composite robot (``sl`` variant) from the front, side and back, and its arm poses
    from the side: what notebook 01 builds, as one matplotlib figure (``python -m husls_lib.robot
    --render runs/robot`` and ``python -m husls_lib.ship figure runs/robot robot``). ``size``: px per image."""
    import matplotlib.pyplot as plt  # lazily: rendering needs no matplotlib

    sl = build_robot("sl", pose="neutral")
    views = [(f"{v} (neutral pose)", render(sl, view=v, width=size, height=size)) for v in ("front", "side", "back")]
    poses = [(f"{p} (side)", render(sl, qpos=sl.stand_qpos(p), view="side", width=size, height=size))
             for p in C.POSE_NAMES[1:]]
    images = views + poses
    cols = 4
    rows = -(-len(images) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3 * cols, 3 * rows))
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (title, img) in zip(axes.ravel(), images):
        ax.imshow(img)
        ax.set_title(title, fontsize=8)
    fig.suptitle("H1 + SL backpack (2 x Kinova Gen3 + 2F-85): views and the curriculum's arm poses")
    fig.tight_layout()
    return fig
