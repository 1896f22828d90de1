"""Rigid-body geometry: transforms and their conventions, time-stamped tracks, the TF tree.

Imports nothing of lira but :mod:`lira_cli.errors`.
"""
