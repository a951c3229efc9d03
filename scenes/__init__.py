"""USD scenes and the MJCF they are generated from."""
