"""inferctl.robust."""
