"""roscert.physics."""
