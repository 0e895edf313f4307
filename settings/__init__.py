"""The experiment's settings: config.yaml, its schema and its presets (the lowest layer, with runfiles)."""
