"""ODDIT dashboard: ``streamlit run app.py`` (``make run``).  Pages live in ``pages/``."""
import streamlit as st

from appkit import ICON, LOGO

st.set_page_config(page_title="ODDIT", page_icon=str(ICON), layout="wide")
st.logo(str(LOGO), icon_image=str(ICON), size="large")

PAGES = [
    st.Page("pages/home.py", title="Home", icon=":material/home:", default=True),
    st.Page("pages/live.py", title="Live twin", icon=":material/sailing:", url_path="live"),
    st.Page("pages/experiments.py", title="Experiments", icon=":material/science:", url_path="experiments"),
    st.Page("pages/compare.py", title="Compare runs", icon=":material/compare:", url_path="compare"),
    st.Page("pages/twins.py", title="Twins", icon=":material/model_training:", url_path="twins"),
]
st.navigation(PAGES).run()
