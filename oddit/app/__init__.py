"""The library side of the dashboard: a mission played live, and background jobs (no Streamlit here)."""
