"""Reporting: what finished runs say over run seeds (pooled targets, learning curves, Table 5,
figures), the reproduction plan and the main job."""
