"""Evaluation metrics of thesis Ch. 3, on recorded arrays (numpy), testable on synthetic data.

* DTW of CoM trajectories (§3.2);
* CoM-CoS distance D(t), gait-cycle segmentation, GCSM (Eq. gcsm) and the averaged
  time-normalised recovery cycle (§3.3);
* GRF phase-plane PCA: major-axis angle, orientation error to the 135 deg anti-phase axis,
  eigenvalue ratio (§3.4);
* gait figures of the walking bar (:mod:`husls_lib.evaluate`): flight and double-support
  fractions, touchdowns per foot per second, from foot contact derived from vertical GRFs;

Statistics over trials and policies are :mod:`husls_lib.analysis`'s.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy import signal


# ------------------------------------------------------------------------------ DTW --
@dataclasses.dataclass(frozen=True)
class DTWResult:
    """Exact DTW between two trajectories."""

    distance: float        # sum of local costs along the optimal warping path (m)
    path_length: int       # number of aligned pairs on that path
    normalized: float      # distance / path_length (m per aligned pair)
    path: np.ndarray       # (K, 2) index pairs


def dtw(a: np.ndarray, b: np.ndarray) -> DTWResult:
    """Exact dynamic time warping of ``a`` (N, d) and ``b`` (M, d).

    Definition: local cost c(i, j) = ||a_i - b_j|| (Euclidean); recursion
    D(i, j) = c(i, j) + min(D(i-1, j), D(i, j-1), D(i-1, j-1)) with D(0, 0) = c(0, 0)
    (dtw-python's ``symmetric1`` step pattern); the result is the plain **sum** D(N-1, M-1)
    along the optimal path, also reported per aligned pair so clips of different length
    compare.
    """
    import dtw as dtw_python

    a, b = _as_2d(a, "a"), _as_2d(b, "b")
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"a has {a.shape[1]} dimensions, b has {b.shape[1]}")
    al = dtw_python.dtw(a, b, dist_method="euclidean", step_pattern="symmetric1",
                        keep_internals=False, distance_only=False)
    path = np.stack([al.index1, al.index2], axis=1)
    return DTWResult(float(al.distance), len(path), float(al.distance) / len(path), path)


def _as_2d(x, name):
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or len(x) < 1:
        raise ValueError(f"{name} must be (N, d) with N >= 1, got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError(f"{name} contains NaN or inf")
    return x


def detrend_linear(x: np.ndarray) -> np.ndarray:
    """``x`` (N, d) minus its least-squares straight line in time, per column: what is left
    of a CoM path once its average velocity (walking speed and steady drift) is removed."""
    x = _as_2d(x, "x")
    return signal.detrend(x, axis=0, type="linear") if len(x) > 1 else x - x


def acceleration(path: np.ndarray, dt: float) -> np.ndarray:
    """(T - 2, d) per s^2: the second difference of a sampled ``path`` (T, d), e.g. a carried object's
    position (m) at the control rate ``dt`` (s): m/s^2."""
    return np.diff(np.asarray(path, float), 2, axis=0) / dt ** 2


def band_power(x: np.ndarray, dt: float, edges) -> np.ndarray:
    """(len(edges) - 1,): the share of the power of ``x`` (N,) or (N, d), each column's mean removed
    and the columns summed, in each frequency band [edges[i], edges[i + 1]) Hz (a periodogram; bands
    from 0 to past the Nyquist frequency 1 / (2 dt) hold all of it). E.g. a carried object's
    acceleration: how much of it is the gait's bob."""
    x, edges = _as_2d(x, "x"), np.asarray(edges, float)
    if not (dt > 0 and np.isfinite(dt)) or len(x) < 2:
        raise ValueError(f"band_power needs dt > 0 s (got {dt!r}) and N >= 2 samples (got {len(x)})")
    if edges.ndim != 1 or len(edges) < 2 or not np.all(np.diff(edges) > 0) or edges[0] < 0:
        raise ValueError(f"edges {edges.tolist()!r} must be >= 2 increasing frequencies >= 0 Hz")
    f = np.fft.rfftfreq(len(x), dt)
    power = (np.abs(np.fft.rfft(x - x.mean(axis=0), axis=0)) ** 2).sum(axis=1)
    total = power.sum()
    return np.array([power[(f >= lo) & (f < hi)].sum() / total if total > 0 else np.nan
                     for lo, hi in zip(edges[:-1], edges[1:])])


def lateral_drift(com: np.ndarray) -> float:
    """End minus start of a CoM path (N, 3) along world y (m; the walk goes along +x)."""
    c = _as_2d(com, "com")
    return float(c[-1, 1] - c[0, 1])


# ------------------------------------------------------------- CoM-CoS, GCSM --
def com_cos_distance(com_xy: np.ndarray, cos_xy: np.ndarray) -> np.ndarray:
    """D(t) = ||CoM_xy - CoS_xy|| (T,) in m from (T, 2) arrays."""
    com_xy, cos_xy = np.asarray(com_xy, float), np.asarray(cos_xy, float)
    if com_xy.shape != cos_xy.shape or com_xy.ndim != 2 or com_xy.shape[1] != 2:
        raise ValueError(f"com_xy {com_xy.shape} and cos_xy {cos_xy.shape} must both be (T, 2)")
    return np.linalg.norm(com_xy - cos_xy, axis=1)


@dataclasses.dataclass(frozen=True)
class CycleConfig:
    """Gait-cycle segmentation of D(t), pinned to the thesis (§3.3, Eq. gcsm): "each gait cycle
    (from one peak of CoM-CoS distance to the next)", GCSM_i the minimum between the i-th peak and
    the next: every peak of D bounds a cycle. ``min_period`` is the peak detector's guard against
    double counting one peak, not a cycle length (the unladen policy's peaks come 0.24 s and 0.56 s
    apart in turn). D jumps when the CoS switches feet, so peaks are found on a low-pass-filtered
    copy; minima are taken on the raw signal. The study reports, as a sensitivity row, cycles at
    least one reference step apart (:data:`husls_lib.study.GCSM_SENSITIVITY`)."""

    cutoff_hz: float = 6.0           # Butterworth low-pass (4th order, zero phase) for peak finding
    min_period: float = 0.25         # s, least time between two detected peaks (one peak, not two)
    prominence: float = 0.01         # m, least peak prominence on the filtered D


def cycle_peaks(d: np.ndarray, dt: float, cfg: CycleConfig = CycleConfig()) -> np.ndarray:
    """Indices of the peaks of D(t) (local maxima of instability) that bound the cycles."""
    d = np.asarray(d, float)
    if d.ndim != 1 or len(d) < 4:
        raise ValueError(f"D(t) must be 1-D with at least 4 samples, got shape {d.shape}")
    if not dt > 0:
        raise ValueError(f"dt {dt!r} must be > 0")
    nyq = 0.5 / dt
    smooth = d
    if cfg.cutoff_hz < nyq and len(d) > 15:
        b, a = signal.butter(4, cfg.cutoff_hz / nyq)
        smooth = signal.filtfilt(b, a, d)
    peaks, _ = signal.find_peaks(smooth, distance=max(1, int(round(cfg.min_period / dt))),
                                 prominence=cfg.prominence)
    return peaks


def gcsm(d: np.ndarray, peaks: np.ndarray) -> np.ndarray:
    """GCSM_i = min D(t) for t_peak,i < t < t_peak,i+1 (Eq. gcsm); one value per cycle."""
    d = np.asarray(d, float)
    return np.array([d[p + 1:q].min() for p, q in zip(peaks[:-1], peaks[1:]) if q - p > 1])


def recovery_cycles(d: np.ndarray, peaks: np.ndarray, n: int = 101) -> np.ndarray:
    """Each peak-to-peak cycle of D resampled to ``n`` points on [0, 1]: (cycles, n)."""
    d = np.asarray(d, float)
    u = np.linspace(0.0, 1.0, n)
    out = [np.interp(u, np.linspace(0.0, 1.0, q - p + 1), d[p:q + 1])
           for p, q in zip(peaks[:-1], peaks[1:]) if q - p > 1]
    return np.array(out).reshape(-1, n)


# --------------------------------------------------------------------- GRF PCA --
@dataclasses.dataclass(frozen=True)
class GRFPCA:
    """PCA ellipse of the (left, right) vertical-GRF phase plane."""

    centre: np.ndarray          # (2,) mean (body weights)
    axes: np.ndarray            # (2, 2) unit principal directions, major first (rows)
    variances: np.ndarray       # (2,) eigenvalues, major first
    angle_deg: float            # major-axis angle in [0, 180)
    orientation_error_deg: float  # |angle - 135| folded into [0, 90]
    eigen_ratio: float          # major / minor variance (near 1: the angle means little)


def grf_pca(f_left: np.ndarray, f_right: np.ndarray, body_weight: float = 1.0) -> GRFPCA:
    """PCA of the vertical GRFs (N), normalised by ``body_weight`` (N).

    Perfect anti-phase loading lies on the 135 deg line (left up while right goes down).
    """
    x = np.stack([np.asarray(f_left, float), np.asarray(f_right, float)], axis=1)
    if x.ndim != 2 or len(x) < 3:
        raise ValueError(f"need at least 3 GRF samples per foot, got {x.shape}")
    if not body_weight > 0:
        raise ValueError(f"body_weight {body_weight!r} must be > 0")
    x = x / body_weight
    centre = x.mean(axis=0)
    vals, vecs = np.linalg.eigh(np.cov((x - centre).T))
    order = np.argsort(vals)[::-1]
    vals, vecs = vals[order], vecs[:, order].T
    angle = float(np.degrees(np.arctan2(vecs[0, 1], vecs[0, 0])) % 180.0)
    err = abs(angle - 135.0) % 180.0
    err = min(err, 180.0 - err)
    ratio = float(vals[0] / vals[1]) if vals[1] > 0 else float("inf")
    return GRFPCA(centre, vecs, vals, angle, float(err), ratio)


def contact_samples(grf_z: np.ndarray, body_weight: float, threshold: float = 0.05) -> np.ndarray:
    """(N,) bool: samples of ``grf_z`` (N, 2) N with at least one foot loaded above
    ``threshold`` x ``body_weight`` (the GRF PCA's "contact samples"; flight and NaN dropped)."""
    grf = np.asarray(grf_z, float)
    return np.isfinite(grf).all(axis=1) & (grf > threshold * body_weight).any(axis=1)


def grf_pca_contact(grf_z: np.ndarray, body_weight: float, threshold: float = 0.05) -> tuple:
    """(:class:`GRFPCA` of the contact samples of ``grf_z`` (N, 2) N, samples dropped): flight
    samples sit at (0, 0) and would pull the ellipse along the in-phase diagonal."""
    keep = contact_samples(grf_z, body_weight, threshold)
    grf = np.asarray(grf_z, float)[keep]
    return grf_pca(grf[:, 0], grf[:, 1], body_weight), int((~keep).sum())


# ------------------------------------------------------------------------ gait --
def foot_contact(grf_z: np.ndarray, body_weight: float, threshold: float = 0.05) -> np.ndarray:
    """(..., 2) bool: a foot is in contact when its vertical GRF (..., 2) N exceeds
    ``threshold`` x ``body_weight`` (N); NaN counts as no contact."""
    g = np.nan_to_num(np.asarray(grf_z, float), nan=0.0)
    return g > threshold * body_weight


def flight_fraction(contact: np.ndarray) -> float:
    """Fraction of samples of ``contact`` (T, 2) bool with neither foot in contact."""
    c = np.asarray(contact, bool)
    return float(np.mean(~c[:, 0] & ~c[:, 1])) if len(c) else float("nan")


def double_support_fraction(contact: np.ndarray) -> float:
    """Fraction of samples of ``contact`` (T, 2) bool with both feet in contact."""
    c = np.asarray(contact, bool)
    return float(np.mean(c[:, 0] & c[:, 1])) if len(c) else float("nan")


def touchdowns(contact: np.ndarray, periodic: bool = False, min_off: int = 2) -> np.ndarray:
    """(2,) int: touchdowns per foot in ``contact`` (T, 2) bool: landings after the foot was
    unloaded for at least ``min_off`` samples (shorter dropouts are contact chatter, not a
    step); ``periodic``: the sequence loops (its last sample precedes its first)."""
    c = np.asarray(contact, bool)
    if min_off < 1:
        raise ValueError(f"min_off {min_off!r} must be >= 1")
    out = np.zeros(2, int)
    for f in range(2):
        x = np.concatenate([c[:, f], c[:, f]]) if periodic else c[:, f]
        off, n = (0 if x[0] else min_off), 0   # a sequence starting unloaded may land at once
        first = len(c) if periodic else 0      # periodic: count landings in the second copy
        for t, on in enumerate(x):
            if on:
                if off >= min_off and t >= first:
                    n += 1
                off = 0
            else:
                off += 1
        out[f] = n
    return out


def touchdown_rate(contact: np.ndarray, dt: float, periodic: bool = False, min_off: int = 2) -> float:
    """Touchdowns per foot per second (mean of the two feet) in ``contact`` (T, 2) sampled
    every ``dt`` s (:func:`touchdowns`). A walk at cycle period P has 1/P; a hop adds more."""
    c = np.asarray(contact, bool)
    if len(c) < 2 or not dt > 0:
        raise ValueError(f"need >= 2 samples and dt > 0, got {len(c)} samples, dt={dt!r}")
    return float(np.mean(touchdowns(c, periodic, min_off)) / (len(c) * dt))




# ------------------------------------------------------------ per-scenario helpers --
def valid_slice(result: dict, seed_index: int) -> np.ndarray:
    """Boolean mask (T,) of the recorded (pre-fall) control steps of one trial."""
    return np.asarray(result["valid"][seed_index], bool)


def trial_d(result: dict, seed_index: int) -> np.ndarray:
    """D(t) of one trial (valid steps only; flight samples, where CoS is NaN, dropped)."""
    v = valid_slice(result, seed_index)
    d = com_cos_distance(result["com"][seed_index][v][:, :2], result["cos"][seed_index][v][:, :2])
    return d[np.isfinite(d)]


def trial_gcsm(result: dict, seed_index: int, dt: float, cfg: CycleConfig = CycleConfig()) -> np.ndarray:
    """GCSM values (m) of one trial's cycles (empty if too short)."""
    d = trial_d(result, seed_index)
    return gcsm(d, cycle_peaks(d, dt, cfg)) if len(d) >= 4 else np.zeros(0)


def scenario_gcsm(result: dict, dt: float, cfg: CycleConfig = CycleConfig()) -> np.ndarray:
    """All GCSM values (m) of a scenario, pooled over its trials (for plots; cycles of one
    trial are not independent: test on :func:`scenario_gcsm_per_trial`)."""
    out = [trial_gcsm(result, s, dt, cfg) for s in range(len(result["valid"]))]
    return np.concatenate(out) if out else np.zeros(0)


def cycles_per_touchdown(result: dict, dt: float, cfg: CycleConfig = CycleConfig(), threshold: float = 0.05) -> np.ndarray:
    """(trials,) GCSM cycles of each trial per touchdown of either foot (contact from the vertical
    GRFs above ``threshold`` body weights; NaN without a touchdown): 1 is one cycle per step."""
    bw = float(np.asarray(result["body_weight"], float).ravel()[0])
    out = []
    for s in range(len(result["valid"])):
        contact = foot_contact(np.asarray(result["grf_z"][s], float)[valid_slice(result, s)], bw, threshold)
        steps = int(np.sum(touchdowns(contact)))
        cycles = max(0, len(cycle_peaks(trial_d(result, s), dt, cfg)) - 1) if valid_slice(result, s).sum() >= 4 else 0
        out.append(cycles / steps if steps else np.nan)
    return np.asarray(out)


def scenario_gcsm_per_trial(result: dict, dt: float, cfg: CycleConfig = CycleConfig()) -> np.ndarray:
    """(trials,) median GCSM (m) of each trial (NaN for a trial without a cycle): the unit
    for tests across scenarios."""
    out = []
    for s in range(len(result["valid"])):
        g = trial_gcsm(result, s, dt, cfg)
        out.append(float(np.median(g)) if len(g) else np.nan)
    return np.asarray(out)


def scenario_grf_pca(result: dict, seed_index: int | None = None) -> GRFPCA:
    """GRF-PCA of a scenario (all trials pooled, or one trial) on valid contact samples
    (flight samples dropped: :func:`scenario_grf_pca_dropped` counts them)."""
    return scenario_grf_pca_dropped(result, seed_index)[0]


def scenario_grf_pca_dropped(result: dict, seed_index: int | None = None) -> tuple:
    """(:class:`GRFPCA`, number of valid samples dropped as flight) of a scenario."""
    seeds = range(len(result["valid"])) if seed_index is None else [seed_index]
    grf = np.concatenate([result["grf_z"][s][valid_slice(result, s)] for s in seeds])
    return grf_pca_contact(grf, float(result["body_weight"]))


def scenario_dtw_results(result: dict, baseline: dict) -> list:
    """DTW of each trial's 3-D CoM path to the same seed's baseline path (``DTWResult`` or
    None where a path is empty)."""
    out = []
    for s in range(len(result["valid"])):
        a = result["com"][s][valid_slice(result, s)]
        b = baseline["com"][s][valid_slice(baseline, s)]
        out.append(dtw(a, b) if len(a) and len(b) else None)
    return out


def scenario_dtw_detrended(result: dict, baseline: dict) -> np.ndarray:
    """(trials,) DTW (sum, m) of each trial's linearly detrended CoM path to the same seed's
    detrended baseline path (:func:`detrend_linear`): gait shape without drift (NaN if empty)."""
    out = []
    for s in range(len(result["valid"])):
        a = result["com"][s][valid_slice(result, s)]
        b = baseline["com"][s][valid_slice(baseline, s)]
        out.append(dtw(detrend_linear(a), detrend_linear(b)).distance if len(a) > 1 and len(b) > 1 else np.nan)
    return np.asarray(out)


def scenario_lateral_drift(result: dict) -> np.ndarray:
    """(trials,) lateral CoM drift (m, world y end minus start) of each trial's valid part."""
    out = []
    for s in range(len(result["valid"])):
        c = result["com"][s][valid_slice(result, s)]
        out.append(lateral_drift(c) if len(c) > 1 else np.nan)
    return np.asarray(out)


def scenario_dtw(result: dict, baseline: dict) -> np.ndarray:
    """DTW (sum, m) of each trial's CoM path to the same seed's baseline path (NaN if empty)."""
    return np.asarray([np.nan if r is None else r.distance for r in scenario_dtw_results(result, baseline)])


def scenario_dtw_height_removed(result: dict, baseline: dict) -> np.ndarray:
    """(trials,) DTW (sum, m) of each trial's CoM path to the same seed's baseline path after
    removing the mean height offset between them (the laden CoM sits higher): the path's z
    shifted by mean(baseline z) - mean(path z) (NaN if empty)."""
    out = []
    for s in range(len(result["valid"])):
        a = result["com"][s][valid_slice(result, s)].copy()
        b = baseline["com"][s][valid_slice(baseline, s)]
        if len(a) and len(b):
            a[:, 2] += b[:, 2].mean() - a[:, 2].mean()
            out.append(dtw(a, b).distance)
        else:
            out.append(np.nan)
    return np.asarray(out)


def scenario_height_offset(result: dict, baseline: dict) -> np.ndarray:
    """(trials,) m: mean CoM height of each trial minus the same seed's baseline trial's."""
    out = []
    for s in range(len(result["valid"])):
        a = result["com"][s][valid_slice(result, s)]
        b = baseline["com"][s][valid_slice(baseline, s)]
        out.append(a[:, 2].mean() - b[:, 2].mean() if len(a) and len(b) else np.nan)
    return np.asarray(out)


def grf_asymmetry(grf_z: np.ndarray, body_weight: float, threshold: float = 0.05) -> tuple[float, float]:
    """(right-foot load share, variance asymmetry) of (T, 2) vertical GRFs [left, right] on the
    contact samples (:func:`contact_samples`): mean F_R / mean (F_L + F_R), and
    (var F_R - var F_L) / (var F_R + var F_L) (0: both feet vary alike; > 0: the right more)."""
    g = np.asarray(grf_z, float)
    g = g[contact_samples(g, body_weight, threshold)]
    if len(g) < 2:
        return np.nan, np.nan
    share = g[:, 1].mean() / g.sum(1).mean()
    vl, vr = g[:, 0].var(), g[:, 1].var()
    return float(share), float((vr - vl) / (vr + vl)) if vr + vl > 0 else np.nan


def scenario_grf_asymmetry(result: dict) -> tuple[np.ndarray, np.ndarray]:
    """((trials,), (trials,)) :func:`grf_asymmetry` of each trial's valid part."""
    rows = [grf_asymmetry(result["grf_z"][s][valid_slice(result, s)], float(result["body_weight"]))
            for s in range(len(result["valid"]))]
    return np.asarray([r[0] for r in rows]), np.asarray([r[1] for r in rows])


def trial_balance(rec: dict, body_weight: float, dt: float) -> dict:
    """The balance numbers of one scenario trial ``rec`` (control step ``dt`` s, ``body_weight`` N):
    fell, GCSM median (mm), GRF-PCA orientation error (deg)."""
    res = {k: np.asarray(rec[k])[None] for k in ("com", "cos", "valid", "grf_z", "contact")}
    res["body_weight"] = np.asarray(body_weight)
    gcsm = trial_gcsm(res, 0, dt)
    try:
        grf = scenario_grf_pca(res, 0).orientation_error_deg
    except ValueError:
        grf = np.nan
    return {"fell": bool(rec["fell"]), "gcsm_mm": 1e3 * float(np.median(gcsm)) if len(gcsm) else np.nan,
            "grf_error_deg": float(grf)}
