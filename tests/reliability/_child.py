"""Child process for the SIGKILL tests: writes outputs in a loop until it is killed.

Usage: ``python _child.py MODE PATH``

* ``jsonl``  — rewrite PATH with :func:`roscert.loe.write_jsonl`, alternating two traces of
  different lengths (``N_A``/``N_B`` events); prints ``wrote <n>`` after each complete write;
* ``bag``    — like ``jsonl`` but :func:`roscert.ros.write_bag` to a fresh ``PATH.<k>.bag``
  (bags are never overwritten), printing ``wrote <k>``;
* ``report`` — :func:`roscert.report.write_atomic` of two payloads of different sizes;
* ``stream`` — append events with :class:`roscert.loe.JsonlTraceWriter` (flush per event),
  printing ``flushed <n>`` every 50 events; never finishes on its own.
"""

from __future__ import annotations

import sys
from fractions import Fraction

from roscert.loe import Event, EventKind, JsonlTraceWriter, Topic, mk_imm_mesg, write_jsonl

N_A, N_B = 6_000, 2_000
T = Topic("t", Fraction)


def event(i: int) -> Event:
    return Event("loc", i, Fraction(i, 7), EventKind.SEND, mk_imm_mesg(T, Fraction(i, 3)), 0, None)


def main() -> None:
    mode, path = sys.argv[1], sys.argv[2]
    if mode == "stream":
        w = JsonlTraceWriter(path)
        i = 0
        while True:
            w.write(event(i))
            i += 1
            if i % 50 == 0:
                print(f"flushed {i}", flush=True)
    if mode == "jsonl":
        traces = [[event(i) for i in range(N_A)], [event(i) for i in range(N_B)]]
        k = 0
        while True:
            n = write_jsonl(traces[k % 2], path)
            print(f"wrote {n}", flush=True)
            k += 1
    if mode == "report":
        from roscert.report import write_atomic

        blobs = [b"A" * 3_000_000, b"B" * 1_000_000]
        k = 0
        while True:
            write_atomic(path, blobs[k % 2])
            print(f"wrote {len(blobs[k % 2])}", flush=True)
            k += 1
    if mode == "bag":
        from roscert.ros import BagMessage, write_bag

        msgs = [BagMessage("/cmd_vel", "geometry_msgs/Twist", 1_000 + i,
                           {"linear": {"x": i / 10, "y": 0.0, "z": 0.0},
                            "angular": {"x": 0.0, "y": 0.0, "z": 0.5}}) for i in range(3_000)]
        k = 0
        while True:
            write_bag(f"{path}.{k}.bag", msgs)
            print(f"wrote {k}", flush=True)
            k += 1
    raise SystemExit(f"unknown mode {mode}")


if __name__ == "__main__":
    main()
