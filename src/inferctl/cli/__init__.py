"""inferctl.cli."""
