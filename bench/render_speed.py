"""Video rendering speed (frames/s) of robot.render_frames on this machine's renderer.

    MUJOCO_GL=egl python bench/render_speed.py

Prints frames/s for the videos' sizes with the fast default (no shadows or reflections) and
with them (the still-image quality). Goal (issue: quiet, explained runs): >= 10 frames/s at the
videos' size on a 2-core CPU.
"""
import time

import husls_lib  # noqa: F401  (headless EGL before mujoco)
import numpy as np

from husls_lib.robot import build_robot, render_frames

robot = build_robot("sl")
q = np.tile(robot.stand_qpos(), (20, 1))
q[:, 0] = np.linspace(0, 1, 20)
for w, h in ((480, 360), (160, 120)):
    for fast in (True, False):
        render_frames(robot, q[:2], width=w, height=h, fast=fast)  # context warm-up
        t = time.time()
        render_frames(robot, q, width=w, height=h, fast=fast, progress=False)
        print(f"{w}x{h} fast={fast}: {len(q) / (time.time() - t):.1f} frames/s")
