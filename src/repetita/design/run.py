"""Design a task's cycle: optimise it (spectral radius, or robust) and certify it
when the task has an uncertainty. The results folder is :mod:`repetita.writers.design`'s.
"""

from __future__ import annotations

from dataclasses import replace

from repetita.design.optimize import DesignResult, Progress, optimize_cycle
from repetita.design.task import Task

__all__ = ["certify_design", "design"]


def certify_design(result: DesignResult, *, run_audit: bool = False) -> DesignResult:
    """Add the certified ε_x (``repetita.robust``, optimised method) to a design.

    Without an uncertainty in the task the result is returned unchanged.

    Parameters
    ----------
    result : DesignResult
        A design whose ``task.uncertainty`` names the uncertain parameters.
    run_audit : bool
        Also run the Floquet audit of the certificate (slower).

    Returns
    -------
    DesignResult
        With ``eps_x`` and ``certificate`` (a :class:`~repetita.robust.RobustnessResult`).
    """
    task = result.task
    if task.uncertainty is None:
        return result
    from repetita.robust import certify

    rob = certify(result.cycle, task.uncertainty, "optimized", run_audit=run_audit)
    return replace(result, eps_x=float(rob.eps_x), certificate=rob)


def design(task: Task, progress: Progress | None = None, **overrides) -> DesignResult:
    """Optimise the task's cycle with its objective and certify it.

    ``overrides`` go to :func:`~repetita.design.optimize.optimize_cycle`
    (``parametrization``, ``starts``, ``seed``). With ``objective = "robust"`` the
    ρ-optimal cycle is designed first and then made robust
    (:func:`repetita.design.robust.robust_design`).

    Parameters
    ----------
    task : Task
        For example :func:`repetita.design.task.default_task` (seed 000).
    progress : callable, optional
        Receives an :class:`~repetita.design.optimize.IterationReport` per IPOPT iteration.
    **overrides
        ``parametrization``, ``starts``, ``seed`` or ``dt`` of
        :func:`~repetita.design.optimize.optimize_cycle`; an unknown keyword
        raises :class:`TypeError`.

    Returns
    -------
    DesignResult
        Certified (``eps_x``) when the task has an uncertainty and the design
        succeeded.
    """
    result = optimize_cycle(task, progress=progress, **overrides)
    if task.design.objective == "robust":
        from repetita.design.robust import robust_design

        result = robust_design(task, start=result, progress=progress)
        return result
    if not result.success:
        return result
    # elapsed_s stays the optimisation time; certify_design keeps it as it is.
    return certify_design(result)
