"""The Live twin page's parts (Streamlit): the sidebar, the session, the shared widgets, and the
tester's and the trainer's views.  Every decision they show is made in ``oddit.app``."""
