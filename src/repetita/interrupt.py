"""Ctrl-C as a request that every layer can see.

Python raises :class:`KeyboardInterrupt` at the next bytecode after a SIGINT.
Inside C code that calls back into Python (IPOPT through CasADi) that
exception is caught and printed by the C side, which then goes on: the run
continues and writes its results after the user asked it to stop.

This module records each SIGINT instead, so that:

* the command line knows a SIGINT arrived even when the exception was
  swallowed (:func:`seen`);
* a solver whose C loop calls Python regularly can ask IPOPT to stop at its
  next iteration (:func:`pending`, inside :func:`deferred`), and raise the
  interrupt once the C code has returned;
* the atomic writers of :mod:`repetita.io` refuse to replace a file once a
  SIGINT was seen, so nothing is written after a Ctrl-C whatever path the
  exception took.

A SIGINT that arrives while the main thread is inside one long C call
(CasADi's code generator takes seconds on a 40-joint chain) reaches Python's
handler only when the call returns. For the command line a watchdog thread
learns of it at once, through the wake-up file descriptor that the C-level
handler writes to, and ends the process after :data:`STUCK_S` unless a layer
has taken the interrupt by then (:func:`watch`'s ``stuck``).

Standard library only: the command line installs the handler before it
imports any numerics.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

__all__ = [
    "REPEAT_S",
    "STUCK_S",
    "deferred",
    "pending",
    "raise_if_seen",
    "seen",
    "taken",
    "unwatch",
    "watch",
]

#: Seconds between two KeyboardInterrupts of a command whose first one was
#: swallowed (by C code that catches it and goes on), until it is taken.
REPEAT_S = 0.2

#: Seconds a command may stay in C code after a Ctrl-C before the watchdog
#: ends it: the target is an exit within 1 s, and the exit itself takes a
#: few tens of milliseconds.
STUCK_S = 0.6

#: The watchdog of :func:`watch`: its thread, its pipe and the event "taken".
_WATCHDOG: dict = {}

#: The SIGINTs noted by :func:`_note` (a list: appended from the handler, no ``global``).
_SEEN: list[int] = []
#: Start marks of the open :func:`deferred` blocks (innermost last).
_MARKS: list[int] = []
#: Set by :func:`watch` (the command line) and by :func:`taken`.
_STATE = {"command": False, "taken": False}


def _note(signum, frame):
    """SIGINT handler: record it; raise at once unless C code will poll for it."""
    _SEEN.append(signum)
    if _STATE["command"] and hasattr(signal, "setitimer") and len(_SEEN) == 1:
        # A command must end after a Ctrl-C even when C code swallows the
        # exception (a CasADi integrator catches it and goes on): it is raised
        # again every REPEAT_S until a layer takes it (taken()).
        signal.signal(signal.SIGALRM, _again)
        signal.setitimer(signal.ITIMER_REAL, REPEAT_S, REPEAT_S)
    if not _MARKS:
        raise KeyboardInterrupt


def _again(signum, frame):
    """SIGALRM after a Ctrl-C: the interrupt again, unless taken or polled for."""
    if _SEEN and not _MARKS and not _STATE["taken"]:
        raise KeyboardInterrupt


def taken() -> None:
    """The interrupt reached a layer that ends the command: stop raising it again.

    Called where a :class:`KeyboardInterrupt` is handled for good (a results
    folder recording the interrupt, the command line's exit), so that the
    clean-up after it runs undisturbed.
    """
    _STATE["taken"] = True
    if "taken" in _WATCHDOG:
        _WATCHDOG["taken"].set()
    if hasattr(signal, "setitimer"):
        try:
            signal.setitimer(signal.ITIMER_REAL, 0)
        except ValueError:
            pass  # not the main thread: no timer was set from it


def _install() -> bool:
    """Install :func:`_note` in place of Python's default SIGINT handler; True if done."""
    try:
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.signal(signal.SIGINT, _note)
            return True
    except ValueError:
        pass  # not the main thread: signals are delivered to the main thread only
    return False


def watch(stuck: Callable[[], None] | None = None) -> None:
    """Record every SIGINT of this process from now on (the command line calls it first).

    A SIGINT then still raises :class:`KeyboardInterrupt` at once, as Python's
    own handler does, except inside :func:`deferred`. A SIGINT that the user
    set to be ignored (a background job of a non-interactive shell) stays
    ignored.

    Parameters
    ----------
    stuck : callable, optional
        Called from a watchdog thread when a SIGINT has not been taken
        (:func:`taken`) within :data:`STUCK_S`: the main thread is inside C
        code that does not return. It is expected to end the process
        (``os._exit``). Default: no watchdog (a caller that goes on).
    """
    _STATE["command"] = True
    if _install() and stuck is not None:
        _start_watchdog(stuck)


def _start_watchdog(stuck: Callable[[], None]) -> None:
    """The thread that learns of a SIGINT from the C-level handler's wake-up byte."""
    read_fd, write_fd = os.pipe()
    os.set_blocking(write_fd, False)  # the C handler must never block on it
    try:
        signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
    except (ValueError, OSError):
        os.close(read_fd)
        os.close(write_fd)
        return  # not the main thread, or no wake-up fd here: no watchdog
    taken_event = threading.Event()

    def run():
        while True:
            try:
                data = os.read(read_fd, 64)
            except OSError:
                return
            if not data or _WATCHDOG.get("stop"):
                return
            # The byte is the signal's number; SIGALRM of REPEAT_S writes too.
            if signal.SIGINT in data and not taken_event.wait(STUCK_S):
                if not _WATCHDOG.get("stop"):
                    stuck()
                return

    thread = threading.Thread(target=run, name="repetita-interrupt", daemon=True)
    _WATCHDOG.update(thread=thread, fds=(read_fd, write_fd), taken=taken_event, stop=False)
    thread.start()


def _stop_watchdog() -> None:
    if "fds" not in _WATCHDOG:
        return
    _WATCHDOG["stop"] = True
    _WATCHDOG["taken"].set()
    read_fd, write_fd = _WATCHDOG["fds"]
    try:
        signal.set_wakeup_fd(-1)
    except ValueError:
        pass  # not the main thread
    try:
        os.write(write_fd, b"\0")  # wakes the thread, which sees "stop"
    except OSError:
        pass
    _WATCHDOG["thread"].join(timeout=1.0)
    for fd in (read_fd, write_fd):
        os.close(fd)
    _WATCHDOG.clear()


def unwatch() -> None:
    """Undo :func:`watch` for a caller that goes on (``main(argv)`` called from Python).

    Python's own SIGINT handler is back, the recorded SIGINTs are forgotten and
    no repeated interrupt is pending.
    """
    taken()
    _stop_watchdog()
    _STATE.update(command=False, taken=False)
    _SEEN.clear()
    try:
        if signal.getsignal(signal.SIGINT) is _note:
            signal.signal(signal.SIGINT, signal.default_int_handler)
    except ValueError:
        pass  # not the main thread: watch() installed nothing


def seen() -> bool:
    """True once a SIGINT was recorded by :func:`watch`'s handler (the process is ending)."""
    return bool(_SEEN)


def raise_if_seen() -> None:
    """Raise :class:`KeyboardInterrupt` if a SIGINT was recorded.

    For the last step before a result is written: an interrupt that C code
    swallowed must not let the run write as if it had finished.

    Raises
    ------
    KeyboardInterrupt
    """
    if _SEEN:
        raise KeyboardInterrupt


def pending() -> bool:
    """True when a SIGINT arrived since the innermost :func:`deferred` block began.

    Returns
    -------
    bool
        Always False outside a :func:`deferred` block.
    """
    return bool(_MARKS) and len(_SEEN) > _MARKS[-1]


@contextmanager
def deferred() -> Iterator[None]:
    """Run C code that polls :func:`pending` with SIGINT recorded, not raised.

    Inside the block a SIGINT only sets :func:`pending`; the C code's Python
    callback reads it and asks the C loop to stop (IPOPT's intermediate
    callback returns false). When the block ends after a SIGINT,
    :class:`KeyboardInterrupt` is raised, so the caller never takes the
    stopped solve for a result.

    Outside the command line (a library user, a notebook) the handler is
    installed for the block only, and the block's SIGINTs are forgotten once
    raised, so the next call starts afresh.

    Raises
    ------
    KeyboardInterrupt
        On leaving the block, when a SIGINT arrived inside it.
    """
    installed = _install()
    _MARKS.append(len(_SEEN))
    try:
        yield
    except Exception as exc:
        # A SIGINT that reached the C code's callback surfaces as its error.
        if pending():
            raise KeyboardInterrupt from exc
        raise
    finally:
        start = _MARKS.pop()
        arrived = len(_SEEN) > start
        if installed:
            signal.signal(signal.SIGINT, signal.default_int_handler)
            del _SEEN[start:]
    if arrived:
        raise KeyboardInterrupt
