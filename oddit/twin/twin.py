"""DigitalTwin = DTM (ReLiNet forecaster) + DTC (autoencoder on forecasts) + mean+3std threshold.

At every time t with a full window the twin forecasts t+1..t+H (``forecasts``) and the autoencoder
reconstructs each predicted step; the step errors (``step_errors``) are what the paper's ODDIT
scores on, its threshold ``threshold_`` is mean + 3 std of the step errors of the predicted training
states.  The twin makes no alarm: detectors do (``oddit.detect``), on the twin's public frames.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterator, NamedTuple

import numpy as np
import pandas as pd

from .. import __version__
from ..errors import ConfigError, DataError, NotFittedError, TwinFormatError, TwinMismatchError
from ..vessels import MEASURED, UNITS, get_vessel
from .inference import AutoencoderForward, ReLiNetConfig, ReLiNetForward
from .manifest import FORMAT_VERSION, read_manifest
from .profiles import Profile, get_profile
from .scaling import MinMaxScaler
from .windows import FUTURE_CONTROLS, window_index, windows

if TYPE_CHECKING:
    from .fitting import TrainingSet

__all__ = ["DigitalTwin", "Forecasts", "MissionForecast", "mean_plus_3std", "FORMAT_VERSION"]

W_DEFAULT = H_DEFAULT = 60
BODY_CURRENT = ("u_c", "v_c")    # a body-axes current's features [m/s] (Profile.current_axes)
REDUCE = ("max", "mean")
Progress = Callable[[int, int], None] | None
_CHUNK = 2048  # windows per forward pass when scoring
WEIGHTS = "weights.npz"  # the twin's weights, beside manifest.json
_STREAM = _CHUNK  # windows in memory at once when only the scores are asked for: memory independent of the log


def mean_plus_3std(values) -> float:
    """The paper's threshold rule on training values (computed in their own precision, as the twin always has)."""
    v = np.asarray(values)
    if v.size == 0 or not np.isfinite(v).all():
        raise DataError("the paper's threshold needs finite training values")
    return float(v.mean() + 3 * v.std())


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
        missions; fitting and scoring in plan mode need each mission's plan (``plans=``).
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
    world : "paper" | "realistic"
        The world of the training missions (``oddit.sim.instruments``), recorded in the manifest
        (older twins read as "paper").  Data whose ``world`` column names the other world is refused
        (``check``) unless ``any_world`` is set True on purpose (``oddit score --any-world``); a log
        without the column (a real vessel's) is of no stated world and accepted.
    card : VesselCard or None
        A vessel ODDIT does not simulate (``oddit.cards``): its features are the card's states and
        controls (and its current where the card has one and ``current`` is observed), ``vessel`` is
        the card's name; it trains and scores on logs read through the card, and has no plan mode.
    """

    def __init__(self, vessel: str, maneuver: str | None = None, profile: str | Profile = "quick",
                 future_controls: str = "causal", reduce: str = "max", window: int = W_DEFAULT,
                 horizon: int = H_DEFAULT, seed: int = 0, current: str = "observed", fidelity: str = "robust",
                 world: str = "paper", card=None):
        from ..cards import VesselCard
        from ..sim.instruments import check_world
        from ..sim.scenario import FIDELITIES
        from ..vessels import VESSEL_NAMES
        from ..vessels.base import CURRENT_OBSERVATION

        if card is not None:
            if not isinstance(card, VesselCard):
                raise ConfigError(f"card must be a VesselCard (oddit.cards.load_card); got {type(card).__name__}")
            if card.name in VESSEL_NAMES:
                raise ConfigError(f"card {card.name!r} carries a simulated vessel's name: name the card's vessel "
                                  f"otherwise, or train a {card.name} twin without a card")
            if current not in CURRENT_OBSERVATION:
                raise ConfigError(f"unknown current observation {current!r}; expected one of "
                                  f"{', '.join(CURRENT_OBSERVATION)}")
            if future_controls == "plan":
                raise ConfigError(f"plan mode runs the vessel's own pilot, which card vessel {card.name!r} has not "
                                  "(ODDIT does not simulate it); train it causal or recorded")
            vessel = card.name
        else:
            get_vessel(vessel).twin_controls(current)      # a clear error for an unknown vessel or option
        self.card = card
        if fidelity not in FIDELITIES:
            raise ConfigError(f"unknown fidelity {fidelity!r}; expected one of {', '.join(FIDELITIES)}")
        self.current = current
        self.fidelity = fidelity
        self.world = check_world(world)
        self.any_world = False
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
        """The twin's conventional name, as the shipped folders: ``vessel-maneuver[-unobserved]`` (a card
        vessel's: ``vessel[-unobserved]``)."""
        base = self.vessel if self.card is not None else f"{self.vessel}-{self.maneuver}"
        return base + ("" if self.current == "observed" else f"-{self.current}")

    @property
    def state_features(self) -> tuple[str, ...]:
        return self.card.states if self.card is not None else get_vessel(self.vessel).feature_states

    @property
    def control_features(self) -> tuple[str, ...]:
        if self.card is not None:
            c = self.card
            return c.controls + ((c.current,) if c.current and self.current == "observed" else ())
        controls = get_vessel(self.vessel).twin_controls(self.current)
        if "Vc" in controls and self._profile().current_axes == "body":
            i = controls.index("Vc")
            controls = controls[:i] + BODY_CURRENT + controls[i + 1:]
        return controls

    @property
    def columns(self) -> tuple[str, ...]:
        """The log columns the features are read from: the features, a body-axes current's u_c and v_c
        read from Vc, beta_c and psi (``Profile.current_axes``)."""
        f = self.features
        if BODY_CURRENT[0] not in f:
            return f
        read = {c: ("Vc", "beta_c", "psi") for c in BODY_CURRENT}
        return tuple(dict.fromkeys(c for x in f for c in read.get(x, (x,))))

    def _profile(self) -> Profile:
        return getattr(self, "profile_", None) or get_profile(self.profile, self.name)

    @property
    def features(self) -> tuple[str, ...]:
        return self.state_features + self.control_features

    @property
    def heading(self) -> str:
        """How the twin sees psi (``Profile.heading``): "absolute" (the paper's) or "relative"."""
        return self._profile().heading

    @property
    def _psi(self) -> int | None:
        """The column of psi among the state features of a heading-invariant twin, else None."""
        return self.state_features.index("psi") if self.heading == "relative" and "psi" in self.state_features \
            else None

    @property
    def dtc_features(self) -> tuple[str, ...]:
        """The autoencoder's inputs, in order: every feature, bar psi in a heading-invariant twin."""
        p = self._psi
        return self.features if p is None else self.features[:p] + self.features[p + 1:]

    def _dtc_input(self, Y: np.ndarray, U: np.ndarray) -> np.ndarray:
        """[states, controls] along the last axis without psi where the twin is heading-invariant."""
        p = self._psi
        if p is not None:
            Y = np.delete(Y, p, axis=-1)
        return np.concatenate([Y, U.astype(Y.dtype, copy=False)], axis=-1)

    def _heading_ref(self, Y: np.ndarray, idx: np.ndarray) -> np.ndarray | None:
        """(n,) per present row t, what the window frame subtracts from a normalised psi:
        (psi_t - lo)/sc + lo/sc, so a window's psi reads (psi - psi_t - lo)/sc on the scale of the
        relative headings seen in training (``_relative_range``); None for an absolute twin."""
        p = self._psi
        if p is None:
            return None
        return Y[idx, p] + np.float32(self.scaler_.data_min_[p] / self.scaler_.scale_[p])

    def cut_windows(self, Y, U, mode: str, stride: int = 1, with_targets: bool = False, idx=None):
        """``windows.windows`` of one mission's normalised arrays, in the twin's frame: a heading-invariant
        twin's psi relative to the present sample's."""
        out = windows(Y, U, self.window, self.horizon, mode, stride, with_targets, idx)
        ref = self._heading_ref(Y, out[0]) if out[0].size else None
        if ref is not None:
            p = self._psi
            out[1][..., p] -= ref[:, None]
            if with_targets:
                out[4][..., p] -= ref[:, None]
        return out

    def _absolute(self, pred: np.ndarray, Y: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """Forecasts (n, H, n_states) of the windows at ``idx`` from the twin's frame back to the
        normalised scale of ``Y`` (a heading-invariant twin's psi: plus the present heading)."""
        ref = self._heading_ref(Y, idx)
        if ref is not None and len(pred):
            pred = pred.copy()
            pred[..., self._psi] += ref[:, None]
        return pred

    def check(self, missions: pd.DataFrame) -> pd.DataFrame:
        """``missions`` sorted by mission and t, after raising the error that scoring them would raise
        (another vessel's data, a missing feature column, NaN, time going back), before any work.
        A frame without a ``mission`` column is one mission, 0."""
        if not isinstance(missions, pd.DataFrame):
            raise DataError("missions must be a DataFrame with columns mission, t and the twin's features")
        other = missions.attrs.get("vessel")
        if other and other != self.vessel:
            raise TwinMismatchError(f"data of vessel {other!r} given to a {self.vessel} twin")
        if "world" in missions.columns and not self.any_world:
            worlds = sorted(set(missions["world"].astype(str)) - {self.world})
            if worlds:
                raise TwinMismatchError(f"data of the {', '.join(worlds)} world given to a twin of the {self.world} "
                                        f"world: use a {worlds[0]} twin (`oddit twins` lists each twin's world), or "
                                        "score it on purpose with `oddit score --any-world`")
        missing = [c for c in ("t", *self.columns) if c not in missions.columns]
        if missing:
            raise TwinMismatchError(f"data lacks column(s) {', '.join(missing)} that the {self.vessel} twin needs "
                                    f"(columns: {', '.join(self.columns)})")
        # a canonical vessel column this vessel does not report (UNITS names every canonical column)
        v = get_vessel(self.vessel) if self.card is None else None
        extra = [] if v is None else sorted((set(UNITS) & set(missions.columns)) - set(v.outputs)
                                            - {"t", "U", "Vc", "beta_c"} - {MEASURED[c] for c in v.outputs if c in MEASURED})
        if extra:
            raise TwinMismatchError(f"data has column(s) {', '.join(extra)} that a {self.vessel} does not have; "
                                    f"is it another vessel's? ({self.vessel} columns: {', '.join(v.outputs)})")
        df = missions if "mission" in missions.columns else missions.assign(mission=0)
        try:
            vals = df[list(self.columns)].to_numpy(dtype=float)
        except (TypeError, ValueError):
            raise DataError(f"feature columns must be numeric: {', '.join(self.columns)}") from None
        bad = [c for c, ok in zip(self.columns, np.isfinite(vals).all(axis=0)) if not ok]
        if bad:
            first = int(np.flatnonzero(~np.isfinite(vals).all(axis=1))[0])
            raise DataError(f"NaN or infinite values in column(s) {', '.join(bad)} (first at row {first}); "
                            "every feature must be a finite number (no gap policy: drop or fill such rows first)")
        _check_time(df)
        return df.sort_values(["mission", "t"], kind="stable")

    def _raw(self, g: pd.DataFrame) -> np.ndarray:
        """One mission's feature values (n, n_features) in SI units; a heading-invariant twin's psi
        unwrapped (a wrapped log's 2 pi jumps are no change of heading); a body-axes current from Vc,
        beta_c and psi (``Profile.current_axes``)."""
        f = self.features
        if BODY_CURRENT[0] in f:
            vc = g["Vc"].to_numpy(dtype=float)
            rel = g["beta_c"].to_numpy(dtype=float) - g["psi"].to_numpy(dtype=float)   # off the bow
            body = {"u_c": vc * np.cos(rel), "v_c": vc * np.sin(rel)}
            X = np.column_stack([body[c] if c in body else g[c].to_numpy(dtype=float) for c in f])
        else:
            X = g[list(f)].to_numpy(dtype=float, copy=True)
        if self._psi is not None:
            X[:, self._psi] = np.unwrap(X[:, self._psi])
        return X

    def _arrays(self, df: pd.DataFrame):
        """Per mission: (mission id, frame, normalised Y, normalised U)."""
        ny = len(self.state_features)
        for m, g in df.groupby("mission", sort=True):
            Z = self.scaler_.transform(self._raw(g)).astype(np.float32)
            yield m, g, Z[:, :ny], Z[:, ny:]

    def _relative_range(self, df: pd.DataFrame) -> tuple[float, float]:
        """The least and greatest psi - psi_t [rad] over every training window and horizon (t - W + 1 ..
        t + H about each present t): a heading-invariant twin's scale for psi."""
        p, W, H = self._psi, self.window, self.horizon
        lo, hi = 0.0, 0.0
        for _, g in df.groupby("mission", sort=True):
            psi = self._raw(g)[:, p]
            if len(psi) < W + H:
                continue
            span = np.lib.stride_tricks.sliding_window_view(psi, W + H)
            d = span - span[:, W - 1:W]
            lo, hi = min(lo, float(d.min())), max(hi, float(d.max()))
        return lo, hi

    # ------------------------------------------------------------------ fit
    def fit(self, missions: pd.DataFrame, progress: Progress = None, plans=None,
            checkpoint: str | os.PathLike | None = None, checkpoint_every: int = 5, resume: bool = False,
            device: str = "cpu") -> "DigitalTwin":
        """Train on normal missions only: prepare (scaler, windows), the DTM's two phases, the DTC,
        then calibrate the threshold.  The steps are in ``oddit.twin.fitting``.  ``plans``: each
        mission's MissionPlan (or Scenario) by mission id, needed by a plan twin (its threshold is on plan forecasts).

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
        prof = self.profile_ = get_profile(self.profile, self.name)   # standard: this twin's searched values
        started = time.perf_counter()
        if self.future_controls == "plan":        # every mission's plan, before the minutes of training
            from .plan import check_plan_pilot, mission_plan
            check_plan_pilot(self.vessel, self.maneuver)
            for m in self.check(missions)["mission"].unique():
                mission_plan(plans, m, self.vessel, self.maneuver)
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
        self._calibrate(data, missions if self.future_controls == "plan" else None, plans, prof.stride)
        self.metrics_["fit_seconds"] = round(time.perf_counter() - started, 1)
        return self

    def _prepare(self, missions: pd.DataFrame, prof: Profile) -> "TrainingSet":
        """Validate normal missions, fit the scaler (sets ``scaler_``, ``data_hash_``) and cut the
        normalised training windows (every ``prof.stride``-th) and rows."""
        df = self.check(missions)
        if "ood" in df.columns and df["ood"].any():
            raise DataError("training data must be normal: it has rows with ood = 1 (train on normal data only)")
        logged = np.ascontiguousarray(df[list(self.columns)].to_numpy(dtype=float))
        self.data_hash_ = hashlib.sha256(logged.tobytes()).hexdigest()[:16]
        X = np.concatenate([self._raw(g) for _, g in df.groupby("mission", sort=True)])
        self.scaler_ = MinMaxScaler().fit(X)
        if self._psi is not None:                     # psi is read relative to the present: scaled as such
            self.scaler_.data_min_[self._psi], self.scaler_.data_max_[self._psi] = self._relative_range(df)
        W, H = self.window, self.horizon
        arrays = list(self._arrays(df))
        mode = _training_controls(self.future_controls, prof)
        parts = [self.cut_windows(Y, U, mode, prof.stride, with_targets=True) for _, _, Y, U in arrays]
        parts = [p for p in parts if p[0].size]
        if not parts:
            raise DataError(f"training missions are shorter than window + horizon = {W + H} samples")
        import torch

        from .fitting import TrainingSet

        yw, uw, uf, yf = (torch.from_numpy(np.concatenate([p[i] for p in parts])) for i in range(1, 5))
        rows = torch.from_numpy(np.concatenate([self._dtc_input(Y, U) for _, _, Y, U in arrays]))
        return TrainingSet(yw, uw, uf, yf, rows, int(df["mission"].nunique()))

    def _calibrate(self, data: "TrainingSet", plan_missions: pd.DataFrame | None = None, plans=None,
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
            for m, g, Y, U in self._arrays(self.check(plan_missions)):
                idx = window_index(len(Y), self.window, self.horizon, stride, with_targets=True)
                if idx.size:
                    parts.append(self._forecast_errors(g, Y, U, idx, "plan", self._plan_of(m, g, plans))[:2])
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
                             AutoencoderForward(w["autoencoder"], len(self.dtc_features), self.profile_.ae_widths))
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
            self._autoencoder = _torch_module(Autoencoder(len(self.dtc_features), self.profile_.ae_widths),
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
    def _plan_of(self, m, g: pd.DataFrame, plans):
        """The mission's pilot, replayed along its log (plan mode)."""
        from .plan import PlanRollout, check_plan_pilot, mission_plan

        check_plan_pilot(self.vessel, self.maneuver)
        return PlanRollout(mission_plan(plans, m, self.vessel, self.maneuver), g)

    def _forecast_errors(self, g: pd.DataFrame, Y, U, idx, mode: str, plan=None):
        """Forecasts (in the twin's frame: ``_absolute`` takes them back), autoencoder residuals and the
        horizon controls fed (normalised) of the windows at rows ``idx`` of one mission, in
        future-controls ``mode`` (``plan``: a ``PlanRollout``)."""
        _, yw, uw, uf = self.cut_windows(Y, U, "causal" if mode == "plan" else mode, idx=idx)
        if mode == "plan":
            uf = self._plan_controls(yw, uw, idx, Y, U, plan)
        pred, resid = self._step_errors(yw, uw, uf)
        return pred, resid, uf

    def _plan_controls(self, yw, uw, idx, Y, U, plan) -> np.ndarray:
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

            def next_controls(k, y, batch=batch, held=held, rows=idx[sl]):
                y = self._absolute(y[:, None], Y, rows)[:, 0]      # the pilot steers on absolute heading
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
        z = self._dtc_input(pred, uf)
        ae = self.forward_[1]
        rec = np.concatenate([ae(z[i:i + _CHUNK]) for i in range(0, len(z), _CHUNK)]) if len(z) else z
        return pred, z - rec

    def normalised(self, missions: pd.DataFrame) -> Iterator[tuple[Any, pd.DataFrame, np.ndarray, np.ndarray]]:
        """Per mission (sorted by id): (mission id, its rows sorted by t, normalised states Y (n, n_states),
        normalised controls U (n, n_controls)), both float32 on the training min-max scale."""
        self._check_fitted()
        yield from self._arrays(self.check(missions))

    def row_errors(self, missions: pd.DataFrame) -> Iterator[tuple[Any, pd.DataFrame, np.ndarray]]:
        """Per mission: (mission id, its rows, (n,) the DTC's reconstruction error of each *measured*
        row [state, control], normalised units): the reactive reference the paper compares with."""
        ae = self.forward_[1]
        for m, g, Y, U in self.normalised(missions):
            z = self._dtc_input(Y, U)
            yield m, g, np.linalg.norm(z - ae(z), axis=-1)

    def step_errors(self, missions: pd.DataFrame, mode: str | None = None,
                    plans=None) -> Iterator[tuple[Any, pd.DataFrame, np.ndarray, np.ndarray]]:
        """Per mission with a full window: (mission id, its rows, rows (n,) of the present t, step errors
        (n, H): the DTC's error of each forecast step t+1..t+H), window chunk by window chunk
        (_STREAM at a time, aligned with the forward passes, so the numbers are those of
        ``forecasts``): memory independent of the log's length."""
        mode = self._mode(mode)
        for m, g, Y, U in self.normalised(missions):
            idx = window_index(len(Y), self.window, self.horizon)
            if not idx.size:
                continue
            err = np.empty((len(idx), self.horizon), dtype=np.float32)
            plan = self._plan_of(m, g, plans) if mode == "plan" else None
            for a in range(0, len(idx), _STREAM):
                chunk = idx[a:a + _STREAM]
                _, resid, _ = self._forecast_errors(g, Y, U, chunk, mode, plan)
                err[a:a + len(chunk)] = np.linalg.norm(resid, axis=-1)
            yield m, g, idx, err

    def _mode(self, mode: str | None) -> str:
        self._check_fitted()
        mode = mode or self.future_controls
        _check_choice("future_controls mode", mode, FUTURE_CONTROLS)
        return mode

    def forecasts(self, missions: pd.DataFrame, mode: str | None = None, plans=None) -> "Forecasts":
        """The DTM's forecasts of ``missions`` in future-controls ``mode``, computed now.

        Pass the result to the detectors' ``score``/``fit`` (``forecasts=``) to share one computation
        between them.  ``plans`` (each mission's MissionPlan, or its Scenario, by mission id) are kept with
        it, as plans alone, for plan mode and the scorers that replay the mission's pilot.  It belongs
        to the caller: the twin keeps nothing, so sessions and threads sharing one twin never see each
        other's data.
        """
        from ..sim.mission import plan_of

        mode = self._mode(mode)
        out = []
        for m, g, Y, U in self.normalised(missions):
            idx = window_index(len(Y), self.window, self.horizon)
            if idx.size:
                plan = self._plan_of(m, g, plans) if mode == "plan" else None
                pred, resid, _ = self._forecast_errors(g, Y, U, idx, mode, plan)
                out.append(MissionForecast(m, g, idx, self._absolute(pred, Y, idx), resid, Y, U))
        if plans is not None:
            items = plans.items() if isinstance(plans, dict) else enumerate(plans)
            plans = {k: plan_of(p) for k, p in items}
        return Forecasts(self, mode, len(missions), tuple(out), plans)

    # ------------------------------------------------------------------ persistence
    def manifest(self) -> dict:
        self._check_fitted()
        prof = getattr(self, "profile_", None) or get_profile(self.profile, self.name)
        return {
            "format_version": FORMAT_VERSION, "oddit_version": __version__,
            "vessel": self.vessel, "maneuver": self.maneuver, "profile": prof.to_dict(),
            "future_controls": self.future_controls, "reduce": self.reduce,
            "window": self.window, "horizon": self.horizon, "seed": self.seed, "current": self.current,
            "fidelity": self.fidelity, "world": self.world,
            "state_features": list(self.state_features), "control_features": list(self.control_features),
            "scaler": self.scaler_.to_dict(), "threshold": self.threshold_, "threshold_rule": "mean+3std",
            "relinet": self.relinet_config_.to_dict(), "data_hash": self.data_hash_,
            "metrics": self.metrics_, "history": self.history_,
            "trained_on": getattr(self, "trained_on_", None),
            **({"card": self.card.to_dict()} if self.card is not None else {}),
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
            from ..cards import VesselCard

            prof = man["profile"]
            card = VesselCard.from_dict(man["card"], where=f"the card in {d}/manifest.json") if "card" in man else None
            twin = cls(man["vessel"], man.get("maneuver"), Profile(**prof), man["future_controls"], man["reduce"],
                       man["window"], man["horizon"], man["seed"], man.get("current", "observed"),
                       man.get("fidelity", "robust"), man.get("world", "paper"), card=card)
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
    """One mission's forecasts: ``frame`` (its rows, sorted by t), ``rows`` (n,) the rows of the present
    t, ``pred`` (n, H, n_states) normalised forecasts (on ``Y``'s scale), ``resid`` (n, H, len(dtc_features))
    autoencoder input minus reconstruction, ``Y`` and ``U`` the mission's normalised states and controls."""

    mission: object
    frame: pd.DataFrame
    rows: np.ndarray
    pred: np.ndarray
    resid: np.ndarray
    Y: np.ndarray
    U: np.ndarray

    @property
    def step_errors(self) -> np.ndarray:
        """(n, H) the DTC's reconstruction error of each forecast step (normalised units)."""
        return np.linalg.norm(self.resid, axis=-1)


@dataclass(frozen=True)
class Forecasts:
    """The forecasts of one missions frame in one future-controls mode, made by ``twin``
    (``DigitalTwin.forecasts``); iterating gives one ``MissionForecast`` per mission with a full window.
    ``plans``: each mission's ``MissionPlan`` by mission id where they were given, else None."""

    twin: DigitalTwin
    mode: str
    n_rows: int
    missions: tuple[MissionForecast, ...]
    plans: dict | None = None

    def __iter__(self):
        return iter(self.missions)

    def require(self, twin: DigitalTwin, missions: pd.DataFrame, mode: str) -> "Forecasts":
        """These forecasts, after checking they were made by ``twin`` in ``mode`` of a frame as long as
        ``missions`` (ConfigError otherwise: pass the Forecasts of these missions)."""
        if self.twin is not twin or self.mode != mode or self.n_rows != len(missions):
            raise ConfigError(f"forecasts made in {self.mode!r} mode of {self.n_rows} rows"
                              f"{'' if self.twin is twin else ' by another twin'} cannot score "
                              f"{len(missions)} rows in {mode!r} mode; pass the Forecasts of these missions")
        return self

    def frame(self, with_forecast: bool = True, with_contributions: bool = True,
              with_step_errors: bool = True) -> pd.DataFrame:
        """One row per mission and present t: mission, t (and ood where given); ``forecast`` (H x state
        features, original units), ``contrib`` (share of the squared reconstruction error per feature at
        the worst horizon step, summing to 1) and ``step_errors`` (H,) on request."""
        tw, parts = self.twin, []
        ny = len(tw.state_features)
        lo, sc = tw.scaler_.data_min_[:ny], tw.scaler_.scale_[:ny]
        for f in self:
            part = pd.DataFrame({"mission": f.mission, "t": f.frame["t"].to_numpy()[f.rows]})
            if "ood" in f.frame.columns:
                part["ood"] = f.frame["ood"].to_numpy()[f.rows]
            err = f.step_errors
            if with_forecast:
                part["forecast"] = list(f.pred * sc + lo)
            if with_step_errors:
                part["step_errors"] = list(err)
            if with_contributions:
                r2 = f.resid[np.arange(len(f.rows)), err.argmax(axis=1)] ** 2
                part["contrib"] = list(r2 / np.maximum(r2.sum(axis=1, keepdims=True), 1e-12))
            parts.append(part)
        if not parts:
            raise DataError(f"no mission is long enough for a full window of {tw.window} samples")
        return pd.concat(parts, ignore_index=True)
