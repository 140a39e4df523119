"""``roscert certify FILE.py:NAME`` and ``roscert simulate FILE.py:NAME`` (a user's own CPS),
``roscert certify pair`` and ``roscert simulate pair`` (the two-robot example); registered in
``cli._certify``.

``FILE.py:NAME`` — the file is loaded with :mod:`importlib` from its location (this runs the
user's own file, at their request) and ``NAME`` is read from it: a
:class:`roscert.certify.CertifiableSystem` (``docs/tutorial.md``). The command runs the
certification pipeline (:func:`roscert.certify.certify_system`) on it itself, so the label
printed is the pipeline's: no object's own ``certify()`` can print PROVED. Bad input (missing
file, missing name, not a CertifiableSystem, an ill-formed CPS, a property that cannot be
evaluated) is one line naming the file and the field, exit code 2; a proved result exits 0,
anything else 1.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.machinery
import importlib.util
import sys
import time
from fractions import Fraction as Q
from pathlib import Path
from typing import Any

from roscert._io import read_input_bytes
from roscert.cli._args import check_runs, check_seed, print_certificate, print_json
from roscert.errors import InputError, RoscertError

FILE_SPEC = "FILE.py:NAME"


class _RoutingMap(dict):  # type: ignore[type-arg]
    """The robot sub-parser table of ``roscert certify``: registered names, plus any
    ``something.py:NAME`` routed to the user-CPS parser."""

    def __init__(self, base: dict[str, Any], user: Any) -> None:
        super().__init__(base)
        self._user = user

    @staticmethod
    def _is_user(key: object) -> bool:
        return isinstance(key, str) and ".py:" in key

    def __contains__(self, key: object) -> bool:
        return self._is_user(key) or super().__contains__(key)

    def __getitem__(self, key: str) -> Any:
        if self._is_user(key):
            return self._user
        return super().__getitem__(key)


def install(robots: Any, kind: str = "certify") -> None:
    """Let ``roscert certify`` (``kind``; or ``simulate``) accept ``FILE.py:NAME`` besides the
    registered robot names (``robots`` is its sub-parser action)."""
    sub = robots.add_parser(FILE_SPEC, help=f"{kind} your own CPS: a Python file and the name "
                            "of its CertifiableSystem (docs/tutorial.md)")
    if kind == "certify":
        add_certify_arguments(sub)
        sub.set_defaults(func=run_certify)
    else:
        add_simulate_arguments(sub)
        sub.set_defaults(func=run_simulate)
    table = _RoutingMap(robots._name_parser_map, sub)
    robots._name_parser_map = table
    robots.choices = table


def add_certify_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print the certificate as JSON")
    p.add_argument("--out", metavar="DIR", help="write the counterexample's (else the "
                   "witness's) sequence diagram (SVG) and trajectories (PNG) here")
    p.add_argument("--mutant", action="store_true",
                   help="pair only: the coordinator that does not wait (refuted)")
    p.add_argument("--params", metavar="FILE.toml",
                   help="pair only: its parameters (start from `roscert params pair`)")


class _PinnedLoader(importlib.machinery.SourceFileLoader):
    """Runs exactly the bytes it was given for the file (no second read, no cached bytecode):
    what was hashed is what runs."""

    def __init__(self, fullname: str, path: str, source: bytes) -> None:
        super().__init__(fullname, path)
        self._source = source

    def get_data(self, path: str) -> bytes:
        if path == self.path:
            return self._source
        raise OSError(f"{path}: only the pinned source is loaded")

    def path_stats(self, path: str) -> Any:
        raise OSError("no bytecode cache for a pinned source")


def load_system(spec: str, *, source: bytes | None = None) -> Any:
    """The object named by ``FILE.py:NAME`` (module doc); :class:`InputError` naming the file
    and what is wrong otherwise. ``source`` — the file's bytes as already read and hashed
    (``roscert check-cert``, :func:`origin`): exactly these are run."""
    path, name = _parse_spec(spec)
    path_s = spec.rpartition(":")[0]
    mod_name = f"roscert_user_{abs(hash(path.resolve()))}"
    if source is None:
        source = _read(path)
    mspec = importlib.util.spec_from_file_location(
        mod_name, path, loader=_PinnedLoader(mod_name, str(path), source))
    if mspec is None or mspec.loader is None:
        raise InputError(f"cannot load {path_s!r} as a Python module", field="system",
                         allowed="a Python source file")
    module = importlib.util.module_from_spec(mspec)
    sys.modules[mod_name] = module   # dataclasses resolve their module while the file runs
    try:
        mspec.loader.exec_module(module)
    except RoscertError as exc:
        raise InputError(f"{path_s}: {exc}", field=exc.field, allowed=exc.allowed) from exc
    except MemoryError:  # a limit reached (check-cert --max-memory), not a fault of the file
        raise
    except (Exception, SystemExit) as exc:  # noqa: BLE001 — the user's file (even sys.exit()):
        # bad input, one line
        raise InputError(f"{path_s} failed to load: {_raised(exc)}",
                         field="system", allowed="a file that runs without error") from exc
    from roscert.certify import CertifiableSystem

    if not hasattr(module, name):
        found = [k for k, v in vars(module).items() if isinstance(v, CertifiableSystem)]
        raise InputError(f"{path_s} has no {name!r}", field="system",
                         allowed=", ".join(found) or "a name bound to a CertifiableSystem")
    obj = getattr(module, name)
    if not isinstance(obj, CertifiableSystem):
        raise InputError(f"{path_s}:{name} is a {type(obj).__name__}, not a CertifiableSystem",
                         field="system", allowed="a roscert.certify.CertifiableSystem")
    return obj


def _parse_spec(spec: str) -> tuple[Path, str]:
    path_s, sep, name = spec.rpartition(":")
    if not sep or not path_s.endswith(".py") or not name.isidentifier():
        raise InputError(f"{spec!r} is not FILE.py:NAME", field="system",
                         allowed="path/to/file.py:IDENTIFIER")
    path = Path(path_s)
    if not path.is_file():
        raise InputError(f"no such file {path_s!r}", field="system", allowed="an existing .py file")
    return path, name


def _read(path: Path) -> bytes:
    return read_input_bytes(path, field="system", allowed="a readable .py file")


def origin(spec: str) -> tuple[dict[str, Any], bytes]:
    """A certificate's ``origin`` for ``FILE.py:NAME`` — the file's name within its folder (the
    source folder a certificate binds: ``roscert check-cert --trust-source DIR`` finds it
    there, on any machine), ``NAME`` and the sha256 of its bytes (check-cert re-imports only
    that file, only if it still hashes to that) — and those bytes, to load with
    :func:`load_system`."""
    from roscert.verify import files_sha256

    rel, name = _parse_spec(spec)
    path = rel.resolve()
    data = _read(path)
    return ({"kind": "file", "path": path.name, "name": name,
             "sha256": files_sha256([path], contents=[data])}, data)


def make_portable(binding: dict[str, Any], root: Path) -> dict[str, Any]:
    """``binding`` (:func:`roscert.verify.binding`) with each user file named by its path
    relative to the source folder ``root`` instead of its absolute path (the list order, which
    the hashes follow, is kept): a certificate never names an absolute path, and checks after
    the folder has moved. A file outside ``root`` is an :class:`InputError` (the certificate
    could not bind it portably)."""
    root = root.resolve()
    out = dict(binding)
    for key in ("program_modules", "specs_modules"):
        labels = []
        for lab in binding[key]:
            p = Path(lab)
            if p.is_absolute():
                if not p.is_relative_to(root):
                    raise InputError(f"the system uses {p.name} from outside its folder {root}",
                                     field=key, allowed=f"the system's own files inside {root} "
                                                        "(and installed packages)")
                lab = p.relative_to(root).as_posix()
                from roscert.integrity import is_source_label

                if not is_source_label(lab):
                    raise InputError(f"the system's file {lab!r} cannot be named portably",
                                     field=key, allowed="file names of ASCII letters, digits, "
                                                        "_ . - (a .py path inside the folder)")
            labels.append(lab)
        out[key] = labels
    return out


def rerun_user(path: Path, name: str, source: bytes, root: Path) -> Any:
    """``roscert check-cert``'s re-run of a user's CPS (in its child process): the system
    ``NAME`` of the file ``path`` loaded from exactly the bytes ``source`` already hashed,
    validated and certified, its binding made :func:`make_portable` for the source folder
    ``root``."""
    spec = f"{path}:{name}"
    cert = _certify_user(spec, load_system(spec, source=source))
    from roscert.certify import SystemCertificate

    if not isinstance(cert, SystemCertificate):
        raise InputError(f"{path.name}:{name}: certify() now returns a {type(cert).__name__}",
                         field="origin", allowed="a CertifiableSystem")
    return dataclasses.replace(cert, binding=make_portable(cert.binding, root))


def _raised(exc: BaseException) -> str:
    """``Type: message (at file:line)`` of an exception from the user's code: the innermost
    frame, where their code (or what it called) raised."""
    import traceback

    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (at {frames[-1].filename}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _certify_user(spec: str, system: Any) -> Any:
    """The pipeline (:func:`roscert.certify.certify_system`) on a ``FILE.py:NAME``
    :class:`~roscert.certify.CertifiableSystem`; an error raised by the user's code (a handler,
    a physical model, a property) is bad input (one line naming the file, the exception and
    where it was raised)."""
    from roscert.certify import CertifiableSystem, certify_system

    if not isinstance(system, CertifiableSystem):
        raise InputError(f"{spec} is a {type(system).__name__}, not a CertifiableSystem",
                         field="system", allowed="a roscert.certify.CertifiableSystem")
    try:
        system.validate()
        return certify_system(system)
    except (RoscertError, MemoryError):
        raise
    except (Exception, SystemExit) as exc:  # noqa: BLE001 — the user's code
        raise InputError(f"{spec}: certification raised {_raised(exc)}", field="system",
                         allowed="a system whose handlers, models and property run normally"
                         ) from exc


def _pair_system(args: argparse.Namespace) -> Any:
    from roscert.robots.pair import PairParams, load_params, pair_system

    p = load_params(args.params) if getattr(args, "params", None) else PairParams()
    return pair_system(p.icreate, wait=Q(0) if args.mutant else p.wait, clearance=p.clearance)


def run_certify(args: argparse.Namespace) -> int:
    spec = args.robot
    if args.out:
        from roscert._io import output_dir

        output_dir(args.out, "--out")  # fail before the proof, not after it
    if spec == "pair":
        system = _pair_system(args)
    else:
        if args.mutant:
            raise InputError("--mutant is for the pair example", field="--mutant",
                             allowed="roscert certify pair --mutant")
        if args.params:
            raise InputError("--params is for the pair example (a user's CPS takes its "
                             "parameters from its own file)", field="--params",
                             allowed="roscert certify pair --params FILE.toml")
        where, source = origin(spec)
        system = load_system(spec, source=source)
    try:
        if spec == "pair":
            system.validate()
            cert = system.certify()
        else:
            cert = _certify_user(spec, system)
    except RoscertError as exc:
        if isinstance(exc, InputError):
            raise
        from roscert.errors import SpecError

        if isinstance(exc, SpecError):
            raise InputError(f"{spec}: {exc}", field=exc.field, allowed=exc.allowed) from exc
        raise
    from roscert.certify import CertifiableSystem, SystemCertificate, write_pictures

    if isinstance(cert, SystemCertificate):  # how roscert check-cert rebuilds the system
        binding = (cert.binding if spec == "pair" else
                   make_portable(cert.binding, Path(spec.rpartition(":")[0]).parent))
        cert = dataclasses.replace(cert, origin={"kind": "pair", "mutant": bool(args.mutant)}
                                   if spec == "pair" else where, binding=binding)
    files: list[str] = []
    if args.out:

        if isinstance(system, CertifiableSystem) and isinstance(cert, SystemCertificate):
            files = [str(f) for f in write_pictures(cert, system, Path(args.out))]
    print_certificate(cert, files, as_json=args.json)
    return 0 if cert.label == "proved" else 1


def add_simulate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--runs", type=int, default=5, metavar="N", help="number of runs (default 5)")
    p.add_argument("--plant", default="random", choices=("nominal", "random", "adversarial"),
                   help="how the plant picks inside the specs (default random)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="first seed (default 0)")
    p.add_argument("--mutant", action="store_true", help="the coordinator that does not wait")
    p.add_argument("--params", metavar="FILE.toml",
                   help="the pair's parameters (start from `roscert params pair`)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")


def run_simulate(args: argparse.Namespace) -> int:
    from fractions import Fraction

    from roscert.sim import make_plant, simulate

    check_runs(args.runs)
    check_seed(args.seed)
    if args.robot == "pair":
        system = _pair_system(args)
    else:
        if args.mutant or args.params:
            raise InputError("--mutant and --params are for the pair example",
                             field="--mutant" if args.mutant else "--params",
                             allowed="roscert simulate pair --mutant|--params FILE.toml")
        system = load_system(args.robot)
    robots = {r.loc: r for r in system.robots}
    rows = []
    t0 = time.perf_counter()
    for i in range(args.runs):
        seed = args.seed + i
        ex = simulate(system.cps, make_plant(args.plant, seed=seed))
        rep = system.cps.check(ex)
        end = max(e.time for e in ex.trace) + 1
        step = Fraction(1, 8)
        ts = [step * k for k in range(int(end / step) + 1)]
        margins = [system.property.margin_at(ex, robots, t) for t in ts]
        lo = min(m[0] for m in margins)
        hi = min(m[1] for m in margins)
        rows.append({"seed": seed, "events": len(ex.trace), "checked": rep.ok,
                     "min_margin_m": [str(lo), str(hi)], "violated": hi < 0})
    dt = time.perf_counter() - t0
    bad = sum(1 for r in rows if not r["checked"] or r["violated"])
    if args.json:
        print_json({"system": system.name, "plant": args.plant, "runs": rows, "violations": bad,
                    "runs_per_second": round(len(rows) / dt, 2)})
    else:
        for r in rows:
            lo, _ = (Fraction(v) for v in r["min_margin_m"])
            print(f"seed {r['seed']:>4}  {r['events']:>3} events  "
                  f"{'checked' if r['checked'] else 'SPEC VIOLATED'}  min clearance margin "
                  f"{float(lo):8.4f} m{'  VIOLATED' if r['violated'] else ''}")
        print(f"{system.name}: {len(rows)} {args.plant} runs, {bad} with a violation, "
              f"{len(rows) / dt:.1f} runs/s")
    return 0 if bad == 0 else 1
