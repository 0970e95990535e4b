"""ODDIT: digital-twin out-of-distribution detection for autonomous vessels."""
__version__ = "0.1.0"
