"""Cut missions into (window, horizon) samples for the twin; the future-controls rules live here."""
from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

__all__ = ["FUTURE_CONTROLS", "future_controls", "windows", "window_index"]

FUTURE_CONTROLS = ("causal", "recorded", "plan")   # plan: the vessel's pilot on the forecast (oddit.twin.plan)


def future_controls(U: np.ndarray, idx: np.ndarray, H: int, mode: str) -> np.ndarray:
    """Controls fed to the predictor for t+1..t+H, shape (n, H, n_u).

    causal   : the last control u_t held over the horizon (only what is known at t).
    recorded : the logged u_{t+1..t+H}; past the mission's end the last logged control is held.
    (plan needs the forecast itself; ``DigitalTwin`` computes it with ``oddit.twin.plan``.)
    """
    if mode not in ("causal", "recorded"):
        raise ValueError(f"future_controls computes the causal and recorded controls; got {mode!r}")
    if mode == "causal":
        return np.repeat(U[idx][:, None, :], H, axis=1)
    pad = np.concatenate([U, np.repeat(U[-1:], H, axis=0)])
    fut = sliding_window_view(pad, H, axis=0).transpose(0, 2, 1)   # (T, H, n_u), row i = pad[i:i+H]
    return fut[idx + 1]


def window_index(T: int, W: int, H: int, stride: int = 1, with_targets: bool = False) -> np.ndarray:
    """Rows t of a mission of T samples that have a full window (and, with targets, t + H inside)."""
    last = T - 1 - (H if with_targets else 0)
    return np.arange(W - 1, last + 1, stride)


def windows(Y: np.ndarray, U: np.ndarray, W: int, H: int, mode: str, stride: int = 1,
            with_targets: bool = False, idx: np.ndarray | None = None):
    """Samples of one mission (rows already sorted by t, normalised).

    Returns idx (n,) of the present sample t, y_win (n, W, Y), u_win (n, W, U),
    u_fut (n, H, U) and, with targets, y_fut (n, H, Y) (then only t + H inside the mission).
    ``idx``: only these present samples (a slice of ``window_index``), for scoring in chunks.
    """
    if idx is None:
        idx = window_index(len(Y), W, H, stride, with_targets)
    if idx.size == 0:
        empty = np.zeros((0,))
        return (idx, empty, empty, empty) + ((empty,) if with_targets else ())
    yw = sliding_window_view(Y, W, axis=0).transpose(0, 2, 1)[idx - W + 1]
    uw = sliding_window_view(U, W, axis=0).transpose(0, 2, 1)[idx - W + 1]
    uf = future_controls(U, idx, H, mode)
    if not with_targets:
        return idx, yw, uw, uf
    yf = sliding_window_view(Y, H, axis=0).transpose(0, 2, 1)[idx + 1]
    return idx, yw, uw, uf, yf
