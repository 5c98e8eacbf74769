"""PettingZoo and Gymnasium interfaces: official checkers, seeding, a fixed agent set through
failures and joins, the action and observation maps, numeric infos, rendering and pickling."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

from tests.paths import ROOT, load_script

pytest.importorskip("pettingzoo")
gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

from cohortsim.env import ENV_ID, FleetEnv, FleetParallelEnv  # noqa: E402
from cohortsim.env.core import FleetSimulation  # noqa: E402
from cohortsim.env.spaces import OBS_DIM, OBS_FIELDS, ActionMap, ObservationBounds  # noqa: E402
from cohortsim.metrics.summary import summarize  # noqa: E402
from cohortsim.rl.spec import AGENT_DIM, SLOT_DIM, agent_vector, state_dim  # noqa: E402

EXAMPLES = ROOT / "examples"


def unit(bid: float, keep: bool = False) -> np.ndarray:
    """The default action for a protocol bid in [0, 400]."""
    return np.array([bid / 200.0 - 1.0, 1.0 if keep else -1.0], np.float32)


# --- the spaces and the map's positions, piece by piece: fast, and first for an env mutant ---

from types import SimpleNamespace as NS  # noqa: E402

from cohortsim.env.render import _positions_now, check_render_mode  # noqa: E402
from cohortsim.env.spaces import ObservationMap, check_mode  # noqa: E402


def _world(power=(50.0, 80.0), ambient=(20.0, 25.0), r_th=(0.1, 0.2), in_flight=(3,), budget=(0.5,),
           tensor=((1000, 4000),)):  # noqa: ANN001, ANN202 - what ObservationBounds.of reads of a World
    devices = [NS(max_power_w=w, profile=NS(thermal=NS(ambient_c=a, r_th_k_per_w=r)))
               for w, a, r in zip(power, ambient, r_th, strict=True)]
    sources = [NS(max_in_flight=f, budget_s=b, input_bytes=t) for f, b, t in zip(in_flight, budget, tensor, strict=True)]
    return NS(devices=devices, sources=sources)


def test_the_bounds_follow_the_scenario_field_by_field():
    got = ObservationBounds.of(_world(in_flight=(3, 4), budget=(0.5, 0.25), tensor=((1000, 4000), (500,)))).describe()
    want = {"battery_horizon_s": (0.0, 604_800.0), "soc": (0.0, 1.0), "power_w": (0.0, 80.0),
            "temp_c": (0.0, 25.0 + 0.2 * 80.0),  # the hottest steady state at peak power; 0 °C for a device that is down
            "cpu": (0.0, 1.0), "gpu": (0.0, 1.0), "ram": (0.0, 1.0), "queue": (0.0, 7.0),
            "rssi_dbm": (-200.0, 30.0), "rtt_ms": (0.0, 1e4), "deadline_ms": (-500.0, 500.0),
            "tensor_bytes": (0.0, 4000.0)}
    for field, bounds in want.items():
        assert got[field] == pytest.approx(bounds), field
    onehots = [f for f in OBS_FIELDS if f.startswith(("stage_", "type_"))] + ["available", "is_host"]
    assert len(onehots) > 2 and all(got[f] == (0.0, 1.0) for f in onehots)
    assert set(got) == set(want) | set(onehots)
    below_zero = ObservationBounds.of(_world(ambient=(-30.0, -10.0))).describe()["temp_c"]
    assert below_zero == pytest.approx((-30.0, -10.0 + 0.2 * 80.0))  # a cold site's floor is its ambient
    flat = ObservationBounds.of(_world(tensor=((0,),), in_flight=(0,))).describe()
    assert flat["tensor_bytes"] == flat["queue"] == (0.0, 1.0)  # a degenerate range still spans 1


def test_an_observation_is_clipped_into_its_bounds_and_normalised_in_place():
    bounds = ObservationBounds(np.array([0.0, -10.0, 2.0], np.float32), np.array([1.0, 10.0, 4.0], np.float32))
    raw = ObservationMap(bounds, "raw")
    x = np.array([2.0, -20.0, 3.0], np.float32)
    assert raw(x) is x and x.tolist() == [1.0, -10.0, 3.0]
    assert raw.space.low.tolist() == [0.0, -10.0, 2.0] and raw.space.high.tolist() == [1.0, 10.0, 4.0]
    norm = ObservationMap(bounds, "normalised")
    x = np.array([[0.5, 5.0, 4.0], [0.0, -99.0, 2.5]], np.float32)  # one per row
    assert norm(x) is x and x.tolist() == [[0.0, 0.5, 1.0], [-1.0, -1.0, -0.5]]
    assert norm.space.low.tolist() == [-1.0] * 3 and norm.space.high.tolist() == [1.0] * 3
    # float32 rounding: at these bounds an observation at the top (or the bottom) would map to
    # 1.0000002 (or -1.0000001), outside the Box; it is held at 1 (or -1)
    for lo, hi, at, want in ((50.072933197021484, 64.0940933227539, "high", 1.0), (62.65405, 108.291916, "low", -1.0)):
        edge = ObservationBounds(np.array([lo], np.float32), np.array([hi], np.float32))
        norm_edge = ObservationMap(edge, "normalised")
        x = getattr(edge, at).copy()
        assert norm_edge(x).tolist() == [want] and norm_edge.space.contains(x), (lo, hi)
    with pytest.raises(ValueError) as err:
        ObservationMap(bounds, "z")
    assert str(err.value) == "observations='z': expected one of 'raw', 'normalised'"
    assert check_mode("actions", "bids", ("unit", "bids")) == "bids"


def test_the_one_bidder_bid_is_the_first_of_the_bids():
    unit_map, raw_map = ActionMap("unit"), ActionMap("bids")
    for u, want in ((-2.0, 0.0), (-1.0, 0.0), (-0.5, 100.0), (0.0, 200.0), (0.25, 250.0), (1.0, 400.0), (3.0, 400.0)):
        a = np.array([u, 0.0], np.float32)
        assert unit_map.bid(a) == unit_map.bids(a)[0] == want, u
    for b, want in ((-5.0, 0.0), (0.0, 0.0), (7.5, 7.5), (400.0, 400.0), (900.0, 400.0)):
        a = np.array([b], np.float32)
        assert raw_map.bid(a) == raw_map.bids(a)[0] == want, b
    assert raw_map.space.low.tolist() == [0.0] and raw_map.space.high.tolist() == [400.0]
    got = unit_map.bids(np.array([0.1, 0.0], np.float32))  # a float32 action: the bid in float64
    assert got.dtype == np.float64 and got[0] == 200.0 * (float(np.float32(0.1)) + 1.0)
    many = ActionMap("bids", count=3).bids(np.array([[-5.0, 7.5, 900.0]], np.float32))  # any shape: a bid an entry
    assert many.shape == (3,) and many.tolist() == [0.0, 7.5, 400.0]
    assert unit_map.keep(np.array([[0.0, 0.5]], np.float32)) and not unit_map.keep(np.array([[0.0, -0.5]]))


def test_the_map_shows_each_device_where_it_is_now_after_its_sampled_timeline():
    class Dev:
        def __init__(self, id_, present=True, alive=True) -> None:  # noqa: ANN001
            self.id, self.present, self.alive = id_, present, alive

        def position(self, t):  # noqa: ANN001, ANN202
            return (t, 2 * t)

    timeline = {"a": {"t": [0.0, 1.0], "x_m": [0.0, 0.5], "y_m": [0.0, 1.0], "rssi_dbm": [-60.0, -65.0],
                      "up": [True, True]}}
    world = NS(env=NS(now=2.0), device_timeline=timeline, devices=[Dev("a"), Dev("b", alive=False)])
    assert _positions_now(world) == {
        "a": {"t": [0.0, 1.0, 2.0], "x_m": [0.0, 0.5, 2.0], "y_m": [0.0, 1.0, 4.0],
              "rssi_dbm": [-60.0, -65.0, -65.0], "up": [True, True, True]},  # the last sampled RSSI repeats
        "b": {"t": [2.0], "x_m": [2.0], "y_m": [4.0], "rssi_dbm": [-200.0], "up": [False]},  # nothing sampled yet
    }
    assert timeline["a"]["t"] == [0.0, 1.0]  # the world's own timeline is left as it was
    assert check_render_mode(None) is None and check_render_mode("ansi") == "ansi"
    with pytest.raises(ValueError) as err:
        check_render_mode("human")
    assert str(err.value) == "render_mode='human': expected None or one of 'ansi', 'rgb_array'"


def test_the_rgb_frame_is_the_fleet_map_of_what_the_world_has_done(monkeypatch):
    from matplotlib.figure import Figure

    from cohortsim.env.render import rgb_array
    from cohortsim.plots import fleet_map

    drawn = []

    def figure(summary):  # noqa: ANN001, ANN202 - a 4 x 3 pixel map, all one colour
        drawn.append(summary)
        return Figure(figsize=(0.4, 0.3), dpi=10, facecolor=(1.0, 0.5, 0.0))

    monkeypatch.setattr(fleet_map, "fleet_map_figure", figure)
    dev = NS(id="a", present=True, alive=True, position=lambda t: (1.0, 2.0))
    for topology, ap in (("mesh", None), ("access_point", (5.0, 6.0))):
        net = NS(topology=topology, access_point_position_m=(5.0, 6.0))
        sc = NS(name="site", network=net, timeline_bin_s=2.5, area=NS(width_m=40.0, height_m=30.0))
        world = NS(scenario=sc, events=[{"t": 1.0}], env=NS(now=3.0), device_timeline={}, devices=[dev])
        frame = rgb_array(world)
        assert frame.shape == (3, 4, 3) and frame.dtype == np.uint8 and frame.flags.writeable
        assert {tuple(p) for p in frame.reshape(-1, 3)} == {(255, 128, 0)}  # RGB, the alpha left out
        assert drawn.pop() == {
            "scenario": "site", "scheduler": "env", "events": [{"t": 1.0}],
            "timeline": {"bin_s": 2.5, "devices": _positions_now(world), "area_m": [40.0, 30.0],
                         "access_point_m": ap}}


@pytest.mark.parametrize("scenario,duration", [("paper-3robots", 60.0), ("fault-sprint", None)])
@pytest.mark.parametrize("observations", ["raw", "normalised"])
def test_parallel_api(scenario, duration, observations):
    parallel_api_test(FleetParallelEnv(scenario, duration_s=duration, observations=observations),
                      num_cycles=200_000)


def test_parallel_seed():
    parallel_seed_test(lambda: FleetParallelEnv("fault-sprint", duration_s=20.0), num_cycles=400)


# "bids" is the raw-protocol action mode ([0, 400] on purpose); "unit" is the normalised one the
# checker recommends, so its advice about the raw mode is expected here
@pytest.mark.filterwarnings("ignore:.*we recommend using a symmetric and normalized space:UserWarning")
@pytest.mark.parametrize("scenario", ["paper-3robots", "fault-sprint"])
@pytest.mark.parametrize("actions", ["unit", "bids"])
def test_gymnasium_checker_and_registration(scenario, actions):
    env = gymnasium.make(ENV_ID, scenario=scenario, duration_s=30.0, actions=actions,
                         render_mode="rgb_array")
    check_env(env.unwrapped)
    assert isinstance(env.unwrapped, FleetEnv)
    # the module-qualified id works without importing cohortsim.env first
    other = gymnasium.make("cohortsim.env:" + ENV_ID, scenario=scenario, duration_s=5.0)
    assert isinstance(other.unwrapped, FleetEnv)


def _rollout(env, seed, steps=300):
    rng = np.random.default_rng(seed)
    obs, infos = env.reset(seed=seed)
    trace = []
    for _ in range(steps):
        if not env.agents:
            break
        acts = {a: rng.uniform(-1, 1, size=2).astype(np.float32) for a in env.agents}
        obs, rew, term, trunc, infos = env.step(acts)
        trace.append((sorted(rew.items()), sorted((a, o.tobytes()) for a, o in obs.items())))
    return trace


def test_same_seed_same_trajectory_and_different_seed_differs():
    a = _rollout(FleetParallelEnv("paper-3robots", duration_s=60.0), 3)
    b = _rollout(FleetParallelEnv("paper-3robots", duration_s=60.0), 3)
    c = _rollout(FleetParallelEnv("paper-3robots", duration_s=60.0), 4)
    assert a == b and a != c


def test_every_device_is_an_agent_all_episode_and_a_down_one_sees_zeros():
    """fault-sprint: husky crashes at 10 s and rejoins at 25 s; the laptop is absent until 15 s
    and leaves at 45 s (gracefully: it finishes its work first). No agent ends early; down devices are masked with zero observations."""
    env = FleetParallelEnv("fault-sprint")
    assert env.possible_agents == ["husky", "jackal", "spot", "laptop"]
    obs, infos = env.reset(seed=0)
    rng = np.random.default_rng(0)
    seen_down, lives, steps = {a: False for a in env.agents}, {}, 0
    while env.agents:
        assert env.agents == env.possible_agents
        for a in env.agents:
            if not infos[a]["up"]:
                seen_down[a] = True
                assert not infos[a]["available"] and not obs[a].any()
            t = infos[a]["time_s"]
            if a == "husky" and 11.0 < t < 25.0 or a == "laptop" and (t < 15.0 or 55.0 < t):
                assert not infos[a]["up"], (a, t)
            if a == "laptop" and t > 45.0:  # leaving: it drains its work but takes no more
                assert not infos[a]["available"]
        obs, rew, term, trunc, infos = env.step(
            {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents})
        steps += 1
        assert not any(term.values())
        assert len(set(trunc.values())) == 1  # everyone ends together, at the horizon
        lives = {a: infos[a]["lives"] for a in infos}
    assert all(trunc.values()) and env.agents == []
    assert seen_down == {"husky": True, "jackal": False, "spot": False, "laptop": True}
    assert lives == {"husky": 2, "jackal": 1, "spot": 1, "laptop": 1}
    assert steps > 500


def test_keep_runs_every_stage_on_its_host():
    env = FleetParallelEnv("fault-sprint")
    env.reset(seed=1)
    while env.agents:  # everyone bids 0 and asks to keep: only the host's keep counts
        env.step({a: unit(0.0, keep=True) for a in env.agents})
    s = summarize(env.sim.world)
    assert s.devices["laptop"]["stages_run"] == 0
    assert all(d["offload_share"] == 0.0 for d in s.devices.values())
    env.reset(seed=1)
    while env.agents:  # the laptop bids 0 and nobody keeps: it wins whatever it is offered
        env.step({a: unit(0.0 if a == "laptop" else 400.0) for a in env.agents})
    assert summarize(env.sim.world).devices["laptop"]["stages_run"] > 100


def test_the_hosts_keep_decides_against_the_bids_and_no_one_elses_keep_does():
    """Built so that only ``keep`` can decide: the hosts bid 400 and the laptop 0, so by the
    bids the laptop wins every stage it is offered; with the hosts' keep it runs none."""
    env = FleetParallelEnv("fault-sprint", duration_s=30.0)
    for hosts_keep, laptop_keep, laptop_runs in ((True, False, False), (False, False, True), (False, True, True)):
        env.reset(seed=1)
        while env.agents:
            env.step({a: unit(0.0, keep=laptop_keep) if a == "laptop" else unit(400.0, keep=hosts_keep)
                      for a in env.agents})
        ran = summarize(env.sim.world).devices["laptop"]["stages_run"]
        assert (ran > 20) == laptop_runs, (hosts_keep, laptop_keep, ran)


def test_the_gym_envs_keep_entry_decides_against_the_bids():
    env = FleetEnv("fault-sprint", duration_s=30.0)
    laptop = env.device_ids.index("laptop")
    for keep, laptop_runs in ((1.0, False), (-1.0, True)):
        env.reset(seed=1)
        action = np.ones(len(env.device_ids) + 1, np.float32)  # every bid 400 ...
        action[laptop] = -1.0  # ... but the laptop's, 0
        action[-1] = keep
        done = False
        while not done:
            _, _, _, done, _ = env.step(action)
        ran = summarize(env.sim.world).devices["laptop"]["stages_run"]
        assert (ran > 20) == laptop_runs, (keep, ran)


def test_the_action_maps():
    m = ActionMap("unit")
    assert m.space.shape == (2,) and list(m.space.low) == [-1, -1] and list(m.space.high) == [1, 1]
    assert list(m.bids(np.array([-1.0, 0.0]))) == [0.0]
    assert list(m.bids(np.array([1.0, 0.0]))) == [400.0]
    assert list(m.bids(np.array([0.0, 0.0]))) == [200.0]
    assert list(m.bids(np.array([3.0, 0.0]))) == [400.0]  # out of the box: clipped
    assert m.keep(np.array([0.0, 0.01])) and not m.keep(np.array([0.0, 0.0]))
    raw = ActionMap("bids", count=3)
    assert raw.space.shape == (3,) and raw.space.high[0] == 400.0
    assert list(raw.bids(np.array([-5.0, 7.5, 900.0]))) == [0.0, 7.5, 400.0]
    assert not raw.keep(np.array([0.0, 0.0, 1.0]))
    with pytest.raises(ValueError, match="actions='gaussian': expected one of 'unit', 'bids'"):
        FleetParallelEnv("fault-sprint", actions="gaussian")
    with pytest.raises(ValueError, match="observations='z'"):
        FleetEnv("fault-sprint", observations="z")
    with pytest.raises(ValueError, match="render_mode='human'"):
        FleetParallelEnv("fault-sprint", render_mode="human")


def test_observation_bounds_are_finite_hold_and_normalise_onto_the_unit_box():
    raw_env = FleetParallelEnv("fault-sprint", duration_s=30.0)
    norm_env = FleetParallelEnv("fault-sprint", duration_s=30.0, observations="normalised")
    bounds = ObservationBounds.of(FleetSimulation(raw_env.scenario, 0).world).describe()
    assert list(bounds) == list(OBS_FIELDS) and len(bounds) == OBS_DIM
    assert all(np.isfinite(lo) and np.isfinite(hi) and lo < hi for lo, hi in bounds.values())
    assert bounds["soc"] == (0.0, 1.0) and bounds["rtt_ms"] == (0.0, 1e4)
    assert bounds["queue"] == (0.0, 3 * 2 * 4)  # three hosts x two pipelines x 4 frames in flight
    assert bounds["tensor_bytes"] == (0.0, 4_194_304.0)  # the largest input: SAM's image embedding
    ro, _ = raw_env.reset(seed=2)
    no, _ = norm_env.reset(seed=2)
    rng = np.random.default_rng(0)
    while raw_env.agents:
        for a in raw_env.agents:
            assert raw_env.observation_space(a).contains(ro[a])
            assert norm_env.observation_space(a).contains(no[a])
            lo, hi = raw_env.observation_space(a).low, raw_env.observation_space(a).high
            np.testing.assert_allclose(no[a], 2 * (ro[a] - lo) / (hi - lo) - 1, atol=1e-5)
        acts = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in raw_env.agents}
        ro, *_ = raw_env.step(acts)
        no, *_ = norm_env.step(acts)


def test_infos_are_numbers_with_the_same_keys_at_every_step():
    env = FleetParallelEnv("fault-sprint", duration_s=20.0)
    obs, infos = env.reset(seed=0)
    keys = set(infos["husky"])
    assert {"available", "up", "lives", "stage", "host", "pipeline", "time_s",
            "reward_successes", "reward_misses", "reward_energy_j"} <= keys
    views = {}
    while True:
        if env.sim.decision is not None:
            views = dict(zip(env.possible_agents, env.sim.views(env.sim.decision), strict=True))
        for a, info in infos.items():
            assert set(info) == keys
            assert all(isinstance(v, (bool, int, float)) for v in info.values()), info
            o = dict(zip(OBS_FIELDS, obs[a], strict=True))
            assert o["available"] == info["available"] and o["is_host"] == (info["host"] == env.possible_agents.index(a))
            view = views.get(a, (None, False))[0]
            if env.agents and view is not None:  # the paper's o_t^i and the robot type, then the two bits,
                # clipped into the space's bounds (frames run late here: slack below minus the budget)
                low, high = env.obs_map.bounds.low[:AGENT_DIM], env.obs_map.bounds.high[:AGENT_DIM]
                assert obs[a][:AGENT_DIM].tobytes() == np.clip(agent_vector(view), low, high).tobytes()
        if not env.agents:
            break
        if infos["husky"]["stage"] >= 0:
            assert env.stage_names[infos["husky"]["stage"]] == env.sim.decision.request.stage
            assert env.possible_agents[infos["husky"]["host"]] == env.sim.decision.request.host.id
            assert env.pipeline_names[infos["husky"]["pipeline"]] == env.sim.decision.request.pipeline
        obs, rew, term, trunc, infos = env.step({a: unit(100.0) for a in env.agents})
    assert infos["husky"]["stage"] == -1  # the episode is over: no stage pending


def test_state_slots_and_reward_bookkeeping():
    env = FleetParallelEnv("paper-3robots", duration_s=40.0)
    obs, infos = env.reset(seed=1)
    a = env.agents[0]
    assert env.observation_space(a) is env.observation_space(a)
    assert env.action_space(a) is env.action_space(a)
    assert obs[a].shape == (OBS_DIM,) and obs[a].dtype == np.float32
    s = env.state()
    assert s.shape == (state_dim(3),)
    mask = [infos[x]["available"] for x in ("husky", "jackal", "spot")]
    assert [s[i * SLOT_DIM + SLOT_DIM - 1] for i in range(3)] == [float(m) for m in mask]
    total = {"successes": 0.0, "misses": 0.0, "cost": 0.0, "cost_clip": 0.0, "cost_sam": 0.0}
    while env.agents:
        obs, rew, term, trunc, infos = env.step({x: unit(10.0) for x in env.agents})
        for k in total:
            total[k] += infos["husky"][f"reward_{k}"]
    s = summarize(env.sim.world)
    pipes = [p for h in s.hosts.values() for p in h["pipelines"].values()]
    assert total["successes"] == sum(p["successes"] for p in pipes)
    assert total["misses"] == sum(p["completed"] - p["successes"] + p["dropped"] + p["failed"] for p in pipes)
    # the graded cost: every lost frame costs 1, a completed miss at most 1, a success nothing
    lost = sum(p["dropped"] + p["failed"] for p in pipes)
    assert lost <= total["cost"] <= total["misses"] and total["cost"] > 0
    assert total["cost_clip"] + total["cost_sam"] == pytest.approx(total["cost"])


def _continue(env, seed, steps):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(steps):
        if not env.agents:
            break
        obs, rew, term, trunc, infos = env.step(
            {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents})
        out.append((rew["husky"], b"".join(o.tobytes() for o in obs.values()), infos["husky"]["time_s"]))
    return out


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_a_restored_parallel_env_resumes_exactly_where_it_was(how):
    env = FleetParallelEnv("fault-sprint", render_mode="ansi")
    env.reset(seed=5)
    _continue(env, 1, 700)  # past husky's crash at 10 s
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    assert clone.render() == env.render()
    assert _continue(clone, 2, 400) == _continue(env, 2, 400)
    # and the episode generator moved on identically: the next reset draws the same seed
    assert clone.reset()[0]["husky"].tobytes() == env.reset()[0]["husky"].tobytes()


def test_an_env_pickles_before_reset_and_after_the_end():
    env = FleetParallelEnv("fault-sprint", duration_s=3.0)
    fresh = pickle.loads(pickle.dumps(env))
    assert fresh.sim is None and fresh.agents == []
    env.reset(seed=0)
    while env.agents:
        env.step({a: unit(50.0) for a in env.agents})
    done = pickle.loads(pickle.dumps(env))
    assert done.sim.decision is None and done.agents == []
    with pytest.raises(RuntimeError, match="finished episode"):
        done.step({})


def test_the_gym_env_pickles_and_resumes_too():
    env = FleetEnv("fault-sprint", duration_s=20.0)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(200):
        env.step(env.action_space.sample())
    clone = pickle.loads(pickle.dumps(env))
    acts = rng.uniform(-1, 1, size=(300, env.action_space.shape[0])).astype(np.float32)
    a = [env.step(x)[:2] for x in acts]
    b = [clone.step(x)[:2] for x in acts]
    assert all(x[0].tobytes() == y[0].tobytes() and x[1] == y[1] for x, y in zip(a, b, strict=True))


def test_rendering_shows_the_auction_and_the_map_and_changes_nothing():
    plain = _rollout(FleetParallelEnv("fault-sprint", duration_s=15.0), 7, steps=400)
    env = FleetParallelEnv("fault-sprint", duration_s=15.0, render_mode="ansi")
    env.reset(seed=7)
    assert "no auction resolved yet" in env.render()
    rng = np.random.default_rng(7)
    trace = []
    for _ in range(400):
        if not env.agents:
            break
        acts = {a: rng.uniform(-1, 1, size=2).astype(np.float32) for a in env.agents}
        obs, rew, term, trunc, infos = env.step(acts)
        text = env.render()
        trace.append((sorted(rew.items()), sorted((a, o.tobytes()) for a, o in obs.items())))
    assert trace == plain  # rendering draws no randomness and moves no clock
    last = env._last
    assert f"won by {last.winner}" in text and f"stage {last.stage} of {last.host}" in text
    assert text.count("\n") == 1 + len(env.possible_agents)
    img = FleetParallelEnv("fault-sprint", duration_s=15.0, render_mode="rgb_array")
    img.reset(seed=0)
    frame = img.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0  # a drawn map, not a blank canvas


def _load_example(name):
    return load_script(EXAMPLES / f"{name}.py")


def test_random_bid_example_runs():
    out = _load_example("random_bids").main(["--duration", "30"])
    assert out["steps"] > 100 and sum(out["wins"].values()) > 0


@pytest.mark.torch
def test_sb3_example_runs():
    pytest.importorskip("stable_baselines3")
    out = _load_example("sb3_ppo").main(["--steps", "1024", "--duration", "30"])
    assert out["finite"]


def test_the_gym_env_refuses_an_action_of_another_shape():
    """A longer vector would otherwise be read silently (its first values as bids, its last as
    the keep flag), a shorter one would bid for the wrong slots."""
    env = FleetEnv("fault-sprint", duration_s=5.0)
    env.reset(seed=0)
    shape = env.action_space.shape
    for bad in (np.zeros(shape[0] + 1, np.float32), np.zeros(shape[0] - 1, np.float32), np.zeros((1, *shape))):
        with pytest.raises(ValueError) as err:
            env.step(bad)
        assert str(err.value) == f"action: shape {bad.shape}, but the action space's is {shape}"
    env.step(np.zeros(shape, np.float32))  # the right shape still steps
