"""Atomic file writes for reports: the shared helper :func:`roscert._io.atomic_write_bytes`
(a reader sees the old file or the new one, never half of one)."""

from __future__ import annotations

import os  # noqa: F401 — the module the shared helper renames with (tests patch os.replace here)

from roscert._io import atomic_write_bytes as write_atomic

__all__ = ["write_atomic"]
