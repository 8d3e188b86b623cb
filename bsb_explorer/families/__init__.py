"""The built-in problem families, each declared in its own module (see `bsb_explorer.family`)."""
