"""Repetitive control: the seed law, the model law, the runner, the result."""

__all__: list[str] = []
