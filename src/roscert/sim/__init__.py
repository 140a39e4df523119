"""roscert.sim."""
