"""The digital twin: ReLiNet forecaster (DTM) + autoencoder capability (DTC).

``DigitalTwin`` and friends load torch on first use, so that the light parts of this package
(``installed``, ``profiles``, ``detectors.DETECTORS``) can be imported without it.
"""
from .profiles import PROFILES, Profile, get_profile

__all__ = ["DigitalTwin", "TwinStream", "StepResult", "PROFILES", "Profile", "get_profile"]


def __getattr__(attr: str):
    if attr in ("DigitalTwin", "TwinStream", "StepResult"):
        from . import twin

        return getattr(twin, attr)
    raise AttributeError(f"module {__name__!r} has no attribute {attr!r}")
