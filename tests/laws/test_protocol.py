"""The protocol cannot be rewritten under the fits: docs/force-model-protocol.md, by its SHA-256.

The page fixes the models, the runs and the goals before any fit (its section 1 says what was
looked at first); every memory fit of the bundled table records the hash of the page it followed
(dragfit.laws.protocol), and so does the choice of the table's model. A changed page is a new
protocol: this test then fails until the fits are redone under it and the hash is updated.
"""

import hashlib

from dragfit.coefficients import load_table
from dragfit.laws import protocol
from tools.expected_results import REPO


def test_the_recorded_hash_is_the_committed_page():
    page = (REPO / protocol.PAGE).read_bytes()
    assert hashlib.sha256(page).hexdigest() == protocol.SHA256


def test_every_fit_and_the_choice_of_the_bundled_table_follow_that_page():
    laws = load_table("bundled").laws
    recorded = [fit["protocol"] for fit in laws["fits"].values()] + [laws["choice"]["protocol"]]
    assert recorded and all(r == protocol.provenance() for r in recorded)
    assert set(laws["fits"]) == {"inflow", "wake"} and laws["choice"]["best"] == laws["best"]
