"""Plugin machinery: the pluggy hookspecs, the plugin manager and the stage registry."""
