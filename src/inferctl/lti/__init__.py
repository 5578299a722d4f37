"""inferctl.lti."""
