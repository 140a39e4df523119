"""Vectorised campaigns: final poses of many unicycle runs inside a velocity envelope (numpy).

Floats are fine here: a campaign is **tested**, never **proved**. Each run realises, for every
command ``k`` received at a time ``T_k`` in its interval, one signal per velocity (linear m/s,
angular rad/s) of the shape the ``changesTo`` envelope allows: hold the old value for ``h``, ramp
linearly for ``τ`` to a level ``L`` within ``ε`` of the command, hold ``L`` (``h + τ ≤ reacTime``;
the two signals' shapes are independent, as ``HwAgent``'s two witnesses are). Strategies:

* ``nominal`` — midpoint times, ``h = 0``, ``τ = reacTime``, ``L`` = the command;
* ``random`` — uniform times, ``h = 0``, ``τ`` uniform in ``(0, reacTime]``, ``L`` uniform in the band;
* ``adversarial`` — corner times (either end of each interval), ``L = v ± ε`` (bang-bang), an
  immediate ramp of ``reacTime/1000`` toward the chosen edge, or — when the old value is already
  past it — a hold for the whole reaction time then the ramp. Signs are random per run (seeded)
  unless ``directions`` fixes them, so the runs sample the envelope's corners.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from roscert.errors import InputError

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_STRATEGIES = ("nominal", "random", "adversarial")


@dataclass(frozen=True)
class CampaignResult:
    """Final poses of ``n`` runs at ``t_end``: arrays ``x``, ``y`` (metres), ``theta`` (radians),
    and the ``strategy`` that produced them."""

    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    strategy: str

    @property
    def n(self) -> int:
        return int(self.x.shape[0])


def _ramp_value(t: np.ndarray, T: np.ndarray, a: np.ndarray, L: np.ndarray, h: np.ndarray,
                tau: np.ndarray) -> np.ndarray:
    u = np.clip((t - T - h) / tau, 0.0, 1.0)
    return np.asarray(a + (L - a) * u)


def _ramp_integral(t: np.ndarray, T: np.ndarray, a: np.ndarray, L: np.ndarray, h: np.ndarray,
                   tau: np.ndarray) -> np.ndarray:
    """``∫_T^t`` of :func:`_ramp_value` (closed form)."""
    s = np.clip(t - T - h, 0.0, None)
    inside = np.minimum(s, tau)
    ramp = inside * inside / (2 * tau) + np.clip(s - tau, 0.0, None)
    return np.asarray(a * (t - T) + (L - a) * ramp)


def unicycle_campaign(commands: Sequence[tuple[float, float]],
                      times: Sequence[tuple[float, float]], reac_time: float,
                      eps: Sequence[tuple[float, float]], n: int, t_end: float, *,
                      strategy: str = "adversarial", seed: int | None = None,
                      directions: tuple[int, int] | None = None,
                      initial_eps: tuple[float, float] = (0.0, 0.0)) -> CampaignResult:
    """Final poses at ``t_end`` (seconds) of ``n`` unicycle runs from the origin at rest.

    ``commands[k] = (v, ω)`` is received at a time in ``times[k] = (lo, hi)`` (seconds, both
    ends in order; windows may overlap, a run's receipts are then in order); ``eps[k] = (ε_v, ε_ω)`` is ``motorPrec(commands[k])``;
    ``reac_time`` is ``reacTime``; ``initial_eps`` the accuracy of the default command ``(0, 0)``
    in force before the first. ``directions`` fixes the adversary's signs ``(±1 for v, ±1 for ω)``.
    """
    if strategy not in _STRATEGIES:
        raise InputError(f"unknown strategy {strategy!r}", field="strategy",
                         allowed=", ".join(_STRATEGIES))
    if n < 1:
        raise InputError(f"n must be >= 1, got {n}", field="n", allowed="integer >= 1")
    if not (len(commands) == len(times) == len(eps)) or not commands:
        raise InputError("need one time interval and one accuracy per command",
                         field="commands/times/eps", allowed="equal non-empty lengths")
    if reac_time <= 0:
        raise InputError(f"reac_time must be > 0, got {reac_time}", field="reac_time",
                         allowed="> 0 seconds")
    for k, (t_lo, t_hi) in enumerate(times):
        if not 0 <= t_lo <= t_hi <= t_end or (k and (t_lo < times[k - 1][0] or
                                                     t_hi < times[k - 1][1])):
            raise InputError(f"times[{k}] = ({t_lo}, {t_hi}) is not an ordered interval within "
                             f"[0, t_end]", field=f"times[{k}]",
                             allowed="0 <= lo <= hi <= t_end, both ends in order (windows may "
                                     "overlap)")
    rng = np.random.default_rng(seed)
    K = len(commands)
    lo = np.array([t[0] for t in times])
    hi = np.array([t[1] for t in times])
    if strategy == "nominal":
        T = np.broadcast_to((lo + hi) / 2, (n, K))
    elif strategy == "random":
        T = lo + (hi - lo) * rng.random((n, K))
    else:
        T = np.where(rng.random((n, K)) < 0.5, lo, hi)
    # windows may overlap (commands sent close together): each run receives them in order, so
    # a receipt drawn before the previous one happens with it (still inside its own window,
    # both ends being in order)
    T = np.maximum.accumulate(T, axis=1)
    T = np.concatenate([np.zeros((n, 1)), T, np.full((n, 1), float(t_end))], axis=1)
    cmds = np.array([(0.0, 0.0)] + [tuple(map(float, c)) for c in commands])   # (K+1, 2)
    epss = np.array([initial_eps] + [tuple(map(float, e)) for e in eps])
    R = float(reac_time)
    jump = R / 1000
    x = np.zeros(n)
    y = np.zeros(n)
    theta = np.zeros(n)
    cur = np.zeros((2, n))      # current v, ω
    for k in range(K + 1):
        Tk, Tn = T[:, k], T[:, k + 1]
        shapes = []
        for j in range(2):
            v, e = cmds[k, j], epss[k, j]
            a = cur[j]
            if strategy == "nominal":
                L = np.full(n, v)
                h = np.zeros(n)
                tau = np.full(n, R)
            elif strategy == "random":
                L = v + e * (2 * rng.random(n) - 1)
                h = np.zeros(n)
                tau = R * (1 - rng.random(n)) + 1e-12
            else:
                d = (np.full(n, directions[j]) if directions is not None
                     else np.where(rng.random(n) < 0.5, -1.0, 1.0))
                L = v + d * e
                beyond = np.where(d > 0, a > L, a < L)
                h = np.where(beyond, R - jump, 0.0)
                tau = np.full(n, jump)
            shapes.append((a, L, h, tau))
        dur = Tn - Tk
        if np.any(dur < 0):
            raise InputError("command times overlap", field="times", allowed="disjoint intervals")
        w_max = max(abs(cmds[k, 1]) + epss[k, 1], float(np.max(np.abs(cur[1]))))
        m = max(1, math.ceil(w_max * float(np.max(dur)) / 0.5))
        # Composite Gauss–Legendre on the smooth sub-intervals between the ramps' kinks
        # (per run, sorted), m panels each; θ in closed form at the nodes.
        av, Lv, hv, tv = shapes[0]
        aw, Lw, hw, tw = shapes[1]
        kinks = np.stack([Tk, Tk + hv, Tk + hv + tv, Tk + hw, Tk + hw + tw, Tn], axis=1)
        kinks = np.sort(np.clip(kinks, Tk[:, None], Tn[:, None]), axis=1)
        zx = np.zeros(n)
        zy = np.zeros(n)
        for q in range(kinks.shape[1] - 1):
            for p in range(m):
                a_p = kinks[:, q] + (kinks[:, q + 1] - kinks[:, q]) * (p / m)
                b_p = kinks[:, q] + (kinks[:, q + 1] - kinks[:, q]) * ((p + 1) / m)
                half = ((b_p - a_p) / 2)[:, None]
                nodes = ((a_p + b_p) / 2)[:, None] + half * _GL_X
                vv = _ramp_value(nodes, Tk[:, None], av[:, None], Lv[:, None], hv[:, None],
                                 tv[:, None])
                th = theta[:, None] + _ramp_integral(nodes, Tk[:, None], aw[:, None],
                                                     Lw[:, None], hw[:, None], tw[:, None])
                zx += half[:, 0] * ((vv * np.cos(th)) @ _GL_W)
                zy += half[:, 0] * ((vv * np.sin(th)) @ _GL_W)
        x += zx
        y += zy
        theta = theta + _ramp_integral(Tn, Tk, aw, Lw, hw, tw)
        cur = np.stack([_ramp_value(Tn, Tk, av, Lv, hv, tv), _ramp_value(Tn, Tk, aw, Lw, hw, tw)])
    return CampaignResult(x, y, theta, strategy)
