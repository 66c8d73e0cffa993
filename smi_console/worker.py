"""One thread lifecycle for every loop that runs until told to stop.

The live control loop, the console's adapter around it, the idle stand-in and the 3D
view's publisher each run a function on a daemon thread until :meth:`Worker.stop`; this
is the one start/stop they share.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

JOIN_S = 5.0  # how long stop() waits for the thread to end


class Worker:
    """Runs ``target(stop)`` on a named daemon thread until :meth:`stop` sets ``stop``.

    ``start`` and ``stop`` may be called repeatedly (a started worker is not started
    twice; a stopped one can be started again). ``target`` should return soon after its
    event is set: wait on it (``stop.wait(dt)``) rather than sleeping.

    Args:
        name: the thread's name (shown by ``py-spy``, ``top -H`` and the benches).
        target: the function to run; it gets the worker's stop event.
        join_s: how long :meth:`stop` waits for the thread to end.
    """

    def __init__(
        self, name: str, target: Callable[[threading.Event], None], join_s: float = JOIN_S
    ) -> None:
        self.name = name
        self.target = target
        self.join_s = join_s
        self.stop_event = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def running(self) -> bool:
        """Whether the thread is alive."""
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> None:
        """Start the thread (nothing happens if it is already running)."""
        if self.running:
            return
        self.stop_event.clear()
        self._thread = threading.Thread(
            target=self.target, args=(self.stop_event,), name=self.name, daemon=True
        )
        self._thread.start()

    def stop(self) -> None:
        """Ask the thread to end and wait for it (up to ``join_s``; not from itself)."""
        self.stop_event.set()
        thread = self._thread
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=self.join_s)
        self._thread = None
