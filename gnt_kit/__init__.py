"""Kit: what every model shares (TOML loading with key paths, validation messages, variable declarations, result files)."""
