"""Iterative learning control: laws, filters and their design, the runner, the result."""

__all__: list[str] = []
