"""Task and training configurations (TOML)."""
