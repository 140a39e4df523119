"""``roscert certify icreate`` and ``roscert simulate icreate`` (registered in ``cli._certify``).

Targets are ``X,Y`` in metres relative to the robot's start pose, each a decimal (``-1.5``,
``1e-3``) or a rational (``1/3``), read exactly. A target must be finite, non-zero and inside the
workspace ``|X|, |Y| ≤ 5 m`` (:data:`WORKSPACE_HALF_WIDTH`: the room the default parameters are
justified for, docs/icreate-bounds.md; the paper's ``ThetaErrLe90`` would allow about 9 m). A
negative first coordinate may be written ``--target -1,1``.
"""

from __future__ import annotations

import argparse
import re
import sys
from fractions import Fraction
from typing import Any

from roscert._checks import parse_rational
from roscert.cli._args import print_json
from roscert.errors import InputError

WORKSPACE_HALF_WIDTH = Fraction(5)
"""The CLI accepts targets with ``|X| ≤ 5`` and ``|Y| ≤ 5`` (metres)."""
MAX_COORDINATE_CHARS = 40
"""Longest accepted text of one target coordinate (a millimetre needs 4 decimals, not 40)."""

_ALLOWED = (f"X,Y in metres, each a finite decimal or p/q in [-{WORKSPACE_HALF_WIDTH}, "
            f"{WORKSPACE_HALF_WIDTH}], not both 0 (e.g. 1,1 or -1.5,2/3)")
DEFAULT_MIN_RADIUS = "1/10"
"""``--min-radius`` default (metres): region targets closer to the start are excluded."""
_COORDS = ("x", "y", "theta", "xp", "yp", "phi")
_SYMBOL = {"x": "x (m)", "y": "y (m)", "theta": "θ (rad)", "xp": "X' (m)", "yp": "Y' (m)",
           "phi": "φ (rad)"}


def parse_target(text: str) -> tuple[Fraction, Fraction]:
    """``"X,Y"`` → two exact rationals (metres), or an :class:`~roscert.errors.InputError` naming
    the coordinate and the allowed range (module notes)."""
    parts = text.split(",")
    if len(parts) != 2:
        raise InputError(f"--target {text!r} must be two numbers separated by a comma",
                         field="--target", allowed=_ALLOWED)
    out = []
    for name, raw in zip(("--target X", "--target Y"), parts, strict=True):
        s = raw.strip()
        if len(s) > MAX_COORDINATE_CHARS:
            raise InputError(f"{name} has {len(s)} characters", field=name,
                             allowed=f"at most {MAX_COORDINATE_CHARS} characters; {_ALLOWED}")
        low = s.lower().lstrip("+-")
        if low in ("nan", "inf", "infinity"):
            raise InputError(f"{name} = {s!r} is not a finite number", field=name,
                             allowed=_ALLOWED)
        q = parse_rational(s, name, _ALLOWED)
        if abs(q) > WORKSPACE_HALF_WIDTH:
            raise InputError(f"{name} = {s} m is outside the workspace", field=name,
                             allowed=_ALLOWED)
        out.append(q)
    if out[0] == 0 and out[1] == 0:
        raise InputError("--target 0,0 is the robot's start: the program has nowhere to go "
                         "(nztp: 0 < |target|)", field="--target", allowed=_ALLOWED)
    return out[0], out[1]


def allow_negative_values(parser: argparse.ArgumentParser, pattern: str = r"^-[^-]") -> None:
    """Let values such as ``-1,1``, ``-1/2`` or ``-inf,1`` (refused then by the value's own
    check, as one clear line) start with a minus sign (argparse would take them for an option:
    its own test only accepts ``-1`` or ``-1.5``). argparse still tries the parser's own options
    (and their abbreviations) first; an option added *after* this call that matches
    ``pattern`` (a short ``-d``) would switch the whole rule off, so call it after those."""
    parser._negative_number_matcher = re.compile(pattern)  # noqa: SLF001


def params_from_args(args: argparse.Namespace) -> Any:
    """``--params FILE.toml`` (every key required) or the defaults."""
    from roscert.robots.icreate import DEFAULT_PARAMS, load_params

    return load_params(args.params) if getattr(args, "params", None) else DEFAULT_PARAMS


def certify_with(target: tuple[Fraction, Fraction], params: Any) -> Any:
    """:func:`roscert.robots.icreate.certify_target`; a CPS that the parameters make ill-formed
    (a ``SpecError``, e.g. a ``min_gap`` longer than the goal's send time) is bad input."""
    from roscert.errors import SpecError
    from roscert.robots.icreate import certify_target

    try:
        return certify_target(target, params)
    except SpecError as exc:
        raise InputError(f"the parameters make the CPS ill-formed: {exc}", field="params",
                         allowed=exc.allowed or "parameters satisfying the paper's assumptions"
                         ) from None


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--params", metavar="FILE.toml",
                   help="iCreate parameters (TOML, every key given; start from `roscert params "
                        "icreate`); default: DEFAULT_PARAMS, justified in docs/icreate-bounds.md")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")


# -- roscert certify icreate -----------------------------------------------------------------------

def add_certify_arguments(p: argparse.ArgumentParser) -> None:
    allow_negative_values(p)
    p.description = ("Prove where the go-to-point program brings the robot: the pose box at rest "
                     "and at mt3 (receipt of the last stop) for every behaviour the specs allow, "
                     "beside the paper's mt3 box. Exit 0 proved, 1 unknown, 2 bad input.")
    # what to certify: one target (a region of targets joins this group)
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--target", metavar="X,Y", help=f"the target: {_ALLOWED}")
    what.add_argument("--region", metavar="XMIN,XMAX,YMIN,YMAX",
                      help="every target of this rectangle (metres, each in [-5, 5]): one proved "
                           "bound on |rest - target| by branch-and-bound over sub-boxes")
    p.add_argument("--min-radius", metavar="R", default=None,
                   help="with --region: exclude targets closer than R m to the start (nztp; "
                        "default 1/10); boxes touching that disc are reported")
    from roscert.distributed import add_cluster_arguments

    add_cluster_arguments(p)
    _add_common(p)
    p.add_argument("--report", metavar="DIR", help="also write the certificate's HTML page "
                   "(DIR/index.html, DIR/certificate.json) with an adversarial campaign: 12 "
                   "exact simulator runs (drawn) and 2000 vectorised runs + the directed search")


def _text_table(header: list[str], rows: list[list[str]]) -> str:
    """Columns padded to their widest cell (first column left-aligned, the rest right)."""
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    return "\n".join("  ".join(c.ljust(w) if i == 0 else c.rjust(w)
                               for i, (c, w) in enumerate(zip(r, widths, strict=True))).rstrip()
                     for r in [header, *rows])


def _iv_text(iv: Any, digits: int = 4) -> str:
    from roscert.verify import interval_json

    lo, hi = interval_json(iv, digits)
    return f"[{lo}, {hi}]"


def box_table(cert: Any, tightness: dict[str, float | None] | None = None) -> str:
    """The rest, mt3 and paper boxes per coordinate (decimals rounded outward) with their labels,
    and the tightness (proved width at rest / observed spread) when given."""
    rest, mt3, paper = (b.coordinates() for b in (cert.final_box, cert.mt3_box, cert.paper_box))
    header = ["", f"rest box [{cert.label}]", f"mt3 box [{cert.label}]", "paper box at mt3 [paper]"]
    if tightness is not None:
        header.append("tightness")
    rows = []
    for c in _COORDS:
        row = [_SYMBOL[c], _iv_text(rest[c]), _iv_text(mt3[c]), _iv_text(paper[c])]
        if tightness is not None:
            t = tightness.get(c)
            row.append("—" if t is None else f"{t:.4f}")
        rows.append(row)
    return _text_table(header, rows)


def commands_table(cert: Any) -> str:
    """The program's exact commands (topic, delay, linear, angular)."""
    from roscert.robots.icreate import VELOCITY

    lines = [f"{'#':<2} {'topic':<9} {'delay (s)':>12} {'linear (m/s)':>13} "
             f"{'angular (rad/s)':>16}"]
    for i, (d, c) in enumerate(cert.commands):
        lines.append(f"{i:<2} {VELOCITY.name:<9} {str(d):>12} {str(c.rad):>13} "
                     f"{str(c.theta):>16}")
    return "\n".join(lines)


def _parse_region(text: str, min_radius: str) -> tuple[list[Fraction], Fraction]:
    """``XMIN,XMAX,YMIN,YMAX`` → four exact rationals (each checked like a --target coordinate)
    and the exact ``--min-radius``."""
    parts = text.split(",")
    if len(parts) != 4:
        raise InputError(f"--region {text!r} must be four numbers XMIN,XMAX,YMIN,YMAX",
                         field="--region", allowed="four numbers in [-5, 5] (metres)")
    # each pair is a valid --target unless both are 0, which a region may have: check with 1
    bounds = []
    for v in parts:
        bounds.append(parse_target(f"{v},1")[0])
    radius = parse_rational(min_radius, "--min-radius", "a rational > 0 (metres)")
    x0, x1, y0, y1 = bounds
    far = max(x * x + y * y for x in (x0, x1) for y in (y0, y1))  # the farthest corner, squared
    if radius > 0 and x0 <= x1 and y0 <= y1 and far <= radius * radius:
        raise InputError(f"--min-radius {min_radius} excludes the whole region {text} (its "
                         f"farthest corner is within it)", field="--min-radius",
                         allowed="a radius smaller than the distance of the region's farthest "
                                 "corner from the start")
    return bounds, radius


def _run_region(args: argparse.Namespace, params: Any) -> int:
    from roscert.distributed import cluster_target
    from roscert.robots.icreate import certify_region

    radius_text = DEFAULT_MIN_RADIUS if args.min_radius is None else args.min_radius
    bounds, radius = _parse_region(args.region, radius_text)
    xmin, xmax, ymin, ymax = bounds
    from roscert._progress import progress

    # the branch-and-bound's total grows as boxes split: the bar follows it
    with progress(None, "certify region", json_output=args.json, unit="boxes") as bar:
        cert = certify_region(xmin, xmax, ymin, ymax, params, min_radius=radius,
                              progress=bar.update, **cluster_target(args))
    if args.json:
        print_json(cert.to_json())
    else:
        d = cert.distance
        print(f"iCreate go to every target of [{bounds[0]}, {bounds[1]}] x [{bounds[2]}, "
              f"{bounds[3]}] with |t| >= {radius}: {cert.label} in {cert.seconds:.2f} s")
        if d is not None:
            print(f"|rest - target| <= {float(d):.6f} m (exact {d}); refinement {cert.status}, "
                  f"{len(cert.proofs)} proved boxes, {len(cert.excluded)} excluded (within "
                  f"{float(cert.excluded_radius()):.6f} m), {cert.evaluations} evaluations")
        for box, reason in cert.failures[:10]:
            print(f"not proved: {box.bounds}: {reason}")
    return 0 if cert.label == "proved" else 1


def run_certify(args: argparse.Namespace) -> int:
    from roscert.robots.icreate import attack_and_report

    params = params_from_args(args)
    if args.region is not None:
        return _run_region(args, params)
    # one target is one proof in this process: the region options would be silently ignored
    for option, value in (("--min-radius", args.min_radius), ("--workers", args.workers),
                          ("--scheduler", args.scheduler)):
        if value is not None:
            raise InputError(f"{option} only applies to --region", field=option,
                             allowed="--region XMIN,XMAX,YMIN,YMAX with it, or no " + option)
    target = parse_target(args.target)
    if args.report:
        from roscert._io import output_dir

        output_dir(args.report, "--report")  # fail before the proof and the campaign
    cert = certify_with(target, params)
    page = attack_and_report(args.report, cert)[0] if args.report else None
    if args.json:
        print_json(cert.to_json())
        if page is not None:
            sys.stderr.write(f"roscert: wrote {page}\n")
    else:
        print(f"iCreate go to ({target[0]}, {target[1]}): {cert.label} "
              f"in {cert.seconds:.2f} s (program sha256 {cert.program_sha256[:12]}…, "
              f"params sha256 {cert.params_sha256[:12]}…)")
        print(commands_table(cert))
        print(box_table(cert))
        if page is not None:
            print(f"report: {page}")
    return 0 if cert.label == "proved" else 1


# -- roscert simulate icreate ----------------------------------------------------------------------

def add_simulate_arguments(p: argparse.ArgumentParser) -> None:
    from roscert.distributed import add_cluster_arguments

    allow_negative_values(p)
    p.description = ("Run a campaign of admissible runs for one target and report the final "
                     "poses' min/max per coordinate beside the proved box. Exit 0 when no run "
                     "left the proved box, 1 otherwise, 2 bad input.")
    p.add_argument("--target", metavar="X,Y", required=True, help=f"the target: {_ALLOWED}")
    p.add_argument("--runs", type=int, default=100, metavar="N", help="number of runs (default 100)")
    p.add_argument("--plant", default="nominal", choices=("nominal", "random", "adversarial"),
                   help="how the plant picks inside the specs (default nominal)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="first seed (default 0)")
    p.add_argument("--engine", default="exact", choices=("exact", "vectorised"),
                   help="exact: the discrete-event simulator, every run checked by CPS.check "
                        "(default); vectorised: numpy float campaign, >= 10^4 runs/s")
    _add_common(p)
    add_cluster_arguments(p)


def run_simulate(args: argparse.Namespace) -> int:
    from roscert._progress import progress
    from roscert.cli._args import check_runs, check_seed
    from roscert.distributed import cluster_target
    from roscert.robots.icreate import run_campaign

    check_runs(args.runs)
    check_seed(args.seed)
    params = params_from_args(args)
    target = parse_target(args.target)
    cert = certify_with(target, params)
    with progress(args.runs, f"simulate icreate ({args.plant}, {args.engine})",
                  json_output=args.json, unit="runs") as bar:
        camp = run_campaign(cert, args.plant, args.runs, seed=args.seed, engine=args.engine,
                            on_done=bar.advance, **cluster_target(args))
    if args.json:
        data = camp.to_json(cert)
        data["proved_final_box"] = cert.to_json()["final_box"]
        data["certificate_label"] = cert.label
        print_json(data)
    else:
        print(campaign_text(camp, cert))
    return 0 if camp.ok else 1


def campaign_text(camp: Any, cert: Any) -> str:
    """Observed min/max per coordinate at rest beside the proved box and the tightness."""
    rest = cert.final_box.coordinates()
    tight = camp.tightness(cert)
    rows = []
    for c in _COORDS:
        lo, hi = camp.extremes["rest"][c]
        t = tight[c]
        rows.append([_SYMBOL[c], f"{lo:.6f}", f"{hi:.6f}", _iv_text(rest[c]),
                     "—" if t is None else f"{t:.4f}"])
    table = _text_table(["", "observed min", "observed max", f"rest box [{cert.label}]",
                         "tightness"], rows)
    return f"{table}\n{campaign_summary(camp)}"


def campaign_summary(camp: Any) -> str:
    """One line: how many runs of which plant and engine, what they found, the label, the speed."""
    extra = f" + {camp.directed_runs} directed" if camp.directed_runs else ""
    verdict = ("no run left the proved box" if camp.ok else
               f"{camp.escapes} escaped, {camp.undecided} undecided, "
               f"{camp.spec_failures} failed CPS.check")
    return (f"{camp.runs}{extra} {camp.plant} runs ({camp.engine} engine), {verdict} "
            f"[{camp.label}]; {camp.runs_per_second:,.0f} runs/s")
