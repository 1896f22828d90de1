"""``lira topics``' room: what a recording holds and the role lira would give each topic.

It reads like learning does (``demo``'s inventory and roles) but keeps going
where learning would stop, so that the user sees why a role was not found.
"""

from .describe import FrameRow, Survey, TopicRow, survey, survey_each

__all__ = ["FrameRow", "Survey", "TopicRow", "survey", "survey_each"]
