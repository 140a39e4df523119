"""roscert.robots.train."""
