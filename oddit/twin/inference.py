"""Torch-free inference: ReLiNet's and the autoencoder's forward passes in NumPy (float32).

Why: importing torch takes about 2 s on these machines, more than scoring an hour of log, and a
score, a forecast or the app's Live twin need only the forward pass.  Training stays in torch
(``relinet.py``, ``autoencoder.py``, ``fitting.py``); the classes here read the same weights (the
torch modules' state dicts, as NumPy arrays) and compute the same functions, equal to torch's up
to float32 round-off (tests/twin/test_inference.py).

Rows (windows) are independent, so a batch is cut into fixed blocks of ``BLOCK`` rows that run on
a small thread pool (NumPy releases the GIL; BLAS is held to one thread meanwhile).  The blocks do
not depend on the number of threads, so neither do the numbers.
"""
from __future__ import annotations

import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np

__all__ = ["ReLiNetConfig", "ReLiNetForward", "AutoencoderForward", "relinet_shapes", "autoencoder_shapes",
           "set_num_threads", "AE_WIDTHS", "RRELU_SLOPE"]

AE_WIDTHS = (64, 32, 16, 8)          # the paper's encoder; the decoder mirrors it
RRELU_SLOPE = (1 / 8 + 1 / 3) / 2    # torch's RReLU in eval mode: a leaky ReLU with the mean of [lower, upper]
BLOCK = 512                          # rows per thread task


@dataclass(frozen=True)
class ReLiNetConfig:
    """ReLiNet's architecture: Y outputs, U controls, LSTM hidden size and layers, the LPV state."""

    n_outputs: int
    n_controls: int
    hidden: int = 64
    layers: int = 2
    dropout: float = 0.0
    state_dim: int | None = None   # LPV state size X >= Y (None = Y)
    stable: bool = False           # A_t = T^-1 diag(tanh) T, eigenvalues inside the unit circle
    learn_output: bool = False     # learned C (True) or identity (False)

    @property
    def n_state(self) -> int:
        return self.state_dim or self.n_outputs

    def to_dict(self) -> dict:
        return asdict(self)


# ---------------------------------------------------------------- threads
_threads = max(1, min(2, os.cpu_count() or 1))
_pool: ThreadPoolExecutor | None = None
_lock = threading.Lock()     # one parallel pass at a time per process: the pool already fills the cores


def set_num_threads(n: int) -> None:
    """Threads for a forward pass (1 in a worker of a process pool, which already uses every core)."""
    global _threads, _pool
    with _lock:
        _threads = max(1, int(n))
        if _pool is not None:
            _pool.shutdown(wait=False)
            _pool = None


def _blocks(fn: Callable[..., np.ndarray], *arrays: np.ndarray) -> np.ndarray:
    """fn over fixed blocks of BLOCK rows of ``arrays``, concatenated (in parallel where allowed)."""
    n = len(arrays[0])
    starts = range(0, n, BLOCK)
    if _threads == 1 or n <= BLOCK:
        return np.concatenate([fn(*(a[s:s + BLOCK] for a in arrays)) for s in starts])
    from threadpoolctl import threadpool_limits

    global _pool
    with _lock, threadpool_limits(1, "blas"):
        if _pool is None:
            _pool = ThreadPoolExecutor(_threads, thread_name_prefix="oddit-forward")
        parts = list(_pool.map(lambda s: fn(*(a[s:s + BLOCK] for a in arrays)), starts))
    return np.concatenate(parts)


# ---------------------------------------------------------------- LSTM
class _LSTM:
    """torch.nn.LSTM (batch_first, gates i, f, g, o) in eval mode, time-major inside.

    The sigmoid gates use sigmoid(x) = (1 + tanh(x/2)) / 2, the halving folded into the weights,
    so each step is one matmul and one tanh over all four gates."""

    def __init__(self, state: dict[str, np.ndarray], prefix: str, layers: int):
        self.layers = []
        for k in range(layers):
            w_ih, w_hh = state[f"{prefix}.weight_ih_l{k}"], state[f"{prefix}.weight_hh_l{k}"]
            b = state[f"{prefix}.bias_ih_l{k}"] + state[f"{prefix}.bias_hh_l{k}"]
            R = w_hh.shape[1]
            s = np.full(4 * R, 0.5, np.float32)
            s[2 * R:3 * R] = 1.0                                 # the cell candidate g keeps tanh(x)
            self.layers.append((np.ascontiguousarray((w_ih * s[:, None]).T, np.float32),
                                np.ascontiguousarray((w_hh * s[:, None]).T, np.float32),
                                (b * s).astype(np.float32), R))

    def run(self, x: np.ndarray, hc=None):
        """Outputs (T, N, R) of the top layer and the final (h, c) per layer, from x (T, N, in)."""
        T, N, _ = x.shape
        hs, cs = [], []
        for k, (wi, wh, b, R) in enumerate(self.layers):
            pre = (x.reshape(T * N, -1) @ wi).reshape(T, N, 4 * R)
            pre += b
            h = np.zeros((N, R), np.float32) if hc is None else hc[0][k].copy()
            c = np.zeros((N, R), np.float32) if hc is None else hc[1][k].copy()
            out = np.empty((T, N, R), np.float32)
            g, tmp = np.empty((N, 4 * R), np.float32), np.empty((N, R), np.float32)
            for t in range(T):
                np.matmul(h, wh, out=g)
                g += pre[t]
                h = out[t]
                self._cell(g, c, h, tmp, R)
            hs.append(h.copy())
            cs.append(c)
            x = out
        return x, (hs, cs)

    @staticmethod
    def _cell(g, c, h, tmp, R):
        """In place: gates g -> c = f c + i g, h = o tanh(c), with i, f, o = (1 + tanh) / 2."""
        np.tanh(g, out=g)
        g[:, :2 * R] += 1.0
        g[:, 3 * R:] += 1.0
        c *= g[:, R:2 * R]
        np.multiply(g[:, :R], g[:, 2 * R:3 * R], out=tmp)
        c += tmp
        c *= 0.5
        np.tanh(c, out=h)
        h *= g[:, 3 * R:]
        h *= 0.5

    def step(self, x: np.ndarray, hc):
        """One time step: top-layer output (N, R) and the new (h, c) from x (N, in)."""
        hs, cs = [], []
        for k, (wi, wh, b, R) in enumerate(self.layers):
            g = x @ wi + hc[0][k] @ wh + b
            c, h = hc[1][k].copy(), np.empty_like(hc[0][k])
            self._cell(g, c, h, np.empty_like(c), R)
            hs.append(h)
            cs.append(c)
            x = h
        return x, (hs, cs)


def _linear(state: dict[str, np.ndarray], name: str):
    w = np.ascontiguousarray(state[f"{name}.weight"].T, np.float32)
    b = state.get(f"{name}.bias")
    return w, (None if b is None else b.astype(np.float32))


def relinet_shapes(cfg: ReLiNetConfig) -> dict[str, tuple[int, ...]]:
    """Every weight of a ReLiNet of ``cfg`` with its shape (what a twin's weights file must hold)."""
    Y, U, X, R = cfg.n_outputs, cfg.n_controls, cfg.n_state, cfg.hidden
    out: dict[str, tuple[int, ...]] = {}
    for prefix, n_in in (("init_lstm", U + Y), ("pred_lstm", U)):
        for k in range(cfg.layers):
            out.update({f"{prefix}.weight_ih_l{k}": (4 * R, n_in if k == 0 else R),
                        f"{prefix}.weight_hh_l{k}": (4 * R, R),
                        f"{prefix}.bias_ih_l{k}": (4 * R,), f"{prefix}.bias_hh_l{k}": (4 * R,)})
    out.update({"init_head.weight": (Y, R), "init_head.bias": (Y,),
                "to_A.weight": (X if cfg.stable else X * X, R), "to_A.bias": (X if cfg.stable else X * X,),
                "to_B.weight": (X * U, R), "to_B.bias": (X * U,)})
    if cfg.stable:
        out["T"] = (X, X)
    if cfg.learn_output:
        out["C.weight"] = (Y, X)
    return out


def autoencoder_shapes(n_features: int, widths: tuple[int, ...] = AE_WIDTHS) -> dict[str, tuple[int, ...]]:
    """Every weight of the autoencoder (``torch.nn.Sequential`` names) with its shape."""
    dims = (n_features, *widths, *widths[-2::-1], n_features)
    out = {}
    for j, (a, b) in enumerate(zip(dims[:-1], dims[1:])):
        out[f"net.{2 * j}.weight"], out[f"net.{2 * j}.bias"] = (b, a), (b,)
    return out


def check_shapes(state: dict[str, np.ndarray], shapes: dict[str, tuple[int, ...]], what: str) -> None:
    """ValueError naming the first missing, extra or misshapen weight."""
    missing, extra = sorted(set(shapes) - set(state)), sorted(set(state) - set(shapes))
    if missing or extra:
        raise ValueError(f"{what} weights do not match its architecture: missing {missing[:3]}, unexpected {extra[:3]}")
    for k, shape in shapes.items():
        if tuple(state[k].shape) != shape:
            raise ValueError(f"{what} weight {k} has shape {tuple(state[k].shape)}; expected {shape}")


class ReLiNetForward:
    """``ReLiNet.forward`` and ``ReLiNet.rollout`` (see relinet.py for the model) in NumPy."""

    def __init__(self, cfg: ReLiNetConfig, state: dict[str, np.ndarray]):
        check_shapes(state, relinet_shapes(cfg), "ReLiNet")
        self.cfg = cfg
        self.init_lstm = _LSTM(state, "init_lstm", cfg.layers)
        self.pred_lstm = _LSTM(state, "pred_lstm", cfg.layers)
        self.to_A, self.to_B = _linear(state, "to_A"), _linear(state, "to_B")
        self.T = state["T"].astype(np.float32) if cfg.stable else None
        self.C = state["C.weight"].astype(np.float32) if cfg.learn_output else None

    def _start(self, yw: np.ndarray, uw: np.ndarray):
        """The initializer's final (h, c) and x_0 = [y_last, 0] of windows yw (N, W, Y), uw (N, W, U)."""
        z = np.concatenate([uw[:, 1:], yw[:, :-1]], axis=-1).transpose(1, 0, 2)
        _, hc = self.init_lstm.run(np.ascontiguousarray(z, np.float32))
        x = np.zeros((len(yw), self.cfg.n_state), np.float32)
        x[:, :self.cfg.n_outputs] = yw[:, -1]
        return hc, x

    def _matrices(self, h: np.ndarray):
        """A (M, X, X) and B (M, X, U) from predictor outputs h (M, R)."""
        X, U = self.cfg.n_state, self.cfg.n_controls
        a = h @ self.to_A[0] + self.to_A[1]
        if self.T is not None:
            A = np.linalg.inv(self.T) @ (np.tanh(a)[..., None] * self.T)
        else:
            A = a.reshape(-1, X, X)
        return A, (h @ self.to_B[0] + self.to_B[1]).reshape(-1, X, U)

    def _output(self, x: np.ndarray) -> np.ndarray:
        return x @ self.C.T if self.C is not None else x[:, :self.cfg.n_outputs]

    def __call__(self, yw: np.ndarray, uw: np.ndarray, uf: np.ndarray) -> np.ndarray:
        """Forecasts (N, H, Y) from windows (N, W, Y), (N, W, U) and horizon controls (N, H, U)."""
        if not len(yw):
            return np.zeros((0, uf.shape[1], self.cfg.n_outputs), np.float32)
        return _blocks(self._forward, yw, uw, uf)

    def _forward(self, yw, uw, uf):
        hc, x = self._start(yw, uw)
        N, H = uf.shape[:2]
        uf_t = np.ascontiguousarray(uf.transpose(1, 0, 2), np.float32)
        h, _ = self.pred_lstm.run(uf_t, hc)                         # (H, N, R)
        A, B = self._matrices(h.reshape(H * N, -1))
        A = A.reshape(H, N, *A.shape[1:])
        Bu = (B.reshape(H, N, *B.shape[1:]) @ uf_t[..., None])[..., 0]
        ys = np.empty((N, H, self.cfg.n_outputs), np.float32)
        x = x[..., None]
        for t in range(H):
            x = A[t] @ x
            x[..., 0] += Bu[t]
            ys[:, t] = self._output(x[..., 0])
        return ys

    def rollout(self, yw: np.ndarray, uw: np.ndarray, horizon: int,
                next_controls: Callable[[int, np.ndarray], np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Closed-loop forecast (N, H, Y) and the controls used (N, H, U): before step k the control
        comes from ``next_controls(k, y_k)``, y_k the forecast before it (the last window state at k = 0)."""
        N, Y = len(yw), self.cfg.n_outputs
        ys = np.empty((N, horizon, Y), np.float32)
        us = np.empty((N, horizon, self.cfg.n_controls), np.float32)
        if not N:
            return ys, us
        hc, x = self._start(yw, uw)
        y = yw[:, -1]
        for k in range(horizon):
            u = np.asarray(next_controls(k, y), np.float32)
            h, hc = self.pred_lstm.step(u, hc)
            A, B = self._matrices(h)
            x = (A @ x[..., None] + B @ u[..., None])[..., 0]
            y = ys[:, k] = self._output(x)
            us[:, k] = u
        return ys, us


class AutoencoderForward:
    """The DTC autoencoder (``autoencoder.Autoencoder``) in eval mode: Linear + RReLU, Sigmoid at the end."""

    def __init__(self, state: dict[str, np.ndarray], n_features: int, widths: tuple[int, ...] = AE_WIDTHS):
        shapes = autoencoder_shapes(n_features, tuple(widths))
        check_shapes(state, shapes, "autoencoder")
        n = len(shapes) // 2
        self.layers = [_linear(state, f"net.{2 * j}") for j in range(n)]

    def __call__(self, z: np.ndarray) -> np.ndarray:
        """Reconstruction of z (..., n_features)."""
        shape = z.shape
        flat = np.ascontiguousarray(z.reshape(-1, shape[-1]), np.float32)
        if not len(flat):
            return flat.reshape(shape)
        return _blocks(self._forward, flat).reshape(shape)

    def _forward(self, x):
        last = len(self.layers) - 1
        for j, (w, b) in enumerate(self.layers):
            x = x @ w
            x += b
            if j < last:
                np.maximum(x, x * np.float32(RRELU_SLOPE), out=x)
        x *= 0.5                                                 # sigmoid = (1 + tanh(x/2)) / 2, in place
        np.tanh(x, out=x)
        x += 1.0
        x *= 0.5
        return x
