"""An independent NumPy model of the spray task's geometry (standard PUMA-560 DH table,
no CasADi), used by the tests as an oracle for the signals behind the figures."""

from __future__ import annotations

import math

import numpy as np

DH_A = (0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0)
DH_D = (0.0, 0.0, 0.15005, 0.4318, 0.0, 0.0)
DH_ALPHA = (math.pi / 2, 0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, 0.0)


def dh_points(q5: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Link end-points (N, 3, 6), tracked point p (N, 3) and tool axis z6 (N, 3) for q (N, 5).

    p1..p5 = DH origins o1..o5, p6 = wrist + 0.2 z6 (nozzle), p = wrist + 0.45 z6; q6 = 0.
    """
    q = np.column_stack([np.atleast_2d(q5), np.zeros(len(np.atleast_2d(q5)))])
    n = len(q)
    T = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    origins = []
    for k in range(6):
        ct, st = np.cos(q[:, k]), np.sin(q[:, k])
        ca, sa = math.cos(DH_ALPHA[k]), math.sin(DH_ALPHA[k])
        A = np.zeros((n, 4, 4))
        A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = ct, -st * ca, st * sa, DH_A[k] * ct
        A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = st, ct * ca, -ct * sa, DH_A[k] * st
        A[:, 2, 1], A[:, 2, 2], A[:, 2, 3], A[:, 3, 3] = sa, ca, DH_D[k], 1.0
        T = T @ A
        origins.append(T[:, :3, 3].copy())
    z6 = T[:, :3, 2]
    wrist = origins[4]
    ends = np.stack(origins[:5] + [wrist + 0.2 * z6], axis=2)
    return ends, wrist + 0.45 * z6, z6


def dh_pdot(q5: np.ndarray, qd5: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """ṗ = J q̇ with J by central differences of `dh_points` (N, 3)."""
    out = np.zeros((len(q5), 3))
    for k in range(5):
        dq = np.zeros(5)
        dq[k] = h
        out += (dh_points(q5 + dq)[1] - dh_points(q5 - dq)[1]) / (2 * h) * qd5[:, k:k + 1]
    return out
