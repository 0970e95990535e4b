"""Training profiles: ``paper`` (the paper's settings), ``quick`` (shipped twins), ``test`` (CI), and
``standard``: per twin, the hyper-parameters an Optuna search chose on the validation split
(``oddit tune``, ``oddit.eval.tune``), kept in ``standard_profiles.json`` beside this module."""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from ..errors import ConfigError
from .inference import AE_WIDTHS

__all__ = ["Profile", "PROFILES", "get_profile", "standard_profiles", "STANDARD_FILE", "TRAIN_CONTROLS", "HEADINGS",
           "check_heading", "CURRENT_AXES"]

STANDARD_FILE = Path(__file__).with_name("standard_profiles.json")
TRAIN_CONTROLS = ("held", "logged")     # Profile.train_controls
HEADINGS = ("absolute", "relative")     # Profile.heading
CURRENT_AXES = ("speed", "body")        # Profile.current_axes


def check_heading(heading: str) -> str:
    """``heading`` if it is one of HEADINGS, else a ConfigError naming them."""
    if heading not in HEADINGS:
        raise ConfigError(f"unknown heading {heading!r}; expected one of {', '.join(HEADINGS)} (absolute: the paper's "
                          "feature; relative: heading-invariant)")
    return heading


@dataclass(frozen=True)
class Profile:
    """Hyper-parameters of one twin training.

    stride : step between training windows [samples of 1 s].
    epochs_init, epochs_pred : initializer and predictor epochs; epochs_ae : autoencoder epochs.
    ae_widths : the autoencoder's encoder widths (the decoder mirrors them); the paper's 64-32-16-8.
    train_controls : the horizon controls a *causal* twin's forecaster is trained on. ``held``: the
        last control held, as it is scored (the default, and every twin saved before the field);
        ``logged``: the recorded ones, so the forecaster learns the vessel's response to its controls
        and, scored with the held control, forecasts what holding it would do.  Scoring stays causal
        either way.  Recorded and plan twins always train on the logged controls.
    heading : how the twin sees the heading psi. ``absolute``: as logged, the paper's feature (a vessel
        sailing a heading it never sailed in training looks OOD for that alone; every twin saved before
        the field); ``relative``: heading-invariant, psi only through its change within the window
        (psi - psi_t, t the present sample) in the forecaster, and not at all in the autoencoder, so
        no score depends on where north is.
    current_axes : how a twin that observes the current (``current="observed"``) reads it. ``speed``:
        the measured current speed Vc alone, the paper's input (every twin saved before the field);
        ``body``: the current in the vessel's axes, u_c = Vc cos(beta_c - psi) along the heading and
        v_c = Vc sin(beta_c - psi) across it [m/s] (as the vessel models compute it), from the measured
        Vc, beta_c and psi.  A heading-invariant twin sees no absolute heading, so without them the
        current's direction relative to the vessel, which sets how hard it pushes the vessel sideways,
        is unknown to it.
    """

    name: str
    hidden: int
    layers: int
    lr: float
    batch: int
    epochs_init: int
    epochs_pred: int
    stride: int
    epochs_ae: int
    lr_ae: float
    batch_ae: int
    dropout: float = 0.0
    ae_widths: tuple[int, ...] = AE_WIDTHS
    train_controls: str = "held"
    heading: str = "absolute"
    current_axes: str = "speed"

    def __post_init__(self):
        object.__setattr__(self, "ae_widths", tuple(int(w) for w in self.ae_widths))   # JSON gives a list
        if self.train_controls not in TRAIN_CONTROLS:
            raise ConfigError(f"profile {self.name!r}: train_controls {self.train_controls!r}; expected one of "
                              f"{', '.join(TRAIN_CONTROLS)}")
        if self.heading not in HEADINGS:
            raise ConfigError(f"profile {self.name!r}: heading {self.heading!r}; expected one of {', '.join(HEADINGS)}")
        if self.current_axes not in CURRENT_AXES:
            raise ConfigError(f"profile {self.name!r}: current_axes {self.current_axes!r}; expected one of "
                              f"{', '.join(CURRENT_AXES)}")

    def to_dict(self) -> dict:
        return asdict(self)


PROFILES = {
    "paper": Profile("paper", hidden=256, layers=2, lr=0.0025, batch=256, epochs_init=600, epochs_pred=1000,
                     stride=1, epochs_ae=100, lr_ae=0.001, batch_ae=128, dropout=0.25),
    "quick": Profile("quick", hidden=64, layers=2, lr=0.0025, batch=128, epochs_init=30, epochs_pred=60,
                     stride=10, epochs_ae=30, lr_ae=0.002, batch_ae=256, heading="relative",
                     current_axes="body"),
    "test": Profile("test", hidden=16, layers=1, lr=0.005, batch=64, epochs_init=2, epochs_pred=4,
                    stride=30, epochs_ae=4, lr_ae=0.005, batch_ae=256, heading="relative",
                    current_axes="body"),
}


def standard_profiles(path: Path | None = None) -> dict[str, Profile]:
    """The searched ``standard`` profiles by twin name (e.g. ``mariner-waypoint``); an entry searched
    before the heading and current-axes settings trains as the quick profile (``relative``, ``body``)."""
    path = path or STANDARD_FILE
    if not path.exists():
        return {}
    names = {f.name for f in fields(Profile)}
    quick = {"heading": "relative", "current_axes": "body"}
    return {twin: Profile(**{**quick, **{k: v for k, v in entry["profile"].items() if k in names}})
            for twin, entry in json.loads(path.read_text()).items()}


def get_profile(profile: str | Profile, twin: str | None = None) -> Profile:
    """A profile by name; ``standard`` is per twin (``twin``: its name, e.g. ``mariner-waypoint``)."""
    if isinstance(profile, Profile):
        return profile
    if profile == "standard":
        found = standard_profiles()
        if twin not in found:
            raise ConfigError(f"no standard profile has been searched for {twin} yet (searched: "
                              f"{', '.join(sorted(found)) or 'none'}); run `oddit tune` for it, or train with quick")
        return found[twin]
    try:
        return PROFILES[profile]
    except (KeyError, TypeError):
        raise ConfigError(f"unknown profile {profile!r}; expected one of {', '.join([*PROFILES, 'standard'])}") from None
