"""Twins: the installed twins with their manifests and forecast quality; train a new one in the background."""
from __future__ import annotations

import re

import pandas as pd
import plotly.express as px
import streamlit as st

import appkit
from oddit import logs
from oddit.errors import OdditError
from oddit.sim.instruments import APP_WORLD, WORLDS
from oddit.sim.scenario import FIDELITIES
from oddit.twin import PROFILES
from oddit.detect.calibration import recommendation
from oddit.detect.recommend import recommended_twin
from oddit.twin.installed import installed_twins, twins_dir, variant_name
from oddit.vessels import VESSELS

NAME = re.compile(r"^[a-z0-9][a-z0-9_-]{0,63}$")


def _name_problem(name: str) -> str | None:
    """Why a new twin cannot take ``name`` (None: it can)."""
    if not NAME.match(name):
        return "The name may use lower-case letters, digits, - and _ (at most 64), starting with a letter or digit"
    if (twins_dir() / name).exists():
        return f"A twin named {name!r} exists already; choose another name (installed twins are never overwritten here)"
    return None

st.title("Twins")
st.caption(f"Installed in this server's twins folder. A twin = ReLiNet forecaster + autoencoder on its forecasts + a threshold "
           "(mean + 3 std of the training step errors). Its recommended detector is chosen on its validation missions; "
           "'best for' names the vessel+manoeuvre it stands for (the installed twin validation ranks best).")
rows, manifests = [], {}
for name, man in installed_twins():
    if man is None:
        rows.append({"twin": name, "vessel": "unreadable manifest"})
        continue
    manifests[name] = man
    m, rec = man.get("metrics", {}), recommendation(twins_dir() / name)
    rows.append({"twin": name, "vessel": man["vessel"], "maneuver": man.get("maneuver"),
                 "recommended detector": rec["detector"] if rec else "not calibrated (oddit calibrate)",
                 "best for": variant_name(man) if recommended_twin(variant_name(man), world=man.get("world", "paper"))
                 == twins_dir() / name else "",
                 "world": man.get("world", "paper"),
                 "profile": man["profile"]["name"], "heading": man["profile"].get("heading", "absolute"),
                 "future controls": man["future_controls"],
                 "current": man.get("current", "observed"), "closed loop": man.get("fidelity", "robust"),
                 "W [s]": man["window"], "H [s]": man["horizon"], "threshold": man["threshold"],
                 "forecast NRMSE": m.get("forecast_nrmse_mean"), "train missions": m.get("train_missions"),
                 "fit [s]": m.get("fit_seconds"), "seed": man["seed"],
                 "trained on": man.get("trained_on") or "",
                 "validation h": rec.get("validation_normal_hours") if rec else None,
                 "validation FA/h": (rec.get("validation", {}).get(rec["detector"], {}).get("false_alarms_per_hour")
                                     if rec else None)})
table = pd.DataFrame(rows)
if table.empty:
    st.info("No twin installed: train one below or run `make twins`.")
else:
    st.dataframe(table, hide_index=True, width="stretch",
                 column_config={"threshold": st.column_config.NumberColumn(format="%.4f"),
                                "forecast NRMSE": st.column_config.NumberColumn(format="%.4f")})

if manifests:
    pick = st.selectbox("Details of", list(manifests), key="twin", bind="query-params")
    man = manifests[pick]
    c = st.columns(2)
    rmse = man.get("metrics", {}).get("forecast_rmse", {})
    if rmse:
        c[0].plotly_chart(px.bar(x=list(rmse), y=list(rmse.values()), labels={"x": "state", "y": "RMSE (original units)"},
                                 title="Forecast RMSE per state over the horizon (training missions)"), key="rmse")
    hist = man.get("history", {})
    if hist:
        h = pd.concat([pd.DataFrame({"epoch": range(1, len(v) + 1), "loss": v, "phase": k}) for k, v in hist.items()
                       if v])
        c[1].plotly_chart(px.line(h, x="epoch", y="loss", color="phase", log_y=True,
                                  title="Training loss per epoch (init, predictor, autoencoder)"), key="hist")
    st.markdown(f"**Features** — states: `{', '.join(man['state_features'])}` · controls: "
                f"`{', '.join(man['control_features'])}`")
    with st.expander("Manifest"):
        st.json({k: v for k, v in man.items() if k != "history"}, expanded=1)

st.subheader("Train a new twin")
c = st.columns(3)
vessel = c[0].selectbox("Vessel", sorted(VESSELS), format_func=lambda n: VESSELS[n].title, key="train_vessel")
maneuver = c[1].selectbox("Manoeuvre", VESSELS[vessel].maneuvers, key="train_maneuver",
                          help="only the manoeuvres this vessel's guidance supports")
profile = c[2].selectbox("Profile", [p for p in PROFILES if p != "paper"], key="train_profile",
                         help="test: a tiny network for trying the workflow (its alarms mean little; the training "
                              "missions are simulated first, so it still takes a minute or more); quick: the shipped "
                              "twins' profile, a few minutes on 2 cores. paper: use `oddit train --profile paper` "
                              "on a GPU machine")
c = st.columns(6)
mode = c[0].radio("Future controls", ["causal", "recorded"], horizontal=True, key="train_mode")
current = c[1].radio("Measured current Vc", ["observed", "unobserved"], horizontal=True, key="train_current",
                     help="observed: Vc is a twin input (the paper's); unobserved: the twin must notice a current "
                          "from the motion (RQ3's second variant)") if VESSELS[vessel].supports_current else "observed"
fidelity = c[2].radio("Closed loop", list(FIDELITIES), horizontal=True, key="train_fidelity",
                      help="the training missions' closed-loop choices: robust (ours, the shipped twins') or mss "
                           "(the MSS SIM scripts'); see docs/simulator.md")
world = c[3].radio("World", list(WORLDS), index=WORLDS.index(APP_WORLD), horizontal=True, key="train_world",
                   help="paper: the paper's clean world; realistic: missions logged through the vessel's instruments "
                        "with a random-walk current and a gusting wind on the surface vessels (docs/simulator.md). "
                        "The twin refuses data of the other world")
seed = int(c[4].number_input("Seed", 0, 1_000_000, 1, key="train_seed"))
suffix = (("" if current == "observed" else "-unobserved") + ("" if fidelity == "robust" else f"-{fidelity}")
          + ("" if world == "paper" else f"-{world}"))
name = c[5].text_input("Name", placeholder=f"{vessel}-{maneuver}-{profile}-{mode}-s{seed}{suffix}", key="train_name")
if st.button("Train", type="primary"):
    name = (name or f"{vessel}-{maneuver}-{profile}-{mode}-s{seed}{suffix}").strip().lower()
    if problem := _name_problem(name):
        st.error(problem)
    else:
        job = appkit.get_jobs().start_training(vessel, maneuver, twins_dir() / name, profile, mode, seed, current,
                                               fidelity, world=world)
        st.toast(f"Training {name} in the background (job {job.id})")

st.subheader("Train on your own logs")
st.caption("Normal missions only (no disturbance: a log whose ood labels mark one is refused; an unlabelled log is "
           f"taken as normal). {logs.LIMITS}. Uploads are kept in this server's data folder only. The twin's own "
           "threshold (the paper rule) comes from these logs; its calibrated rule is fitted on simulated validation "
           "missions of the vessel and manoeuvre, so for logs of another source prefer the paper rule.")
appkit.log_upload("train_log")
kept = {i.name: i for i in logs.stored_logs() if not i.labelled or i.normal}
if not kept:
    st.info("No normal log is kept yet: upload one above.")
else:
    c = st.columns([3, 1, 1])
    picked = c[0].multiselect("Logs", list(kept), format_func=lambda n: kept[n].describe(), key="log_pick",
                              default=[ss_log] if (ss_log := st.session_state.get("train_log")) in kept else None)
    log_vessel = kept[picked[0]].vessel if picked else sorted({i.vessel for i in kept.values()})[0]
    lv = VESSELS[log_vessel]
    c[1].markdown(f"Vessel: **{lv.title}**")
    log_maneuver = c[2].selectbox("They sail", lv.maneuvers, key="log_maneuver",
                                  help="the manoeuvre of these missions: the twin is offered for it on Live twin")
    c = st.columns(5)
    log_profile = c[0].selectbox("Profile", [p for p in PROFILES if p != "paper"], key="log_profile")
    log_mode = c[1].radio("Future controls", ["causal", "recorded"], horizontal=True, key="log_mode")
    log_current = c[2].radio("Measured current Vc", ["observed", "unobserved"], horizontal=True,
                             key="log_current") if lv.supports_current else "observed"
    log_seed = int(c[3].number_input("Seed", 0, 1_000_000, 1, key="log_seed"))
    log_name = c[4].text_input("Name", placeholder=f"{log_vessel}-{log_maneuver}-logs-s{log_seed}", key="log_name")
    if st.button("Train on the logs", type="primary"):
        log_name = (log_name or f"{log_vessel}-{log_maneuver}-logs-s{log_seed}").strip().lower()
        if problem := _name_problem(log_name):
            st.error(problem)
        else:
            try:
                data, what = logs.training_data(picked, log_vessel, log_current)
                job = appkit.get_jobs().start_training(log_vessel, log_maneuver, twins_dir() / log_name, log_profile,
                                                       log_mode, log_seed, log_current, data=data, trained_on=what)
                st.toast(f"Training {log_name} on {len(picked)} log(s) in the background (job {job.id})")
            except OdditError as e:
                st.error(f"Cannot train on these logs: {e}")


st.subheader("A vessel of your own")
st.caption("A vessel ODDIT does not simulate, learnt from its normal logs alone (docs/cards.md): its vessel card says "
           "which column is which quantity and its unit (no card: one is drafted from the first log's header; check "
           "it). The logs are split by mission into training and validation, and the twin is calibrated on them with "
           "sensor faults injected into the validation logs; nothing is simulated. Plan mode, the steering check and "
           "the EKF need the simulator and are not offered.")
with st.form("card_upload", clear_on_submit=True, border=False):
    c = st.columns([2, 3])
    card_file = c[0].file_uploader("Vessel card (.toml, optional)", type=["toml"], key="card_file")
    card_logs = c[1].file_uploader("Its normal logs", type=["csv", "parquet"], accept_multiple_files=True,
                                   key="card_logs", help=logs.LIMITS.split(", sampled")[0] + " each; any sampling, "
                                                         "gaps split a mission (docs/cards.md)")
    if st.form_submit_button("Check and keep them") and card_logs:
        try:
            card, _, notes = logs.save_card_logs([(f.name, f.getvalue()) for f in card_logs],
                                                 card_file.getvalue().decode() if card_file else None)
            st.session_state.update(card_kept=card.name, card_notes=notes, card_error=None)
        except (OdditError, UnicodeDecodeError) as e:
            st.session_state.update(card_error=f"Nothing was kept: {e}", card_notes=())
if st.session_state.get("card_error"):
    st.error(st.session_state["card_error"])
for note in st.session_state.get("card_notes") or ():
    st.caption(f"Kept; {note}.")
kept_cards = {card.name: (card, folder, n) for card, folder, n in logs.card_vessels()}
if kept_cards:
    c = st.columns([3, 1, 1, 2])
    cv = c[0].selectbox("Vessel", list(kept_cards), key="card_pick",
                        format_func=lambda n: f"{n} ({kept_cards[n][2]} log(s), {kept_cards[n][0].length_m:g} m)",
                        index=list(kept_cards).index(st.session_state["card_kept"])
                        if st.session_state.get("card_kept") in kept_cards else 0)
    card_profile = c[1].selectbox("Profile", [p for p in PROFILES if p not in ("paper", "standard")], key="card_profile")
    card_seed = int(c[2].number_input("Seed", 0, 1_000_000, 0, key="card_seed"))
    card_name = c[3].text_input("Name", placeholder=f"{cv}-{card_profile}-s{card_seed}", key="card_name")
    with st.expander(f"The card of {cv}: check it, correct it"):
        from oddit.cards import TABLE_ROLES, card_from_rows, card_rows, card_toml
        from oddit.vessels.columns import UNITS

        card, folder, _ = kept_cards[cv]
        header = logs.card_log_columns(cv)
        with st.form(f"card_form_{cv}", border=False):
            length = st.number_input("Length [m]", 0.1, 1000.0, float(card.length_m), key=f"card_length_{cv}",
                                     help="the vessel's length: injected GNSS faults of 0.1 L scale with it")
            table = st.data_editor(
                pd.DataFrame(card_rows(card)), num_rows="dynamic", hide_index=True, key=f"card_table_{cv}",
                column_config={
                    "quantity": st.column_config.SelectboxColumn("quantity", options=[*UNITS, "mission", "ood"],
                                                                 required=True, help="the canonical name"),
                    "log column": st.column_config.SelectboxColumn("log column", options=header, required=True,
                                                                   help="the log's own column (the first log's header)"),
                    "unit": st.column_config.TextColumn("unit", help="as in the log: deg, kn, rps, ... (converted on read)"),
                    "role": st.column_config.SelectboxColumn("role", options=list(TABLE_ROLES), required=True)})
            if st.form_submit_button("Save the card"):
                try:
                    notes = logs.replace_card(card_from_rows(card, table.to_dict("records"), length))
                    st.session_state.update(card_kept=cv, card_notes=["card saved", *notes], card_error=None)
                    st.rerun()
                except OdditError as e:
                    st.error(f"The card was not saved: {e}")
        st.code(card_toml(card), language="toml")
    if st.button("Train on its logs", type="primary"):
        card_name = (card_name or f"{cv}-{card_profile}-s{card_seed}").strip().lower()
        if problem := _name_problem(card_name):
            st.error(problem)
        else:
            card, folder, _ = kept_cards[cv]
            job = appkit.get_jobs().start_card_training(card, folder / "logs", twins_dir() / card_name, card_profile,
                                                        card_seed)
            st.toast(f"Training {card_name} on {cv}'s logs in the background (job {job.id})")


def _saved(job, cols) -> None:
    if job.status == "done":
        cols[0].success(f"Saved to {job.result}; it is listed above and offered on *Live twin* now.")


# training jobs already finished when this session opened the page are listed already
st.session_state.setdefault("trained_seen", {j.id for j in appkit.get_jobs().jobs() if j.kind == "train"
                                             and j.status == "done"})


@st.fragment(run_every=1.0)
def training_jobs() -> None:
    jobs = [j for j in appkit.get_jobs().jobs() if j.kind == "train"]
    for j in jobs:
        appkit.job_card(j, "epoch {done} / {total}", _saved)
    seen = st.session_state["trained_seen"]
    fresh = {j.id for j in jobs if j.status == "done"} - seen
    if fresh:                       # a twin just finished: list it above without a page refresh
        seen |= fresh
        st.rerun(scope="app")


training_jobs()
