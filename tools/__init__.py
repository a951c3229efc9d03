"""Command-line entry points (train, play, export, bench, make_scene)."""
