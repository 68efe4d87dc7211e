"""Shared core of the cooperative-control project: errors, scenario, models, run directory, CLI."""
