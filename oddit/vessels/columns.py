"""The canonical columns every vessel reports: their units and their names in words (no kernels here)."""
from __future__ import annotations

__all__ = ["UNITS", "NAMES", "MEASURED"]

# The position the vessel measured (what its guidance used), beside the true one, by true column:
# equal to it except while position-sensor noise is active.  A real vessel's log holds only these.
MEASURED = {"x": "x_meas", "y": "y_meas", "z": "z_meas"}

# Every canonical column: its unit (SI, radians; propeller speeds in rpm) and its name in words.
UNITS = {"t": "s", "x": "m", "y": "m", "z": "m", "u": "m/s", "v": "m/s", "w": "m/s", "p": "rad/s", "q": "rad/s",
         "r": "rad/s", "phi": "rad", "theta": "rad", "psi": "rad", "delta_r": "rad", "delta_s": "rad",
         "delta_bp": "rad", "delta_bs": "rad", "n": "rpm", "n_left": "rpm", "n_right": "rpm", "Vc": "m/s",
         "beta_c": "rad", "U": "m/s", "x_meas": "m", "y_meas": "m", "z_meas": "m"}
NAMES = {"t": "time", "x": "north position", "y": "east position", "z": "depth", "u": "surge speed",
         "v": "sway speed", "w": "heave speed", "p": "roll rate", "q": "pitch rate", "r": "yaw rate",
         "phi": "roll angle", "theta": "pitch angle", "psi": "heading", "delta_r": "rudder angle",
         "delta_s": "stern-plane angle", "delta_bp": "port bow-plane angle", "delta_bs": "starboard bow-plane angle",
         "n": "propeller speed", "n_left": "left propeller speed", "n_right": "right propeller speed",
         "Vc": "current speed", "beta_c": "current direction", "U": "speed over ground",
         "x_meas": "measured north position", "y_meas": "measured east position", "z_meas": "measured depth"}
