"""arbiter_executors plugin."""
