"""inferctl.design."""
