"""Where many runs ended: a fixed grid of counts, filled chunk by chunk (pictures only).

A vectorised campaign has thousands to millions of runs; drawing each would be unreadable and
keeping every pose for the picture would grow with the campaign. :class:`PositionDensity` keeps
a fixed number of counters instead: its grid is chosen before the first run (around the box the
runs are compared with), each chunk of positions is binned by :meth:`PositionDensity.add` and can
then be dropped, and runs outside the grid are counted, never silently lost. numpy is imported
on use, so importing :mod:`roscert.report` stays light.
"""

from __future__ import annotations

import math
from typing import Any

from roscert.errors import InputError
from roscert.report._model import Frame, Interval, Number, PlotBox, as_float

MAX_BINS = 240
"""Most bins along the grid's longer side (the counters are at most ``MAX_BINS²`` int64s)."""


class PositionDensity:
    """Counts of run positions on a regular grid of ``u_bins × v_bins`` cells covering
    ``[u_lo, u_hi] × [v_lo, v_hi]`` (metres) in ``frame`` (``"world"``: ``u`` = x, ``v`` = y;
    ``"target"``: ``u`` = X', ``v`` = Y' along ``target``, as :class:`PlotBox`). ``name`` is the
    legend text, e.g. ``"final positions of 2000 vectorised adversarial runs"``."""

    def __init__(self, u: tuple[Number, Number], v: tuple[Number, Number], u_bins: int,
                 v_bins: int, *, frame: Frame = "world",
                 target: tuple[Number, Number] | None = None, name: str = "runs") -> None:
        import numpy as np

        for field, bins in (("u_bins", u_bins), ("v_bins", v_bins)):
            if isinstance(bins, bool) or not isinstance(bins, int) or not 1 <= bins <= MAX_BINS:
                raise InputError(f"{field} must be an integer in [1, {MAX_BINS}], got {bins!r}",
                                 field=field, allowed=f"integer in [1, {MAX_BINS}]")
        # a PlotBox checks the extent, the frame and the target with the report's own rules
        box = PlotBox(Interval.of(u, "u"), Interval.of(v, "v"), instant="density",
                      label="tested", frame=frame, target=target)
        self.frame: Frame = frame
        self.target = (None if target is None
                       else (as_float(target[0]), as_float(target[1])))
        self.u_lo, self.u_hi = as_float(box.u.lo), as_float(box.u.hi)
        self.v_lo, self.v_hi = as_float(box.v.lo), as_float(box.v.hi)
        if not (self.u_hi > self.u_lo and self.v_hi > self.v_lo):
            raise InputError("a density grid needs a non-empty extent", field="u/v",
                             allowed="lo < hi on both axes")
        self.counts: Any = np.zeros((u_bins, v_bins), dtype=np.int64)
        self.runs = 0
        """Positions added so far (inside the grid or not)."""
        self.outside = 0
        """Positions outside the grid (counted in ``runs``, not drawn)."""
        self.name = name

    @classmethod
    def around(cls, box: PlotBox, runs: int, *, pad: float = 0.15,
               name: str = "runs") -> PositionDensity:
        """A grid over ``box`` (in its frame) widened by ``pad`` of its size on every side, with
        about three runs per cell for ``runs`` expected runs (between 12 and :data:`MAX_BINS`
        cells along the longer side, cells as square as the box allows)."""
        if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
            raise InputError(f"runs must be a positive integer, got {runs!r}", field="runs",
                             allowed="integer >= 1")
        u0, u1, v0, v1 = (as_float(c) for c in (box.u.lo, box.u.hi, box.v.lo, box.v.hi))
        du, dv = max(u1 - u0, 1e-9), max(v1 - v0, 1e-9)
        long_side = max(12, min(MAX_BINS, round(math.sqrt(runs / 3 * max(du, dv) / min(du, dv)))))
        cell = max(du, dv) * (1 + 2 * pad) / long_side
        u_bins = max(1, min(MAX_BINS, math.ceil(du * (1 + 2 * pad) / cell)))
        v_bins = max(1, min(MAX_BINS, math.ceil(dv * (1 + 2 * pad) / cell)))
        return cls((u0 - pad * du, u1 + pad * du), (v0 - pad * dv, v1 + pad * dv), u_bins, v_bins,
                   frame=box.frame, target=box.target, name=name)

    def add(self, x: Any, y: Any) -> None:
        """Bin one chunk of positions: ``x``, ``y`` are equal-length arrays of world
        coordinates (metres); the chunk need not be kept afterwards."""
        import numpy as np

        xs, ys = np.asarray(x, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
        if xs.shape != ys.shape:
            raise InputError(f"x and y differ in length ({xs.size} vs {ys.size})", field="y",
                             allowed="as many values as x")
        u, v = self._to_frame(xs, ys)
        hist, _, _ = np.histogram2d(u, v, bins=self.counts.shape,
                                    range=((self.u_lo, self.u_hi), (self.v_lo, self.v_hi)))
        inside = int(hist.sum())
        self.counts += hist.astype(np.int64)
        self.runs += int(xs.size)
        self.outside += int(xs.size) - inside

    def _to_frame(self, xs: Any, ys: Any) -> tuple[Any, Any]:
        if self.frame == "world":
            return xs, ys
        assert self.target is not None
        r = math.hypot(*self.target)
        cx, cy = self.target[0] / r, self.target[1] / r
        return cx * xs + cy * ys, cx * ys - cy * xs  # X', Y' of spec §2.5

    def cell_corners(self) -> tuple[Any, Any]:
        """World ``x``, ``y`` of the grid's cell corners, ``(u_bins + 1) × (v_bins + 1)``
        arrays (for ``pcolormesh``; a target-frame grid is rotated like its box)."""
        import numpy as np

        ue = np.linspace(self.u_lo, self.u_hi, self.counts.shape[0] + 1)
        ve = np.linspace(self.v_lo, self.v_hi, self.counts.shape[1] + 1)
        uu, vv = np.meshgrid(ue, ve, indexing="ij")
        if self.frame == "world":
            return uu, vv
        assert self.target is not None
        r = math.hypot(*self.target)
        cx, cy = self.target[0] / r, self.target[1] / r
        return cx * uu - cy * vv, cy * uu + cx * vv

    @property
    def nbytes(self) -> int:
        """Memory of the counters (bytes): fixed by the grid, whatever the number of runs."""
        return int(self.counts.nbytes)
