"""The device's power model, stage placement and rate adaptation against their definitions.

Every power figure is a distinct number, so a formula that takes the wrong term cannot pass."""

from __future__ import annotations

import math

import pytest
import simpy

from cohortsim.config.device import DeviceProfile
from cohortsim.config.scenario import FleetMember, Network
from cohortsim.models.compute import place_stage
from cohortsim.models.device import POWER_EWMA_S, Device
from cohortsim.models.mobility import Static
from cohortsim.models.radio import PHY_RATE_MBPS, SENSITIVITY_DBM, RadioModel

LOGN = {"kind": "lognormal", "mean_s": 0.2, "cv": 0.3}


def profile(**changes: object) -> DeviceProfile:
    data = {
        "name": "bench",
        "compute": {"gpu_slots": 2, "vram_mb": 8000, "vram_reserved_mb": 1000, "cpu_slots": 4,
                    "ram_mb": 16000, "cpu_base_util": 0.1, "cpu_util_per_gpu_stage": 0.05},
        "stages": {"yolo": {"gpu": LOGN, "cpu": {"kind": "deterministic", "value_s": 0.9},
                            "vram_mb": 500, "ram_mb": 300},
                   "sam_encoder": {"gpu": LOGN, "cpu": None, "vram_mb": 7500, "ram_mb": 100},
                   "clip_text": {"gpu": None, "cpu": LOGN, "ram_mb": 20000}},
        "power": {"cpu_idle_w": 3.0, "cpu_peak_w": 23.0, "gpu_idle_w": 5.0, "gpu_peak_w": 65.0,
                  "payload_base_w": 7.0, "radio_tx_w": 1.5, "radio_rx_w": 0.75,
                  "platform_base_w": 40.0, "motion_w_per_mps": 11.0},
        "battery": {"capacity_wh": 100.0, "cutoff_soc": 0.05},
        "thermal": {"r_th_k_per_w": 0.2, "tau_s": 60.0, "throttle_c": 80.0},
        "radio": {"tx_power_dbm": 17.0, "antenna_gain_dbi": 2.0},
        "mobility": {"max_speed_mps": 1.5},
    }
    data.update(changes)
    return DeviceProfile.model_validate(data)


def device(p: DeviceProfile | None = None, soc: float = 0.8) -> Device:
    member = FleetMember(id="d", profile="bench", role="host", position_m=[0, 0], initial_soc=soc)
    return Device(simpy.Environment(), 3, member, p or profile(), Static(0.0, 0.0))


def test_idle_power_is_every_idle_term_and_the_platform():
    d = device()
    cpu = 0.1  # the background load
    assert d.cpu_util == pytest.approx(cpu) and d.gpu_util == 0.0
    heat = 3.0 + 20.0 * cpu + 5.0
    assert d.heat_w == pytest.approx(heat)
    assert d.compute_w == pytest.approx(heat + 7.0)
    assert d.power_w == pytest.approx(heat + 7.0 + 40.0)
    # every peak, the platform, and 8 concurrent transfers each way (static: no motion term)
    assert d.max_power_w == pytest.approx(23.0 + 65.0 + 7.0 + 40.0 + 8 * (1.5 + 0.75))
    assert (d.index, d.id, d.role) == (3, "d", "host")
    assert d.eirp_dbm == 19.0 and d.rx_gain_dbi == 2.0


def test_load_changes_move_exactly_their_terms():
    d = device()
    d.busy(0.0, "gpu", 1, 300.0)  # one of two GPU slots, plus its CPU pre/post-processing
    assert d.gpu_util == pytest.approx(0.5)
    assert d.cpu_util == pytest.approx(0.1 + 0.05)
    assert d.ram_busy_mb == 300.0 and d.ram_util == pytest.approx(300 / 16000)
    d.busy(0.0, "cpu", 1, 300.0)  # one of four CPU slots
    assert d.cpu_util == pytest.approx(0.1 + 0.25 + 0.05)
    assert d.heat_w == pytest.approx(3.0 + 20.0 * 0.4 + 5.0 + 60.0 * 0.5)
    d.radio(0.0, 1, 0)
    d.radio(0.0, 0, 2)
    assert d.radio_w == pytest.approx(1.5 + 2 * 0.75)
    assert d.power_w == pytest.approx(d.compute_w + 3.0 + 40.0)
    d.radio(0.0, -1, -2)
    d.busy(0.0, "cpu", -1, 300.0)
    d.busy(0.0, "gpu", -1, 300.0)
    assert (d.n_gpu, d.n_cpu, d.n_tx, d.n_rx, d.ram_busy_mb) == (0, 0, 0, 0, 0.0)
    assert d.power_w == pytest.approx(3.0 + 2.0 + 5.0 + 7.0 + 40.0)


def test_cpu_utilisation_saturates_at_one():
    d = device()
    for _ in range(6):
        d.busy(0.0, "cpu", 1, 0.0)
    assert d.cpu_util == 1.0


def test_down_and_absent_devices_draw_what_is_left():
    d = device()
    d.set_state(0.0, alive=False)  # crashed: compute off, the platform still on
    assert (d.compute_w, d.radio_w, d.power_w) == (0.0, 0.0, 40.0)
    d.set_state(0.0, alive=True, dead_battery=True)  # a flat battery: nothing at all
    assert d.power_w == pytest.approx(3.0 + 2.0 + 5.0 + 7.0)
    d.set_state(0.0, present=False, dead_battery=False)
    assert d.power_w == 0.0 and not d.available
    d.set_state(0.0, present=True, accepting=False)
    assert d.present and not d.available


def test_advance_integrates_energy_heat_utilisation_and_the_power_ewma():
    d = device(soc=0.8)
    p0, e0 = d.power_w, d.battery.energy_j
    d.busy(0.0, "gpu", 1, 0.0)
    p1 = d.power_w
    d.advance(30.0)
    assert d.total_j == pytest.approx(p1 * 30.0)
    assert d.compute_j == pytest.approx((p1 - 40.0) * 30.0)
    assert e0 - d.battery.energy_j == pytest.approx(p1 * 30.0)
    assert d.gpu_busy_s == pytest.approx(0.5 * 30.0)
    assert d.cpu_util_s == pytest.approx(0.15 * 30.0)
    t_inf = 25.0 + d.heat_w * 0.2
    assert d.thermal.temp_c == pytest.approx(t_inf + (25.0 - t_inf) * math.exp(-0.5))
    assert d.mean_power_w == pytest.approx(p1 * (1 - math.exp(-30.0 / POWER_EWMA_S)))
    d.advance(30.0)  # nothing passes at the same instant
    assert d.total_j == pytest.approx(p1 * 30.0)
    assert p0 < p1
    assert d.lines["gpu"].capacity == 2 and d.lines["cpu"].capacity == 4


def test_placement_follows_the_vram_check_and_the_cpu_fallback():
    p = profile()
    yolo = place_stage(p, "yolo")
    assert [pl.processor for pl in yolo] == ["gpu", "cpu"]
    assert yolo[0].mean_s == pytest.approx(0.2) and yolo[1].mean_s == 0.9
    assert yolo[0].dyn_power_w == 60.0 and yolo[1].dyn_power_w == pytest.approx(20.0 / 4)
    assert (yolo[0].slots, yolo[1].slots) == (2, 4)
    assert yolo[0].ram_mb == 300
    # 7500 MiB does not fit in 8000 - 1000 free: no GPU, and no CPU fallback either
    assert place_stage(p, "sam_encoder") == ()
    # more RAM than the device has: infeasible anywhere
    assert place_stage(p, "clip_text") == ()
    assert place_stage(p, "clip_vision") == ()  # not in the profile at all
    no_gpu = profile(compute={"gpu_slots": 0, "vram_mb": 0, "cpu_slots": 2, "ram_mb": 16000})
    assert [pl.processor for pl in place_stage(no_gpu, "yolo")] == ["cpu"]
    d = device()
    assert d.placement["yolo"].processor == "gpu" and d.placement["sam_encoder"] is None


def test_rate_adaptation_picks_the_highest_mcs_with_margin_and_rtt_grows_past_the_knee():
    cfg = Network.model_validate({"phy": {"channel_width_mhz": 40, "noise_figure_db": 0.0,
                                          "rate_margin_db": 2.0, "spatial_streams": 1, "efficiency": 0.6},
                                  "rtt": {"base_s": 0.004, "slope_s_per_db": 0.001, "knee_dbm": -60.0}})
    model = RadioModel(cfg)
    sens = SENSITIVITY_DBM[40]
    for mcs in (0, 3, 7):
        rssi = sens[mcs] + 2.0 + 0.01  # just above MCS mcs with its margin
        st = model.state(rssi)
        assert st.up and st.mcs == mcs
        assert st.rate_bps == pytest.approx(PHY_RATE_MBPS[40][mcs] * 1e6 * 0.6)
    assert model.state(sens[0] + 1.0).mcs == 0  # above sensitivity, below the margin: MCS0
    assert not model.state(sens[0] - 0.01).up
    assert model.state(sens[0] - 0.01) == (False, sens[0] - 0.01, 0.0, math.inf, -1)  # every field
    assert model.state(sens[0]).up and model.state(sens[0]).mcs == 0  # the sensitivity itself is up
    assert model.state(-50.0).rtt_s == pytest.approx(0.004)
    assert model.state(-70.0).rtt_s == pytest.approx(0.004 + 0.001 * 10.0)
    assert model.rssi_dbm(20.0, 2.0, 10.0, 3.0) == pytest.approx(20.0 + 2.0 - model.path_loss_db(10.0) - 3.0)
    assert model.ap_link(25.0, 2.0, 20.0, 10.0, 0.0).rssi_dbm == model.rssi_dbm(20.0, 2.0, 10.0, 0.0)
    assert model.peer_link(18.0, 3.0, 21.0, 1.0, 10.0, 0.0).rssi_dbm == model.rssi_dbm(18.0, 1.0, 10.0, 0.0)


def test_a_fresh_device_starts_idle_up_and_empty():
    d = device()
    assert (d.present, d.alive, d.accepting, d.dead_battery, d.hold_down) == (True, True, True, False, False)
    assert (d.failures, d.queued, d.stages_run, d.n_gpu, d.n_cpu, d.n_tx, d.n_rx) == (0,) * 7
    assert d.backlog_s == {"gpu": 0.0, "cpu": 0.0}
    assert (d.gpu_busy_s, d.cpu_util_s, d.compute_j, d.total_j, d.mean_power_w) == (0.0,) * 5
    assert d.lines["gpu"].capacity == 2 and d.lines["cpu"].capacity == 4
    assert d.lines["gpu"] is not d.lines["cpu"] and d.lines["cpu"].env is d.env
    assert d.battery.soc == pytest.approx(0.8) and d.thermal.temp_c == 25.0
    no_gpu = device(profile(compute={"gpu_slots": 0, "vram_mb": 0, "cpu_slots": 2, "ram_mb": 16000}))
    assert no_gpu.lines["gpu"] is no_gpu.lines["cpu"]  # no GPU placement can ask for it anyway
    one_gpu = device(profile(compute={"gpu_slots": 1, "vram_mb": 8000, "cpu_slots": 2, "ram_mb": 16000}))
    assert one_gpu.lines["gpu"] is not one_gpu.lines["cpu"] and one_gpu.lines["gpu"].capacity == 1


def test_a_moving_device_pays_motion_energy_per_metre_while_its_platform_is_on():
    from cohortsim.config.scenario import WaypointMobility
    from cohortsim.models.mobility import WaypointPath

    path = WaypointPath((0.0, 0.0), WaypointMobility(kind="waypoints", points_m=[[30.0, 0.0]],
                                                     speed_mps=1.5, loop=False))
    member = FleetMember(id="m", profile="bench", role="host", position_m=[0, 0])
    d = Device(simpy.Environment(), 0, member, profile(), path)
    assert d.max_power_w == pytest.approx(23.0 + 65.0 + 7.0 + 40.0 + 11.0 * 1.5 + 8 * (1.5 + 0.75))
    p = d.power_w
    d.advance(10.0)  # 15 m travelled
    assert d.total_j == pytest.approx(p * 10.0 + 11.0 * 15.0)
    assert d.compute_j == pytest.approx((p - 40.0) * 10.0)  # motion is not compute energy
    d.set_state(10.0, present=False)  # off the fleet: the platform is off, so no motion energy
    d.advance(20.0)
    assert d.total_j == pytest.approx(p * 10.0 + 11.0 * 15.0)


def test_a_transfer_moves_the_radio_term_only_while_the_device_is_up():
    d = device()
    d.set_state(0.0, alive=False)  # crashed: a transfer still in flight changes nothing
    d.radio(0.0, 1, 0)
    assert (d.radio_w, d.power_w) == (0.0, 40.0)
    d = device()
    d.set_state(0.0, present=False)
    d.radio(0.0, 0, 1)
    assert (d.radio_w, d.power_w) == (0.0, 0.0)
    d = device()
    d.set_state(0.0, dead_battery=True)  # the platform is off: compute and radio only
    d.radio(0.0, 1, 1)
    assert d.power_w == pytest.approx(d.compute_w + 1.5 + 0.75) and d.radio_w == pytest.approx(2.25)


def test_a_change_of_state_during_a_transfer_keeps_both_radio_terms():
    d = device()
    d.radio(0.0, 1, 1)
    d.set_state(1.0, dead_battery=True)  # recomputes every term
    assert d.radio_w == pytest.approx(1.5 + 0.75)
    d.radio(2.0, 0, 1)
    d.set_state(3.0, dead_battery=False)
    assert d.radio_w == pytest.approx(1.5 + 2 * 0.75)


def test_a_stage_that_exactly_fills_the_memory_fits_and_no_gpu_slot_means_no_gpu():
    # sam_encoder needs 7500 MiB of VRAM: 8500 - 1000 reserved leaves exactly that
    exact = profile(compute={"gpu_slots": 2, "vram_mb": 8500, "vram_reserved_mb": 1000, "cpu_slots": 4,
                             "ram_mb": 300})  # and yolo's 300 MiB of RAM is all there is
    assert [pl.processor for pl in place_stage(exact, "sam_encoder")] == ["gpu"]
    assert [pl.processor for pl in place_stage(exact, "yolo")] == ["gpu", "cpu"]
    # plenty of VRAM but no GPU slot: the CPU only
    slotless = profile(compute={"gpu_slots": 0, "vram_mb": 8000, "vram_reserved_mb": 0, "cpu_slots": 4,
                                "ram_mb": 16000})
    assert [pl.processor for pl in place_stage(slotless, "yolo")] == ["cpu"]
