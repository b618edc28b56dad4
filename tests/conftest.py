"""Test-suite configuration: the `crosscheck` marker.

A test marked `crosscheck` compares the Rust core with the reference integrator (the twins agree);
`pytest -m "not crosscheck"` runs only the tests that check facts (the paper's claims, formulas
against geometry, orders, identities) on each implementation on its own, which is what must catch
a bug made the same way in both twins (tests/mutations/catalogue.py checks that it does).
"""

from __future__ import annotations


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "crosscheck: the core against the reference integrator (deselect: -m 'not crosscheck')"
    )
