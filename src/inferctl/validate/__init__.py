"""inferctl.validate."""
