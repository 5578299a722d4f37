"""inferctl.identify."""
