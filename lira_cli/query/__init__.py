"""Resolving a task in a new scene: scenes, grouping, answers, and the session state machine."""
