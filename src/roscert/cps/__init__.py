"""roscert.cps."""
