"""The ground floor: input checks, resource estimates, progress, whole-or-absent file writes, the version.

Nothing here imports any other part of stickslip.
"""
