"""Plot functions. Each takes ``ax=None`` and returns the figure; none calls
``show()``. The Agg backend is selected on import: there is no screen."""

import matplotlib

matplotlib.use("Agg")

__all__: list[str] = []
