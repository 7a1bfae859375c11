"""A plug-in planner in its own process: one that exits, raises or crashes is the episode's
planning failure, never the end of the program.

`IsolatedPlugin` forks one child process per episode that builds the user's planner (the
class instantiated there, or the function itself) and answers each call: ``plan(obs)`` (a
`symgrasp.planner.protocol.Planner`, or a function of an observation) or ``(contour,
gripper, mu)`` (a contour-level planner). The planner keeps its state between the calls of
one episode, in the child. Each answer comes back through a pipe; a planner that

- raises, is a `PlannerError` naming the exception (a `SymgraspError` it raises stays what
  it is);
- calls ``sys.exit``, is a `PlannerError` naming the exit;
- kills its process (a segfault in native code, ``os._exit``, a signal), is a
  `PlannerError` naming the signal or exit status, and the child is gone.

The episode's plan phase turns a `PlannerError` into its typed failure (``planning``), so
the episode goes on to its record. The child ignores SIGINT (the parent stops it), dies
with the parent (Linux ``PR_SET_PDEATHSIG``) and is stopped when the plug-in object is
dropped (`close`). Forking is cheap here: the planner is made before the episode's scene
and renderer exist. A planner whose construction fails is a `SimError` (a bad planner, as
in-process).
"""

from __future__ import annotations

import faulthandler
import multiprocessing
import pickle
import signal
import weakref
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

from symgrasp.planner.errors import PlannerError, SymgraspError
from symgrasp.sim.errors import SimError

_STOP_S = 1.0  # a closing child gets this long before SIGKILL [s]


def die_with_parent() -> None:
    """Asks Linux to SIGKILL this process when its parent dies (a no-op elsewhere)."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGKILL))
    except (OSError, AttributeError):
        pass


def exit_text(exitcode: int | None) -> str:
    """A process exit status as text: ``signal SIGSEGV`` or ``exit status 3``."""
    if exitcode is None:
        return "unknown exit status"
    if exitcode < 0:
        try:
            return f"signal {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"signal {-exitcode}"
    return f"exit status {exitcode}"


def _first_line(err: BaseException) -> str:
    text = str(err).strip()
    name = type(err).__name__
    return f"{name}: {text.splitlines()[0]}" if text else name


def _answer(err: BaseException) -> tuple:
    """What the child sends for an exception: itself when it is a `SymgraspError` that
    pickles, else its text."""
    if isinstance(err, SystemExit):
        return ("exit", repr(err.code))
    if isinstance(err, SymgraspError):
        try:
            return ("symgrasp", pickle.dumps(err))
        except Exception:  # an error whose arguments do not pickle: its text
            pass
    return ("raised", _first_line(err))


def _serve(conn: Connection, parent_end: Connection, make: Callable[[], object]) -> None:
    """The child's loop: build the planner, then answer (method, args) requests until the
    parent closes its end."""
    parent_end.close()  # the parent's end, inherited: else no EOF when the parent closes
    faulthandler.disable()  # a crash here is reported by the parent, in one line
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()
    try:
        planner = make()
    except BaseException as err:
        conn.send(_answer(err))
        return
    conn.send(("ready",))
    while True:
        try:
            method, args = conn.recv()
        except (EOFError, OSError):
            return
        try:
            fn = getattr(planner, "plan", planner) if method == "plan" else planner
            result = fn(*args)
            if method == "plan":
                result = list(result)  # a generator is run here, in the child
            reply: tuple = ("ok", result)
        except BaseException as err:
            reply = _answer(err)
        try:
            conn.send(reply)
        except Exception as err:  # the answer does not pickle
            conn.send(("raised", f"its answer cannot be sent back ({_first_line(err)})"))
        if reply[0] == "exit":
            return


def _stop(process: multiprocessing.process.BaseProcess, conn: Connection) -> None:
    conn.close()
    process.join(_STOP_S)
    if process.is_alive():
        process.kill()
        process.join()


class IsolatedPlugin:
    """A user's planner living in a forked child process for one episode (module doc).

    Args:
        make: builds the planner in the child (instantiates the class, or returns the
            function); called once.
        name: how messages name it (the planner's spec).

    Raises:
        SimError: building the planner raised, exited or killed the child.
    """

    def __init__(self, make: Callable[[], object], name: str) -> None:
        self.name = name
        context = multiprocessing.get_context("fork")
        conn, child = context.Pipe()
        self._process = context.Process(target=_serve, args=(child, conn, make), daemon=True)
        self._process.start()
        child.close()
        self._conn = conn
        self._finalizer = weakref.finalize(self, _stop, self._process, conn)
        try:
            self._receive()
        except PlannerError as err:
            self.close()
            raise SimError(f"planner {name!r}: building it failed: {err}") from None

    def plan(self, observation: Any) -> list:
        """The planner's grasps for an observation (``plan(observation)``, or the function
        of an observation)."""
        return self._call("plan", observation)

    def __call__(self, *args: Any) -> Any:
        """A contour-level planner's answer for ``(contour, gripper, mu)``."""
        return self._call("call", *args)

    def _call(self, method: str, *args: Any) -> Any:
        if not self._process.is_alive():
            raise PlannerError(f"planner {self.name}: its process is gone")
        try:
            self._conn.send((method, args))
        except (OSError, ValueError) as err:  # the child died, or an argument will not pickle
            if isinstance(err, ValueError) or self._process.is_alive():
                raise PlannerError(f"planner {self.name}: cannot send it the request") from None
            self._receive()  # names the death
        return self._receive()

    def _receive(self) -> Any:
        try:
            reply = self._conn.recv()
        except (EOFError, OSError):
            self._process.join(_STOP_S)
            how = exit_text(self._process.exitcode)
            raise PlannerError(f"planner {self.name} killed its process ({how})") from None
        kind = reply[0]
        if kind in ("ok", "ready"):
            return reply[1] if kind == "ok" else None
        if kind == "symgrasp":
            raise pickle.loads(reply[1])
        if kind == "exit":
            raise PlannerError(f"planner {self.name} called sys.exit({reply[1]})")
        raise PlannerError(f"planner {self.name} raised {reply[1]}")

    def close(self) -> None:
        """Stops the child (also done when the object is dropped)."""
        self._finalizer()
