"""inferctl.plant."""
