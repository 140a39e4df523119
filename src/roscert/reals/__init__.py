"""roscert.reals."""
