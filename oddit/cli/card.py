"""``oddit vessel-card``: draft a vessel card from a log's header and values (oddit.cards)."""
from __future__ import annotations

import sys

from .common import check_out, number, read_table

__all__ = ["add_parsers"]


def add_parsers(sub) -> None:
    c = sub.add_parser("vessel-card", help="draft a vessel card (TOML) from a log",
                       description="Draft a vessel card from a log's header and values: which column is which canonical "
                                   "quantity (time, positions, velocities, angles, rudder, propellers, current), the "
                                   "unit each is in (from '[unit]', '(unit)' or a '_deg' suffix, else judged from the "
                                   "values) and the twin's states and controls. Prints what it guessed; check the "
                                   "card, and set the vessel's length, before training on it (docs/cards.md).")
    c.add_argument("--from", dest="log", required=True, metavar="LOG", help="a CSV or Parquet log")
    c.add_argument("--name", default="my-vessel", help="the vessel's name (default my-vessel)")
    c.add_argument("--length", type=number, default=10.0, metavar="M",
                   help="the vessel's length [m] (default 10: a placeholder, set it)")
    c.add_argument("--out", metavar="CARD", help="write the card here (.toml); default print it")
    c.set_defaults(func=cmd_vessel_card)


def cmd_vessel_card(a) -> int:
    from ..cards import card_toml, draft_card, save_card

    out = check_out(a.out, (".toml",)) if a.out else None
    card, notes = draft_card(read_table(a.log), name=a.name, length_m=a.length)
    for k, note in notes.items():
        print(f"{k}: {note}", file=sys.stderr)
    comments = {k: v for k, v in notes.items() if k in card.columns}
    if out is None:
        sys.stdout.write(card_toml(card, comments))
    else:
        save_card(card, out, comments)
        print(f"wrote {out}", file=sys.stderr)
    return 0
