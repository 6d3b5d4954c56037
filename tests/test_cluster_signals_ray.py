"""A local Ray cluster started by the bench is stopped on SIGTERM, its finished rows kept
(the test of tests/test_cluster_signals.py, on Ray; a file of its own so that both run at once)."""

from __future__ import annotations

from test_cluster_signals import stop_a_local_cluster


def test_timeouts_then_sigterm_stop_a_local_ray_cluster_and_keep_the_journal(tmp_path):
    stop_a_local_cluster(tmp_path, "ray")
