"""Home: what ODDIT is, and where to go."""
import streamlit as st

import appkit

st.title("ODDIT")
st.markdown(
    "**Digital-twin out-of-distribution detection for autonomous vessels.**  \n"
    "A digital twin of each vessel (a ReLiNet forecaster and an autoencoder on its forecasts) predicts the next "
    "minute of the voyage and warns when that future leaves what the twin has seen: *before* the vessel gets there.  \n"
    "Five simulated vessels (Mariner, Container, Remus 100, NPS AUV, Otter); sensor noise, rudder faults and "
    "current spikes as disturbances; every experiment stored and comparable.  \n"
    "The pages open in the *realistic* world (noisy instruments, a wandering current, gusting wind, faults inside "
    "the normal range); the paper's clean world is one click away on each.")
c = st.columns(4)
c[0].page_link("views/live.py", label="Live twin", icon=":material/sailing:",
               help="Play a scenario and watch the twin warn before the disturbance")
c[1].page_link("views/experiments.py", label="Experiments", icon=":material/science:",
               help="Run the paper's RQ1–RQ4 or a custom sweep in the background")
c[2].page_link("views/compare.py", label="Compare runs", icon=":material/compare:",
               help="Tables beside the paper's, boxplots, traces aligned on the onset")
c[3].page_link("views/twins.py", label="Twins", icon=":material/model_training:",
               help="Installed twins, their manifests and forecast quality; train a new one")
st.caption("Start with *Live twin*: pick a vessel and a disturbance, press Run.")


@st.fragment(run_every=None if appkit.warmup().done else 1.0)
def readiness() -> None:
    appkit.warmup_status()
    if appkit.warmup().done and not st.session_state.get("warm_shown"):
        st.session_state["warm_shown"] = True
        st.rerun()               # the whole page: stops this fragment's timer


readiness()
