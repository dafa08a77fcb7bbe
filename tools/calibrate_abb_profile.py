#!/usr/bin/env python3
"""Fits the ABB controller profile (robots/abb_irb6640_180_255/controller.yaml) on recordings.

    python tools/calibrate_abb_profile.py --data ../shared/rsdata [--evals 150] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --servo-split-only [--split-evals 600] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --servo-matrix-only [--ridge 0.01] [--window 0.15] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --arc-only [--arc-grid 0,4e-5,...] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --corner-turn-only [--turn-grid 380,417,460] [--turn-exponents 0.2,0.3,0.4] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --swing-only [--swing-grid 0,1800,2090,2400] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --dip-only [--dip-grid 0,0.07,0.08,0.09,0.1] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --stop-only [--brake-grid 1.10,1.15,1.273] [--ramp-joint-grid 0,1.3,1.4,1.5] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --tangential-scale-only [--scale-grid 0.97,0.98,0.99,1] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --arc-exponent-only [--exponent-grid 1,1.25,1.5,1.75,2] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --tangential-softening-only [--softening-grid 0,0.05,0.1,0.15,0.2] [--softening-exponents 2,3] [--softening-windows 0,0.05] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --arm-compliance-only [--arm-iterations 3] [--arm-max-weight 3] [--arm-ridge 0.01] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --lead-share-only [--share-grid 0.4,0.5,0.6,0.7,0.8,1] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --curvature-arc-only [--smoothing-grid 0,0.004,...] [--binormal-grid 0,2e-5,...] [--write]
    python tools/calibrate_abb_profile.py --data ../shared/rsdata --dip-cap-only [--cap-grid 0,1400,1500,1600,1800] [--write]

Every step takes --jobs N: worker processes that emulate the runs of each evaluation.
Only the recordings in --data are used (the shared RobotStudio logs, ../shared/rsdata).  Steps:
 1. log clock: median plateau TCP speed / programmed speed over the v50..v1000 runs -> log_clock_factor;
 2. servo compliance: linear least squares of the recorded path deviation from the kinematic
    emulation (distance of each recorded TCP sample to the emulated path, perpendicular part) on the
    per-joint regressors J_j r''_j (r = reference joints at the matched path point, timed as
    recorded): the deflection model x = r + C r'' gives C_j = c_j (s^2);
 3. Nelder-Mead over the parameters shared by all cases (ramp_time_s, ramp_time_per_speed_s,
    brake_time_factor, a common scale of the C_j, the acceleration filter's natural frequency and
    damping, max_normal_acceleration_mm_s2, joint_acceleration_scale, rest_ramp_extra_s) minimizing, per speed group,
    median mean path mismatch / target (0.05 mm up to v500, 0.15 mm above) + median cycle-time error / 1 %
    + (v300, v500) median |max error emulated - recorded| / 0.1 mm, on all runs at v300..vmax (every
    zone);
 4. Nelder-Mead over the ramp parameters and a scale per joint of the C_j, the rest held.
 5. (--servo-split-only, on the profile as written by steps 1-4) the compliance split in two:
    servo.compliance_s2 for the joint path's curvature at speed, q''(s) s'^2, and
    servo.tangential_compliance_s2 for the path acceleration, q'(s) s''.
    Nelder-Mead over a log-scale per joint of each (12), from the profile's values, on the servo terms
    of the objective (mean path mismatch and, at v300/v500, the max-error difference; the servo does
    not move the cycle time).  Straight-line plateaus bow with the first, ramps and stops (the overshoot
    at the final target that sets the max error) with the second.
 6. (--servo-matrix-only, on the profile as written by steps 1-5) a coupled compliance for the slow
    component of the curvature part (servo.compliance_matrix_s2, servo.coupling_window_s): least
    squares of the deviation on the constant-speed stretches (no ramp, corner or blend within 40 mm;
    runs z10/z20 at v300..v1500) for a symmetric positive semi-definite 6x6 C, with a ridge toward the
    per-joint compliance (--ridge, relative to the mean diagonal of the normal matrix) so that
    directions the stretches hardly excite (the wrist's) stay per-joint; the window (--window) is not
    fitted.  Check it with --exclude (leave cases out) and bench/fidelity.py.
 7. (--arc-only, on the profile as it is) the arc term servo.arc_compliance_s2 (circle interiors bow
    toward the centre by K v^2 / R): a scan of --arc-grid on the servo terms of the objective (as in
    step 5), all runs at v300..vmax; the best grid value is kept.
 8. (--corner-turn-only, on the profile as it is) the corner turn budget (blend.corner_turn_speed_mm_s,
    blend.corner_turn_exponent: v (2 sin(theta/2))^beta <= A (L / 10 mm)^gamma in a corner path of length
    L, beta = blend.corner_turn_angle_exponent as in the profile, measured on the 15-degree corners):
    a scan of --turn-grid x --turn-exponents on the whole objective (as in steps 3-4: the budget moves
    the cycle times), all runs at v300..vmax.
 9. (--swing-only, on the profile as it is) J1's inertia-rate radius servo.swing_inertia_radius_mm
    (J1's curvature-part acceleration gets 2 r r' q1' / R^2, r the wrist centre's distance from J1's
    axis): a scan of --swing-grid on the servo terms of the objective, all runs at v300..vmax.
10. (--dip-only, on the profile as it is) the floor on the duration of ramps between moving speeds,
    time_law.dip_ramp_time_per_speed_s (s per m/s of the ramp's top speed): a scan of --dip-grid on
    the whole objective (it moves the cycle times), all runs at v300..vmax.
11. (--stop-only, on the profile as it is) time_law.brake_time_factor x time_law.ramp_joint_acceleration_scale
    (ramps keep every joint's path-acceleration part within that multiple of the acceleration limits,
    so that joint-loaded stops take longer than the speed-change law alone): a grid of --brake-grid x
    --ramp-joint-grid on the whole objective, all runs at v300..vmax.
12. (--tangential-scale-only, on the profile as it is) a common scale of servo.tangential_compliance_s2
    (after a change of the ramps, e.g. step 11): a scan of --scale-grid on the whole objective with the
    (v300, v500) max-error term counted only above its 0.1 mm target (10 x the excess / 0.1 mm), so that
    the scan trades the path mismatch against that prediction only where the target is at stake.
13. (--arc-exponent-only, on the profile as it is) servo.arc_speed_exponent (the arc term grows as
    v^g, equal to the v^2 law at 1000 mm/s): a scan of --exponent-grid on the servo terms of the
    objective (as in step 7), all runs at v300..vmax.
14. (--tangential-softening-only, on the profile as it is) servo.tangential_speed_softening,
    servo.tangential_softening_exponent and servo.tangential_softening_window_s (the path-acceleration
    compliances divided by 1 + beta (v / 1000 mm/s)^p, v the highest reference TCP speed within +- the
    window): a scan of --softening-grid x --softening-exponents x --softening-windows on the whole objective with the max-error term as in step 12 (the
    softening trades the v1000+ stops against the v300/v500 max-error prediction), all runs at
    v300..vmax.
15. (--arm-compliance-only, on the profile as it is) the arm's configuration-dependent compliance
    servo.arm_compliance_s2 (J1 with its acceleration times 1, cos q2, sin q2, cos(q2+q3), sin(q2+q3);
    J2/J3 with J2/J3's accelerations times 1, cos q3, sin q3; J4-J6 one common extra compliance; 18
    coefficients): weighted linear least squares, iterated (--arm-iterations; each pass fits the
    residual of the profile with the previous coefficients), of (a) the recorded TCP samples'
    deviation from the emulated path, perpendicular to it, each run weighted equally, all runs at
    v300..vmax, and (b) at v300/v500 one row per run for the max error (the recorded minus the emulated
    max distance to the desired curve, along the emulated deviation there; weight --arm-max-weight
    against a whole run's samples), on the regressors J_j (coefficient basis x joint acceleration) of
    the emulated joints, with a ridge toward zero (--arm-ridge, relative to the mean diagonal of the
    normal matrix: the five J1 functions are nearly collinear over the recorded configurations).  The
    coefficients hold q2 and q3 within the recorded ranges (written with them).  With --exclude the
    left-out cases are emulated without the term and with the coefficients fitted without them (a
    held-out check; --jobs applies to it, the passes emulate each run once, serially).
16. (--lead-share-only, on the profile as it is) servo.along_path_lead_share (the share of the
    deflection's along-path lead that shows in the logged timing; the path's shape does not change, so
    the path mismatch hardly moves, and a lag shows whole, so the stops' timing stays): a scan of
    --share-grid on the median speed-profile difference (spd of bench/fidelity.py, RMS over arc length /
    commanded speed) summed over v300..vmax.
17. (--curvature-arc-only, on the profile as it is) servo.curvature_smoothing_s (the curvature part's
    q''(s) averaged over a Gaussian window in time, weighted by s'^2) x servo.arc_binormal_compliance_s2
    (circle interiors leave their plane along n x t by K_b v^2 / R): a grid of --smoothing-grid x
    --binormal-grid on the whole objective with the max-error term as in step 12 (neither moves the
    cycle times), all runs at v300..vmax.
18. (--dip-cap-only, on the profile as it is) time_law.dip_ramp_speed_cap_mm_s (the top speed the dip
    floor counts, capped; 0 = no cap): a scan of --cap-grid on the whole objective with the max-error
    term as in step 12 (it moves the cycle times of the runs faster than the cap), all runs at
    v300..vmax.
The net delay (0.022 s) does not change any metric measured from the motion start and is not fitted.
Prints the fitted values (and with --write updates the yaml in place).  Needs the staged curvetrack
package on PYTHONPATH and bench/fidelity.py (imported from the repository).
"""
from __future__ import annotations

import argparse
import multiprocessing
import re
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
import fidelity as F  # noqa: E402
import curvetrack._core as core  # noqa: E402

YAML = ROOT / "robots" / "abb_irb6640_180_255" / "controller.yaml"


def clock_factor(ctxs) -> float:
    ratios = []
    for ctx in ctxs:
        for row in F.read_index(ctx.dir):
            if row["speed"] not in ("v50", "v300", "v500", "v1000"):
                continue
            t, q, cmd = F.read_run(ctx.dir / "runs" / row["file"], row.get("glitch_rows", ""))
            k0 = F.path_motion_start(q, cmd)
            p = ctx.tcp(q[k0:])
            s, v = F.speed_over_arclength(p, 0.004)
            mid = (s > 0.3 * s[-1]) & (s < 0.45 * s[-1])
            if mid.sum() > 10:
                ratios.append(np.median(v[mid]) / core.rsdata_speed(row["speed"]).v_tcp_mm_s)
    return float(np.median(ratios))


def deviation_samples(ctxs, speeds, zones, plateau_only: bool = False):
    """Recorded path deviation from the kinematic emulation and its regressors, per recorded sample.

    Yields per run (Jp, rdd, dev): Jp (n, 3, 6) the position Jacobian at the matched reference point
    with its part along the path removed, rdd (n, 6) the reference's joint acceleration timed as
    recorded (rad/s^2), dev (n, 3) the recorded TCP minus the matched point (mm).  plateau_only keeps
    the constant-speed stretches: recorded speed within 2 % of the run's median and more than 40 mm
    from the start, the end and every primitive boundary (no ramp, corner or blend).
    """
    for ctx in ctxs:
        for row in F.read_index(ctx.dir):
            if row["speed"] not in speeds or row["zone"] not in zones:
                continue
            t, q, cmd = F.read_run(ctx.dir / "runs" / row["file"], row.get("glitch_rows", ""))
            k0 = F.path_motion_start(q, cmd)
            pall = ctx.tcp(q)
            k1 = F.standstill(pall, k0)
            pr = pall[k0 : k1 + 1]
            res = ctx.controller.run(ctx.program(row["speed"], row["zone"], row["last_primitive_zone"]),
                                     start_joints=q[k0], dynamics=False)
            qe = np.asarray(res.q)
            pe = ctx.tcp(qe)
            prim = np.asarray(res.primitive)
            keep = np.r_[True, np.linalg.norm(np.diff(pe, axis=0), axis=1) > 1e-6]
            boundaries = np.vstack([pe[:1], pe[-1:], pe[1:][np.diff(prim) != 0]])
            qe, pe = qe[keep], pe[keep]
            if len(pe) < 3:
                continue
            _, idx = cKDTree(pe).query(pr)
            best = np.full(len(pr), np.inf)
            qm, pm, tg = np.zeros((len(pr), 6)), np.zeros_like(pr), np.zeros_like(pr)
            for off in (-1, 0):
                a = np.clip(idx + off, 0, len(pe) - 2)
                A, B = pe[a], pe[a + 1]
                AB = B - A
                u = np.clip(np.einsum("ij,ij->i", pr - A, AB) / np.einsum("ij,ij->i", AB, AB), 0, 1)
                P = A + u[:, None] * AB
                d = np.linalg.norm(pr - P, axis=1)
                m = d < best
                best[m] = d[m]
                pm[m] = P[m]
                qm[m] = (qe[a] + u[:, None] * (qe[a + 1] - qe[a]))[m]
                tg[m] = (AB / np.linalg.norm(AB, axis=1)[:, None])[m]
            rdd = np.gradient(np.gradient(qm, 0.004, axis=0), 0.004, axis=0)
            k = np.ones(5) / 5
            rdd = np.array([np.convolve(rdd[:, j], k, "same") for j in range(6)]).T
            J = ctx.kin.fk_jacobian_batch(np.ascontiguousarray(qm))[2].reshape(-1, 6, 6)[:, :3, :]
            Jp = J - np.einsum("ni,nij->nj", tg, J)[:, None, :] * tg[:, :, None]
            sel = np.ones(len(pr), dtype=bool)
            if plateau_only:
                _, v = F.speed_over_arclength(pr, 0.004)
                sel = np.abs(v - np.median(v)) < 0.02 * np.median(v)
                sel &= cKDTree(boundaries).query(pm)[0] > 40.0
            if sel.sum() > 0:
                yield Jp[sel], rdd[sel], (pr - pm)[sel]


def servo_regression(ctxs, speeds=("v500", "v1000", "v1500"), zones=("z10", "fine", "z50")) -> np.ndarray:
    rows_a, rows_b = [], []
    for Jp, rdd, dev in deviation_samples(ctxs, speeds, zones):
        rows_a.append(np.stack([Jp[:, :, j] * rdd[:, j][:, None] for j in range(6)], axis=2).reshape(-1, 6))
        rows_b.append(dev.reshape(-1))
    A, b = np.vstack(rows_a), np.hstack(rows_b)
    c, *_ = np.linalg.lstsq(A, b, rcond=None)
    print(f"servo regression: {len(b) // 3} samples, rms {np.sqrt(np.mean(b**2)):.3f} -> {np.sqrt(np.mean((b - A @ c)**2)):.3f} mm; c = {c}")
    return np.maximum(c, 0.0)


def coupled_regression(ctxs, speeds=("v300", "v500", "v1000", "v1500"), zones=("z10", "z20"), ridge: float = 0.0) -> np.ndarray:
    """Step 6: a symmetric positive semi-definite 6x6 compliance C from the constant-speed stretches.

    dev = Jp C rdd, least squares over C = L L^T (L lower triangular; a deflection never feeds energy
    in), on the quadratic form of the normal equations (36 x 36, so the fit is cheap).
    """
    M, g, bb, n = np.zeros((36, 36)), np.zeros(36), 0.0, 0
    for Jp, rdd, dev in deviation_samples(ctxs, speeds, zones, plateau_only=True):
        # Column (j, k) of the design: Jp[:, :, j] * rdd[:, k]  (vec(C) row-major).
        A = (Jp[:, :, :, None] * rdd[:, None, None, :]).reshape(-1, 36)
        b = dev.reshape(-1)
        M += A.T @ A
        g += A.T @ b
        bb += b @ b
        n += len(dev)
    tril = np.tril_indices(6)
    # Ridge toward the per-joint compliance: only the couplings the data demand (directions the
    # stretches hardly excite stay per-joint instead of growing freely).
    D0 = np.diag(np.asarray(ctxs[0].profile.servo_compliance_s2, dtype=float)).reshape(-1)
    lam = ridge * np.trace(M) / 36.0

    def sse(x):
        L = np.zeros((6, 6))
        L[tril] = x
        c = (L @ L.T).reshape(-1)
        return c @ M @ c - 2 * g @ c + bb + lam * np.sum((c - D0) ** 2)

    # Start from the diagonal least-squares fit.
    d = np.linalg.solve(M[np.ix_(range(0, 36, 7), range(0, 36, 7))], g[::7])
    x0 = np.diag(np.sqrt(np.maximum(d, 1e-8)))[tril]
    res = minimize(sse, x0, method="BFGS", options=dict(gtol=1e-10, maxiter=5000))
    L = np.zeros((6, 6))
    L[tril] = res.x
    C = L @ L.T
    c = C.reshape(-1)
    print(f"step 6 (coupled compliance, ridge {ridge}): {n} plateau samples, rms {np.sqrt(bb / (3 * n)):.3f} -> "
          f"{np.sqrt(max(c @ M @ c - 2 * g @ c + bb, 0.0) / (3 * n)):.3f} mm")
    return C


# Worker processes for run_groups (--jobs): forked per call, so that each sees the profiles as the
# caller has just set them; the runs to emulate are handed over through this module global.
JOBS = 1
_RUNS: list = []


def _evaluate_share(share: tuple[int, int]) -> list[dict]:
    first, step = share
    return [F.evaluate_run(ctx, row) for ctx, row in _RUNS[first::step]]


def run_groups(ctxs, runs) -> dict:
    global _RUNS
    if JOBS > 1:
        _RUNS = runs
        with multiprocessing.get_context("fork").Pool(JOBS) as pool:
            results = [r for part in pool.map(_evaluate_share, [(k, JOBS) for k in range(JOBS)]) for r in part]
    else:
        results = [F.evaluate_run(ctx, row) for ctx, row in runs]
    groups: dict[str, list] = {}
    for r in results:
        groups.setdefault(r["speed"], []).append(r)
    return groups


def score(groups: dict, cycle_time: bool = True, max_error_to_target: bool = False) -> float:
    """The objective: per speed group median mean path mismatch / target + median cycle-time error / 1 %
    + at v300 / v500 median |max error emulated - recorded| / 0.1 mm (with max_error_to_target: 10 x its
    excess over 0.1 mm / 0.1 mm, nothing below the target)."""
    f = 0.0
    for sp, rr in groups.items():
        target = 0.05 if sp in ("v300", "v500") else 0.15
        f += np.median([r["mm_mean"] for r in rr]) / target
        if cycle_time:
            f += np.median([r["cyc"] for r in rr]) / 0.01
        if sp in ("v300", "v500"):
            d = np.median([abs(r["err_emu"] - r["err_rec"]) for r in rr]) / 0.1
            f += 10.0 * max(0.0, d - 1.0) if max_error_to_target else d
    return f


def nelder_mead(ctxs, runs, apply, x0, steps, evals: int, label: str) -> np.ndarray:
    def objective(x):
        try:
            apply(x)
            return score(run_groups(ctxs, runs))
        except Exception:
            return 1e3

    res = minimize(objective, x0, method="Nelder-Mead",
                   options=dict(maxfev=evals, xatol=1e-4, fatol=1e-3,
                                initial_simplex=np.vstack([x0] + [x0 + np.eye(len(x0))[i] * steps[i] for i in range(len(x0))])))
    print(f"{label}: objective {res.fun:.3f} after {res.nfev} evaluations")
    return res.x


def joint_fit(ctxs, c0: np.ndarray, evals: int) -> dict:
    speeds = ("v300", "v500", "v1000", "v1500", "vmax")
    zones = ("fine", "z1", "z10", "z20", "z50", "z100", "z200", "z500")
    runs = [(ctx, row) for ctx in ctxs for row in F.read_index(ctx.dir) if row["speed"] in speeds and row["zone"] in zones]
    state = dict(x=np.array([0.035, 0.096, 1.31, 1.13, 156.0, 1.04, 24.8, 2.7, 0.028]), joint=np.ones(6))

    def apply(x=None, joint=None):
        x = state["x"] if x is None else x
        joint = state["joint"] if joint is None else joint
        for ctx in ctxs:
            p = ctx.profile
            p.servo_model = core.ServoModel.Deflection
            p.ramp_by_speed_change = p.brake_only_to_stop = p.ramp_truncation = True
            p.ramp_time_s, p.ramp_time_per_speed_s, p.brake_time_factor = max(0.01, x[0]), max(0.0, x[1]), max(0.5, x[2])
            p.servo_compliance_s2 = c0 * max(0.0, x[3]) * np.maximum(joint, 0.0)
            p.servo_natural_frequency_rad_s = np.full(6, max(5.0, x[4]))
            p.servo_damping = np.full(6, min(3.0, max(0.3, x[5])))
            p.max_normal_acceleration_mm_s2 = 1000.0 * max(1.0, x[6])
            p.joint_acceleration_scale = max(0.5, x[7])
            p.rest_ramp_extra_s = max(0.0, x[8])
            ctx.controller = core.Controller(ctx.robot, ctx.tool, p)

    x0 = state["x"]
    steps = np.array([0.015, 0.015, 0.28, 0.23, 28.0, 0.18, 4.0, 0.5, 0.015])
    state["x"] = nelder_mead(ctxs, runs, lambda x: apply(x=x), x0, steps, evals, "step 3 (shared parameters)")
    # Step 4: the ramps and a scale per joint of the compliance.
    ramp = [0, 1, 2, 8]
    y0 = np.r_[state["x"][ramp], np.ones(6)]

    def apply4(y):
        x = state["x"].copy()
        x[ramp] = y[:4]
        apply(x=x, joint=y[4:])

    y = nelder_mead(ctxs, runs, apply4, y0, np.r_[0.015, 0.015, 0.28, 0.015, np.full(6, 0.2)], evals,
                    "step 4 (per-joint compliance)")
    x = state["x"].copy()
    x[ramp] = y[:4]
    return dict(ramp_time_s=float(x[0]), ramp_time_per_speed_s=float(x[1]), brake_time_factor=float(x[2]),
                compliance_s2=[float(v) for v in c0 * x[3] * np.maximum(y[4:], 0.0)], rest_ramp_extra_s=float(x[8]),
                natural_frequency_rad_s=[float(x[4])] * 6, damping=float(x[5]),
                max_normal_acceleration_mm_s2=float(1000.0 * x[6]), joint_acceleration_scale=float(x[7]))


def servo_split_fit(ctxs, evals: int, start: np.ndarray | None = None) -> dict:
    speeds = ("v300", "v500", "v1000", "v1500", "vmax")
    runs = [(ctx, row) for ctx in ctxs for row in F.read_index(ctx.dir) if row["speed"] in speeds]
    p0 = ctxs[0].profile
    # Copies: the profile's arrays are views into the profile, which apply() overwrites.
    c0 = np.array(p0.servo_compliance_s2, dtype=float)
    t0 = np.array(p0.servo_tangential_compliance_s2 if p0.servo_tangential_compliance_s2 is not None else c0, dtype=float)
    if start is not None:  # both parts from one given compliance (e.g. step 4's, for a held-out check)
        c0, t0 = np.array(start, dtype=float), np.array(start, dtype=float)

    def apply(x):
        for ctx in ctxs:
            ctx.profile.servo_compliance_s2 = c0 * np.exp(x[:6])
            ctx.profile.servo_tangential_compliance_s2 = t0 * np.exp(x[6:])
            ctx.controller = core.Controller(ctx.robot, ctx.tool, ctx.profile)

    best = [np.inf]

    def objective(x):
        apply(x)
        f = score(run_groups(ctxs, runs), cycle_time=False)  # the servo does not move the cycle time
        if f < best[0]:
            best[0] = f
            print(f"  step 5: {f:.3f}", flush=True)
        return f

    x0 = np.zeros(12)
    res = minimize(objective, x0, method="Nelder-Mead",
                   options=dict(maxfev=evals, xatol=1e-3, fatol=1e-3, initial_simplex=np.vstack([x0] + [x0 + 0.3 * np.eye(12)[i] for i in range(12)])))
    print(f"step 5 (compliance split): objective {res.fun:.3f} after {res.nfev} evaluations")
    return dict(compliance_s2=[float(v) for v in c0 * np.exp(res.x[:6])],
                tangential_compliance_s2=[float(v) for v in t0 * np.exp(res.x[6:])])


def scan_runs(ctxs) -> list:
    """The runs the scans emulate: every case's runs at v300..vmax."""
    return [(ctx, row) for ctx in ctxs for row in F.read_index(ctx.dir) if row["speed"] in ("v300", "v500", "v1000", "v1500", "vmax")]


def emulate_setting(ctxs, runs, setting: dict) -> dict:
    """Sets `setting` (profile attribute -> value) on every case's profile and emulates `runs` with it."""
    for ctx in ctxs:
        for attr, value in setting.items():
            setattr(ctx.profile, attr, value)
        ctx.controller = core.Controller(ctx.robot, ctx.tool, ctx.profile)
    return run_groups(ctxs, runs)


def profile_scan(ctxs, settings: list[dict], cycle_time: bool, max_error_to_target: bool = False) -> dict:
    """Emulates all runs at v300..vmax with each of `settings` (profile attribute -> value) and returns
    the best one by the objective (with or without its cycle-time terms)."""
    runs = scan_runs(ctxs)
    best = None
    for setting in settings:
        groups = emulate_setting(ctxs, runs, setting)
        f = score(groups, cycle_time=cycle_time, max_error_to_target=max_error_to_target)
        meds = "  ".join(f"{sp} {np.median([r['mm_mean'] for r in rr]):.4f}" for sp, rr in sorted(groups.items(), key=lambda g: F.speed_key(g[0])))
        label = ", ".join(f"{a} {v:.4g}" if np.ndim(v) == 0 else f"{a} [{', '.join(f'{x:.4g}' for x in v)}]"
                          for a, v in setting.items())
        print(f"{label}: objective {f:.3f}  (median mean mismatch {meds})", flush=True)
        if best is None or f < best[0]:
            best = (f, setting)
    return dict(best[1])


def scalar_scan(ctxs, attr: str, key: str, grid, cycle_time: bool) -> dict:
    """Steps 7, 9, 10, 13: the best of `grid` for one profile attribute, as the yaml key it is written to."""
    best = profile_scan(ctxs, [{attr: v} for v in grid], cycle_time=cycle_time)
    return {key: float(best[attr])}


def stop_scan(ctxs, brake_factors, ramp_joint_scales) -> dict:
    settings = [{"brake_time_factor": b, "ramp_joint_acceleration_scale": k} for b in brake_factors for k in ramp_joint_scales]
    best = profile_scan(ctxs, settings, cycle_time=True)
    return dict(brake_time_factor=float(best["brake_time_factor"]),
                ramp_joint_acceleration_scale=float(best["ramp_joint_acceleration_scale"]))


def tangential_scale_scan(ctxs, scales) -> dict:
    base = np.asarray(ctxs[0].profile.servo_tangential_compliance_s2, dtype=float)
    settings = [{"servo_tangential_compliance_s2": base * k} for k in scales]
    best = profile_scan(ctxs, settings, cycle_time=True, max_error_to_target=True)
    return dict(tangential_compliance_s2=[float(v) for v in best["servo_tangential_compliance_s2"]])


def tangential_softening_scan(ctxs, softenings, exponents, windows) -> dict:
    settings = [{"servo_tangential_speed_softening": b, "servo_tangential_softening_exponent": p,
                 "servo_tangential_softening_window_s": w}
                for w in windows for b in softenings for p in exponents]
    best = profile_scan(ctxs, settings, cycle_time=True, max_error_to_target=True)
    return dict(tangential_speed_softening=float(best["servo_tangential_speed_softening"]),
                tangential_softening_exponent=float(best["servo_tangential_softening_exponent"]),
                tangential_softening_window_s=float(best["servo_tangential_softening_window_s"]))


def curvature_arc_scan(ctxs, smoothings, binormals) -> dict:
    """Step 17: the curvature smoothing and the arcs' out-of-plane term, on one grid (both act on the
    corners' and arcs' deflection)."""
    settings = [{"servo_curvature_smoothing_s": c, "servo_arc_binormal_compliance_s2": k} for c in smoothings for k in binormals]
    best = profile_scan(ctxs, settings, cycle_time=True, max_error_to_target=True)
    return dict(curvature_smoothing_s=float(best["servo_curvature_smoothing_s"]),
                arc_binormal_compliance_s2=float(best["servo_arc_binormal_compliance_s2"]))


def dip_cap_scan(ctxs, caps) -> dict:
    """Step 18: the dip floor's speed cap (only ramps whose top speed is above the cap change)."""
    best = profile_scan(ctxs, [{"dip_ramp_speed_cap_mm_s": c} for c in caps], cycle_time=True, max_error_to_target=True)
    return dict(dip_ramp_speed_cap_mm_s=float(best["dip_ramp_speed_cap_mm_s"]))


def lead_share_scan(ctxs, shares) -> dict:
    """Step 16: the along-path lead share by the speed profile (the path's shape does not change; the
    whole objective is printed too, to see the cycle times stay)."""
    runs = scan_runs(ctxs)
    best = None
    for share in shares:
        groups = emulate_setting(ctxs, runs, {"servo_along_path_lead_share": share})
        order = sorted(groups.items(), key=lambda g: F.speed_key(g[0]))
        f = sum(np.median([r["spd"] for r in rr]) / 0.01 for _, rr in order)
        spd = "  ".join(f"{sp} {100 * np.median([r['spd'] for r in rr]):.2f}" for sp, rr in order)
        cyc = "  ".join(f"{sp} {100 * np.median([r['cyc'] for r in rr]):.2f}" for sp, rr in order)
        whole = score(groups, cycle_time=True, max_error_to_target=True)
        print(f"along_path_lead_share {share:.3g}: speed-profile objective {f:.3f} (median spd % {spd}); "
              f"whole objective {whole:.3f} (median cycle-time error % {cyc})", flush=True)
        if best is None or f < best[0]:
            best = (f, share)
    return dict(along_path_lead_share=float(best[1]))


def corner_turn_scan(ctxs, budgets, exponents) -> dict:
    settings = [{"corner_turn_speed_mm_s": A, "corner_turn_exponent": g} for A in budgets for g in exponents]
    best = profile_scan(ctxs, settings, cycle_time=True)
    return dict(corner_turn_speed_mm_s=float(best["corner_turn_speed_mm_s"]), corner_turn_exponent=float(best["corner_turn_exponent"]))


def arm_from_vector(v: np.ndarray, q2_range, q3_range) -> "core.ArmCompliance":
    """The 18 coefficients (s^2) in the order j1 (5), j23, j23_cos_q3, j23_sin_q3 (row-major), wrist."""
    a = core.ArmCompliance()
    a.j1 = [float(x) for x in v[0:5]]
    a.j23 = np.asarray(v[5:9], dtype=float).reshape(2, 2)
    a.j23_cos_q3 = np.asarray(v[9:13], dtype=float).reshape(2, 2)
    a.j23_sin_q3 = np.asarray(v[13:17], dtype=float).reshape(2, 2)
    a.wrist = float(v[17])
    a.q2_range_rad = [float(x) for x in q2_range]
    a.q3_range_rad = [float(x) for x in q3_range]
    return a


def arm_regressors(ctx, q: np.ndarray, dt: float, q2_range, q3_range) -> np.ndarray:
    """N x 3 x 18: the TCP displacement (mm) per unit coefficient (s^2) of each arm compliance term,
    J_j(q) x basis(q) x the joint acceleration, on the joints q (N x 6, rad) sampled every dt."""
    q = np.ascontiguousarray(q)
    _, _, jac = ctx.kin.fk_jacobian_batch(q)
    jp = np.asarray(jac)[:, :3, :]
    a = np.gradient(np.gradient(q, dt, axis=0), dt, axis=0)
    q2 = np.clip(q[:, 1], *q2_range)
    q3 = np.clip(q[:, 2], *q3_range)
    j1_basis = (np.ones_like(q2), np.cos(q2), np.sin(q2), np.cos(q2 + q3), np.sin(q2 + q3))
    j23_basis = (np.ones_like(q3), np.cos(q3), np.sin(q3))
    cols = [jp[:, :, 0] * (a[:, 0] * b)[:, None] for b in j1_basis]
    for b in j23_basis:
        for row in (1, 2):
            for col in (1, 2):
                cols.append(jp[:, :, row] * (a[:, col] * b)[:, None])
    cols.append(sum(jp[:, :, j] * a[:, j][:, None] for j in range(3, 6)))
    return np.stack(cols, axis=2)


def set_arm(ctxs, arm) -> None:
    for ctx in ctxs:
        ctx.profile.servo_arm_compliance = arm
        ctx.controller = core.Controller(ctx.robot, ctx.tool, ctx.profile)


def arm_compliance_fit(ctxs, iterations: int, max_weight: float, ridge: float, held_out=()) -> dict:
    speeds = ("v300", "v500", "v1000", "v1500", "vmax")
    runs = [(ctx, row) for ctx in ctxs for row in F.read_index(ctx.dir) if row["speed"] in speeds]
    # The configurations the recordings cover (their desired joint paths), rounded outward to 0.01 rad.
    js = np.vstack([np.loadtxt(ctx.dir / "curve_js.csv", delimiter=",", skiprows=1, ndmin=2)[:, :3] for ctx in ctxs])
    q2_range = (np.floor(js[:, 1].min() * 100) / 100, np.ceil(js[:, 1].max() * 100) / 100)
    q3_range = (np.floor(js[:, 2].min() * 100) / 100, np.ceil(js[:, 2].max() * 100) / 100)
    v = np.zeros(18)  # 1e-3 s^2 (the normal matrix is better scaled so)
    for it in range(iterations + 1):
        set_arm(ctxs, arm_from_vector(v * 1e-3, q2_range, q3_range) if it > 0 else None)
        # One emulation per run and pass: its figures score the pass, its samples give the next fit.
        results = [(ctx, row, F.evaluate_run(ctx, row, keep=True)) for ctx, row in runs]
        groups: dict[str, list] = {}
        for _, _, o in results:
            groups.setdefault(o["speed"], []).append(o)
        meds = "  ".join(f"{sp} {np.median([r['mm_mean'] for r in rr]):.4f}" for sp, rr in sorted(groups.items(), key=lambda g: F.speed_key(g[0])))
        print(f"pass {it}: objective {score(groups, max_error_to_target=True):.3f}  (median mean mismatch {meds})", flush=True)
        if it == iterations:
            break
        normal = np.zeros((18, 18))
        rhs = np.zeros(18)
        for ctx, row, o in results:
            p_rec, p_emu = o["p_rec"], o["p_emu"]
            R = arm_regressors(ctx, o["q_emu"], o["dt"], q2_range, q3_range) * 1e-3  # mm per 1e-3 s^2
            tangent = np.gradient(p_emu, axis=0)
            length = np.linalg.norm(tangent, axis=1)
            _, nearest = cKDTree(p_emu).query(p_rec)
            moving = length[nearest] > 1e-3
            k = nearest[moving]
            t = tangent[k] / length[k][:, None]
            perp = np.eye(3)[None] - t[:, :, None] * t[:, None, :]
            e = np.einsum("kab,kb->ka", perp, p_rec[moving] - p_emu[k]).reshape(-1)
            A = np.einsum("kab,kbc->kac", perp, R[k]).reshape(-1, 18)
            normal += A.T @ A / len(k)
            rhs += A.T @ e / len(k)
            if row["speed"] in ("v300", "v500") and max_weight > 0:
                d, i = ctx.curve_tree.query(p_emu)
                m = int(np.argmax(d))
                u = (p_emu[m] - ctx.curve[i[m]]) / max(d[m], 1e-12)
                a_row = u @ R[m]
                normal += max_weight * np.outer(a_row, a_row)
                rhs += max_weight * a_row * (o["err_rec"] - o["err_emu"])
        lam = ridge * np.trace(normal) / 18
        v = v + np.linalg.solve(normal + lam * np.eye(18), rhs - lam * v)
    arm = arm_from_vector(v * 1e-3, q2_range, q3_range)
    if held_out:
        for label, a in (("without the term", None), ("fitted without them", arm)):
            set_arm(held_out, a)
            hruns = [(ctx, row) for ctx in held_out for row in F.read_index(ctx.dir) if row["speed"] in speeds]
            groups = run_groups(held_out, hruns)
            meds = "  ".join(f"{sp} {np.median([r['mm_mean'] for r in rr]):.4f} / {np.median([abs(r['err_emu'] - r['err_rec']) for r in rr]):.3f}"
                             for sp, rr in sorted(groups.items(), key=lambda g: F.speed_key(g[0])))
            print(f"held out, {label}: objective {score(groups, max_error_to_target=True):.3f}  (median mean mismatch / max-error difference {meds})")
    return dict(arm_compliance_s2=arm)


def write_arm_block(arm) -> str:
    def flow(x):
        return "[" + ", ".join(f"{float(v):.4g}" for v in x) + "]"

    def matrix(m):
        m = np.asarray(m)
        return "[" + ", ".join(flow(r) for r in m) + "]"

    lines = ["  # The arm's configuration-dependent compliance on the whole joint acceleration (s^2; calibration",
             "  # step 15): J1 x [1, cos q2, sin q2, cos(q2+q3), sin(q2+q3)] . j1, J2/J3 (rows) from J2/J3's",
             "  # accelerations x j23 + j23_cos_q3 cos q3 + j23_sin_q3 sin q3, J4-J6 x wrist; q2 and q3 held within",
             "  # the recorded configurations' ranges.",
             "  arm_compliance_s2:",
             f"    j1: {flow(arm.j1)}",
             f"    j23: {matrix(arm.j23)}",
             f"    j23_cos_q3: {matrix(arm.j23_cos_q3)}",
             f"    j23_sin_q3: {matrix(arm.j23_sin_q3)}",
             f"    wrist: {float(arm.wrist):.4g}",
             f"    q2_range_rad: {flow(arm.q2_range_rad)}",
             f"    q3_range_rad: {flow(arm.q3_range_rad)}"]
    return "\n".join(lines) + "\n"


def write_yaml(values: dict) -> None:
    text = YAML.read_text()
    if "arm_compliance_s2" in values:
        # A nested block: replaced whole (the key's line and the deeper-indented lines after it), or
        # added after swing_inertia_radius_mm.
        block = write_arm_block(values.pop("arm_compliance_s2"))
        text, n = re.subn(r"^(?:  # The arm's configuration-dependent[^\n]*\n(?:  # [^\n]*\n)*)?  arm_compliance_s2:[^\n]*\n(?:    [^\n]*\n)*",
                          lambda m: block, text, count=1, flags=re.M)
        if n != 1:
            text, n = re.subn(r"^(  swing_inertia_radius_mm:[^\n]*\n)", lambda m: m.group(1) + block, text, count=1, flags=re.M)
        if n != 1:
            raise SystemExit(f"{YAML}: no place for arm_compliance_s2")
    for key, val in values.items():
        if isinstance(val, list) and val and isinstance(val[0], list):
            # A matrix: one row per line, in flow style; replaced whole, or added to the servo section.
            indent = " " * (len(key) + 5)
            rows = (",\n" + indent).join("[" + ", ".join(f"{v:.4g}" for v in row) + "]" for row in val)
            block = f"  {key}: [{rows}]"
            if "coupling_window_s" in values and not re.search(r"^  coupling_window_s:", text, flags=re.M):
                block += "\n  coupling_window_s: 0"  # its value is written below
            text, n = re.subn(rf"^  {key}:[ \t]*\[\[.*?\]\]", lambda m: block, text, count=1, flags=re.M | re.S)
            if n != 1:
                text, n = re.subn(r"^(  tangential_compliance_s2:[^\n]*\n)", lambda m: m.group(1) + block + "\n", text, count=1, flags=re.M)
            if n != 1:
                raise SystemExit(f"{YAML}: no place for {key}")
            continue
        if isinstance(val, list):
            val = "[" + ", ".join(f"{v:.4g}" for v in val) + "]"
        elif isinstance(val, float):
            val = f"{val:.4g}"
        # Keep the comment after the value (and the blank before it: YAML needs it).
        text, n = re.subn(rf"^(\s*{key}:)[ \t]*[^#\n]*?([ \t]+#[^\n]*)?$", lambda m: f"{m.group(1)} {val}{m.group(2) or ''}",
                          text, count=1, flags=re.M)
        if n != 1:
            raise SystemExit(f"{YAML}: key {key} not found")
    YAML.write_text(text)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "rsdata")
    ap.add_argument("--evals", type=int, default=150)
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--servo-split-only", action="store_true", help="only step 5, on the profile as it is")
    ap.add_argument("--split-evals", type=int, default=600)
    ap.add_argument("--servo-matrix-only", action="store_true", help="only step 6, on the profile as it is")
    ap.add_argument("--ridge", type=float, default=0.01, help="step 6: ridge toward the per-joint compliance")
    ap.add_argument("--window", type=float, default=0.15, help="step 6: coupling window (s)")
    ap.add_argument("--start-compliance", default="", help="6 comma-separated C_j (s^2) to start both parts from")
    ap.add_argument("--arc-only", action="store_true", help="only step 7, on the profile as it is")
    ap.add_argument("--arc-grid", default="0,4e-5,8e-5,1e-4,1.2e-4,1.6e-4", help="step 7: arc compliances to scan (s^2)")
    ap.add_argument("--corner-turn-only", action="store_true", help="only step 8, on the profile as it is")
    ap.add_argument("--turn-grid", default="380,417,460", help="step 8: turn budgets A to scan (mm/s)")
    ap.add_argument("--turn-exponents", default="0.2,0.3,0.4", help="step 8: exponents gamma to scan")
    ap.add_argument("--swing-only", action="store_true", help="only step 9, on the profile as it is")
    ap.add_argument("--swing-grid", default="0,1800,2090,2400", help="step 9: J1 inertia-rate radii to scan (mm; 0 = off)")
    ap.add_argument("--dip-only", action="store_true", help="only step 10, on the profile as it is")
    ap.add_argument("--dip-grid", default="0,0.07,0.08,0.09,0.1", help="step 10: dip ramp times to scan (s per m/s; 0 = off)")
    ap.add_argument("--stop-only", action="store_true", help="only step 11, on the profile as it is")
    ap.add_argument("--brake-grid", default="1.10,1.15,1.273", help="step 11: final-stop brake time factors to scan")
    ap.add_argument("--ramp-joint-grid", default="0,1.3,1.4,1.5", help="step 11: ramp joint acceleration scales to scan (0 = off)")
    ap.add_argument("--tangential-scale-only", action="store_true", help="only step 12, on the profile as it is")
    ap.add_argument("--scale-grid", default="0.97,0.98,0.99,1", help="step 12: scales of the path-acceleration compliances")
    ap.add_argument("--arc-exponent-only", action="store_true", help="only step 13, on the profile as it is")
    ap.add_argument("--exponent-grid", default="1,1.25,1.5,1.75,2", help="step 13: arc speed exponents to scan")
    ap.add_argument("--tangential-softening-only", action="store_true", help="only step 14, on the profile as it is")
    ap.add_argument("--softening-grid", default="0,0.05,0.1,0.15,0.2", help="step 14: softenings beta of the path-acceleration compliances")
    ap.add_argument("--softening-exponents", default="3", help="step 14: powers p of the speed to scan")
    ap.add_argument("--softening-windows", default="0.05", help="step 14: windows (s) of the softening's speed (its highest within +- the window; 0 = the sample's own)")
    ap.add_argument("--arm-compliance-only", action="store_true", help="only step 15, on the profile as it is")
    ap.add_argument("--arm-iterations", type=int, default=3, help="step 15: least-squares passes")
    ap.add_argument("--arm-max-weight", type=float, default=3.0, help="step 15: weight of a run's max-error row (a run's samples: 1)")
    ap.add_argument("--arm-ridge", type=float, default=0.01, help="step 15: ridge toward zero, relative to the normal matrix's mean diagonal")
    ap.add_argument("--lead-share-only", action="store_true", help="only step 16, on the profile as it is")
    ap.add_argument("--share-grid", default="0.4,0.5,0.6,0.7,0.8,1", help="step 16: along-path lead shares to scan")
    ap.add_argument("--curvature-arc-only", action="store_true", help="only step 17, on the profile as it is")
    ap.add_argument("--smoothing-grid", default="0,0.004,0.006,0.008,0.01,0.012", help="step 17: curvature smoothing sigmas (s; 0 = off)")
    ap.add_argument("--binormal-grid", default="0,2e-5,3e-5,4e-5", help="step 17: arc out-of-plane compliances (s^2)")
    ap.add_argument("--dip-cap-only", action="store_true", help="only step 18, on the profile as it is")
    ap.add_argument("--cap-grid", default="0,1400,1500,1600,1800", help="step 18: dip floor speed caps to scan (mm/s; 0 = no cap)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes emulating the runs of each evaluation")
    ap.add_argument("--exclude", default="", help="comma-separated case names left out of the fit (to check it on them)")
    args = ap.parse_args()
    global JOBS
    JOBS = max(1, args.jobs)
    def grid(text: str) -> list[float]:
        return [float(v) for v in text.split(",")]

    left_out = {c for c in args.exclude.split(",") if c}
    cases = sorted(d for d in args.data.iterdir() if (d / "program.json").exists() and d.name not in left_out)
    ctxs = [F.CaseContext(c) for c in cases]
    if args.arm_compliance_only:
        held = [F.CaseContext(args.data / c) for c in sorted(left_out)]
        values = arm_compliance_fit(ctxs, args.arm_iterations, args.arm_max_weight, args.arm_ridge, held)
    elif args.curvature_arc_only:
        values = curvature_arc_scan(ctxs, grid(args.smoothing_grid), grid(args.binormal_grid))
    elif args.dip_cap_only:
        values = dip_cap_scan(ctxs, grid(args.cap_grid))
    elif args.lead_share_only:
        values = lead_share_scan(ctxs, grid(args.share_grid))
    elif args.arc_only:
        values = scalar_scan(ctxs, "servo_arc_compliance_s2", "arc_compliance_s2", grid(args.arc_grid), cycle_time=False)
    elif args.corner_turn_only:
        values = corner_turn_scan(ctxs, grid(args.turn_grid), grid(args.turn_exponents))
    elif args.dip_only:
        # The floor moves the cycle times: the whole objective.
        values = scalar_scan(ctxs, "dip_ramp_time_per_speed_s", "dip_ramp_time_per_speed_s", grid(args.dip_grid), cycle_time=True)
    elif args.arc_exponent_only:
        values = scalar_scan(ctxs, "servo_arc_speed_exponent", "arc_speed_exponent", grid(args.exponent_grid), cycle_time=False)
    elif args.tangential_softening_only:
        values = tangential_softening_scan(ctxs, grid(args.softening_grid), grid(args.softening_exponents),
                                           grid(args.softening_windows))
    elif args.stop_only:
        values = stop_scan(ctxs, grid(args.brake_grid), grid(args.ramp_joint_grid))
    elif args.tangential_scale_only:
        values = tangential_scale_scan(ctxs, grid(args.scale_grid))
    elif args.swing_only:
        values = scalar_scan(ctxs, "servo_swing_inertia_radius_mm", "swing_inertia_radius_mm", grid(args.swing_grid), cycle_time=False)
    elif args.servo_matrix_only:
        C = coupled_regression(ctxs, ridge=args.ridge)
        values = dict(compliance_matrix_s2=[[float(c) for c in row] for row in C], coupling_window_s=args.window)
    elif args.servo_split_only:
        start = np.array([float(v) for v in args.start_compliance.split(",")]) if args.start_compliance else None
        if start is not None and start.shape != (6,):
            raise SystemExit("--start-compliance needs 6 numbers")
        values = servo_split_fit(ctxs, args.split_evals, start)
    else:
        clock = clock_factor(ctxs)
        print(f"log_clock_factor: {clock:.4f}")
        for ctx in ctxs:
            ctx.profile.log_clock_factor = clock
            ctx.controller = core.Controller(ctx.robot, ctx.tool, ctx.profile)
        c0 = servo_regression(ctxs)
        print("servo compliance C_j (regression, s^2):", c0)
        values = joint_fit(ctxs, c0, args.evals)
        values["log_clock_factor"] = clock
    for k, v in values.items():
        print(write_arm_block(v).rstrip() if isinstance(v, core.ArmCompliance) else f"  {k}: {v}")
    if args.write:
        write_yaml(values)
        print(f"written to {YAML}")
    return 0

if __name__ == "__main__":
    sys.exit(main())
