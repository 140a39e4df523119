"""roscert.report: what people look at — certificate pages, plots and sequence diagrams.

The report renders what it is given and computes no bound (design §2): boxes come from
``roscert.verify``, trajectories from ``roscert.sim``, traces from any back end (``loe.Trace``).

* :func:`sequence_svg` — message-sequence diagram of a ``loe.Trace`` (SVG text);
* :func:`trajectory_png`, :func:`position_time_png` — matplotlib plots (PNG bytes);
  :func:`trajectory_figure` — the figure behind :func:`trajectory_png`, to inspect what is drawn;
* :class:`PositionDensity` — where a vectorised campaign's runs ended, binned chunk by chunk on
  a fixed grid (bounded memory), drawn by :func:`trajectory_png`;
* :func:`write_report` / :func:`render_html` — the self-contained ``index.html`` of a
  certificate (:class:`PageData`), written atomically with ``certificate.json``;
* :func:`page_from_certificate`, :func:`plot_boxes_from_certificate` — a page and drawable boxes
  from a certificate JSON object (schemas :data:`SCHEMAS`, ``docs/certificate-format.md``);
* :func:`polyline_from_execution`, :func:`trajectory_from_path`, :func:`series_from_signal` —
  sample a simulated run (``cps.Execution``), a planar path or a 1-D signal into a polyline;
* :func:`rows_from_reach`, :func:`plot_boxes_from_reach` — numbers-table rows and drawable boxes
  of a ``verify`` reachability result, carrying the result's own label;
* input types: :class:`Interval`, :class:`PlotBox`, :class:`Polyline`, :class:`NumberRow`,
  :class:`Spread`, :class:`CampaignSummary`, :class:`Picture`, :class:`PageData`;
  claim labels :data:`LABELS` (proved / checked / tested / refuted / vacuous) and
  :data:`REFERENCE_LABEL` (``"paper"``: a cited number, not a roscert claim);
* :func:`write_atomic` — :func:`roscert._io.atomic_write_bytes` under a public name, for
  picture and page writers outside the library (``robots/…`` use only public API).
"""

from roscert._io import atomic_write_bytes as write_atomic  # public name (see above)
from roscert.report._adapters import (
    SampledPlanarPath,
    SampledSignal,
    plot_box_from_pose_box,
    plot_boxes_from_reach,
    polyline_from_execution,
    rows_from_pose_box,
    rows_from_reach,
    series_from_signal,
    trajectory_from_path,
)
from roscert.report._certificates import (
    SCHEMAS,
    campaign_from_extremes,
    page_from_certificate,
    plot_boxes_from_certificate,
)
from roscert.report._density import PositionDensity
from roscert.report._model import (
    LABELS,
    REFERENCE_LABEL,
    UNKNOWN_LABEL,
    CampaignSummary,
    Interval,
    NumberRow,
    PageData,
    Picture,
    PlotBox,
    Polyline,
    Spread,
    Table,
    normalize_label,
)
from roscert.report._page import LABEL_MEANING, render_html, write_report
from roscert.report._plots import position_time_png, trajectory_figure, trajectory_png
from roscert.report._sequence import sequence_svg

__all__ = [
    "LABELS",
    "LABEL_MEANING",
    "REFERENCE_LABEL",
    "SCHEMAS",
    "CampaignSummary",
    "Interval",
    "NumberRow",
    "PageData",
    "Picture",
    "Polyline",
    "PlotBox",
    "PositionDensity",
    "SampledPlanarPath",
    "SampledSignal",
    "Spread",
    "Table",
    "UNKNOWN_LABEL",
    "campaign_from_extremes",
    "normalize_label",
    "page_from_certificate",
    "plot_boxes_from_certificate",
    "plot_box_from_pose_box",
    "plot_boxes_from_reach",
    "polyline_from_execution",
    "position_time_png",
    "render_html",
    "rows_from_pose_box",
    "rows_from_reach",
    "sequence_svg",
    "series_from_signal",
    "trajectory_figure",
    "trajectory_from_path",
    "trajectory_png",
    "write_atomic",
    "write_report",
]
