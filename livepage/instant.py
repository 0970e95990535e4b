"""Buttons that act at the instant the browser shows.

``st.button``'s click carries no data, so the server can only guess the instant on screen: the last one
it drew.  On a loaded machine the browser draws a tick behind the server, so a fault injected "now" at
60x started 28 simulated seconds after the clock the instructor saw (bench/app.py).  Here the page's
clock carries the sample index ``k`` of its instant (``clock``), and a listener (a Streamlit custom
component, ``st.components.v2``, drawing nothing) takes the clicks on the buttons named to it and sends
the ``k`` of the clock on screen instead; the server then calls the button's action with that ``k``.

The buttons stay Streamlit's own (drawn and greyed at once with the clock; a component's own DOM is
updated a tick late at times).  Without the listener (a test, a browser without JavaScript modules)
a click is the button's own, at the instant the server drew it."""
from __future__ import annotations

from typing import Callable

import streamlit as st

KEY = "instant_listener"

JS = """
export default function({ data, setTriggerValue }) {
    window.odditInstant = { keys: data.keys, send: setTriggerValue };
    if (!window.odditInstantListening) {
        window.odditInstantListening = true;
        // capture phase on the document: before React's handler on the app's root, which it then never sees
        document.addEventListener('click', (ev) => {
            const o = window.odditInstant;
            const button = ev.target instanceof Element ? ev.target.closest('button') : null;
            if (!o || !button || button.disabled) return;
            const key = o.keys.find(k => button.closest('.st-key-' + k));
            const clock = [...document.querySelectorAll('.oddit-clock')].find(e => e.offsetParent !== null);
            if (!key || !clock) return;
            ev.stopPropagation();
            ev.preventDefault();
            o.send('clicked', { key: key, k: Number(clock.dataset.k) });
        }, true);
    }
    return () => { if (window.odditInstant && window.odditInstant.send === setTriggerValue) window.odditInstant = null; };
}
"""

_listener = st.components.v2.component("oddit_instant", js=JS, isolate_styles=False)


def clock(k: int, text: str, tag: str = "span") -> str:
    """HTML for the clock on screen (``st.markdown(..., unsafe_allow_html=True)``): ``text`` carrying the
    ``k`` of its instant, the one a click on an instant button acts at."""
    return f"<{tag} class='oddit-clock' data-k='{int(k)}'>{text}</{tag}>"


class InstantButtons:
    """The buttons of one view that act at the instant on screen: draw each with ``button``, then call
    ``listen`` once, after them."""

    def __init__(self) -> None:
        self.actions: dict[str, tuple[Callable[..., None], tuple]] = {}

    def button(self, where, label: str, *, key: str, k: int, on_click: Callable[..., None], args: tuple = (),
               **kwargs) -> None:
        """``where.button(label, ...)`` whose click calls ``on_click(k_shown, *args)``: ``k_shown`` is the
        clock's on screen (the listener's), or ``k``, the instant drawn now (the button's own click)."""
        self.actions[key] = (on_click, args)
        where.button(label, key=key, on_click=on_click, args=(int(k), *args), **kwargs)

    def listen(self) -> None:
        actions = dict(self.actions)

        def clicked() -> None:
            got = st.session_state[KEY].clicked
            if isinstance(got, dict) and got.get("key") in actions:
                on_click, args = actions[got["key"]]
                on_click(int(got["k"]), *args)

        _listener(key=KEY, data={"keys": list(actions)}, height=0, on_clicked_change=clicked)
