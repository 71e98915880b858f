"""The protocol the memory fits follow: docs/force-model-protocol.md, by its SHA-256.

The page fixes the terms, the models, the training and held-out runs, the goals and the rule that
picks the table's model, and was committed before the fits. Every fit records :func:`provenance`
(the page and this hash) in the table it writes; tests/laws/test_protocol.py checks that the hash
is the committed page's, so a changed page (a new protocol) cannot pass for the old one.
"""

from __future__ import annotations

#: The protocol page, relative to the source tree's root.
PAGE = "docs/force-model-protocol.md"
#: Its SHA-256 as committed (hex).
SHA256 = "899005729b2f0a7d72f3d5350d91f0012031a81008ca96241a8df807b272f78a"


def provenance() -> dict:
    """Return ``{"page", "sha256"}``: the protocol a fit followed."""
    return {"page": PAGE, "sha256": SHA256}
