"""Battery: exact energy integration and shutdown at the cutoff SoC."""

from __future__ import annotations

import pytest

import cohortsim as cs
from cohortsim.config.loading import validate_scenario
from tests.conftest import single_queue_scenario, textbook_profile, write_profile


def _idle_power_w(profile: dict) -> float:
    pw = profile["power"]
    return pw["cpu_idle_w"] + pw["gpu_idle_w"] + pw["payload_base_w"] + pw["platform_base_w"]


def test_constant_load_drains_exactly_p_times_t(tmp_path):
    prof = textbook_profile({"kind": "deterministic", "value_s": 0.01}, capacity_wh=500.0, mains=False)
    path = write_profile(tmp_path, prof)
    # fps tiny: the first frame arrives after the run ends, so power stays at idle all along
    sc = single_queue_scenario(path, fps=1e-6, arrival="periodic", duration_s=3600.0)
    world = cs.World(sc, "local", seed=0)
    world.run()
    assert world.sources[0].stats.generated == 0  # the seed-0 camera phase falls after the run
    p = _idle_power_w(prof)
    dev = world.devices[0]
    used_j = 500.0 * 3600.0 - dev.battery.energy_j
    assert used_j == pytest.approx(p * 3600.0, rel=1e-12)
    assert dev.compute_j == pytest.approx((p - prof["power"]["platform_base_w"]) * 3600.0, rel=1e-12)


def test_busy_load_energy_is_integrated_exactly(tmp_path):
    # deterministic 0.1 s jobs at exactly 2 per second: GPU busy 20 % of the time
    prof = textbook_profile({"kind": "deterministic", "value_s": 0.1}, capacity_wh=500.0, mains=False)
    sc = single_queue_scenario(write_profile(tmp_path, prof), fps=2.0, arrival="periodic", duration_s=1000.0)
    world = cs.World(sc, "local", seed=0)
    world.run()
    dev = world.devices[0]
    busy_s = dev.gpu_busy_s
    pw = prof["power"]
    expected = _idle_power_w(prof) * 1000.0 + (pw["gpu_peak_w"] - pw["gpu_idle_w"]) * busy_s
    assert busy_s == pytest.approx(0.1 * world.sources[0].stats.completed, abs=0.1 + 1e-9)
    assert dev.total_j == pytest.approx(expected, rel=1e-9)
    assert 500.0 * 3600.0 - dev.battery.energy_j == pytest.approx(dev.total_j, rel=1e-12)


def _two_device_scenario(exec_profile: str, host_profile: str, duration_s: float, extra=None) -> dict:
    data = {
        "name": "battery-death",
        "duration_s": duration_s,
        "area": {"width_m": 20, "height_m": 20},
        "network": {"topology": "access_point", "access_point_position_m": [10, 10],
                    "shadowing": {"sigma_db": 0.0}},
        "fleet": [
            {"id": "host", "profile": host_profile, "role": "host", "position_m": [9, 10],
             "pipelines": [{"name": "p", "stages": ["yolo"], "fps": 5.0, "latency_budget_s": 5.0,
                            "max_in_flight": 50}]},
            {"id": "helper", "profile": exec_profile, "role": "executor", "position_m": [11, 10]},
        ],
    }
    data.update(extra or {})
    return data


def test_shutdown_at_cutoff_is_a_failure_and_work_is_reauctioned(tmp_path):
    # the host is slow (1 s per job), the helper fast but with a tiny battery: the auction
    # sends work to the helper until its battery dies, then the host takes it back
    host = textbook_profile({"kind": "deterministic", "value_s": 1.0})
    helper = textbook_profile({"kind": "deterministic", "value_s": 0.05}, capacity_wh=2.0, mains=False)
    sc = validate_scenario(_two_device_scenario(write_profile(tmp_path, helper, "helper"),
                                                write_profile(tmp_path, host, "host"), 600.0))
    s = cs.run(sc, "auction", seed=1, trace=True)
    ev = [e for e in s.events if e[1] == "helper"]
    assert ev and ev[0][2] == "fail:battery"
    t_dead = ev[0][0]
    dev = s.devices["helper"]
    assert dev["failed"] and dev["final_soc"] == pytest.approx(0.05, abs=1e-4)
    # total energy drawn equals the usable charge (0.95 x 2 Wh) at the moment of death
    assert dev["total_energy_wh"] == pytest.approx(0.95 * 2.0, rel=1e-3)
    assert 0 < t_dead < 600
    after = [r for r in s.trace if r["t_start"] > t_dead + 1e-9 and r["outcome"] == "done"]
    assert after and all(r["executor"] == "host" for r in after)
    lost = [r for r in s.trace if r["outcome"] == "lost"]
    lost_frames = {r["frame_id"] for r in lost}
    done_frames = {r["frame_id"] for r in s.trace if r["outcome"] == "done"}
    # a frame whose stage died with the helper was re-auctioned and finished elsewhere
    assert lost_frames and lost_frames <= done_frames
    p = s.hosts["host"]["pipelines"]["p"]
    assert p["reauctions"] >= len(lost_frames)


def test_soc_never_rises_and_mains_never_drains(tmp_path):
    prof = textbook_profile({"kind": "deterministic", "value_s": 0.1})
    sc = single_queue_scenario(write_profile(tmp_path, prof), fps=3.0, arrival="poisson", duration_s=300.0)
    s = cs.run(sc, "local")
    assert s.devices["dev"]["soc_drop_pct"] == 0.0
    assert s.devices["dev"]["energy_wh"] > 0


@pytest.mark.parametrize("part_w", [0.5, 0.125])  # 2 W and 0.5 W in all: above and below 1 W
def test_a_low_draw_high_peak_device_cuts_off_at_the_exact_crossing(tmp_path, part_w):
    # 2 W (or 0.5 W) idle against a peak of over 350 W: a tolerance sized at the peak would
    # shut it down 0.18 s early, at a SoC above its cutoff
    prof = textbook_profile({"kind": "deterministic", "value_s": 0.01}, capacity_wh=0.01, mains=False)
    prof["power"].update({"cpu_idle_w": part_w, "cpu_peak_w": 30.0, "gpu_idle_w": part_w,
                          "gpu_peak_w": 300.0, "payload_base_w": part_w, "platform_base_w": part_w})
    draw_w = 4 * part_w
    sc = single_queue_scenario(write_profile(tmp_path, prof), fps=1e-6, arrival="periodic",
                               duration_s=240.0)
    world = cs.World(sc, "local", seed=0)
    world.run()
    dev = world.devices[0]
    capacity_j = 0.01 * 3600.0
    exact_s = (1.0 - 0.05) * capacity_j / draw_w  # usable energy over a constant draw: 17.1 s at 2 W
    (t, who, kind), = world.events
    assert (who, kind) == ("dev", "fail:battery")
    assert exact_s - 1e-3 <= t <= exact_s + 1e-9  # within 1 ms, and never after the crossing
    # the energy left above the cutoff is at most 1 ms of the draw, and never negative
    assert 0.0 <= dev.battery.energy_j - 0.05 * capacity_j <= draw_w * 1e-3 + 1e-9
