"""The digital twin: ReLiNet forecaster (DTM) + autoencoder capability (DTC).

``DigitalTwin`` loads torch only to train, so that the light parts of this package
(``installed``, ``profiles``) and the twin's scoring can be imported without it.
"""
from .profiles import PROFILES, Profile, get_profile

__all__ = ["DigitalTwin", "PROFILES", "Profile", "get_profile"]


def __getattr__(attr: str):
    if attr == "DigitalTwin":
        from . import twin

        return twin.DigitalTwin
    raise AttributeError(f"module {__name__!r} has no attribute {attr!r}")
