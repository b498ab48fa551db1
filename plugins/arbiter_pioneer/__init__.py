"""arbiter_pioneer plugin."""
