"""The error of the bag tools."""

from __future__ import annotations


class BagError(Exception):
    """A bag that cannot be written or read; the message is one line naming the path."""
