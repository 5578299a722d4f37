"""inferctl.report."""
