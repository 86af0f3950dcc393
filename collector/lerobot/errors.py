"""`ExportError`: why an export cannot be made, in one line naming the file or the filter."""

from __future__ import annotations


class ExportError(ValueError):
    """An export refused before or while writing; nothing is left in the output."""
