"""What is computed from runs: the named studies (grids of scenario variants), the numeric gains
study, and ``coop report``.
"""
