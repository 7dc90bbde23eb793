"""Results folders of the learning runs: files, figures, animations."""

__all__: list[str] = []
