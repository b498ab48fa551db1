"""The 2D maze simulator."""
