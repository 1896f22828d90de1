"""Recordings on disk: one adapter per container format, chosen by content.

``base`` is what every adapter gives (the :class:`Recording` protocol,
topic statistics, the read report and damage handling); ``registry``
recognises a file and picks its adapter; ``codecs`` holds every
decompression; ``typesys`` decodes messages with the recording's own
definitions, and ``columns`` reads the fields of a whole block of them at once
with numpy; ``mcap``, ``rosbag1`` and ``rosbag2`` are the adapters, the
only modules that import the container libraries.
"""

from .base import Block, Codec, Decoding, Message, ReadReport, Recording, TopicStats
from .registry import FORMATS, open_recording

__all__ = [
    "FORMATS",
    "Block",
    "Codec",
    "Decoding",
    "Message",
    "ReadReport",
    "Recording",
    "TopicStats",
    "open_recording",
]
