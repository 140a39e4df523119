"""roscert.robots."""
