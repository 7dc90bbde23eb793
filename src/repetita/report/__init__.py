"""One page to open per results folder: ``report.html``.

:func:`write_report` builds the page of a folder from the files the command
wrote (JSON, CSV-derived JSON summaries, PNG/SVG figures, ``manifest.json``
and ``animation.html``) without recomputing anything. :mod:`.animate` makes
the animations of the arm, :mod:`.captions` says what each figure shows,
:mod:`.compare` where and why a run differs from the seeds, and
:mod:`.notebook` the ``_repr_html_`` of the result objects.
"""

from repetita.report.build import build_report, write_report, write_reports

__all__ = ["build_report", "write_report", "write_reports"]
