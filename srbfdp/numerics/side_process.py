"""A second Python process that runs calls for this one: the second core for independent work.

Two users: ``analyze`` draws its figures there (:mod:`srbfdp.report.plot_worker`: matplotlib is
imported and the figures drawn while the main process reads, analyses and writes), and
``predict --replay`` analyses the cut-offs' data there (all but the first) while the main process fits and
forecasts (about 0.3 s a cut-off on a 12 s firing). It is a plain child (``python -m
srbfdp.numerics.side_process``) that reads ``(function, args, kwargs)`` pickles on its stdin and
writes ``("ok", result)`` or ``("error", text)`` on its stdout, in order: not
:mod:`multiprocessing`, whose spawned children import the caller's ``__main__`` again and
would run an unguarded script twice.

Whatever goes wrong (it could not start, died, a call raised or did not pickle), the waiting
side gets ``None`` and does the work itself: the results never depend on the side process, only
the time does.
"""

from __future__ import annotations

import os
import pickle
import queue
import threading
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["SideProcess", "main", "on_second_core", "worth_a_side_process"]


def worth_a_side_process() -> bool:
    """A side process pays off only with a second core to run it on."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not on Linux
        cores = os.cpu_count() or 1
    return cores > 1


def on_second_core(wanted: bool, make: Callable[[], Any]):
    """``make()`` (a side process, or something built on one) when wanted and a second core runs
    it, else a context that yields None: the caller then does the work itself."""
    from contextlib import nullcontext

    return make() if wanted and worth_a_side_process() else nullcontext()


def main() -> None:
    """The side process: import the modules named on the command line (its warm-up), then run
    each call read from stdin and write back its result, until stdin ends."""
    import importlib
    import signal
    import sys

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group: the parent decides
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "wb")
    sys.stdout = sys.stderr  # nothing printed by a call can corrupt the answers
    for name in sys.argv[1:]:
        try:
            importlib.import_module(name)
        except Exception:  # the call that needs it fails, and the parent does it itself
            pass
    requests = sys.stdin.buffer
    while True:
        try:
            fn, args, kwargs = pickle.load(requests)
        except (EOFError, OSError):  # the parent is done (or gone)
            return
        except Exception as exc:  # a call whose pickle does not load here: say so, go on
            answer: tuple[str, Any] = ("error", f"{type(exc).__name__}: {exc}")
        else:
            try:
                answer = ("ok", fn(*args, **kwargs))
            except Exception as exc:
                answer = ("error", f"{type(exc).__name__}: {exc}")
        try:
            pickle.dump(answer, answers, protocol=pickle.HIGHEST_PROTOCOL)
            answers.flush()
        except Exception:  # an answer that does not pickle: the parent reads an error
            try:
                pickle.dump(("error", "the result did not pickle"), answers, protocol=pickle.HIGHEST_PROTOCOL)
                answers.flush()
            except OSError:
                return


def _writer(pipe, requests: queue.Queue[bytes | None]) -> None:
    """Write the requests in the order they were queued (one thread: two would race for the pipe
    and could swap two requests); ``None`` ends it. A child that died shows as an EOF when its
    answer is read."""
    while True:
        data = requests.get()
        if data is None:
            return
        try:
            pipe.write(data)
            pipe.flush()
        except (OSError, ValueError):
            return


class SideProcess:
    """A child Python running the calls :meth:`submit` sends it, one after the other.

    Use as a context manager; ``preload`` names modules it imports while this process does
    other work. ``close`` ends it whatever state it is in.
    """

    def __init__(self, preload: Sequence[str] = ()) -> None:
        self.preload = tuple(preload)
        self._proc = None
        self._lock = threading.Lock()  # answers come back in the order the calls were sent
        self._requests: queue.Queue[bytes | None] = queue.Queue()
        self._sent = 0
        self._next_answer = 0
        self.ran = 0  # calls the side process answered with a result

    def __enter__(self) -> SideProcess:
        import subprocess
        import sys
        from pathlib import Path

        package_root = str(Path(__file__).resolve().parents[2])  # the child imports this srbfdp
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH")) if p)
        try:
            self._proc = subprocess.Popen([sys.executable, "-m", "srbfdp.numerics.side_process", *self.preload],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env, close_fds=True)
        except OSError:
            self._proc = None
            return self
        # a pipe holds 64 kB and the child reads a request only when done with the one before:
        # the requests go out from a thread, so that submitting never blocks the caller
        threading.Thread(target=_writer, args=(self._proc.stdin, self._requests), daemon=True).start()
        return self

    def submit(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Callable[[], Any | None]:
        """Send ``fn(*args, **kwargs)``; the callable returned waits for its result (``None`` when the
        side process could not run it). Results must be waited for in the order of submission."""
        if self._proc is None:
            return lambda: None
        try:
            data = pickle.dumps((fn, args, kwargs), protocol=pickle.HIGHEST_PROTOCOL)
        except Exception:  # does not pickle: the caller runs it
            return lambda: None
        self._requests.put(data)
        index = self._sent
        self._sent += 1

        def wait() -> Any | None:
            with self._lock:
                if self._proc is None or index != self._next_answer:
                    return None  # gone, or waited for out of order
                try:
                    status, payload = pickle.load(self._proc.stdout)
                except Exception:  # died or was killed
                    self._close_locked()
                    return None
                self._next_answer += 1
                if status != "ok":
                    return None
                self.ran += 1
                return payload

        return wait

    def _close_locked(self) -> None:
        proc, self._proc = self._proc, None
        if proc is None:
            return
        self._requests.put(None)
        for pipe in (proc.stdin, proc.stdout):
            try:
                pipe.close()
            except OSError:
                pass
        proc.kill()  # nothing to flush: not worth waiting out its interpreter's teardown
        proc.wait()

    def close(self) -> None:
        with self._lock:
            self._close_locked()

    def __exit__(self, *exc: Any) -> None:
        self.close()


if __name__ == "__main__":
    main()
