"""ODDIT dashboard: ``streamlit run app.py`` (``make run``).

The page scripts live in ``views/``, deliberately not ``pages/``: Streamlit treats a ``pages/``
folder beside the entry script as a legacy multipage app until some session has run
``st.navigation``, so the first deep link on a fresh server (``/live?vessel=...``) would bypass
this file (tests/e2e: ``test_deep_link_on_fresh_server``).
"""
import streamlit as st

import appkit

# a trainer's link (?trainer=true) opens the presenter screen with the sidebar collapsed
st.set_page_config(page_title="ODDIT", page_icon=str(appkit.ICON), layout="wide",
                   initial_sidebar_state="collapsed" if st.query_params.get("trainer") == "true" else "auto")
st.logo(str(appkit.LOGO), icon_image=str(appkit.ICON), size="large")
appkit.warmup()        # the twin's code and the simulator's kernels load in the background from the first view on

PAGES = [
    st.Page("views/home.py", title="Home", icon=":material/home:", default=True),
    st.Page("views/live.py", title="Live twin", icon=":material/sailing:", url_path="live"),
    st.Page("views/experiments.py", title="Experiments", icon=":material/science:", url_path="experiments"),
    st.Page("views/compare.py", title="Compare runs", icon=":material/compare:", url_path="compare"),
    st.Page("views/twins.py", title="Twins", icon=":material/model_training:", url_path="twins"),
]
st.navigation(PAGES).run()
