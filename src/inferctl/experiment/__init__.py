"""inferctl.experiment."""
