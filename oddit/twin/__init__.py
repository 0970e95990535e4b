"""The digital twin: ReLiNet forecaster (DTM) + autoencoder capability (DTC)."""
from .profiles import PROFILES, Profile, get_profile
from .twin import DigitalTwin, StepResult, TwinStream

__all__ = ["DigitalTwin", "TwinStream", "StepResult", "PROFILES", "Profile", "get_profile"]
