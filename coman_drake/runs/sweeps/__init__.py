"""Shipped sweep specs (YAML), see coman_drake.runs.sweep."""
