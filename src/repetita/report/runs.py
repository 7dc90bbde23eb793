"""What a result file says, in one shape whatever command or demo wrote it.

The demos write pipeline summaries of different layouts (the SCARA demo keys
its learning runs by law, the Panda and payload demos keep one run flat; the
Panda names its certificates' audits at the top level), and the single
commands write their own JSON. The tables, the comparisons with the seeds and
the sentences of a page all read these files through the functions here, so
that they cannot disagree about what a file holds.
"""

from __future__ import annotations

from dataclasses import dataclass

from repetita.labels import multiplier_labels
from repetita.report.values import is_number, lookup

__all__ = [
    "ARM_LABELS",
    "SEED_ARMS",
    "Certificate",
    "LearningRun",
    "arm_label",
    "arm_of",
    "certificates",
    "has_key",
    "input_unit",
    "learning_runs",
    "multiplier_labels",
    "seed_task_ran",
]

#: The arms of the seeds (``Arm.params.name``): only their results have published figures.
SEED_ARMS = ("scara", "deluca3r")
#: The seed-000 task (``data/seed_task.toml``): period, s, and input bound, V.
SEED000_PERIOD = 3.2
SEED000_BOUND = 5.0


#: How a page names the arms it knows; any other arm by its own name.
ARM_LABELS = {
    "scara": "SCARA of seed 000 (preset scara, Table 1 data)",
    "deluca3r": "planar 3R arm of seed 002 (preset deluca3r, data 28)",
    "panda": "Franka Panda (example-robot-data, with the springs of data/robots/panda.toml)",
}


def arm_label(obj, default: str = "SCARA of seed 000 (preset scara, Table 1 data)") -> str:
    """The arm of a result in words (:data:`ARM_LABELS`), ``default`` when it names none.

    Parameters
    ----------
    obj : dict or str
        A parsed JSON file, or an arm's name.
    default : str
        For results that name no arm (those of the seed-000 commands).

    Returns
    -------
    str
    """
    name = obj if isinstance(obj, str) else arm_of(obj)
    if name is None:
        return default
    return ARM_LABELS.get(name, f"arm {name}")


def arm_of(obj) -> str | None:
    """The arm a result names (``arm``, its design's, or ``model``), None if it names none.

    Parameters
    ----------
    obj : dict
        A parsed JSON file.

    Returns
    -------
    str or None
    """
    if not isinstance(obj, dict):
        return None
    # ``model`` is the arm's name in ``learn ilc``'s result.json (a task's is a table).
    for path in ("arm", "design.arm", "model"):
        value = lookup(obj, path)
        if isinstance(value, str):
            return value
    return None


def input_unit(obj) -> str:
    """The unit of a design's input: the file's ``input_unit``, else by its arm.

    Results written before ``input_unit`` was recorded name only the arm; of
    those, only the seed-000 SCARA is voltage-driven.

    Parameters
    ----------
    obj : dict
        A design's JSON (``cycle.json``) or a summary holding one under ``design``.

    Returns
    -------
    str
        ``"V"`` or ``"Nm"``.
    """
    for path in ("input_unit", "design.input_unit"):
        value = lookup(obj, path)
        if isinstance(value, str):
            return value
    return "V" if arm_of(obj) in (None, "scara") else "Nm"


def seed_task_ran(obj) -> bool:
    """Whether a result is of a seed's arm on that seed's task (its figures then apply).

    A result that names no arm is from before arms were recorded, which ran
    only the seeds' arms. The seed-000 task is recognised by its period and
    input bound when the file records them; a payload picked and placed is
    another task.

    Parameters
    ----------
    obj : dict

    Returns
    -------
    bool
    """
    if not isinstance(obj, dict):
        return False
    arm = arm_of(obj)
    if arm is not None and arm not in SEED_ARMS:
        return False
    if "payload" in obj or "hybrid" in obj:
        return False
    design = obj.get("design") if isinstance(obj.get("design"), dict) else obj
    period, bound = design.get("period"), design.get("input_bound")
    if arm in (None, "scara") and is_number(period) and abs(period - SEED000_PERIOD) > 1e-9:
        return False
    if isinstance(bound, list) and any(b != SEED000_BOUND for b in bound):
        return False
    return True


@dataclass(frozen=True)
class Certificate:
    """One certificate with its audit, as a summary or a certificate file records it.

    Attributes
    ----------
    method : str
    eps_x : float or None
        Certified fraction of the uncertainty box.
    eps_unstable : float or None
        The audit's smallest unstable ε (None: none found, or no audit).
    audited : bool
    sound : bool or None
    parameters : tuple of dict
        ``name``, ``bound``, ``certified`` of each uncertain parameter.
    path : str
        Key path of the certificate in its file (``""`` for a file of its own).
    found_by : str
        How the audit found its unstable system, when it says.
    audited_in_audit : bool
        Whether the audit's figures are under ``audit`` (else at the certificate's top
        level, as the Panda demo's summary has them).
    """

    method: str
    eps_x: float | None
    eps_unstable: float | None
    audited: bool
    sound: bool | None
    parameters: tuple
    path: str
    found_by: str = ""

    audited_in_audit: bool = True

    def key(self, name: str) -> str:
        """The key path of a field of this certificate in its file.

        Parameters
        ----------
        name : str
            The field's key in the certificate (``"eps_x"``).

        Returns
        -------
        str
        """
        return f"{self.path}.{name}" if self.path else name

    @property
    def unstable_key(self) -> str:
        """The key path of the audit's smallest unstable ε in the file."""
        return self.key("audit.eps_unstable") if self.audited_in_audit else self.key("eps_unstable")


def _certificate(method: str, r: dict, path: str) -> Certificate:
    audit = r.get("audit") if isinstance(r.get("audit"), dict) else None
    eu = audit.get("eps_unstable") if audit else r.get("eps_unstable")
    params = tuple(p for p in r.get("parameters") or [] if isinstance(p, dict))
    return Certificate(
        method=str(method),
        eps_x=r.get("eps_x") if is_number(r.get("eps_x")) else None,
        eps_unstable=eu if is_number(eu) else None,
        audited=audit is not None or "eps_unstable" in r,
        sound=r.get("sound") if isinstance(r.get("sound"), bool) else None,
        parameters=params,
        path=path,
        found_by=str((audit or {}).get("found_by") or ""),
        audited_in_audit=audit is not None,
    )


def certificates(obj) -> list[Certificate]:
    """The certificates of a result file: its own, or those of a summary's ``robustness``.

    Parameters
    ----------
    obj : dict

    Returns
    -------
    list of Certificate
    """
    if not isinstance(obj, dict):
        return []
    if "eps_x" in obj and "method" in obj:
        return [_certificate(obj["method"], obj, "")]
    rob = obj.get("robustness")
    if not isinstance(rob, dict):
        return []
    if "eps_x" in rob:  # a design's single certificate
        return [_certificate(rob.get("method", "optimized"), rob, "robustness")]
    return [
        _certificate(m, r, f"robustness.{m}")
        for m, r in rob.items()
        if isinstance(r, dict) and "eps_x" in r
    ]


@dataclass(frozen=True)
class LearningRun:
    """One repetitive-control run, as a summary or ``history.json`` records it.

    Attributes
    ----------
    law : str
    path : str
        Key path of the run in its file (``""`` for ``history.json``).
    errors : dict of int to (str, str)
        Learning cycle (1-based) → key paths of the pick and place error, m.
    cycles : int or None
        Learning cycles run, when recorded.
    first_within : str or None
        Key of the first cycle within 1 mm.
    recover, predicted, radius, radius_cycles, steady_pick, steady_place, model : str or None
        Key paths of the open-loop figures, None where the file has none.
    """

    law: str
    path: str
    errors: dict
    cycles: int | None
    first_within: str | None
    recover: str | None
    predicted: str | None
    radius: str | None
    radius_cycles: str | None
    steady_pick: str | None
    steady_place: str | None
    model: str | None


def has_key(obj, path: str) -> bool:
    """Whether a dotted key path exists in parsed JSON (its value may be null).

    Parameters
    ----------
    obj : dict or list
        Parsed JSON.
    path : str
        Dotted key path (integers index lists).

    Returns
    -------
    bool
    """
    *head, last = path.split(".")
    parent = lookup(obj, ".".join(head)) if head else obj
    if isinstance(parent, dict):
        return last in parent
    return isinstance(parent, list) and last.isdigit() and int(last) < len(parent)


def _present(obj, base: str, *names) -> str | None:
    for name in names:
        path = f"{base}.{name}" if base else name
        if has_key(obj, path):
            return path
    return None


#: Keys of the open-loop figures: in a demo summary's run, and under ``history.json``'s
#: ``open_loop``.
_SUMMARY_KEYS = {
    "first_within": "first_cycle_within_1mm",
    "recover": "open_loop_cycles_to_recover",
    "predicted": "open_loop_predicted_cycles_to_recover",
    "radius": "recovery_radius_m",
    "radius_cycles": "recovery_radius_cycles",
    "steady_pick": "steady_pick_error_m",
    "steady_place": "steady_place_error_m",
    "model": "prediction_model",
}
_HISTORY_KEYS = {
    "first_within": "first_cycle_within_1mm",
    "recover": "cycles_to_recover",
    "predicted": "predicted_cycles_to_recover",
    "radius": "recovery_radius.radius_m",
    "radius_cycles": "recovery_radius.cycles",
    "steady_pick": "steady_pick_error_m",
    "steady_place": "steady_place_error_m",
    "model": "prediction_model",
}


def _run(obj, law, path, errors, cycles, base, keys) -> LearningRun:
    found = {field: _present(obj, base, key) for field, key in keys.items()}
    return LearningRun(law=law, path=path, errors=errors, cycles=cycles, **found)


def _summary_run(obj: dict, law: str, base: str) -> LearningRun:
    r = lookup(obj, base)
    errors = {}
    for k in (10, 40):
        if f"pick_error_m_cycle{k}" in r:
            errors[k] = (f"{base}.pick_error_m_cycle{k}", f"{base}.place_error_m_cycle{k}")
    cycles = int(r["cycles"]) if is_number(r.get("cycles")) else None
    if "pick_error_m_last" in r and cycles:
        errors[cycles] = (f"{base}.pick_error_m_last", f"{base}.place_error_m_last")
    return _run(obj, law, base, errors, cycles, base, _SUMMARY_KEYS)


def learning_runs(obj) -> list[LearningRun]:
    """The repetitive-control runs of a result file (``history.json`` or a demo summary).

    Parameters
    ----------
    obj : dict

    Returns
    -------
    list of LearningRun
    """
    if not isinstance(obj, dict):
        return []
    if "pick_error_m" in obj and "law" in obj:
        n = len(obj.get("pick_error_m") or [])
        errors = {
            k + 1: (f"pick_error_m.{k}", f"place_error_m.{k}")
            for k in sorted({0, 9, 19, 39, n - 1} & set(range(n)))
        }
        return [_run(obj, str(obj["law"]), "", errors, n, "open_loop", _HISTORY_KEYS)]
    learning = obj.get("learning")
    if not isinstance(learning, dict):
        return []
    if isinstance(learning.get("law"), str):  # one run, flat (the Panda demo)
        return [_summary_run(obj, learning["law"], "learning")]
    return [
        _summary_run(obj, str(law), f"learning.{law}")
        for law, r in learning.items()
        if isinstance(r, dict)
    ]
