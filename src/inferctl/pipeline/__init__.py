"""inferctl.pipeline."""
