"""An offline HTML replay of a recorded trial: turn the robot round, scrub the timeline, and
see the CoM, the centre of support (CoS) and the foot forces where they happen.

    python -m husls_lib.view --recording runs/view/neutral_balanced.npz --html runs/view/replay.html
    python -m husls_lib.view --policy data/policies/curriculum --scenario neutral_balanced \\
        --headless --html runs/view/replay.html          # record, then write the replay

One self-contained file that opens from disk with no network and no server: viser's scene
serialiser records the scene a frame at a time and its embeddable client plays it back
(play/pause, a timeline to scrub, 0.5-4x speed); mjviser turns the MuJoCo model into viser
meshes. Drawn over the robot, all from the recording:

====================  ===================================================================
CoM                   red sphere at the whole-body CoM, red dots: its path
CoS                   blue sphere on the floor at the centre of support, blue dots: its path
support polygon       green outline of the feet in contact (convex hull of the foot capsules)
GRF                   orange arrow up from each foot in contact, ``grf_scale`` m per body weight
arm targets           translucent purple stick arms at the joint targets (balanced cells)
push                  dark red arrow at the pelvis while a push acts (push recordings)
====================  ===================================================================

A panel beside the scene gives the trial's numbers (SL mass, fall, GCSM, GRF orientation
error). A recording is the scenario runner's ``.npz`` (:func:`husls_lib.recording.save_results`:
the runner, the viewer, a push trial from ``view --push``); each trial of it is one replay.
"""
from __future__ import annotations

import contextlib
import dataclasses
import html
import io
import json
from pathlib import Path

import mujoco
import numpy as np

from husls_lib import balance as B
from husls_lib import constants as C
from husls_lib import metrics as M
from husls_lib import paths as P
from husls_lib import scenarios as S
from husls_lib import recording as RC
from husls_lib import writes as W
from husls_lib.robot import build_robot

# name -> RGB of each overlay (the module docstring's table)
COLOURS = {"com": (220, 30, 30), "cos": (30, 80, 220), "support": (20, 160, 60), "grf": (240, 140, 0),
           "target": (150, 60, 200), "push": (140, 0, 0)}
POLYGON_SEGMENTS = 16  # segments of the support-polygon outline (padded with zero-length ones)


@dataclasses.dataclass(frozen=True)
class ReplayConfig:
    """How a recording becomes a replay."""
    trial: int = 0            # which trial of the recording (row of its seeds axis)
    stride: int = 1           # control steps per replay frame (1: every 0.02 s step)
    track: bool = True        # keep the pelvis in view (the floor moves under the robot)
    grf_scale: float = 0.5    # m of GRF arrow per body weight of vertical force
    dark: bool = False        # dark colour scheme

    def validated(self) -> "ReplayConfig":
        """``ValueError`` naming the bad field."""
        if not (isinstance(self.trial, (int, np.integer)) and self.trial >= 0):
            raise ValueError(f"trial {self.trial!r} must be an integer >= 0")
        if not (isinstance(self.stride, (int, np.integer)) and 1 <= self.stride <= 50):
            raise ValueError(f"stride {self.stride!r} must be an integer in [1, 50]")
        if not (np.isfinite(self.grf_scale) and 0 < self.grf_scale <= 5):
            raise ValueError(f"grf_scale {self.grf_scale!r} must be in (0, 5] m per body weight")
        return self


def load_recording(path) -> dict:
    """A recording (:func:`husls_lib.recording.load_results`): ``FileNotFoundError`` if
    missing, ``ValueError`` if truncated or not one of ours."""
    return RC.load_results(path)


def recording_robot(res: dict, path="the recording"):
    """The model a recording was made on (its scenario's variant and pose, its SL mass);
    ``ValueError`` if the recording's joints or actuators are not that model's."""
    meta = res["meta"]
    sc = S.get_scenario(meta.get("scenario", "?"))
    robot = build_robot(sc.variant, pose=meta.get("pose", sc.pose), training=not meta.get("accurate_contacts", True))
    if sc.variant == "sl":
        robot.set_sl_mass(float(meta.get("sl_mass_kg", sc.sl_mass)))
    m = robot.model
    names = [m.actuator(i).name for i in range(m.nu)]
    recorded = meta.get("actuators")
    if res["qpos"].shape[-1] != m.nq or (recorded is not None and list(recorded) != names):
        raise ValueError(f"{path} is of another model: {res['qpos'].shape[-1]} qpos and actuators "
                         f"{recorded if recorded is None else len(recorded)}; scenario {meta.get('scenario')!r} has {m.nq} qpos and "
                         f"{m.nu} actuators ({', '.join(names[:3])}, ...)")
    return robot


def trial_numbers(res: dict, k: int) -> dict:
    """The numbers shown beside replay ``k``: scenario, seed, SL mass (kg), duration (s),
    fall time (s, None: stood), GCSM median (mm) and GRF orientation error (deg) (None where
    the trial is too short for either)."""
    meta, dt = res["meta"], float(res["meta"].get("control_dt_s", C.CONTROL_DT))
    gcsm = M.trial_gcsm(res, k, dt)
    try:
        grf = float(M.scenario_grf_pca(res, k).orientation_error_deg)
    except ValueError:
        grf = None
    fall = int(res["fall_step"][k]) if "fall_step" in res else -1
    return {"scenario": meta["scenario"], "seed": int(meta["seeds"][k]), "sl_mass_kg": float(meta.get("sl_mass_kg", 0.0)),
            "duration_s": float(res["valid"][k].sum() * dt), "fell_at_s": None if fall < 0 else fall * dt,
            "gcsm_median_mm": float(np.median(gcsm) * 1000) if len(gcsm) else None, "grf_error_deg": grf,
            "balancer": meta.get("balancer") is not None, "push": meta.get("push")}


def hull_2d(points: np.ndarray) -> np.ndarray:
    """(n, 2) -> (h, 2) convex hull, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, np.round(points, 6))))
    if len(pts) <= 2:
        return np.asarray(pts, float).reshape(-1, 2)

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and np.cross(np.subtract(out[-1], out[-2]), np.subtract(p, out[-2])) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]
    return np.asarray(half(pts) + half(pts[::-1]), float)


def foot_points(model, data, side: str) -> np.ndarray:
    """(6, 2) m: the end points of one foot's three capsules on the floor plane."""
    out = []
    for name in C.FOOT_GEOMS[side]:
        g = model.geom(name).id
        axis = data.geom_xmat[g].reshape(3, 3)[:, 2] * model.geom_size[g, 1]
        out += [data.geom_xpos[g, :2] + axis[:2], data.geom_xpos[g, :2] - axis[:2]]
    return np.asarray(out)


def support_segments(model, data, contact) -> np.ndarray:
    """(POLYGON_SEGMENTS, 2, 3) m: the support polygon's outline at floor height (the hull of
    the feet in contact; all zero-length at the first foot when none is)."""
    pts = [foot_points(model, data, s) for s, on in zip(("left", "right"), contact) if on]
    if not pts:
        return np.zeros((POLYGON_SEGMENTS, 2, 3))
    h = hull_2d(np.concatenate(pts))
    seg = np.stack([h, np.roll(h, -1, axis=0)], axis=1)[:POLYGON_SEGMENTS]
    seg = np.concatenate([seg, np.repeat(seg[-1:, :1], POLYGON_SEGMENTS - len(seg), axis=0).repeat(2, axis=1)])
    return np.concatenate([seg, np.full(seg.shape[:2] + (1,), 0.002)], axis=-1)


def arm_chains(model) -> list[np.ndarray]:
    """Body ids along each SL arm, base to gripper (empty for the baseline robot)."""
    arms = [C.SL_ARM_JOINTS[i:i + 7] for i in range(0, len(C.SL_ARM_JOINTS), 7)]
    out = []
    for joints, gripper in zip(arms, C.SL_GRIPPER_BODIES.values()):
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joints[0]) < 0:
            return []
        ids = [model.jnt_bodyid[model.joint(j).id] for j in joints]
        out.append(np.array([model.body_parentid[ids[0]], *ids, model.body(gripper).id]))
    return out


def ghost_segments(model, data, chains) -> np.ndarray:
    """(n, 2, 3) m: the stick arms of ``data``'s pose (:func:`arm_chains`)."""
    return np.concatenate([np.stack([data.xpos[c[:-1]], data.xpos[c[1:]]], axis=1) for c in chains])


def _frames(res: dict, k: int, stride: int) -> np.ndarray:
    valid = np.flatnonzero(res["valid"][k])
    if not len(valid):
        raise ValueError(f"trial {k} of the recording has no recorded steps")
    return valid[::stride]


def record_scene(server, robot, res: dict, cfg: ReplayConfig):
    """Draw trial ``cfg.trial`` of ``res`` on viser ``server`` a frame at a time; returns the
    scene serializer (``.as_html()``)."""
    import mjviser

    k, m = cfg.trial, robot.model
    dt = float(res["meta"].get("control_dt_s", C.CONTROL_DT)) * cfg.stride
    frames = _frames(res, k, cfg.stride)
    bw = float(np.asarray(res.get("body_weight", B.body_weight(m))))
    with contextlib.redirect_stdout(io.StringIO()):
        scene = mjviser.ViserMujocoScene(server, m, num_envs=1)
    scene.camera_tracking_enabled = cfg.track
    server.initial_camera.look_at = (0.0, 0.0, 0.0) if cfg.track else tuple(res["qpos"][k, frames[0], :3])
    server.initial_camera.position = tuple(np.add(server.initial_camera.look_at, (1.0, -2.8, 0.6)))
    data, ghost = mujoco.MjData(m), mujoco.MjData(m)
    world, com, cos = "/fixed_bodies/husls", res["com"][k, frames], res["cos"][k, frames]
    sc = server.scene
    sc.add_point_cloud(f"{world}/com_path", points=com.astype(np.float32), colors=COLOURS["com"], point_size=0.012)
    fin = np.isfinite(cos).all(axis=1)
    sc.add_point_cloud(f"{world}/cos_path", points=(cos[fin] * [1, 1, 0] + [0, 0, 0.003]).astype(np.float32),
                       colors=COLOURS["cos"], point_size=0.012)
    com_h = sc.add_icosphere(f"{world}/com", radius=0.035, color=COLOURS["com"])
    cos_h = sc.add_icosphere(f"{world}/cos", radius=0.025, color=COLOURS["cos"])
    poly_h = sc.add_line_segments(f"{world}/support", points=np.zeros((POLYGON_SEGMENTS, 2, 3)),
                                  colors=COLOURS["support"], thickness=0.012)
    grf_h = sc.add_arrows(f"{world}/grf", points=np.zeros((2, 2, 3)), colors=COLOURS["grf"],
                          shaft_radius=0.012, head_radius=0.03, head_length=0.06)
    chains = arm_chains(m) if res["meta"].get("balancer") is not None else []
    target = res.get("sl_target")
    ghost_h = (sc.add_line_segments(f"{world}/arm_targets", points=np.zeros((8 * len(chains), 2, 3)),
                                    colors=COLOURS["target"], thickness=0.03) if chains else None)
    push = res.get("push_force")
    push_h = (sc.add_arrows(f"{world}/push", points=np.zeros((1, 2, 3)), colors=COLOURS["push"], shaft_radius=0.02,
                            head_radius=0.05, head_length=0.1) if push is not None else None)
    feet = [m.site(C.SITE_PREFIX + f"{s}_foot").id for s in ("left", "right")]
    serializer = server.get_scene_serializer()
    for i in frames:
        data.qpos[:] = res["qpos"][k, i]
        mujoco.mj_kinematics(m, data)
        scene.update_from_arrays(data.xpos[None], data.xmat.reshape(1, -1, 3, 3))
        with server.atomic():
            com_h.position = res["com"][k, i]
            c = res["cos"][k, i]
            cos_h.visible = bool(np.isfinite(c).all())
            if cos_h.visible:
                cos_h.position = (c[0], c[1], 0.0)
            contact = res["contact"][k, i]
            poly_h.points = support_segments(m, data, contact)
            up = np.where(contact, np.nan_to_num(res["grf_z"][k, i]) / bw * cfg.grf_scale, 0.0)
            base = data.site_xpos[feet]
            grf_h.points = np.stack([base, base + np.c_[np.zeros((2, 2)), np.maximum(up, 1e-4)]], axis=1)
            if ghost_h is not None and target is not None and np.isfinite(target[k, i]).all():
                ghost.qpos[:] = data.qpos
                ghost.qpos[robot.idx.qpos_arm] = target[k, i]
                mujoco.mj_kinematics(m, ghost)
                ghost_h.points = ghost_segments(m, ghost, chains)
            if push_h is not None:
                f = np.nan_to_num(push[k, i])
                pelvis = data.xpos[m.body(C.PELVIS_BODY).id]
                push_h.visible = bool(np.linalg.norm(f) > 0)
                push_h.points = np.stack([pelvis - f / 1000.0, pelvis])[None]
        serializer.insert_sleep(dt)
    return serializer


def _fmt(v, unit: str = "", digits: int = 1) -> str:
    return "—" if v is None else f"{v:.{digits}f}{unit}"


def panel_html(numbers: dict) -> str:
    """The numbers panel injected beside the scene (plain HTML + CSS, no script)."""
    fell = "no" if numbers["fell_at_s"] is None else f"at {numbers['fell_at_s']:.2f} s"
    rows = [("seed", numbers["seed"]), ("SL mass", _fmt(numbers["sl_mass_kg"], " kg")),
            ("recorded", _fmt(numbers["duration_s"], " s", 2)), ("fell", fell),
            ("GCSM median", _fmt(numbers["gcsm_median_mm"], " mm")),
            ("GRF orientation error", _fmt(numbers["grf_error_deg"], "°"))]
    if numbers["push"]:
        rows.append(("push", html.escape(json.dumps(numbers["push"]))))
    legend = [("com", "CoM"), ("cos", "CoS"), ("support", "support polygon"), ("grf", "foot GRF")]
    legend += [("target", "arm targets")] * numbers["balancer"] + [("push", "push")] * bool(numbers["push"])
    body = "".join(f"<tr><td>{html.escape(str(a))}</td><td>{b}</td></tr>" for a, b in rows)
    keys = " ".join(f'<span style="color:rgb{COLOURS[c]}">&#9679; {t}</span>' for c, t in legend)
    return ('<div id="husls-panel" style="position:fixed;top:8px;right:8px;z-index:1000;background:rgba(255,255,255,.9);'
            'font:12px sans-serif;padding:8px 10px;border-radius:6px;box-shadow:0 1px 4px rgba(0,0,0,.3);color:#222">'
            f'<b>{html.escape(numbers["scenario"])}</b><table>{body}</table><div>{keys}</div></div>')


# collects page errors into a visible banner (and the DOM, where a test reads it)
ERROR_CATCHER = ("<script>window.__hMsgs=[];function __hErr(m){window.__hMsgs.push(String(m));"
                 "var e=document.getElementById('husls-replay-errors');if(e){e.textContent=window.__hMsgs.join('\\n');"
                 "e.style.display='block';}}window.addEventListener('error',function(e){__hErr(e.message)});"
                 "window.addEventListener('unhandledrejection',function(e){__hErr(e.reason)});</script>")
# viser 1.1.1 fades the canvas in from 0.05 opacity a frame at a time while its lighting loads, and on a
# busy machine the fade can stop at 0.43 for good (a pale robot): show the canvas at full opacity
FULL_OPACITY = "<style>canvas{opacity:1!important}</style>"
ERROR_BANNER = ('<div id="husls-replay-errors" style="display:none;position:fixed;bottom:48px;left:8px;z-index:1001;'
                'background:#fee;color:#900;font:12px monospace;padding:6px;white-space:pre"></div>')


def replay_html(res: dict, cfg: ReplayConfig = ReplayConfig(), path="the recording") -> str:
    """One self-contained HTML page replaying trial ``cfg.trial`` of recording ``res``."""
    import viser

    cfg = cfg.validated()
    n = len(res["meta"]["seeds"])
    if cfg.trial >= n:
        raise ValueError(f"trial {cfg.trial} is not in {path}: it holds {n} trial(s), 0..{n - 1}")
    robot = recording_robot(res, path)
    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)  # loopback only, stopped below
    try:
        page = record_scene(server, robot, res, cfg).as_html(dark_mode=cfg.dark)
    finally:
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()
    title = f"HuSLs replay: {res['meta']['scenario']}, seed {res['meta']['seeds'][cfg.trial]}"
    page = page.replace("<title>Viser</title>", f"<title>{html.escape(title)}</title>", 1)
    head = page.index("<head>") + len("<head>")
    page = page[:head] + FULL_OPACITY + ERROR_CATCHER + page[head:]
    end = page.rindex("</body>")
    return page[:end] + panel_html(trial_numbers(res, cfg.trial)) + ERROR_BANNER + page[end:]


def show(res: dict, cfg: ReplayConfig = ReplayConfig(), height: int = 480):
    """The replay of ``res`` inline in a notebook (an ``IPython.display.HTML`` iframe holding the
    page; display it or leave it as a cell's last value)."""
    from IPython.display import HTML

    page = html.escape(replay_html(res, cfg), quote=True)
    return HTML(f'<iframe srcdoc="{page}" width="100%" height="{int(height)}" style="border:1px solid #ddd"></iframe>')


def check_html_path(out) -> Path:
    """``out`` as a replay file that can be written: ``ValueError`` unless it names an
    ``.html`` file outside the shipped folders."""
    out = Path(out)
    if out.suffix != ".html":
        raise ValueError(f"--html {str(out)!r} must name an .html file")
    P.check_output(out.parent, "--html")
    return out


def write_replay(recording, out, cfg: ReplayConfig = ReplayConfig()) -> Path:
    """Write the replay of ``recording`` (a path or a loaded result) to ``out`` (.html,
    :func:`check_html_path`)."""
    out = check_html_path(out)
    res = load_recording(recording) if isinstance(recording, (str, Path)) else recording
    return W.write_text(out, replay_html(res, cfg, recording if isinstance(recording, (str, Path)) else "the recording"))
