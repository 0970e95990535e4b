"""Start the dashboard (``make run``): ``streamlit run app.py`` with the warm-up started first.

A plain ``streamlit run`` runs nothing until the first browser connects, and that first view then
pays for every import (pandas, plotly, the simulator's compiled kernels from Numba's cache: about
2 s on a 2-core machine).  Here the background warm-up (``oddit.app.warmup``) starts in the
server's own process as soon as Streamlit is imported, before the server starts, so that work
overlaps the server's start and the browser's loading of the page; the pages find it done, or wait
on the same imports.

    python serve.py [streamlit run options, e.g. --server.port 8502]

It lives beside app.py, not in ``oddit/``: the library never imports Streamlit.
"""
from __future__ import annotations

import sys
from pathlib import Path

APP = Path(__file__).resolve().with_name("app.py")


def main(argv: list[str] | None = None) -> int:
    # Streamlit (with pandas and plotly, which it imports) first, in this thread: a warm-up thread
    # importing them at the same time could be handed a partially initialised pandas by Python's
    # import-deadlock detection ("module 'pandas' has no attribute 'Series'"), and the server died.
    from streamlit.web import cli

    from oddit.app.warmup import shared

    shared()                                       # a daemon thread: loads while the server starts

    sys.argv = ["streamlit", "run", str(APP), *(sys.argv[1:] if argv is None else argv)]
    return cli.main()


if __name__ == "__main__":
    sys.exit(main())
