"""Shared builders: a tiny single-device scenario and a textbook device profile."""

from __future__ import annotations

import gc
import os
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import Phase, settings

# The suite runs the source, not the compiled accelerator (make accel): it monkeypatches module
# functions and hands the models stand-in objects, which compiled code would not accept.
# tests/kernel/test_accel.py runs the goldens compiled. COHORTSIM_PURE=0 overrides.
os.environ.setdefault("COHORTSIM_PURE", "1")

from cohortsim.config.loading import validate_scenario  # noqa: E402
from cohortsim.config.scenario import Scenario  # noqa: E402

if "mutmut" in sys.modules:
    # Under mutmut (make mutation): no "explain" phase. Its line tracer, stacked on mutmut's
    # own call tracking, crashed CPython 3.11 (segfaults in the tracer and in contextvars).
    settings.register_profile("mutation", phases=[Phase.explicit, Phase.reuse, Phase.generate,
                                                  Phase.target, Phase.shrink], database=None)
    settings.load_profile("mutation")


# The sharpest checks first. mutmut hands each mutant the tests that reach its function in no
# useful order and stops at the first failure, so a kernel mutant would otherwise run dozens of
# simulations before the one that sees it. It names the mutant in MUTANT_UNDER_TEST: the tests
# of the mutant's own package go first, and for the simulation's packages the micro golden
# (every record of seven short runs, fastest case first) goes before them.
_MICRO = "tests/kernel/test_micro_golden.py::test_a_short_run"
_SHORT = "tests/kernel/test_kernel_short_golden.py::test_short_runs"
_FIRST_FOR = {"kernel": (_MICRO, _SHORT, "tests/kernel/"), "models": (_MICRO, "tests/models/", _SHORT),
              "metrics": (_MICRO, "tests/metrics/"), "protocol": ("tests/protocol/", _MICRO),
              "config": ("tests/config/",), "schedulers": ("tests/schedulers/", _MICRO),
              "gate": ("tests/test_gate.py", "tests/test_gate_files.py"), "compare": ("tests/test_compare.py",),
              "sweep": ("tests/test_sweep.py", "tests/test_sweep_spec.py"), "atomic": ("tests/test_atomic.py",),
              "workers": ("tests/test_workers.py",), "env": ("tests/env/",),
              "recordings": ("tests/recordings/test_messages.py", "tests/recordings/"),
              "formats": ("tests/recordings/test_formats.py", "tests/recordings/"),
              "calibration": ("tests/calibration/test_by_hand.py", "tests/calibration/test_parts.py",
                              "tests/calibration/test_report.py", "tests/calibration/"),
              "errors": ("tests/config/", "tests/core/"),
              "stats": ("tests/core/", "tests/test_compare.py")}
_MICRO_SPEED = ("congested-channel", "fault-sprint local", "paper-4devices", "jackal-battery-dies",
                "fault-sprint auction", "fault-storm", "spot-out-of-range")


def _priority(item: pytest.Item, first: tuple[str, ...]) -> tuple[int, int]:
    for rank, prefix in enumerate(first):
        if item.nodeid.startswith(prefix):
            speed = next((i for i, name in enumerate(_MICRO_SPEED) if name in item.nodeid), 0)
            return rank, speed if prefix == _MICRO else 0
    return len(first), 0


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    if "mutmut" in sys.modules:
        mutant = os.environ.get("MUTANT_UNDER_TEST", "")
        parts = mutant.split(".")
        # cohortsim.PACKAGE.…, or cohortsim.core.MODULE / cohortsim.experiments.MODULE
        package = "" if parts[0] != "cohortsim" else parts[2] if parts[1] in ("core", "experiments") else parts[1]
        first = _FIRST_FOR.get(package, (_MICRO, _SHORT))
        items.sort(key=lambda item: _priority(item, first))  # stable: the rest keep their order


@pytest.fixture(scope="session", autouse=True)
def _fresh_caches_under_mutmut():
    """mutmut forks each mutant from a process that has already run the tests: the profile
    cache and the bundled-file tables would hand a mutant what the unmutated code read. Each
    mutant's session starts them empty (outside mutmut there is nothing to clear)."""
    if "mutmut" in sys.modules:
        from cohortsim.config import loading

        loading._PROFILES.clear()
        loading.bundled_devices.cache_clear()
    yield


@pytest.fixture(autouse=True)
def _garbage_collected_between_tests_under_mutmut():
    """Under mutmut, no garbage collection inside a test: it runs once the test is over.

    An unfinished run's processes (a run stopped at ``until``) are generators in reference
    cycles; the collector closes them, running their ``finally`` blocks, wherever it happens to
    start. Inside a call that mutmut's first phase is tracking, those blocks' own tracked calls
    reset its context variable out of order, and CPython 3.11 raises LookupError (or crashes).
    Collected between tests, they run outside any tracked call."""
    if "mutmut" not in sys.modules:
        yield
        return
    gc.disable()
    try:
        yield
    finally:
        gc.enable()
        gc.collect()


def textbook_profile(service: dict[str, Any], *, capacity_wh: float = 1000.0,
                     mains: bool = True, cpu_service: dict[str, Any] | None = None) -> dict[str, Any]:
    """A one-GPU device whose 'yolo' stage has the given service distribution; no throttling."""
    return {
        "name": "textbook",
        "compute": {"gpu_slots": 1, "vram_mb": 8000, "cpu_slots": 1, "ram_mb": 16000},
        "stages": {"yolo": {"gpu": service, "cpu": cpu_service, "vram_mb": 100, "ram_mb": 10}},
        "power": {"cpu_idle_w": 5.0, "cpu_peak_w": 25.0, "gpu_idle_w": 10.0, "gpu_peak_w": 110.0,
                  "payload_base_w": 3.0, "radio_tx_w": 2.0, "radio_rx_w": 1.0,
                  "platform_base_w": 40.0, "motion_w_per_mps": 0.0},
        "battery": {"capacity_wh": capacity_wh, "cutoff_soc": 0.05, "mains_powered": mains},
        "thermal": {"r_th_k_per_w": 0.1, "tau_s": 60.0, "throttle_c": 500.0},
        "radio": {"tx_power_dbm": 18.0},
        "mobility": {"max_speed_mps": 0.0},
    }


def write_profile(tmp_path: Path, profile: dict[str, Any], name: str = "textbook") -> str:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(profile))
    return str(path)


def single_queue_scenario(profile_path: str, *, fps: float, arrival: str, duration_s: float,
                          seed: int = 0) -> Scenario:
    """One host with one single-stage pipeline: an M/G/1 queue (local execution)."""
    data = {
        "name": "single-queue",
        "duration_s": duration_s,
        "seed": seed,
        "telemetry_interval_s": 100.0,
        "area": {"width_m": 10, "height_m": 10},
        "network": {"topology": "access_point", "access_point_position_m": [5, 5],
                    "shadowing": {"sigma_db": 0.0}},
        "fleet": [{"id": "dev", "profile": profile_path, "role": "host", "position_m": [5, 5],
                   "pipelines": [{"name": "p", "stages": ["yolo"], "fps": fps, "arrival": arrival,
                                  "latency_budget_s": 1000.0, "max_in_flight": 1_000_000}]}],
    }
    return validate_scenario(data)


@pytest.fixture
def paper_dict() -> dict[str, Any]:
    """The bundled paper scenario as a plain dict (for mutation)."""
    from cohortsim.config.loading import bundled_scenarios

    return yaml.safe_load(bundled_scenarios()["paper-3robots"].read_text())
