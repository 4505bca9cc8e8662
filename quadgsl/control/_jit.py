"""The control loop's compiler: numba's ``njit``, its machine code cached on disk.

The controller's hot path (:func:`quadgsl.control.controller.control_step` and the scalar layer
functions it calls: the swing profile, the tilt matrix, the body PID, the leg IK) is written once,
in the numba subset of Python, and compiled on first use (a few seconds, then loaded from the
``__pycache__`` cache). ``NUMBA_DISABLE_JIT=1`` runs the very same source as plain Python (slower;
for debugging). Each decorated function keeps its Python original as ``.py_func``.
"""

from __future__ import annotations

from numba import njit

__all__ = ["jit"]

#: ``@jit``: nopython mode, cached; no fastmath, so results equal the Python source's bit for bit.
jit = njit(cache=True, nogil=True)
