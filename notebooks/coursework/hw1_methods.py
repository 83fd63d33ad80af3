# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# ```otter
# # ASSIGNMENT CONFIG
# init_cell: true
# check_all_cell: false
# export_cell: false
# run_tests: false
# generate: true
# ```

# %% [markdown]
# # Coursework 1 · The methods of the thesis, by hand
#
# Six functions, each against the package's real objects (the robot model, the shipped study's
# recorded trials). Write the body where you see `...`; the cell after each question checks it
# with the visible tests (`grader.check`). The autograder runs hidden tests too: other inputs,
# the library's own implementation as the reference, and a time limit on each. Read notebooks 03–06 first.
# Marks: 14 in total.

# %%
import time

import dtw as dtw_python  # DTW's reference implementation (prints its citation once)
import mujoco
import numpy as np

from husls_lib import balance as B
from husls_lib import constants as C
from husls_lib import metrics as M
from husls_lib import reward as RW
from husls_lib import robot as R
from husls_lib import recording as RC
from husls_lib.paths import RESULTS_DIR

robot = R.build_robot("sl", sl_mass=25.0)
trials = RC.load_results(RESULTS_DIR / "neutral.npz")  # the shipped study's neutral cell (python -m husls_lib.reproduce)

# %% [markdown]
# ```otter
# # BEGIN QUESTION
# name: q1_reward_term
# points: 2
# ```

# %% [markdown]
# ## Q1 · One imitation reward term (thesis Eq. imitation reward)
#
# `site_pos_term(p, p_ref, alpha, kernel)`: the relative-site position match
# `exp(-alpha * E)` for sites `p`, `p_ref` of shape `(..., S, 3)` (m), where `E` is the **sum**
# of the squared errors over sites and axes for `kernel="sum"` (ours), their **mean** for
# `kernel="mean"` (LocoMuJoCo's MimicReward). Leading axes are batch axes.

# %% [markdown]
# ```otter
# # BEGIN SOLUTION
# ```

# %%
def site_pos_term(p, p_ref, alpha, kernel="sum"):
    sq = (np.asarray(p) - np.asarray(p_ref)) ** 2  # SOLUTION
    err = sq.sum(axis=(-2, -1)) if kernel == "sum" else sq.mean(axis=(-2, -1))  # SOLUTION
    return np.exp(-alpha * err)  # SOLUTION


# %% [markdown]
# ```otter
# # END SOLUTION
# ```

# %% [markdown]
# ```otter
# # BEGIN TESTS
# ```

# %%
p = np.zeros((8, 3))
assert np.isclose(site_pos_term(p, p, 40.0), 1.0)  # perfect tracking scores 1
assert np.isclose(site_pos_term(p, p + 0.05, 40.0), np.exp(-40.0 * 8 * 3 * 0.05 ** 2))

# %%
""" # BEGIN TEST CONFIG
hidden: true
points: 1
""" # END TEST CONFIG
rng = np.random.default_rng(7)
a, b = rng.normal(0, 0.05, (5, 8, 3)), rng.normal(0, 0.05, (5, 8, 3))
for kernel, alpha in (("sum", 40.0), ("mean", RW.LOCOMUJOCO_ALPHAS["alpha_site_pos"])):
    np.testing.assert_allclose(site_pos_term(a, b, alpha, kernel), RW.site_pos_term(a, b, alpha, np, kernel))
t0 = time.perf_counter()
_ = site_pos_term(rng.normal(size=(4096, 8, 3)), rng.normal(size=(4096, 8, 3)), 40.0)
assert time.perf_counter() - t0 < 1.0, "vectorise over the batch axes"

# %% [markdown]
# ```otter
# # END TESTS
# ```

# %% [markdown]
# ```otter
# # END QUESTION
# ```

# %% [markdown]
# ```otter
# # BEGIN QUESTION
# name: q2_gain_matrix
# points: 3
# ```

# %% [markdown]
# ## Q2 · The balancer's gain matrix (thesis §2.4.2)
#
# `gain_matrix(robot, g, pose)`: `K = g · pinv(J_xy)` (shape `(14, 2)`, rad/m), where `J_xy` is the
# first two rows of the whole-body CoM Jacobian with respect to the 14 SL arm joints at the
# standing configuration `robot.stand_qpos(pose)`. Use `mujoco.mj_jacSubtreeCom` on the root body
# (body 0: its subtree is the whole robot) and keep the columns `robot.idx.qvel_arm`.

# %% [markdown]
# ```otter
# # BEGIN SOLUTION
# ```

# %%
def gain_matrix(robot, g, pose="neutral"):
    model, data = robot.model, mujoco.MjData(robot.model)  # SOLUTION
    data.qpos[:] = robot.stand_qpos(pose)  # SOLUTION
    mujoco.mj_forward(model, data)  # SOLUTION
    jac = np.zeros((3, model.nv))  # SOLUTION
    mujoco.mj_jacSubtreeCom(model, data, jac, 0)  # SOLUTION
    return g * np.linalg.pinv(jac[:2, robot.idx.qvel_arm])  # SOLUTION


# %% [markdown]
# ```otter
# # END SOLUTION
# ```

# %% [markdown]
# ```otter
# # BEGIN TESTS
# ```

# %%
K = gain_matrix(robot, 0.02)
assert K.shape == (14, 2)
np.testing.assert_allclose(K, B.make_balancer(robot, B.BalanceConfig(gain=0.02)).K, atol=1e-9)

# %%
""" # BEGIN TEST CONFIG
hidden: true
points: 2
""" # END TEST CONFIG
# another pose and gain, and the sign: the targets q_b - K d move the CoM by -g d (first order)
t0 = time.perf_counter()
K = gain_matrix(robot, 0.05, "static_reach")
assert time.perf_counter() - t0 < 2.0, "one Jacobian at one configuration is enough"
np.testing.assert_allclose(K, B.make_balancer(robot, B.BalanceConfig(gain=0.05), "static_reach").K, atol=1e-9)
base = robot.stand_qpos("static_reach")
moved = base.copy()
d = np.array([0.03, -0.02])
moved[robot.idx.qpos_arm] += -K @ d
np.testing.assert_allclose(B.com_xy(robot.model, moved) - B.com_xy(robot.model, base), -0.05 * d, rtol=0.05)  # first order: within 5 %

# %% [markdown]
# ```otter
# # END TESTS
# ```

# %% [markdown]
# ```otter
# # END QUESTION
# ```

# %% [markdown]
# ```otter
# # BEGIN QUESTION
# name: q3_centre_of_support
# points: 2
# ```

# %% [markdown]
# ## Q3 · The centre of support (thesis Eq. CoS)
#
# `centre_of_support(phase, cop, fz, centre)` for one sample: `phase` is `B.LEFT`, `B.RIGHT`,
# `B.DOUBLE` or `B.FLIGHT`; `cop` and `centre` are `(2, 3)` (left row, right row: each foot's
# centre of pressure and the centre of its contact area, world, m), `fz` is `(2,)` N. Single
# support: the stance foot's contact-area centre. Double support: the force-weighted mean of the
# two CoPs. Flight: three NaNs.

# %% [markdown]
# ```otter
# # BEGIN SOLUTION
# ```

# %%
def centre_of_support(phase, cop, fz, centre):
    cop, fz, centre = np.asarray(cop, float), np.asarray(fz, float), np.asarray(centre, float)  # SOLUTION
    if phase == B.DOUBLE:  # SOLUTION
        return (fz[:, None] * cop).sum(axis=0) / fz.sum()  # SOLUTION
    if phase == B.LEFT:  # SOLUTION
        return centre[0]  # SOLUTION
    if phase == B.RIGHT:  # SOLUTION
        return centre[1]  # SOLUTION
    return np.full(3, np.nan)  # SOLUTION


# %% [markdown]
# ```otter
# # END SOLUTION
# ```

# %% [markdown]
# ```otter
# # BEGIN TESTS
# ```

# %%
cop = np.array([[0.1, 0.1, 0.0], [0.3, -0.1, 0.0]])
centre = np.array([[0.12, 0.1, 0.0], [0.32, -0.1, 0.0]])
np.testing.assert_allclose(centre_of_support(B.DOUBLE, cop, [300.0, 100.0], centre), [0.15, 0.05, 0.0])

# %%
""" # BEGIN TEST CONFIG
hidden: true
points: 1
""" # END TEST CONFIG
rng = np.random.default_rng(3)
t0 = time.perf_counter()
for phase in (B.LEFT, B.RIGHT, B.DOUBLE):
    cop, centre, fz = rng.normal(size=(2, 3)), rng.normal(size=(2, 3)), rng.uniform(10, 500, 2)
    ref = B.centre_of_support(phase, cop[0], cop[1], fz[0], fz[1], centre[0], centre[1])
    np.testing.assert_allclose(centre_of_support(phase, cop, fz, centre), ref)
assert np.isnan(centre_of_support(B.FLIGHT, cop, [0.0, 0.0], centre)).all()
assert time.perf_counter() - t0 < 1.0

# %% [markdown]
# ```otter
# # END TESTS
# ```

# %% [markdown]
# ```otter
# # END QUESTION
# ```

# %% [markdown]
# ```otter
# # BEGIN QUESTION
# name: q4_gcsm
# points: 2
# ```

# %% [markdown]
# ## Q4 · The Gait Cycle Stability Minimum (thesis Eq. gcsm)
#
# `gcsm(d, dt)`: from a CoM–CoS distance series `d` (T,) in m sampled every `dt` s, split the gait
# cycles at the peaks of `d` and return the minimum of `d` strictly between each pair of
# consecutive peaks (one value per cycle). Find the peaks as the library does: a 4th-order
# zero-phase Butterworth low-pass at 6 Hz (`scipy.signal.butter`, `filtfilt`), then
# `scipy.signal.find_peaks` with at least 0.25 s between peaks and a prominence of 0.01 m; take
# the minima on the raw `d`.

# %% [markdown]
# ```otter
# # BEGIN SOLUTION
# ```

# %%
def gcsm(d, dt):
    from scipy import signal  # SOLUTION
    d = np.asarray(d, float)  # SOLUTION
    b, a = signal.butter(4, 6.0 / (0.5 / dt))  # SOLUTION
    peaks, _ = signal.find_peaks(signal.filtfilt(b, a, d), distance=int(round(0.25 / dt)), prominence=0.01)  # SOLUTION
    return np.array([d[p + 1:q].min() for p, q in zip(peaks[:-1], peaks[1:]) if q - p > 1])  # SOLUTION


# %% [markdown]
# ```otter
# # END SOLUTION
# ```

# %% [markdown]
# ```otter
# # BEGIN TESTS
# ```

# %%
d0 = M.trial_d(trials, 0)
g0 = gcsm(d0, C.CONTROL_DT)
assert len(g0) > 5 and (g0 > 0).all() and (g0 < d0.max()).all()

# %%
""" # BEGIN TEST CONFIG
hidden: true
points: 1
""" # END TEST CONFIG
t0 = time.perf_counter()
for i in (1, 2, 3):
    np.testing.assert_allclose(gcsm(M.trial_d(trials, i), C.CONTROL_DT), M.trial_gcsm(trials, i, C.CONTROL_DT))
assert time.perf_counter() - t0 < 2.0

# %% [markdown]
# ```otter
# # END TESTS
# ```

# %% [markdown]
# ```otter
# # END QUESTION
# ```

# %% [markdown]
# ```otter
# # BEGIN QUESTION
# name: q5_dtw
# points: 3
# ```

# %% [markdown]
# ## Q5 · Dynamic time warping of two CoM paths (thesis §2.5)
#
# `dtw_distance(a, b)`: the exact DTW distance of paths `a` (N, d) and `b` (M, d): local cost
# `c(i, j) = ||a_i - b_j||`, `D(0, 0) = c(0, 0)`, `D(i, j) = c(i, j) + min(D(i-1, j), D(i, j-1),
# D(i-1, j-1))`; return `D(N-1, M-1)` (dtw-python's `symmetric1` step pattern). It must handle
# 250 × 250 samples within 10 s (compute the local costs with numpy, then the recursion).

# %% [markdown]
# ```otter
# # BEGIN SOLUTION
# ```

# %%
def dtw_distance(a, b):
    a, b = np.atleast_2d(np.asarray(a, float)), np.atleast_2d(np.asarray(b, float))  # SOLUTION
    cost = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1)  # c(i, j), all pairs at once  # SOLUTION
    D = np.full((len(a) + 1, len(b) + 1), np.inf)  # D shifted by one: row/column 0 are the border  # SOLUTION
    D[0, 0] = 0.0  # SOLUTION
    for i in range(1, len(a) + 1):  # SOLUTION
        for j in range(1, len(b) + 1):  # SOLUTION
            D[i, j] = cost[i - 1, j - 1] + min(D[i - 1, j], D[i, j - 1], D[i - 1, j - 1])  # SOLUTION
    return float(D[-1, -1])  # SOLUTION


# %% [markdown]
# ```otter
# # END SOLUTION
# ```

# %% [markdown]
# ```otter
# # BEGIN TESTS
# ```

# %%
a = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
assert np.isclose(dtw_distance(a, a), 0.0)
assert np.isclose(dtw_distance(a, a[[0, 0, 1, 2, 2]]), 0.0)  # repeated samples warp away
assert np.isclose(dtw_distance(a, a + [0.0, 1.0]), 3.0)

# %%
""" # BEGIN TEST CONFIG
hidden: true
points: 2
""" # END TEST CONFIG
rng = np.random.default_rng(11)
for n, m in ((40, 55), (70, 31)):
    x, y = np.cumsum(rng.normal(size=(n, 2)), 0), np.cumsum(rng.normal(size=(m, 2)), 0)
    ref = dtw_python.dtw(x, y, dist_method="euclidean", step_pattern="symmetric1").distance
    assert np.isclose(dtw_distance(x, y), ref), (n, m)
com = trials["com"][0][trials["valid"][0]][::2, :2]  # a recorded CoM path, 250 samples
t0 = time.perf_counter()
assert np.isclose(dtw_distance(com, com[::-1]), M.dtw(com, com[::-1]).distance)
assert time.perf_counter() - t0 < 10.0, "too slow: compute the local costs with numpy first"

# %% [markdown]
# ```otter
# # END TESTS
# ```

# %% [markdown]
# ```otter
# # END QUESTION
# ```

# %% [markdown]
# ```otter
# # BEGIN QUESTION
# name: q6_grf_pca
# points: 2
# ```

# %% [markdown]
# ## Q6 · The GRF phase plane (thesis §3.4)
#
# `grf_orientation_error(f_left, f_right, body_weight)`: normalise the vertical GRFs (N) by the
# body weight (N), take the principal axis (largest eigenvalue) of their covariance, its angle in
# [0°, 180°) from the left-GRF axis, and return its distance in degrees from the anti-phase line at
# 135°, folded into [0°, 90°].

# %% [markdown]
# ```otter
# # BEGIN SOLUTION
# ```

# %%
def grf_orientation_error(f_left, f_right, body_weight):
    x = np.stack([np.asarray(f_left, float), np.asarray(f_right, float)], axis=1) / body_weight  # SOLUTION
    vals, vecs = np.linalg.eigh(np.cov((x - x.mean(0)).T))  # SOLUTION
    major = vecs[:, np.argmax(vals)]  # SOLUTION
    angle = np.degrees(np.arctan2(major[1], major[0])) % 180.0  # SOLUTION
    err = abs(angle - 135.0) % 180.0  # SOLUTION
    return float(min(err, 180.0 - err))  # SOLUTION


# %% [markdown]
# ```otter
# # END SOLUTION
# ```

# %% [markdown]
# ```otter
# # BEGIN TESTS
# ```

# %%
t = np.linspace(0, 4 * np.pi, 400)
assert np.isclose(grf_orientation_error(500 + 400 * np.sin(t), 500 - 400 * np.sin(t), 1000.0), 0.0, atol=1e-6)
assert np.isclose(grf_orientation_error(500 + 400 * np.sin(t), 500 + 400 * np.sin(t), 1000.0), 90.0, atol=1e-6)

# %%
""" # BEGIN TEST CONFIG
hidden: true
points: 1
""" # END TEST CONFIG
bw = float(trials["body_weight"])
t0 = time.perf_counter()
for i in (0, 4):
    keep = M.contact_samples(trials["grf_z"][i][trials["valid"][i]], bw)
    fz = trials["grf_z"][i][trials["valid"][i]][keep]
    ref = M.grf_pca(fz[:, 0], fz[:, 1], bw).orientation_error_deg
    assert np.isclose(grf_orientation_error(fz[:, 0], fz[:, 1], bw), ref, atol=1e-6)
assert time.perf_counter() - t0 < 1.0

# %% [markdown]
# ```otter
# # END TESTS
# ```

# %% [markdown]
# ```otter
# # END QUESTION
# ```
