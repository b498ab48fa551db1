"""arbiter_probabilistic plugin."""
