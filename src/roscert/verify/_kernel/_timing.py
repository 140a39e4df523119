"""KERNEL — when a software agent's outputs can arrive (spec §1.6 ``SwSemantics``, §1.7
``EOReliableDelivery`` with ``accDelDelay``).

Review notes
------------
Times are relative to ``T0``, the software agent's receive of the triggering message.

* Send ``k`` (``SwSemantics``, ``DelayedPureProcDeqSendPair``): within ``timingAcc`` of
  ``T0 + procTime + D_k`` with ``D_k = d_0 + … + d_k`` (absolute, errors do not accumulate), and
  after ``T0`` (it has a larger local index, so a later time: ``timeIndexConsistent``).
* Delivery (``accDelDelay``): ``δ ∈ [delivery_lo, delivery_hi]`` and ``δ > 0`` (``globalCausal``:
  a receive is after its send). So receive ``k`` is in
  ``[max(0, procTime + D_k − timingAcc) + max(0, δ_lo), procTime + D_k + timingAcc + δ_hi]``.
* The jitters and delays of different messages are independent; FIFO delivery and the local
  order only *remove* combinations (``t_0 < t_1 < …``), so independent intervals are an
  over-approximation. The one consequence of the order the kernel relies on — receive ``k``
  is after receive ``k − 1`` — holds for every execution, and :func:`receive_intervals` makes the
  intervals monotone accordingly (``lo`` non-decreasing, ``hi`` non-decreasing), which only
  discards impossible times.
* Interval delays (region certificates: one schedule for a box of targets, each delay known only
  to lie in ``[lo, hi]``): every end point computed above is non-decreasing in every delay (sums,
  ``max`` and ``min`` of non-decreasing terms), so over all delay vectors in the box receive ``k``
  lies in ``[lo_k(all lower delays), hi_k(all upper delays)]`` — the hull of the per-vector
  intervals.

TRUSTED (``docs/trusted-base.md``): a bug here could make a false **proved**."""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

from roscert.agents import QInterval
from roscert.errors import SpecError

__all__ = ["receive_intervals"]


def receive_intervals(delays: Sequence[Fraction | QInterval], proc_time: Fraction,
                      timing_acc: Fraction, delivery_lo: Fraction, delivery_hi: Fraction
                      ) -> tuple[QInterval, ...]:
    """The interval of possible receive times (seconds after ``T0``) of each output of one
    handler invocation whose messages carry the header ``delays`` (``d_0, d_1, …``; a
    :class:`QInterval` delay stands for every rational delay in it)."""
    if any(isinstance(d, QInterval) for d in delays):
        lows = [d.lo if isinstance(d, QInterval) else d for d in delays]
        highs = [d.hi if isinstance(d, QInterval) else d for d in delays]
        lo = _receive(lows, proc_time, timing_acc, delivery_lo, delivery_hi)
        hi = _receive(highs, proc_time, timing_acc, delivery_lo, delivery_hi)
        return tuple(QInterval(a.lo, b.hi) for a, b in zip(lo, hi, strict=True))
    return _receive([d for d in delays if not isinstance(d, QInterval)], proc_time, timing_acc,
                    delivery_lo, delivery_hi)


def _receive(delays: Sequence[Fraction], proc_time: Fraction, timing_acc: Fraction,
             delivery_lo: Fraction, delivery_hi: Fraction) -> tuple[QInterval, ...]:
    for name, v in (("proc_time", proc_time), ("timing_acc", timing_acc)):
        if v < 0:
            raise SpecError(f"{name} must be >= 0, got {v}", field=name, allowed=">= 0 seconds")
    if delivery_hi < delivery_lo or delivery_hi <= 0:
        raise SpecError(f"empty delivery-delay range [{delivery_lo}, {delivery_hi}]",
                        field="delivery", allowed="lo <= hi, hi > 0")
    out: list[QInterval] = []
    total = Fraction(0)
    d_lo = max(Fraction(0), delivery_lo)
    for k, d in enumerate(delays):
        if d < 0:
            raise SpecError(f"delay {k} is negative ({d})", field=f"delays[{k}]",
                            allowed=">= 0 seconds")
        total += d
        send_lo = max(Fraction(0), proc_time + total - timing_acc)
        send_hi = proc_time + total + timing_acc
        lo, hi = send_lo + d_lo, send_hi + delivery_hi
        if out:
            lo = max(lo, out[-1].lo)
        out.append(QInterval(lo, hi))
    # hi non-decreasing backwards: receive k−1 precedes receive k.
    for k in range(len(out) - 2, -1, -1):
        if out[k].hi > out[k + 1].hi:
            out[k] = QInterval(out[k].lo, out[k + 1].hi)
    return tuple(out)
