"""The report's modules imported while a DDS walk runs (``biped walk`` waits then): drawing
figures starts with importing matplotlib, rendering with MuJoCo's renderer and the video
writer, together a few seconds of CPU here (AMD EPYC VM) that ``make walk`` would otherwise
spend after the walk. In a thread of the lowest priority, so the nodes and the recorder
sharing the CPUs go first; the report imports what it needs itself, so a warm-up that has
not finished (or failed) changes nothing but the time."""
from __future__ import annotations

import importlib
import os
import threading

MODULES = ('biped_cli.report.report_cmd', 'biped_cli.report.figures',
           'biped_cli.report.render')


def _import_all() -> None:
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 19)
    except (AttributeError, OSError):       # not Linux: the import at normal priority
        pass
    for name in MODULES:
        try:
            importlib.import_module(name)
        except Exception:                   # the report will import it, and say why
            return


class Warmup:
    """:meth:`start` once (the walk is under way), from any number of calls; :meth:`join`
    before the report (it forks its video's process: no thread may be inside an import
    then)."""

    def __init__(self, enabled: bool) -> None:
        self._enabled = enabled
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        if self._enabled and self._thread is None:
            self._thread = threading.Thread(target=_import_all, name='report-warmup',
                                            daemon=True)
            self._thread.start()

    def join(self) -> None:
        if self._thread is not None:
            self._thread.join()
