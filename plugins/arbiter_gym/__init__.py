"""Gymnasium environment for arbiter."""
