"""roscert.verify."""
