"""roscert.robots.icreate."""
