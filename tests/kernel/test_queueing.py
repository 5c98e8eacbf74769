"""Queueing validation: the kernel against M/M/1 and M/D/1 theory (Ciw-style)."""

from __future__ import annotations

import pytest

import cohortsim as cs
from tests.conftest import single_queue_scenario, textbook_profile, write_profile

LAM, MU = 5.0, 10.0  # arrivals/s, services/s
RHO = LAM / MU


def _run(tmp_path, service, duration_s=20_000.0):
    prof = write_profile(tmp_path, textbook_profile(service))
    sc = single_queue_scenario(prof, fps=LAM, arrival="poisson", duration_s=duration_s, seed=3)
    return cs.run(sc, "local")


@pytest.mark.heavy
def test_mm1_mean_wait_and_utilisation(tmp_path):
    s = _run(tmp_path, {"kind": "exponential", "mean_s": 1 / MU})
    pipe = s.hosts["dev"]["pipelines"]["p"]
    wq_theory = RHO / (MU - LAM)  # M/M/1 mean wait in queue
    assert pipe["queue_wait_mean_s"] == pytest.approx(wq_theory, rel=0.05)
    assert s.devices["dev"]["gpu_util"] == pytest.approx(RHO, rel=0.05)
    assert pipe["dropped"] == 0
    # Little's law on the whole system: L = lambda W, with W = Wq + 1/mu
    assert pipe["latency_mean_s"] == pytest.approx(wq_theory + 1 / MU, rel=0.05)


@pytest.mark.heavy
def test_md1_matches_pollaczek_khinchine(tmp_path):
    s = _run(tmp_path, {"kind": "deterministic", "value_s": 1 / MU})
    pipe = s.hosts["dev"]["pipelines"]["p"]
    wq_pk = RHO / (2 * MU * (1 - RHO))  # P-K with zero service variance
    assert pipe["queue_wait_mean_s"] == pytest.approx(wq_pk, rel=0.05)
    assert pipe["service_mean_s"] == pytest.approx(1 / MU, rel=1e-9)


@pytest.mark.heavy
def test_lognormal_service_mean_and_pk(tmp_path):
    cv = 0.5
    s = _run(tmp_path, {"kind": "lognormal", "mean_s": 1 / MU, "cv": cv})
    pipe = s.hosts["dev"]["pipelines"]["p"]
    es2 = (1 / MU) ** 2 * (1 + cv**2)
    wq_pk = LAM * es2 / (2 * (1 - RHO))
    assert pipe["service_mean_s"] == pytest.approx(1 / MU, rel=0.02)
    assert pipe["queue_wait_mean_s"] == pytest.approx(wq_pk, rel=0.07)
