"""DigitalTwin = DTM (ReLiNet forecaster) + DTC (autoencoder on forecasts) + mean+3std threshold.

Scores are higher-is-more-OOD: at every time t with a full window the twin
forecasts t+1..t+H and the alarm score a_t is the largest (or mean) step
reconstruction error over that horizon; alarm when a_t > ``threshold_``.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import shutil
import tempfile
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, NamedTuple

import numpy as np
import pandas as pd

from .. import __version__
from ..errors import ConfigError, DataError, NotFittedError, TwinFormatError, TwinMismatchError
from ..vessels import MEASURED, UNITS, get_vessel
from .alarms import AlarmLogic
from .inference import AutoencoderForward, ReLiNetConfig, ReLiNetForward
from .manifest import FORMAT_VERSION, read_manifest
from .profiles import Profile, get_profile
from .scaling import MinMaxScaler
from .thresholds import mean_plus_3std
from .windows import FUTURE_CONTROLS, window_index, windows

if TYPE_CHECKING:
    from .fitting import TrainingSet

__all__ = ["DigitalTwin", "Forecasts", "MissionForecast", "TwinStream", "StepResult", "FORMAT_VERSION"]

W_DEFAULT = H_DEFAULT = 60
REDUCE = ("max", "mean")
Progress = Callable[[int, int], None] | None
_CHUNK = 2048  # windows per forward pass when scoring
WEIGHTS = "weights.npz"  # the twin's weights, beside manifest.json
_STREAM = _CHUNK  # windows in memory at once when only the scores are asked for: memory independent of the log


def _check_choice(name, value, valid):
    if value not in valid:
        raise ConfigError(f"unknown {name} {value!r}; expected one of {', '.join(valid)}")


class DigitalTwin:
    """Digital twin of one vessel (scikit-learn/PyOD-style estimator).

    Parameters
    ----------
    vessel : str
    maneuver : str or None
        Informative: what the training data was (shown in listings).
    profile : "paper" | "quick" | "test" or Profile
    future_controls : "causal" | "recorded" | "plan"
        Controls fed to the forecaster over the horizon (and used in training):
        causal = last control held (only what is known at t); recorded = logged future;
        plan = the vessel's own pilot run on the forecast (``oddit.twin.plan``: known at t, so causal
        too).  A plan twin is trained on the logged controls (the forecaster learns the vessel's
        response to its controls) and its threshold comes from plan forecasts of the training
        missions; fitting and scoring in plan mode need each mission's Scenario (``scenarios=``).
    reduce : "max" | "mean"
        How step errors over the horizon become the alarm score.
    window, horizon : int
        W and H [samples of 1 s].
    seed : int
    current : "observed" | "unobserved"
        For vessels that see a current: is the measured current speed Vc a twin input (the
        paper's), or must the twin notice the current from the motion alone?
    fidelity : "robust" | "mss"
        The simulator's closed-loop setting of the training missions (``Scenario.fidelity``),
        recorded in the manifest; twins saved before the setting existed read as "robust".
    """

    def __init__(self, vessel: str, maneuver: str | None = None, profile: str | Profile = "quick",
                 future_controls: str = "causal", reduce: str = "max", window: int = W_DEFAULT,
                 horizon: int = H_DEFAULT, seed: int = 0, current: str = "observed", fidelity: str = "robust"):
        from ..sim.scenario import FIDELITIES

        get_vessel(vessel).twin_controls(current)      # a clear error for an unknown vessel or option
        if fidelity not in FIDELITIES:
            raise ConfigError(f"unknown fidelity {fidelity!r}; expected one of {', '.join(FIDELITIES)}")
        self.current = current
        self.fidelity = fidelity
        self.vessel = vessel
        self.maneuver = maneuver
        self.profile = profile
        self.future_controls = future_controls
        self.reduce = reduce
        self.window = window
        self.horizon = horizon
        self.seed = seed

    # ------------------------------------------------------------------ features and data
    @property
    def name(self) -> str:
        """The twin's conventional name, as the shipped folders: ``vessel-maneuver[-unobserved]``."""
        return f"{self.vessel}-{self.maneuver}" + ("" if self.current == "observed" else f"-{self.current}")

    @property
    def state_features(self) -> tuple[str, ...]:
        return get_vessel(self.vessel).feature_states

    @property
    def control_features(self) -> tuple[str, ...]:
        return get_vessel(self.vessel).twin_controls(self.current)

    @property
    def features(self) -> tuple[str, ...]:
        return self.state_features + self.control_features

    def check(self, missions: pd.DataFrame) -> None:
        """Raise the error that scoring ``missions`` would raise (another vessel's data, a missing
        feature column, NaN, time going back), before any work is done."""
        self._validate(missions)

    def _validate(self, missions: pd.DataFrame) -> pd.DataFrame:
        if not isinstance(missions, pd.DataFrame):
            raise DataError("missions must be a DataFrame with columns mission, t and the twin's features")
        v = get_vessel(self.vessel)
        other = missions.attrs.get("vessel")
        if other and other != self.vessel:
            raise TwinMismatchError(f"data of vessel {other!r} given to a {self.vessel} twin")
        missing = [c for c in ("t", *self.features) if c not in missions.columns]
        if missing:
            raise TwinMismatchError(f"data lacks column(s) {', '.join(missing)} that the {self.vessel} twin needs "
                                    f"(features: {', '.join(self.features)})")
        # a canonical vessel column this vessel does not report (UNITS names every canonical column)
        extra = sorted((set(UNITS) & set(missions.columns)) - set(v.outputs) - {"t", "U", "Vc", "beta_c"}
                       - {MEASURED[c] for c in v.outputs if c in MEASURED})
        if extra:
            raise TwinMismatchError(f"data has column(s) {', '.join(extra)} that a {self.vessel} does not have; "
                                    f"is it another vessel's? ({self.vessel} columns: {', '.join(v.outputs)})")
        df = missions if "mission" in missions.columns else missions.assign(mission=0)
        try:
            vals = df[list(self.features)].to_numpy(dtype=float)
        except (TypeError, ValueError):
            raise DataError(f"feature columns must be numeric: {', '.join(self.features)}") from None
        bad = [c for c, ok in zip(self.features, np.isfinite(vals).all(axis=0)) if not ok]
        if bad:
            first = int(np.flatnonzero(~np.isfinite(vals).all(axis=1))[0])
            raise DataError(f"NaN or infinite values in column(s) {', '.join(bad)} (first at row {first}); "
                            "every feature must be a finite number (no gap policy: drop or fill such rows first)")
        _check_time(df)
        return df.sort_values(["mission", "t"], kind="stable")

    def _arrays(self, df: pd.DataFrame):
        """Per mission: (mission id, frame, normalised Y, normalised U)."""
        ny = len(self.state_features)
        for m, g in df.groupby("mission", sort=True):
            Z = self.scaler_.transform(g[list(self.features)].to_numpy(dtype=float)).astype(np.float32)
            yield m, g, Z[:, :ny], Z[:, ny:]

    # ------------------------------------------------------------------ fit
    def fit(self, missions: pd.DataFrame, progress: Progress = None, scenarios=None,
            checkpoint: str | os.PathLike | None = None, checkpoint_every: int = 5, resume: bool = False,
            device: str = "cpu") -> "DigitalTwin":
        """Train on normal missions only: prepare (scaler, windows), the DTM's two phases, the DTC,
        then calibrate the threshold.  The steps are in ``oddit.twin.fitting``.  ``scenarios``: each
        mission's Scenario by mission id, needed by a plan twin (its threshold is on plan forecasts).

        ``checkpoint``: a file the fit's state is saved to every ``checkpoint_every`` epochs (and at
        each phase's end); with ``resume`` the fit continues from it and ends with the weights an
        uninterrupted fit would have (``oddit.twin.checkpoint``).  ``device``: where torch trains
        ("cpu", or "cuda" where torch sees a GPU); the fitted twin lives on the CPU."""
        import torch

        from .autoencoder import Autoencoder
        from .checkpoint import PHASES, Checkpointer
        from .fitting import Resume, train_dtc, train_initializer, train_predictor
        from .relinet import ReLiNet

        _check_choice("future_controls mode", self.future_controls, FUTURE_CONTROLS)
        _check_choice("reduce", self.reduce, REDUCE)
        get_vessel(self.vessel)
        prof = self.profile_ = get_profile(self.profile, self.name)   # standard: this twin's searched values
        started = time.perf_counter()
        if self.future_controls == "plan":        # every mission's plan, before the minutes of training
            from .plan import mission_scenario
            for m in self._validate(missions)["mission"].unique():
                mission_scenario(scenarios, m, self.vessel, self.maneuver)
        dev = _device(device)
        data = self._prepare(missions, prof)
        cfg = ReLiNetConfig(len(self.state_features), len(self.control_features), hidden=prof.hidden,
                            layers=prof.layers, dropout=prof.dropout)
        epochs = {"init": prof.epochs_init, "pred": prof.epochs_pred, "ae": prof.epochs_ae}
        tick = _Ticker(progress, sum(epochs.values()))
        ck = None if checkpoint is None else Checkpointer(checkpoint, checkpoint_every, {
            "data_hash": self.data_hash_, "profile": json.dumps(prof.to_dict(), sort_keys=True), "vessel": self.vessel,
            "future_controls": self.future_controls, "seed": self.seed, "window": self.window,
            "horizon": self.horizon, "current": self.current, "device": dev})
        state = ck.load() if ck is not None and resume else None
        at = PHASES.index(state["phase"]) if state else -1
        train = dataclasses.replace(data, **{f: getattr(data, f).to(dev) for f in ("yw", "uw", "uf", "yf", "rows")})
        with torch.random.fork_rng(devices=[]):  # seeded without touching the caller's global RNG
            torch.manual_seed(self.seed)
            gen = torch.Generator().manual_seed(self.seed)
            net, ae, hist = ReLiNet(cfg).to(dev), None, {}

            def run(i, name, step, model, *args):
                """Phase ``name``: skipped if the checkpoint is past it, resumed if it is in it."""
                if i < at:
                    hist[name] = list(state["history"][name])
                    tick.done += epochs[name]
                    return
                res = None
                if i == at:
                    model.load_state_dict(state["ae" if name == "ae" else "net"])
                    gen.set_state(state["gen"])
                    torch.set_rng_state(state["rng"])
                    res = Resume(state["epoch"], state["opt"], state["history"].get(name, []))
                    hist.update({k: list(v) for k, v in state["history"].items() if k != name})
                    tick.done += state["epoch"]

                def save(epoch, opt, history):
                    if ck is not None and ck.due(epoch, epochs[name]):
                        ck.save(name, epoch, net, ae, opt, gen, {**hist, name: history})

                hist[name] = step(model, *args, prof, gen, tick, res, save)

            if at > 1:                                       # the checkpoint is in the autoencoder phase
                net.load_state_dict(state["net"])
            run(0, "init", train_initializer, net, train)
            run(1, "pred", train_predictor, net, train)
            net.eval()
            ae = Autoencoder(data.rows.shape[1], prof.ae_widths).to(dev)
            run(2, "ae", train_dtc, ae, train.rows)
            ae.eval()
        self.relinet_config_ = cfg
        self.relinet_, self.autoencoder_, self.history_ = net.cpu(), ae.cpu(), hist
        self._calibrate(data, missions if self.future_controls == "plan" else None, scenarios, prof.stride)
        self.metrics_["fit_seconds"] = round(time.perf_counter() - started, 1)
        return self

    def _prepare(self, missions: pd.DataFrame, prof: Profile) -> "TrainingSet":
        """Validate normal missions, fit the scaler (sets ``scaler_``, ``data_hash_``) and cut the
        normalised training windows (every ``prof.stride``-th) and rows."""
        df = self._validate(missions)
        if "ood" in df.columns and df["ood"].any():
            raise DataError("training data must be normal: it has rows with ood = 1 (train on normal data only)")
        X = df[list(self.features)].to_numpy(dtype=float)
        self.scaler_ = MinMaxScaler().fit(X)
        self.data_hash_ = hashlib.sha256(np.ascontiguousarray(X).tobytes()).hexdigest()[:16]
        W, H = self.window, self.horizon
        arrays = list(self._arrays(df))
        mode = _training_controls(self.future_controls, prof)
        parts = [windows(Y, U, W, H, mode, prof.stride, with_targets=True) for _, _, Y, U in arrays]
        parts = [p for p in parts if p[0].size]
        if not parts:
            raise DataError(f"training missions are shorter than window + horizon = {W + H} samples")
        import torch

        from .fitting import TrainingSet

        yw, uw, uf, yf = (torch.from_numpy(np.concatenate([p[i] for p in parts])) for i in range(1, 5))
        rows = torch.from_numpy(np.concatenate([np.c_[Y, U] for _, _, Y, U in arrays]))
        return TrainingSet(yw, uw, uf, yf, rows, int(df["mission"].nunique()))

    def _calibrate(self, data: "TrainingSet", plan_missions: pd.DataFrame | None = None, scenarios=None,
                   stride: int = 1) -> None:
        """Threshold (``threshold_``) = mean + 3 std of the step errors of the *predicted* states on
        the training windows (a plan twin's: of its plan forecasts of ``plan_missions``, the same
        windows; a causal twin trained on the logged controls: with the control held, as it is
        scored); forecast quality and loss summaries in ``metrics_``."""
        ny = len(self.state_features)
        if plan_missions is None:
            uf = data.uf.numpy()
            if self.future_controls == "causal" and _training_controls("causal", self.profile_) == "recorded":
                uf = np.repeat(data.uw.numpy()[:, -1:, :], self.horizon, axis=1)   # scored with the control held
            pred, resid = self._step_errors(data.yw.numpy(), data.uw.numpy(), uf)
        else:
            parts = []
            for m, g, Y, U in self._arrays(self._validate(plan_missions)):
                idx = window_index(len(Y), self.window, self.horizon, stride, with_targets=True)
                if idx.size:
                    parts.append(self._forecast_errors(g, Y, U, idx, "plan", self._plan_of(m, g, scenarios))[:2])
            pred, resid = (np.concatenate([q[i] for q in parts]) for i in (0, 1))
        err = np.linalg.norm(resid, axis=-1).ravel()
        rmse = np.sqrt(((pred - data.yf.numpy()) ** 2).mean(axis=(0, 1))) * self.scaler_.scale_[:ny]
        self.train_errors_ = err
        self.threshold_ = mean_plus_3std(err)
        self.metrics_ = {
            "forecast_rmse": dict(zip(self.state_features, map(float, rmse))),
            "forecast_nrmse_mean": float(np.mean(rmse / self.scaler_.scale_[:ny])),
            "train_windows": int(len(data.yw)), "train_missions": data.n_missions,
            "step_error_mean": float(err.mean()), "step_error_std": float(err.std()),
            "final_loss": {k: (v[-1] if v else None) for k, v in self.history_.items()},
        }

    def _check_fitted(self):
        if not hasattr(self, "threshold_"):
            raise NotFittedError("this DigitalTwin is not fitted yet; call fit(missions) or DigitalTwin.load(dir)")

    # ------------------------------------------------------------------ the networks
    @property
    def forward_(self) -> tuple[ReLiNetForward, AutoencoderForward]:
        """The forecaster and the autoencoder for inference, in NumPy (``oddit.twin.inference``):
        built once from ``weights_``, no torch needed."""
        if self.__dict__.get("_forward") is None:
            w = self.weights_
            cfg = self.relinet_config_
            self._forward = (ReLiNetForward(cfg, w["relinet"]),
                             AutoencoderForward(w["autoencoder"], cfg.n_outputs + cfg.n_controls,
                                                self.profile_.ae_widths))
        return self._forward

    @property
    def relinet_(self):
        """The forecaster as a torch module (training and its tests); built from ``weights_`` on first use."""
        if self.__dict__.get("_relinet") is None:
            from .relinet import ReLiNet
            self._relinet = _torch_module(ReLiNet(self.relinet_config_), self.weights_["relinet"])
        return self._relinet

    @relinet_.setter
    def relinet_(self, net) -> None:
        self._relinet, self._forward = net, None
        self.__dict__.setdefault("weights_", {})["relinet"] = _numpy_state(net)

    @property
    def autoencoder_(self):
        """The DTC autoencoder as a torch module; built from ``weights_`` on first use."""
        if self.__dict__.get("_autoencoder") is None:
            from .autoencoder import Autoencoder
            cfg = self.relinet_config_
            self._autoencoder = _torch_module(Autoencoder(cfg.n_outputs + cfg.n_controls, self.profile_.ae_widths),
                                              self.weights_["autoencoder"])
        return self._autoencoder

    @autoencoder_.setter
    def autoencoder_(self, ae) -> None:
        self._autoencoder, self._forward = ae, None
        self.__dict__.setdefault("weights_", {})["autoencoder"] = _numpy_state(ae)

    def _predict_chunks(self, yw, uw, uf) -> np.ndarray:
        net = self.forward_[0]
        out = [net(yw[i:i + _CHUNK], uw[i:i + _CHUNK], uf[i:i + _CHUNK]) for i in range(0, len(yw), _CHUNK)]
        return np.concatenate(out) if out else np.zeros((0, self.horizon, len(self.state_features)), np.float32)

    # ------------------------------------------------------------------ scoring
    def _plan_of(self, m, g: pd.DataFrame, scenarios):
        """The mission's pilot, replayed along its log (plan mode)."""
        from .plan import PlanRollout, mission_scenario
        return PlanRollout(mission_scenario(scenarios, m, self.vessel, self.maneuver), g)

    def _forecast_errors(self, g: pd.DataFrame, Y, U, idx, mode: str, plan=None):
        """Forecasts, autoencoder residuals and the horizon controls fed (normalised) of the windows
        at rows ``idx`` of one mission, in future-controls ``mode`` (``plan``: a ``PlanRollout``)."""
        _, yw, uw, uf = windows(Y, U, self.window, self.horizon, "causal" if mode == "plan" else mode, idx=idx)
        if mode == "plan":
            uf = self._plan_controls(yw, uw, idx, U, plan)
        pred, resid = self._step_errors(yw, uw, uf)
        return pred, resid, uf

    def _plan_controls(self, yw, uw, idx, U, plan) -> np.ndarray:
        """The horizon's controls (n, H, n_controls, normalised) from the vessel's pilot run on the
        forecast, in the _CHUNK slices of the forward passes."""
        v, ny = get_vessel(self.vessel), len(self.state_features)
        lo, sc = self.scaler_.data_min_, self.scaler_.scale_
        cols = [v.controls.index(c) if c in v.controls else -1 for c in self.control_features]
        out = []
        for a in range(0, len(idx), _CHUNK):
            sl = slice(a, a + _CHUNK)
            batch = plan.start(idx[sl])
            held = U[idx[sl]]                                      # Vc and any non-actuator input: held at t

            def next_controls(k, y, batch=batch, held=held):
                applied = batch.advance(y.astype(float) * sc[:ny] + lo[:ny], self.state_features)
                u = held.copy()
                for j, c in enumerate(cols):
                    if c >= 0:
                        u[:, j] = (applied[:, c] - lo[ny + j]) / sc[ny + j]
                return u

            _, u = self.forward_[0].rollout(yw[sl], uw[sl], self.horizon, next_controls)
            out.append(u)
        return np.concatenate(out) if out else np.zeros((0, self.horizon, len(self.control_features)), np.float32)

    def _step_errors(self, yw, uw, uf):
        """Forecasts and autoencoder residuals, both computed in the same _CHUNK slices, so a mission
        scored whole and one scored chunk by chunk (``_streamed_scores``) give identical numbers."""
        pred = self._predict_chunks(yw, uw, uf)
        z = np.concatenate([pred, uf.astype(np.float32, copy=False)], axis=-1)
        ae = self.forward_[1]
        rec = np.concatenate([ae(z[i:i + _CHUNK]) for i in range(0, len(z), _CHUNK)]) if len(z) else z
        return pred, z - rec

    def score(self, missions: pd.DataFrame, mode: str | None = None, reduce: str | None = None,
              with_forecast: bool = False, with_contributions: bool = False,
              with_step_errors: bool = False, forecasts: "Forecasts | None" = None,
              alarm_logic: AlarmLogic | None = None, threshold: float | None = None,
              scenarios=None) -> pd.DataFrame:
        """One row per mission and time step with a full window (``forecasts``: see ``forecasts()``).
        ``scenarios``: each mission's Scenario by mission id (plan mode runs its pilot).

        ``alarm`` is the score above ``threshold`` shaped by ``alarm_logic`` (on-delay, off-delay,
        minimum gap; default: every exceedance is an alarm, as the paper decides); ``score`` is raw.
        ``threshold``: the one to alarm on (e.g. ``mode``'s own, or a calibrated one from
        ``oddit.eval.calibration.stored_decisions``); default the twin's, which belongs to its own
        mode: in the other mode a threshold must be given (ConfigError otherwise).

        Columns: mission, t, score (higher = more OOD), threshold, alarm (0/1), mode, ood (if given);
        optionally ``forecast`` (H x state features, original units) and ``contrib`` (share of the
        squared reconstruction error per feature at the worst horizon step) and ``step_errors`` (H,
        reconstruction error of each forecast step t+1..t+H, normalised units).
        """
        self._check_fitted()
        mode = mode or self.future_controls
        reduce = reduce or self.reduce
        _check_choice("future_controls mode", mode, FUTURE_CONTROLS)
        _check_choice("reduce", reduce, REDUCE)
        logic = (alarm_logic or AlarmLogic()).validate()
        if threshold is None and mode != self.future_controls:
            raise ConfigError(f"this twin's threshold ({self.threshold_:.4g}) belongs to its own {self.future_controls!r} "
                              f"mode; to alarm in {mode!r} mode pass threshold= (that mode's, e.g. from "
                              f"oddit.eval.calibration.stored_decisions(twin, folder, modes=({mode!r},)), as `oddit "
                              f"score --mode {mode}` does)")
        thr = self.threshold_ if threshold is None else float(threshold)
        if not (math.isfinite(thr) or thr == math.inf):
            raise ConfigError(f"the alarm threshold must be a finite number (or inf: raw scores, no alarm); "
                              f"got {threshold!r}")
        out = []
        if forecasts is None and not (with_forecast or with_contributions or with_step_errors):
            parts = self._streamed_scores(missions, mode, reduce, scenarios)   # memory independent of the log's length
        else:
            parts = self._scores_of(self._forecasts_for(missions, mode, forecasts, scenarios), reduce)
        for m, g, idx, s, pred, resid, step_err in parts:
            part = pd.DataFrame({"mission": m, "t": g["t"].to_numpy()[idx], "score": s.astype(float),
                                 "threshold": thr, "alarm": logic.apply(s > thr),
                                 "mode": mode})
            if "ood" in g.columns:
                part["ood"] = g["ood"].to_numpy()[idx]
            if with_forecast:
                ny = len(self.state_features)
                lo, sc = self.scaler_.data_min_[:ny], self.scaler_.scale_[:ny]
                part["forecast"] = list(pred * sc + lo)
            if with_step_errors:
                part["step_errors"] = list(step_err)
            if with_contributions:
                worst = step_err.argmax(axis=1)
                r2 = resid[np.arange(len(idx)), worst] ** 2
                part["contrib"] = list(r2 / np.maximum(r2.sum(axis=1, keepdims=True), 1e-12))
            out.append(part)
        if not out:
            raise DataError(f"no mission is long enough for a full window of {self.window} samples")
        return pd.concat(out, ignore_index=True)

    @staticmethod
    def _scores_of(forecasts: "Forecasts", reduce: str):
        for m, g, idx, pred, resid, _, _ in forecasts:
            step_err = np.linalg.norm(resid, axis=-1)             # (n, H)
            s = step_err.max(axis=1) if reduce == "max" else step_err.mean(axis=1)
            yield m, g, idx, s, pred, resid, step_err

    def _streamed_scores(self, missions: pd.DataFrame, mode: str, reduce: str, scenarios=None):
        """Scores only, window chunk by window chunk (_STREAM at a time, aligned with the forward passes,
        so the numbers are those of one pass over the whole mission)."""
        for m, g, Y, U in self._arrays(self._validate(missions)):
            idx = window_index(len(Y), self.window, self.horizon)
            if not idx.size:
                continue
            s = np.empty(len(idx))
            plan = self._plan_of(m, g, scenarios) if mode == "plan" else None
            for a in range(0, len(idx), _STREAM):
                chunk = idx[a:a + _STREAM]
                _, resid, _ = self._forecast_errors(g, Y, U, chunk, mode, plan)
                step_err = np.linalg.norm(resid, axis=-1)
                s[a:a + len(chunk)] = step_err.max(axis=1) if reduce == "max" else step_err.mean(axis=1)
            yield m, g, idx, s, None, None, None

    def forecasts(self, missions: pd.DataFrame, mode: str | None = None, scenarios=None) -> "Forecasts":
        """The DTM's forecasts of ``missions`` in future-controls ``mode``, computed now.

        Pass the result to ``score`` and to the detectors' ``score``/``fit`` (``forecasts=``) to
        share one computation between ODDIT, DTM-R and DTM-E.  ``scenarios`` (each mission's Scenario
        by mission id) are kept with it for the detectors that replay the mission's pilot.  It belongs
        to the caller: the twin keeps nothing, so sessions and threads sharing one twin never see each
        other's data.
        """
        self._check_fitted()
        mode = mode or self.future_controls
        _check_choice("future_controls mode", mode, FUTURE_CONTROLS)
        out = []
        for m, g, Y, U in self._arrays(self._validate(missions)):
            idx = window_index(len(Y), self.window, self.horizon)
            if idx.size:
                plan = self._plan_of(m, g, scenarios) if mode == "plan" else None
                pred, resid, _ = self._forecast_errors(g, Y, U, idx, mode, plan)
                out.append(MissionForecast(m, g, idx, pred, resid, Y, U))
        return Forecasts(self, mode, len(missions), tuple(out), scenarios)

    def _forecasts_for(self, missions: pd.DataFrame, mode: str, forecasts: "Forecasts | None",
                       scenarios=None) -> "Forecasts":
        """``forecasts`` after checking it was made by this twin, in ``mode``, of a frame this long."""
        if forecasts is None:
            return self.forecasts(missions, mode, scenarios)
        if forecasts.twin is not self or forecasts.mode != mode or forecasts.n_rows != len(missions):
            raise ConfigError(f"forecasts made in {forecasts.mode!r} mode of {forecasts.n_rows} rows"
                              f"{'' if forecasts.twin is self else ' by another twin'} cannot score "
                              f"{len(missions)} rows in {mode!r} mode; pass the Forecasts of these missions")
        return forecasts

    def forecast(self, missions: pd.DataFrame, mode: str | None = None) -> np.ndarray:
        """Forecasts (n, H, n_state_features) in original units, rows as in ``score``."""
        return np.stack(self.score(missions, mode=mode, with_forecast=True, threshold=math.inf)["forecast"].to_numpy())

    def decision_function(self, missions: pd.DataFrame) -> np.ndarray:
        """Alarm scores (n_rows,), higher = more OOD, rows as in ``score``."""
        return self.score(missions)["score"].to_numpy()

    def predict(self, missions: pd.DataFrame) -> np.ndarray:
        return (self.decision_function(missions) > self.threshold_).astype(int)

    def stream(self) -> "TwinStream":
        self._check_fitted()
        return TwinStream(self)

    # ------------------------------------------------------------------ persistence
    def manifest(self) -> dict:
        self._check_fitted()
        prof = getattr(self, "profile_", None) or get_profile(self.profile, self.name)
        return {
            "format_version": FORMAT_VERSION, "oddit_version": __version__,
            "vessel": self.vessel, "maneuver": self.maneuver, "profile": prof.to_dict(),
            "future_controls": self.future_controls, "reduce": self.reduce,
            "window": self.window, "horizon": self.horizon, "seed": self.seed, "current": self.current,
            "fidelity": self.fidelity,
            "state_features": list(self.state_features), "control_features": list(self.control_features),
            "scaler": self.scaler_.to_dict(), "threshold": self.threshold_, "threshold_rule": "mean+3std",
            "relinet": self.relinet_config_.to_dict(), "data_hash": self.data_hash_,
            "metrics": self.metrics_, "history": self.history_,
            "trained_on": getattr(self, "trained_on_", None),
        }

    def save(self, directory: str | os.PathLike) -> Path:
        """Write manifest.json and weights.npz to ``directory`` atomically (no half-written twin)."""
        target = Path(directory)
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
        try:
            np.savez(tmp / WEIGHTS, **{f"{net}/{k}": v for net, state in self.weights_.items() for k, v in state.items()})
            (tmp / "manifest.json").write_text(json.dumps(self.manifest(), indent=1))
            if target.exists():
                shutil.rmtree(target)
            os.replace(tmp, target)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return target

    @classmethod
    def load(cls, directory: str | os.PathLike) -> "DigitalTwin":
        d = Path(directory)
        man = read_manifest(d)              # every field checked, with the file and field named
        try:
            prof = man["profile"]
            twin = cls(man["vessel"], man.get("maneuver"), Profile(**prof), man["future_controls"], man["reduce"],
                       man["window"], man["horizon"], man["seed"], man.get("current", "observed"),
                       man.get("fidelity", "robust"))
            if list(twin.features) != man["state_features"] + man["control_features"]:
                raise TwinFormatError(f"twin in {d} lists features that do not match vessel {man['vessel']}")
            twin.weights_ = _read_weights(d)
            twin.relinet_config_ = ReLiNetConfig(**man["relinet"])
            twin.profile_ = twin.profile
            twin.forward_                   # every weight's name and shape checked against the manifest
        except TwinFormatError:
            raise
        except FileNotFoundError:
            raise TwinFormatError(f"no {WEIGHTS} in twin folder {d}") from None
        except Exception as e:  # noqa: BLE001 - truncated zip, wrong keys, wrong shapes
            raise TwinFormatError(f"cannot read twin in {d}: {type(e).__name__}: {str(e)[:200]}") from None
        twin.scaler_ = MinMaxScaler.from_dict(man["scaler"])
        twin.threshold_ = float(man["threshold"])
        twin.data_hash_ = man["data_hash"]
        twin.trained_on_ = man.get("trained_on") if isinstance(man.get("trained_on"), str) else None
        twin.metrics_ = man.get("metrics", {})
        twin.history_ = man.get("history", {})
        return twin


def _training_controls(future_controls: str, prof: Profile) -> str:
    """The horizon controls the forecaster trains on: a plan or recorded twin's and a causal twin of a
    ``train_controls="logged"`` profile, the logged ones (it learns the vessel's response); else held."""
    if future_controls == "plan" or (future_controls == "causal" and prof.train_controls == "logged"):
        return "recorded"
    return future_controls


def _read_weights(d: Path) -> dict[str, dict[str, np.ndarray]]:
    """A twin folder's weights as float32 arrays, {"relinet": {...}, "autoencoder": {...}}: from
    weights.npz (read without pickle), or from a twin saved before it (weights.pt, read by torch
    with ``weights_only``).  Raises FileNotFoundError when neither is there, ValueError when a
    value is not finite or not a number."""
    out: dict[str, dict[str, np.ndarray]] = {"relinet": {}, "autoencoder": {}}
    if (d / WEIGHTS).exists() or not (d / "weights.pt").exists():
        with np.load(d / WEIGHTS, allow_pickle=False) as z:
            items = [(*k.split("/", 1), z[k]) for k in z.files]
    else:
        import torch

        state = torch.load(d / "weights.pt", weights_only=True)
        items = [(net, k, v.numpy()) for net in out for k, v in state[net].items()]
    for entry in items:
        if len(entry) != 3 or entry[0] not in out:
            raise ValueError(f"unexpected entry {'/'.join(map(str, entry[:-1]))!r}; expected relinet/... and autoencoder/...")
        net, k, v = entry
        if v.dtype.kind not in "fiu" or not np.isfinite(v).all():
            raise ValueError(f"weight {net}/{k} is not a finite number array (dtype {v.dtype})")
        out[net][k] = v.astype(np.float32)
    return out


def _numpy_state(module) -> dict[str, np.ndarray]:
    """A torch module's state dict as float32 NumPy copies (the twin's ``weights_``)."""
    return {k: v.detach().cpu().numpy().astype(np.float32) for k, v in module.state_dict().items()}


def _torch_module(module, state: dict[str, np.ndarray]):
    """``module`` (eval mode) with the weights of ``state``."""
    import torch

    module.load_state_dict({k: torch.from_numpy(v.copy()) for k, v in state.items()})
    return module.eval()


class _Ticker:
    """Calls ``progress(done, total)`` once per finished epoch of any phase."""

    def __init__(self, progress: Progress, total: int):
        self.progress, self.total, self.done = progress, total, 0

    def __call__(self) -> None:
        self.done += 1
        if self.progress:
            self.progress(self.done, self.total)


def _device(device: str) -> str:
    """The torch device to train on: "cpu", or "cuda[:N]" where torch sees that GPU (ConfigError otherwise)."""
    if device == "cpu":
        return device
    import torch

    if isinstance(device, str) and (device == "cuda" or device.startswith("cuda:")):
        if not torch.cuda.is_available():
            raise ConfigError(f"device {device!r}: torch sees no GPU on this machine; train with device 'cpu'")
        try:
            torch.device(device)
        except RuntimeError:
            raise ConfigError(f"unknown device {device!r}; expected cpu, cuda or cuda:N") from None
        return device
    raise ConfigError(f"unknown device {device!r}; expected cpu, cuda or cuda:N")


def _check_time(df: pd.DataFrame) -> None:
    """t [s] must be finite and strictly increasing within each mission; names the first bad row."""
    try:
        t = df["t"].to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise DataError("column t must hold numbers (seconds)") from None
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise DataError(f"column t has a NaN or infinite time at row {int(bad[0])}; t must be finite seconds, "
                        "strictly increasing within each mission")
    mission = df["mission"].to_numpy()
    same = mission[1:] == mission[:-1]
    step = np.diff(t)
    wrong = np.flatnonzero(same & (step <= 0))
    if wrong.size:
        i = int(wrong[0]) + 1
        what = "repeats" if step[i - 1] == 0 else "goes back from"
        raise DataError(f"t {what} {t[i - 1]:g} s at row {i} (t = {t[i]:g} s, mission {mission[i]!r}); t must be "
                        "strictly increasing within each mission: drop duplicate rows and sort by time")
    # a mission whose rows are not contiguous would be sorted together silently: refuse it too
    starts = mission[np.r_[True, ~same]]
    if len(starts) != len(pd.unique(starts)):
        raise DataError("the rows of a mission must be contiguous (sorted by mission, then t)")


class MissionForecast(NamedTuple):
    """One mission's forecasts: frame g (its rows, sorted by t), idx (n,) the rows of the present t,
    pred (n, H, n_states) normalised forecasts, resid (n, H, n_features) autoencoder input minus
    reconstruction, Y and U the mission's normalised states and controls."""

    mission: object
    g: pd.DataFrame
    idx: np.ndarray
    pred: np.ndarray
    resid: np.ndarray
    Y: np.ndarray
    U: np.ndarray


@dataclass(frozen=True)
class Forecasts:
    """The forecasts of one missions frame in one future-controls mode, made by ``twin``
    (``DigitalTwin.forecasts``); iterating gives one ``MissionForecast`` per mission with a full window.
    ``scenarios``: each mission's Scenario by mission id where they were given (plan mode and the
    steering check replay the mission's pilot), else None."""

    twin: DigitalTwin
    mode: str
    n_rows: int
    missions: tuple[MissionForecast, ...]
    scenarios: Any = None

    def __iter__(self):
        return iter(self.missions)


@dataclass
class StepResult:
    """What the twin says at time t: forecast (H, n_states, original units), step errors (H,), score, alarm."""

    t: float
    forecast: np.ndarray
    step_errors: np.ndarray
    score: float
    alarm: bool


class TwinStream:
    """Causal streaming: push one sample (state + control) at a time; bounded state (last W samples)."""

    def __init__(self, twin: DigitalTwin):
        self.twin = twin
        self._buf: deque = deque(maxlen=twin.window)

    def push(self, row) -> StepResult | None:
        """Feed one sample (dict or Series with t and the twin's features); None until the window is full."""
        tw = self.twin
        try:
            t = float(row["t"])
            vals = np.array([float(row[c]) for c in tw.features])
        except KeyError as e:
            raise TwinMismatchError(f"sample lacks {e.args[0]!r}; the {tw.vessel} twin needs t and "
                                    f"{', '.join(tw.features)}") from None
        if not np.isfinite(vals).all():
            raise DataError("sample has NaN or infinite feature values")
        self._buf.append((t, tw.scaler_.transform(vals[None])[0].astype(np.float32)))
        if len(self._buf) < tw.window:
            return None
        Z = np.stack([z for _, z in self._buf])
        ny = len(tw.state_features)
        idx, yw, uw, uf = windows(Z[:, :ny], Z[:, ny:], tw.window, tw.horizon, "causal")
        pred, resid = tw._step_errors(yw[-1:], uw[-1:], uf[-1:])
        step_err = np.linalg.norm(resid[0], axis=-1)
        s = float(step_err.max() if tw.reduce == "max" else step_err.mean())
        fc = pred[0] * tw.scaler_.scale_[:ny] + tw.scaler_.data_min_[:ny]
        return StepResult(self._buf[-1][0], fc, step_err, s, s > tw.threshold_)
