"""Child process for test_huge_exponent.py: feeds rationals with huge decimal exponents
(``"1e99999999"``: ``Fraction()`` of it computes ``10**99999999``, minutes of CPU) to every
place that parses rational text from users or files, and prints one JSON line per case
``{"case", "code", "err", "seconds"}`` as it finishes (so a hang names the case it is stuck in).
The parent bounds the whole run with a timeout: a guard that regresses makes it time out.

Usage: ``python _exponent_child.py TMPDIR``
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from roscert.cli import main as cli

HUGE, TINY = "1e99999999", "-1e-99999999"


def _cli(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        code = cli(argv)
    return code, err.getvalue()


def _certificate(argv: list[str]) -> dict[str, Any]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert cli(["certify", *argv, "--json"]) == 0
    data: dict[str, Any] = json.loads(out.getvalue())
    return data


def _set(cert: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    c = copy.deepcopy(cert)
    node: Any = c
    *head, last = path.split(".")
    for k in head:
        node = node[int(k)] if isinstance(node, list) else node[k]
    node[int(last) if isinstance(node, list) else last] = value
    return c


def _api(call: Callable[[], Any]) -> tuple[int, str]:
    """An API call as the CLI would report it: exit 2 and one line for an InputError."""
    from roscert.errors import InputError

    try:
        call()
    except InputError as exc:
        return 2, f"roscert: error: {exc}\n"
    return 0, ""


def main() -> None:
    tmp = Path(sys.argv[1])
    certs = {"icreate": _certificate(["icreate", "--target", "1,1"]),
             "train": _certificate(["train"]), "pair": _certificate(["pair"])}

    def check_cert(kind: str, path: str, value: str) -> Callable[[], tuple[int, str]]:
        def run() -> tuple[int, str]:
            f = tmp / f"{kind}.json"
            f.write_text(json.dumps(_set(certs[kind], path, value)))
            return _cli(["check-cert", str(f)])
        return run

    def page() -> tuple[int, str]:
        from roscert.report import page_from_certificate

        return _api(lambda: page_from_certificate(
            _set(certs["icreate"], "final_box.exact.x.0", HUGE)))

    def to_exact() -> tuple[int, str]:
        from roscert.report._format import to_exact

        return _api(lambda: to_exact(TINY, "lo"))

    def short() -> tuple[int, str]:
        from roscert.certify._system import _short

        # a display helper: huge text is shown as it is, at once
        return (0, "") if _short(HUGE) == HUGE else (1, "changed\n")

    cases: dict[str, Callable[[], tuple[int, str]]] = {
        "certify --target": lambda: _cli(["certify", "icreate", "--target", f"{HUGE},1"]),
        "certify --min-radius": lambda: _cli(["certify", "icreate", "--region", "1,2,1,2",
                                              "--min-radius", TINY]),
        "check-cert icreate target": check_cert("icreate", "target.0", HUGE),
        "check-cert icreate params": check_cert("icreate", "params.rotspeed", TINY),
        "check-cert icreate box": check_cert("icreate", "final_box.exact.y.1", HUGE),
        "check-cert train params": check_cert("train", "params.half_width", HUGE),
        "check-cert pair params": check_cert("pair", "params.sample_step", HUGE),
        "check-cert pair result": check_cert("pair", "proof.margin_m", TINY),
        "report page_from_certificate": page,
        "report to_exact": to_exact,
        "certify _short": short,
    }
    for name, run in cases.items():
        t0 = time.perf_counter()
        code, err = run()
        print(json.dumps({"case": name, "code": code, "err": err,
                          "seconds": time.perf_counter() - t0}), flush=True)


if __name__ == "__main__":
    main()
