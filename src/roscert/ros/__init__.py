"""roscert.ros."""
