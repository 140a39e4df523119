"""The train's parameter file (TOML): :func:`params_toml` writes a complete, commented one that
:func:`~roscert.robots.train.load_params` reads back (``roscert params train`` prints the
defaults; edit a copy to make a mutant, ``docs/train.md``)."""

from __future__ import annotations

from dataclasses import fields
from fractions import Fraction

from roscert.robots.train._params import CONTROLLER_TIMINGS, TrainParams
from roscert.verify import MOTOR_POLICIES

KEYS: dict[str, str] = {
    "half_width": "m, > 0 — half the train's length (hwidth)",
    "boundary": "m, > 0 — the walls are at ±boundary (the stations)",
    "alert_dist": "m, >= 0 — a sensor alerts when the train's end is within this of its wall "
                  "(alertDist)",
    "max_delay": "s, > 0 — a sensor alerts within this of the train entering its zone (maxDelay)",
    "reaction_time": "s, >= 0 — the motor obeys a new command within this (reactionTime)",
    "speed": "m/s, > 0 — the train's speed (|velocity| when moving)",
    "initial_pos": "m — the train's centre at time 0; outside both alert zones",
    "initial_vel": "m/s — +speed, -speed or 0 (the spec's 0 makes every run trivial)",
    "net_delay": "s, > 0 — every message is delivered within this (accDelDelay: δ < net_delay)",
    "proc_time": "s, >= 0 — the controller's processing time (procTime)",
    "timing_acc": "s, > 0 — the controller sends within this of t_r + procTime (swsemantics)",
    "min_gap": "s, > 0 — events at one location are at least this far apart (minGap); "
               "< max_delay / 2",
    "safe_pos": "m, > 0 — TrainSafe: the train's centre stays within ±safe_pos",
    "controller_timing": "the controller's send window: " + " | ".join(
        f'"{t}"' for t in CONTROLLER_TIMINGS) + " (docs/train.md)",
    "motor_policy": "what a repeated command does to the motor's reaction window: " + " | ".join(
        f'"{p}"' for p in MOTOR_POLICIES) + " (docs/train.md)",
}
"""Every key of a train parameter file, with its unit and allowed range."""

_CHOICES = ("controller_timing", "motor_policy")


def params_toml(params: TrainParams | None = None) -> str:
    """``params`` (default: ``TrainParams()``) as a commented TOML file with every key, which
    ``load_params`` reads back to equal parameters."""
    p = TrainParams() if params is None else params
    lines = ["# roscert train parameters (spec §3 ConcreteValues and the choices of "
             "docs/train.md).",
             "# Numbers are exact: integers or strings like \"1/2\" or \"0.25\" (no TOML floats).",
             "# A key left out keeps the value shown here.", "", "[train]"]
    for f in fields(TrainParams):
        v = getattr(p, f.name)
        lines.append(f"# {KEYS[f.name]}")
        if f.name in _CHOICES:
            lines.append(f'{f.name} = "{v}"')
        else:
            q = Fraction(v)
            lines.append(f"{f.name} = {q}" if q.denominator == 1 else f'{f.name} = "{q}"')
    return "\n".join(lines) + "\n"
