"""A small adversarial search inside the iCreate's envelopes (floats; a **tested** claim only).

It answers "how far can an admissible run actually get?", the other half of a tightness ratio
(design §3a). Every run it simulates is admissible for the same specs the kernel uses:

* receive times: each ``t_k`` at a corner of its interval (:func:`~roscert.robots.icreate.schedule_for`,
  i.e. ``SwSemantics`` jitter and ``accDelDelay`` at their bounds), in order;
* velocities: piecewise constant, bang-bang inside the ``changesTo`` sets of the concrete run —
  between ``f(t_k)`` and the target widened by ``ε`` until ``t_k + reacTime``, within ``ε`` after
  (the witness ``tr`` taken as late as allowed, which admits the most behaviours). Jumps are limits
  of the continuous signals the spec requires, so extremes are approached, not exceeded;
* strategies per objective ``σ·(cos β, sin β)·(x, y)`` (``β`` = 0, π/2, the target direction α,
  α + π/2): ω at its upper or lower bound or steering the heading toward ``β``; ``v`` at the bound
  that helps the objective at the current heading; and ω up/down for the heading itself.

Poses are integrated with exact arcs per step (closed form), so the only approximation is the
decision grid ``step``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from roscert.geometry import Cart2D
from roscert.robots.icreate._certify import _as_target
from roscert.robots.icreate._params import ICreateParams
from roscert.robots.icreate._schedule import schedule_for

COORDS = ("x", "y", "theta", "xp", "yp", "phi")


@dataclass(frozen=True)
class AdversaryResult:
    """Per instant (``"mt3"``, ``"rest"``) and coordinate (``x``, ``y``, ``theta``, ``xp``,
    ``yp``, ``phi``): the ``(min, max)`` reached over ``runs`` admissible runs (floats)."""

    extremes: dict[str, dict[str, tuple[float, float]]]
    runs: int
    step: float

    def spread(self, instant: str, coord: str) -> float:
        lo, hi = self.extremes[instant][coord]
        return hi - lo


def _sinc(x: np.ndarray) -> np.ndarray:
    out: np.ndarray = np.sinc(x / np.pi)
    return out


def adversarial_spread(target: Cart2D[Fraction] | tuple[Any, Any], params: ICreateParams, *,
                       step: float = 0.02) -> AdversaryResult:
    """Run the adversarial strategies for ``target`` and return the extremes they reach."""
    tgt = _as_target(target)
    _, sched = schedule_for(tgt, params)
    cmds = sched.commands
    n_cmd = len(cmds)
    alpha = math.atan2(float(tgt.y), float(tgt.x))
    R = float(params.reac_time)
    cv = np.array([float(c.linear) for c in cmds])
    cw = np.array([float(c.angular) for c in cmds])
    ev = np.array([float(c.eps_linear) for c in cmds])
    ew = np.array([float(c.eps_angular) for c in cmds])
    corners = []
    for choice in itertools.product((0, 1), repeat=n_cmd):
        ts = [float(c.receive.hi if b else c.receive.lo) for c, b in zip(cmds, choice, strict=True)]
        if all(a < b for a, b in zip(ts, ts[1:], strict=False)):
            corners.append(ts)
    # strategies: (omega policy 0=max 1=min 2=track, goal, v mode 0=greedy 1=max, beta, sigma)
    strategies: list[tuple[int, float, int, float, float]] = []
    for b in (0.0, math.pi / 2, alpha, alpha + math.pi / 2):
        for sg in (1.0, -1.0):
            for p in (0, 1, 2):
                strategies.append((p, b if sg > 0 else b + math.pi, 0, b, sg))
    strategies += [(0, 0.0, 1, 0.0, 1.0), (1, 0.0, 1, 0.0, 1.0)]
    runs = [(ts, st) for ts in corners for st in strategies]
    n = len(runs)
    T = np.array([r[0] for r in runs])                    # (n, n_cmd) receive times
    pol = np.array([r[1][0] for r in runs])
    goal = np.array([r[1][1] for r in runs])
    vmode = np.array([r[1][2] for r in runs])
    beta = np.array([r[1][3] for r in runs])
    sigma = np.array([r[1][4] for r in runs])
    t_end = T[:, -1] + R
    s = np.zeros(n)
    th = np.zeros(n)
    x = np.zeros(n)
    y = np.zeros(n)
    v = np.zeros(n)
    w = np.zeros(n)
    k = np.full(n, -1)
    fv = np.zeros(n)
    fw = np.zeros(n)
    mt3 = np.zeros((n, 3))
    rows = np.arange(n)
    inf = np.full(n, np.inf)
    while True:
        # receive every command whose time has come — also in a run that has just ended: with
        # reacTime = 0 the run ends at mt3 itself, and gating this on `active` never recorded it
        while True:
            nxt_k = np.minimum(k + 1, n_cmd - 1)
            due = (k + 1 < n_cmd) & (s >= T[rows, nxt_k] - 1e-12)
            if not due.any():
                break
            k = np.where(due, k + 1, k)
            fv = np.where(due, v, fv)
            fw = np.where(due, w, fw)
            last = due & (k == n_cmd - 1)
            mt3[last] = np.stack([x, y, th], axis=1)[last]
        active = s < t_end - 1e-12
        if not active.any():
            break
        kk = np.maximum(k, 0)
        started = k >= 0
        tk = T[rows, kk]
        react = started & (s < tk + R - 1e-12)
        c_v, c_w, e_v, e_w = cv[kk], cw[kk], ev[kk], ew[kk]
        v_lo = np.where(react, np.minimum(fv, c_v - e_v), c_v - e_v)
        v_hi = np.where(react, np.maximum(fv, c_v + e_v), c_v + e_v)
        w_lo = np.where(react, np.minimum(fw, c_w - e_w), c_w - e_w)
        w_hi = np.where(react, np.maximum(fw, c_w + e_w), c_w + e_w)
        v_lo, v_hi = np.where(started, v_lo, 0.0), np.where(started, v_hi, 0.0)
        w_lo, w_hi = np.where(started, w_lo, 0.0), np.where(started, w_hi, 0.0)
        nxt = np.minimum(t_end, (np.floor(s / step + 1e-9) + 1) * step)
        nxt = np.minimum(nxt, np.where(k + 1 < n_cmd, T[rows, np.minimum(k + 1, n_cmd - 1)], inf))
        nxt = np.minimum(nxt, np.where(react, tk + R, inf))
        dt = np.where(active, nxt - s, 0.0)
        safe = np.where(dt > 0, dt, 1.0)
        w_new = np.where(pol == 0, w_hi, np.where(pol == 1, w_lo,
                                                  np.clip((goal - th) / safe, w_lo, w_hi)))
        mid = th + w_new * dt / 2
        gain = sigma * np.cos(mid - beta)
        v_new = np.where(vmode == 1, v_hi, np.where(gain >= 0, v_hi, v_lo))
        v = np.where(active, v_new, v)
        w = np.where(active, w_new, w)
        arc = v * dt * _sinc(w * dt / 2)
        x = x + arc * np.cos(mid)
        y = y + arc * np.sin(mid)
        th = th + w * dt
        s = s + dt
    ux, uy = math.cos(alpha), math.sin(alpha)

    def coords(p: np.ndarray) -> dict[str, tuple[float, float]]:
        px, py, pt = p[:, 0], p[:, 1], p[:, 2]
        vals = {"x": px, "y": py, "theta": pt, "xp": ux * px + uy * py,
                "yp": ux * py - uy * px, "phi": pt - alpha}
        return {c: (float(vals[c].min()), float(vals[c].max())) for c in COORDS}

    rest = np.stack([x, y, th], axis=1)
    return AdversaryResult({"mt3": coords(mt3), "rest": coords(rest)}, n, step)
