"""ReLiNet: an LSTM-scheduled linear recursion forecaster (deepsysid's SwitchingLSTM).

An initializer LSTM reads the window as pairs [u_{k+1}, y_k] (trained one step
ahead); its final (h, c) starts a predictor LSTM fed only the horizon's
controls.  At each horizon step the predictor's output gives A_t and B_t of
x_t = A_t x_{t-1} + B_t u_t, started from x_0 = [y_last, 0] (the last *window*
state, not the first target as the reference code does), and y_t = C x_t.
Everything runs on normalised data.  This is the training model; scoring runs the same
function in NumPy (``inference.ReLiNetForward``), reading this module's state dict.

Dimension letters: N batch, W window, H horizon, Y outputs, U controls, X LPV state.
"""
from __future__ import annotations

import torch
from torch import nn

from .inference import ReLiNetConfig

__all__ = ["ReLiNetConfig", "ReLiNet"]


class ReLiNet(nn.Module):
    def __init__(self, cfg: ReLiNetConfig):
        super().__init__()
        if cfg.n_state < cfg.n_outputs:
            raise ValueError(f"state_dim must be >= n_outputs ({cfg.n_outputs}); got {cfg.n_state}")
        self.cfg = cfg
        Y, U, X, R, L = cfg.n_outputs, cfg.n_controls, cfg.n_state, cfg.hidden, cfg.layers
        drop = cfg.dropout if L > 1 else 0.0
        self.init_lstm = nn.LSTM(U + Y, R, L, dropout=drop, batch_first=True)
        self.init_head = nn.Linear(R, Y)
        self.pred_lstm = nn.LSTM(U, R, L, dropout=drop, batch_first=True)
        self.to_A = nn.Linear(R, X if cfg.stable else X * X)
        self.to_B = nn.Linear(R, X * U)
        if cfg.stable:
            self.T = nn.Parameter(torch.eye(X) + 0.1 * torch.randn(X, X))
        self.C = nn.Linear(X, Y, bias=False) if cfg.learn_output else None
        for lstm in (self.init_lstm,):
            for name, p in lstm.named_parameters():
                if "weight" in name:
                    nn.init.xavier_normal_(p)
        nn.init.xavier_normal_(self.init_head.weight)
        with torch.no_grad():  # start near the identity recursion: A_t ~ I, B_t ~ 0
            self.to_A.weight.mul_(0.01)
            self.to_B.weight.mul_(0.01)
            self.to_B.bias.zero_()
            if not cfg.stable:
                self.to_A.bias.copy_(torch.eye(X).flatten())
            else:
                self.to_A.bias.fill_(2.0)  # tanh(2) = 0.96

    def initializer(self, y_win: torch.Tensor, u_win: torch.Tensor):
        """One-step predictions (N, W-1, Y) and the final LSTM state from a window.

        y_win, u_win : (N, W, Y), (N, W, U); the pairs are [u_{k+1}, y_k], k = 0..W-2.
        """
        z = torch.cat([u_win[:, 1:], y_win[:, :-1]], dim=-1)   # (N, W-1, U+Y)
        out, hc = self.init_lstm(z)
        return self.init_head(out), hc

    def matrices(self, h: torch.Tensor):
        """A_t (N, H, X, X) and B_t (N, H, X, U) from predictor outputs h (N, H, R)."""
        N, H, _ = h.shape
        X, U = self.cfg.n_state, self.cfg.n_controls
        if self.cfg.stable:
            lam = torch.tanh(self.to_A(h))                       # (N, H, X)
            Tinv = torch.linalg.inv(self.T)
            A = Tinv @ (lam.unsqueeze(-1) * self.T)             # T^-1 diag(lam) T
        else:
            A = self.to_A(h).view(N, H, X, X)
        return A, self.to_B(h).view(N, H, X, U)

    def forward(self, y_win: torch.Tensor, u_win: torch.Tensor, u_future: torch.Tensor) -> torch.Tensor:
        """Forecast (N, H, Y) from the window (N, W, Y), (N, W, U) and the horizon's controls (N, H, U)."""
        _, hc = self.initializer(y_win, u_win)
        h, _ = self.pred_lstm(u_future, hc)                     # (N, H, R)
        A, B = self.matrices(h)
        N, H = u_future.shape[:2]
        x = torch.zeros(N, self.cfg.n_state, dtype=y_win.dtype, device=y_win.device)
        x[:, : self.cfg.n_outputs] = y_win[:, -1]               # last observed state
        ys = []
        for t in range(H):
            x = (A[:, t] @ x.unsqueeze(-1)).squeeze(-1) + (B[:, t] @ u_future[:, t].unsqueeze(-1)).squeeze(-1)
            ys.append(self.C(x) if self.C is not None else x[:, : self.cfg.n_outputs])
        return torch.stack(ys, dim=1)

    def rollout(self, y_win: torch.Tensor, u_win: torch.Tensor, horizon: int, next_controls) -> tuple:
        """Forecast (N, H, Y) in closed loop: before each step k = 0..H-1 the horizon's control
        u_{k+1} (N, U) comes from ``next_controls(k, y_k)``, y_k the forecast of the step before
        (the last window state at k = 0), e.g. the vessel's pilot run on the forecast (plan mode).
        Returns the forecast and the controls used (N, H, U).  With the recorded controls it is
        ``forward`` computed step by step."""
        _, hc = self.initializer(y_win, u_win)
        N = y_win.shape[0]
        x = torch.zeros(N, self.cfg.n_state, dtype=y_win.dtype, device=y_win.device)
        x[:, : self.cfg.n_outputs] = y_win[:, -1]
        y, ys, us = y_win[:, -1], [], []
        for k in range(horizon):
            u = next_controls(k, y)
            h, hc = self.pred_lstm(u.unsqueeze(1), hc)
            A, B = self.matrices(h)
            x = (A[:, 0] @ x.unsqueeze(-1)).squeeze(-1) + (B[:, 0] @ u.unsqueeze(-1)).squeeze(-1)
            y = self.C(x) if self.C is not None else x[:, : self.cfg.n_outputs]
            ys.append(y)
            us.append(u)
        return torch.stack(ys, dim=1), torch.stack(us, dim=1)
