"""Periodic signal tools: low-pass filters, Savitzky–Golay, windows."""

__all__: list[str] = []
