"""Ctrl-C that cannot be lost. Python raises KeyboardInterrupt wherever the main thread happens to
be, and some places swallow it: a library's `except BaseException` around an optional import
(trimesh's), or an object's `__del__` ("Exception ignored in ..."). Then the run went on and
wrote its outputs. So the CLI records every SIGINT (`install`), and every output checks the
record before it lands (`check`, called by outputs.write_atomic and the video's commits).

A record is not enough where the run goes on for minutes before its next output (a sweep whose
Ctrl-C an optional import swallowed). So a SIGINT also starts a watchdog that raises it again in
the main thread every REPEAT_S until the command says it has it (`handled`): a Ctrl-C at any
moment ends the run within about a second."""

from __future__ import annotations

import _thread
import contextlib
import signal
import threading

REPEAT_S = 1.0  # how long a swallowed Ctrl-C may go unnoticed
_seen = False
_handled = False  # the command caught its KeyboardInterrupt: no more repeats
_kept = 0  # inside keep_on_interrupt(): outputs that are written after a Ctrl-C on purpose
_watchdog: threading.Thread | None = None
_done = threading.Event()  # set by handled(): the watchdog ends at once


def _on_sigint(signum, frame):
    global _seen
    _seen = True
    if not _handled:
        _start_watchdog()
    raise KeyboardInterrupt


def _repeat() -> None:
    while True:
        _done.wait(REPEAT_S)
        if _handled or not _seen:
            return
        if not _kept:  # an output kept on purpose (the viewer's recordings) finishes first
            _thread.interrupt_main(signal.SIGINT)


def _start_watchdog() -> None:
    global _watchdog
    if _watchdog is None or not _watchdog.is_alive():
        _watchdog = threading.Thread(target=_repeat, name="fovray-interrupt", daemon=True)
        _watchdog.start()


def handled() -> None:
    """The command has the KeyboardInterrupt in hand (it is cleaning up and saying so): the
    watchdog stops repeating it, and has stopped when this returns, so no repeat lands later in
    whatever the process does next (another command, in a test run or a notebook)."""
    global _handled
    _handled = True
    _done.set()
    w = _watchdog
    if w is not None and w is not threading.current_thread():
        w.join(timeout=4 * REPEAT_S)


def forget() -> None:
    """Start afresh: the watchdog stopped and no Ctrl-C on record, the SIGINT handler left as it is.
    A record outlives `handled` on purpose (the interrupted command writes nothing more), so a
    process that runs something else afterwards (the next test, a notebook's next cell) forgets it
    first, or that run's outputs would be refused for an old Ctrl-C."""
    global _seen, _handled
    handled()
    _seen = _handled = False
    _done.clear()


def install() -> None:
    """Record SIGINT as well as raising it (the CLI, once, from the main thread). A watchdog or a
    record left from an earlier command in this process is forgotten first."""
    forget()
    # a process started with SIGINT ignored (a background job, nohup) keeps ignoring it
    if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, _on_sigint)


def check() -> None:
    """KeyboardInterrupt if a Ctrl-C came and was swallowed on the way: no output after it."""
    if _seen and not _kept:
        raise KeyboardInterrupt


@contextlib.contextmanager
def keep_on_interrupt():
    """Outputs written after a Ctrl-C on purpose (the viewer's recordings: what the user did is
    kept): check() lets them through."""
    global _kept
    _kept += 1
    try:
        yield
    finally:
        _kept -= 1


@contextlib.contextmanager
def held():
    """SIGINT held back for the block and raised, as KeyboardInterrupt, when it ends: blocked for
    the main thread while native start-up code runs (scipy's under trimesh, torch's), and
    recorded rather than raised where it still reaches Python (through a thread numpy already
    started) inside an import that would swallow it."""
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        yield
        return
    got = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: got.append(signum))
    mask = hasattr(signal, "pthread_sigmask")
    if mask:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        if mask:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # a pending one lands in `got`
        signal.signal(signal.SIGINT, old)
    if got:
        if old is _on_sigint:
            _on_sigint(signal.SIGINT, None)
        raise KeyboardInterrupt
