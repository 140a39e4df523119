"""roscert.report."""
