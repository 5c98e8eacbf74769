"""The GA's fitness against a plain scalar reading of its docstring's formula (one individual,
one gene at a time), its M/D/1 wait, its tables from the public facts, and its plan lookup."""

from __future__ import annotations

import math
import random
from types import SimpleNamespace as NS

import numpy as np
import pytest

from cohortsim.protocol.contract import FleetEntry, PipelineFacts, SchedulerContext, StageFacts
from cohortsim.schedulers.ga import RHO_KNEE, GAScheduler, PlanTables, md1_wait


def _md1(rho: float, mean_s: float, horizon_s: float) -> float:
    if rho < RHO_KNEE:
        return rho * mean_s / max(2.0 * (1.0 - rho), 1e-9)
    return RHO_KNEE * mean_s / (2.0 * (1.0 - RHO_KNEE)) + (rho - RHO_KNEE) * horizon_s / 2.0


def test_the_md1_wait_below_and_past_the_knee():
    rho = np.array([0.0, 0.5, 0.9, 0.95, 1.2, 3.0])
    got = md1_wait(rho, np.full(6, 0.2), 10.0)
    assert got[0] == 0.0 and got[1] == pytest.approx(0.5 * 0.2 / 1.0)
    assert got[2] == pytest.approx(0.9 * 0.2 / 0.2)
    assert got[3] == pytest.approx(0.95 * 0.2 / 0.1)  # the knee itself: the linear branch, from the same point
    assert got[4] == pytest.approx(0.95 * 0.2 / 0.1 + 0.25 * 5.0)
    assert got[5] == pytest.approx(0.95 * 0.2 / 0.1 + 2.05 * 5.0)
    assert list(got) == pytest.approx([_md1(r, 0.2, 10.0) for r in rho])


def _reference(a: list[int], t: PlanTables, pipes: list, k: int, horizon: float, miss: float, ew: float) -> float:
    genes, n = t.service.shape
    busy, jobs = [0.0] * n, [0.0] * n
    for g in range(genes):
        d = a[g]
        busy[d] += t.weight[g] * t.service[g, d] / t.slots[g, d]
        jobs[d] += t.weight[g]
    mean = [busy[d] / jobs[d] if jobs[d] > 0 else 0.0 for d in range(n)]
    wq = [_md1(busy[d] / horizon, mean[d], horizon) + t.backlog[d] * mean[d] for d in range(n)]
    rows = []
    for g in range(genes):
        d, h = a[g], int(t.host[g])
        src = h if t.from_host[g] else (a[g - 1] if g > 0 else a[0])
        air_in = t.spb[src, d] * t.in_bytes[g] if src != d else 0.0
        air_out = t.spb[d, h] * t.out_bytes[g] if d != h else 0.0
        air = air_in + air_out
        air = horizon if not math.isfinite(air) else air
        moves = (src != d) + (d != h)
        rows.append((g, d, src, h, air_in, air_out, air, moves))
    ch_busy = sum(t.weight[g] * air for g, _, _, _, _, _, air, _ in rows)
    ch_jobs = max(sum(t.weight[g] * m for g, *_, m in rows), 1e-9)
    ch_wait = _md1(ch_busy / horizon, ch_busy / ch_jobs, horizon)
    per = []
    for g, d, src, h, air_in, air_out, _, moves in rows:
        t_in = air_in + 0.5 * t.rtt[src, d] if src != d else 0.0
        t_out = air_out + 0.5 * t.rtt[d, h] if d != h else 0.0
        v = wq[d] + t.service[g, d] + t_in + t_out + moves * ch_wait
        per.append(v if math.isfinite(v) else 1e3)
    cost, start = 0.0, 0
    for p in pipes:
        for slot in range(k):
            lat = sum(per[start + slot * len(p.stages) + s] for s in range(len(p.stages)))
            cost += t.weight[start] * (lat / p.budget_s + miss * (lat > p.budget_s))
        start += k * len(p.stages)
    energy = sum(t.weight[g] * t.service[g, a[g]] * t.dyn_w[g, a[g]] for g in range(genes))
    return cost + ew * energy


def _tables(rng: np.random.Generator, pipes: list, k: int, n: int) -> PlanTables:
    host, in_b, from_host, out_b, weight = [], [], [], [], []
    for pi, p in enumerate(pipes):
        for _slot in range(k):
            for s in range(len(p.stages)):
                host.append(pi % n)
                in_b.append(float(rng.integers(1_000, 200_000)))
                from_host.append(s == 0 or bool(rng.random() < 0.3))
                out_b.append(float(rng.integers(10, 5_000)) if s == len(p.stages) - 1 else 0.0)
                weight.append(p.fps * 10.0 / k)
    g = len(host)
    spb = rng.uniform(1e-7, 5e-6, (n, n))
    np.fill_diagonal(spb, 0.0)
    spb[0, n - 1] = spb[n - 1, 0] = math.inf  # out of range of each other
    rtt = rng.uniform(0.001, 0.05, (n, n))
    np.fill_diagonal(rtt, 0.0)
    rtt[0, n - 1] = rtt[n - 1, 0] = math.inf
    return PlanTables(allowed=np.ones((g, n), bool), seed=np.array(host), service=rng.uniform(0.01, 0.4, (g, n)),
                      dyn_w=rng.uniform(1.0, 30.0, (g, n)), slots=rng.integers(1, 3, (g, n)).astype(float),
                      host=np.array(host), in_bytes=np.array(in_b), from_host=np.array(from_host),
                      out_bytes=np.array(out_b), weight=np.array(weight), spb=spb, rtt=rtt,
                      backlog=rng.uniform(0.0, 3.0, n))


@pytest.mark.parametrize("seed", range(4))
def test_the_fitness_is_the_docstrings_formula(seed):
    rng = np.random.default_rng(seed)
    pipes = [NS(stages=("a", "b", "c"), budget_s=0.8, fps=3.0), NS(stages=("d",), budget_s=0.3, fps=5.0)]
    k, n = 2, 3
    ga = GAScheduler(slots_per_pipeline=k, miss_weight=1.5, energy_weight=0.01, horizon_s=7.0)
    ga.ctx = NS(pipelines=pipes)
    t = _tables(rng, pipes, k, n)
    pop = rng.integers(0, n, size=(40, t.service.shape[0]))
    pop[0] = t.host  # everything local
    pop[1] = 0  # everything on device 0: its queue goes past the knee
    got = ga._cost(pop, t)
    want = [_reference(list(map(int, row)), t, pipes, k, 7.0, 1.5, 0.01) for row in pop]
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9)
    assert len(set(np.round(got, 6))) > 30  # the individuals are told apart


def _ctx(topology: str = "mesh", telemetry: dict | None = None, access_point=(0.0, 0.0)) -> SchedulerContext:
    from cohortsim.config.loading import load_scenario

    net = load_scenario("fault-sprint").network.model_copy(
        update={"topology": topology, "access_point_position_m": access_point})
    fleet = (FleetEntry("r1", 0, "host", "p", {"s1": StageFacts("cpu", 0.1, 1, 5.0), "s2": StageFacts("gpu", 0.2, 2, 20.0)},
                        eirp_dbm=20.0, rx_gain_dbi=2.0),
             FleetEntry("e1", 1, "edge", "p", {"s2": StageFacts("gpu", 0.05, 4, 40.0)}, eirp_dbm=23.0),
             FleetEntry("r2", 2, "host", "p", {"s1": StageFacts("cpu", 0.3, 1, 4.0)}, eirp_dbm=18.0, rx_gain_dbi=1.0))
    pipes = (PipelineFacts("r1", "det", ("s1", "s2"), 4.0, 0.5, (1000, 2000), (True, False), 64),
             PipelineFacts("r2", "nav", ("s1",), 2.0, 1.0, (500,), (True,), 32))
    timers = []
    return SchedulerContext(rng=random.Random(0), fleet=fleet, now=lambda: 0.0,
                            every=lambda dt, fn: timers.append((dt, fn)), telemetry=telemetry or {},
                            np_rng=np.random.default_rng(0), network=net, pipelines=pipes), timers


# --- links at ranges where every metre counts, the reach mask, slow pipelines, exact deadlines ---

def test_peer_links_from_broadcast_positions_off_the_axes_and_a_silent_device_at_the_origin():
    """At 20 m the RTT grows with every metre (and every dB of shadowing), so each distance is
    checked: r1 and r2 are 20 m apart off both axes; e1 has broadcast nothing and counts as at
    (0, 0)."""
    from cohortsim.models.radio import RadioModel
    from cohortsim.models.route import direct

    tel = {"r1": {"x_m": 1.0, "y_m": 2.0}, "e1": {"up": 1.0}, "r2": {"x_m": 13.0, "y_m": 18.0}}
    ctx, _ = _ctx(telemetry=tel)
    ga = GAScheduler()
    ga.start(ctx)
    spb, rtt = ga._links()
    radio = RadioModel(ctx.network)
    radios = [(20.0, 2.0), (23.0, 0.0), (18.0, 1.0)]
    pos = [(1.0, 2.0), (0.0, 0.0), (13.0, 18.0)]
    for a in range(3):
        for b in range(3):
            if a != b:
                d = math.hypot(pos[a][0] - pos[b][0], pos[a][1] - pos[b][1])
                r = direct(radio.peer_link(*radios[a], *radios[b], d, 0.0))
                assert (spb[a, b], rtt[a, b]) == (r.s_per_byte, r.rtt_s), (a, b)
    assert 0.01 < rtt[0, 2] < 0.03 and len({rtt[0, 1], rtt[0, 2], rtt[1, 2]}) == 3  # on the RTT's slope


def test_access_point_links_measure_from_where_the_access_point_is():
    from cohortsim.models.radio import RadioModel
    from cohortsim.models.route import via_access_point

    tel = {"r1": {"x_m": 25.0, "y_m": 10.0}, "e1": {"x_m": 5.0, "y_m": 30.0}, "r2": {"x_m": 17.0, "y_m": 26.0}}
    ctx, _ = _ctx("access_point", tel, access_point=(5.0, 10.0))  # each robot 20 m from it
    ga = GAScheduler()
    ga.start(ctx)
    spb, rtt = ga._links()
    radio = RadioModel(ctx.network)
    ap = ctx.network.access_point_tx_power_dbm
    at_20 = [radio.ap_link(20.0, 2.0, ap, 20.0, 0.0), radio.ap_link(23.0, 0.0, ap, 20.0, 0.0),
             radio.ap_link(18.0, 1.0, ap, 20.0, 0.0)]
    for a in range(3):
        for b in range(3):
            if a != b:
                assert (spb[a, b], rtt[a, b]) == tuple(via_access_point(at_20[a], at_20[b])[1:3]), (a, b)
    assert at_20[0].rtt_s != radio.ap_link(20.0, 2.0, ap, 20.5, 0.0).rtt_s  # half a metre shows


def test_a_device_out_of_range_of_the_host_is_not_offered_its_stages():
    near = {"r1": {"x_m": 0.0, "y_m": 0.0}, "e1": {"x_m": 10.0, "y_m": 0.0}, "r2": {"x_m": 3.0, "y_m": 4.0}}
    far = {**near, "e1": {"x_m": 100.0, "y_m": 0.0}}  # no link at 100 m
    for tel, e1 in ((near, True), (far, False)):
        ctx, _ = _ctx(telemetry=tel)
        ga = GAScheduler(slots_per_pipeline=1)
        ga.start(ctx)
        t = ga._tables()
        assert t.allowed.tolist() == [[True, False, True], [True, e1, False], [True, False, True]], e1
        assert math.isinf(t.spb[0, 1]) is not e1


@pytest.mark.parametrize("seed", range(2))
def test_the_fitness_of_pipelines_under_one_frame_per_slot(seed):
    """0.1 and 0.05 fps over a 10 s horizon in 4 slots: a quarter and an eighth of a frame per
    slot, so a device or the channel can have less than one job to share."""
    rng = np.random.default_rng(seed)
    pipes = [NS(stages=("a", "b"), budget_s=0.8, fps=0.1), NS(stages=("d",), budget_s=0.3, fps=0.05)]
    k, n = 4, 3
    ga = GAScheduler(slots_per_pipeline=k, miss_weight=1.5, energy_weight=0.01, horizon_s=10.0)
    ga.ctx = NS(pipelines=pipes)
    t = _tables(rng, pipes, k, n)
    assert t.weight.max() < 1.0
    pop = rng.integers(0, n, size=(30, t.service.shape[0]))
    pop[0] = t.host
    pop[1] = t.host
    pop[1, 0] = 1  # one stage away from its host: less than one transfer per slot on the channel
    got = ga._cost(pop, t)
    want = [_reference(list(map(int, row)), t, pipes, k, 10.0, 1.5, 0.01) for row in pop]
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_a_device_no_stage_is_placed_on_costs_no_warning():
    import warnings

    rng = np.random.default_rng(0)
    pipes = [NS(stages=("a", "b"), budget_s=0.8, fps=3.0)]
    ga = GAScheduler(slots_per_pipeline=2, horizon_s=10.0)
    ga.ctx = NS(pipelines=pipes)
    t = _tables(rng, pipes, 2, 3)
    pop = np.zeros((2, 4), dtype=np.int64)  # everything on device 0: devices 1 and 2 idle
    pop[1] = [0, 1, 0, 1]  # device 2 idle
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # 0 / 0 for an idle device would warn in every plan
        got = ga._cost(pop, t)
    want = [_reference(list(map(int, row)), t, pipes, 2, 10.0, 2.0, 1e-4) for row in pop]
    assert got == pytest.approx(want, rel=1e-12)


def test_a_frame_done_exactly_at_its_budget_is_not_a_miss():
    """One stage on its host, 2 frames per slot of 0.25 s each over a 1 s horizon: utilisation
    0.5, an M/D/1 wait of 0.5 x 0.25 / (2 x 0.5) = 0.125 s, a latency of 0.375 s, all exact."""
    ga = GAScheduler(slots_per_pipeline=1, horizon_s=1.0, miss_weight=2.0, energy_weight=0.0)
    one = np.zeros((1, 1))
    t = PlanTables(allowed=np.ones((1, 1), bool), seed=np.zeros(1, np.int64), service=np.full((1, 1), 0.25),
                   dyn_w=one, slots=np.ones((1, 1)), host=np.zeros(1, np.int64), in_bytes=np.zeros(1),
                   from_host=np.ones(1, bool), out_bytes=np.zeros(1), weight=np.full(1, 2.0), spb=one, rtt=one,
                   backlog=np.zeros(1))
    pop = np.zeros((1, 1), np.int64)
    ga.ctx = NS(pipelines=[NS(stages=("a",), budget_s=0.375)])
    assert ga._cost(pop, t).tolist() == [2.0 * (0.375 / 0.375)]  # met: no miss term
    ga.ctx = NS(pipelines=[NS(stages=("a",), budget_s=0.25)])
    assert ga._cost(pop, t).tolist() == [2.0 * (0.375 / 0.25 + 2.0)]  # missed: two budgets more


def test_a_misspelt_option_gets_the_closest_name():
    with pytest.raises(ValueError) as err:
        GAScheduler(populaton=64)
    assert str(err.value) == ("populaton: unknown key (its options: population, generations, tournament, "
                              "crossover_rate, mutation_rate, elite, interval_s, horizon_s, slots_per_pipeline, "
                              "miss_weight, energy_weight); did you mean 'population'?")


def test_the_tables_come_from_the_public_facts_and_the_last_broadcast():
    tel = {"r1": {"x_m": 0.0, "y_m": 0.0, "queue": 2.0, "up": 1.0}, "e1": {"x_m": 30.0, "y_m": 40.0, "up": 0.0},
           "r2": {"x_m": 3.0, "y_m": 4.0, "queue": 1.0}}
    ctx, timers = _ctx(telemetry=tel)
    ga = GAScheduler(slots_per_pipeline=2, horizon_s=6.0, interval_s=4.0)
    ga.start(ctx)
    assert [dt for dt, _ in timers] == [4.0] and ga._ids == ["r1", "e1", "r2"]
    assert ga._genes == [(0, 0, 0), (0, 0, 1), (0, 1, 0), (0, 1, 1), (1, 0, 0), (1, 1, 0)]
    t = ga._tables()
    assert list(t.host) == [0, 0, 0, 0, 2, 2] and list(t.seed) == list(t.host)
    inf = 1e3  # infeasible: priced high, never allowed unless nowhere else
    assert t.service.tolist() == [[0.1, inf, 0.3], [0.2, inf, inf], [0.1, inf, 0.3], [0.2, inf, inf],
                                  [0.1, inf, 0.3], [0.1, inf, 0.3]]  # e1 is down: it offers nothing
    assert t.dyn_w[0].tolist() == [5.0, 0.0, 4.0] and t.slots[1].tolist() == [2.0, 1.0, 1.0]
    assert t.allowed.tolist() == [[True, False, True], [True, False, False]] * 2 + [[True, False, True]] * 2
    assert t.in_bytes.tolist() == [1000, 2000, 1000, 2000, 500, 500]
    assert t.from_host.tolist() == [True, False, True, False, True, True]
    assert t.out_bytes.tolist() == [0.0, 64.0, 0.0, 64.0, 32.0, 32.0]
    assert t.weight.tolist() == [4.0 * 6.0 / 2] * 4 + [2.0 * 6.0 / 2] * 2
    assert t.backlog.tolist() == [2.0, 0.0, 1.0]
    spb, rtt = ga._links()
    assert np.array_equal(t.spb, spb) and np.array_equal(t.rtt, rtt)
    from cohortsim.models.radio import RadioModel
    from cohortsim.models.route import direct

    radio = RadioModel(ctx.network)
    link = direct(radio.peer_link(20.0, 2.0, 18.0, 1.0, 5.0, 0.0))
    assert (spb[0, 2], rtt[0, 2]) == (link.s_per_byte, link.rtt_s) == (spb[2, 0], rtt[2, 0])
    far = direct(radio.peer_link(20.0, 2.0, 23.0, 0.0, 50.0, 0.0))
    assert (spb[0, 1], rtt[0, 1]) == (far.s_per_byte, far.rtt_s)
    assert spb[0, 0] == rtt[1, 1] == 0.0


def test_a_stage_feasible_nowhere_stays_on_its_host_and_an_up_device_is_offered():
    ctx, _ = _ctx(telemetry={"e1": {"up": 1.0, "x_m": 1.0}})
    ctx.pipelines = (*ctx.pipelines, PipelineFacts("r2", "odd", ("s9",), 1.0, 1.0, (10,), (True,), 1))
    ga = GAScheduler(slots_per_pipeline=1)
    ga.start(ctx)
    t = ga._tables()
    assert t.allowed.tolist() == [[True, False, True], [True, True, False], [True, False, True], [False, False, True]]
    assert t.service[1].tolist() == [0.2, 0.05, 1e3] and t.service[3].tolist() == [1e3, 1e3, 1e3]
    ctx.telemetry["r1"] = {"up": 0.0}  # the host itself down: its own stages stay allowed there
    assert ga._tables().allowed[:2].tolist() == [[True, False, True], [True, True, False]]


def test_links_through_an_access_point_and_without_a_radio():
    tel = {"r1": {"x_m": 10.0, "y_m": 0.0}, "e1": {"x_m": 0.0, "y_m": 20.0}, "r2": {"x_m": 3.0, "y_m": 4.0}}
    ctx, _ = _ctx("access_point", tel, access_point=(0.0, 0.0))
    ga = GAScheduler()
    ga.start(ctx)
    spb, rtt = ga._links()
    from cohortsim.models.radio import RadioModel
    from cohortsim.models.route import via_access_point

    radio = RadioModel(ctx.network)
    ap = ctx.network.access_point_tx_power_dbm
    states = [radio.ap_link(20.0, 2.0, ap, 10.0, 0.0), radio.ap_link(23.0, 0.0, ap, 20.0, 0.0),
              radio.ap_link(18.0, 1.0, ap, 5.0, 0.0)]
    for a in range(3):
        for b in range(3):
            want = (0.0, 0.0) if a == b else tuple(via_access_point(states[a], states[b])[1:3])
            assert (spb[a, b], rtt[a, b]) == want, (a, b)
    ctx.network = None
    ga.start(ctx)
    assert ga._radio is None
    spb, rtt = ga._links()
    assert spb.tolist() == rtt.tolist() == [[0.0] * 3] * 3


def test_replan_stores_the_best_plan_per_host_pipeline_slot_and_stage():
    ctx, timers = _ctx(telemetry={"e1": {"up": 1.0}})
    ga = GAScheduler(slots_per_pipeline=2, population=8, generations=3)
    ga.start(ctx)
    ga.replan()
    assert ga.plans_made == 1
    assert set(ga.plan) == {("r1", "det", s, k) for s in range(2) for k in range(2)} | {("r2", "nav", 0, 0),
                                                                                         ("r2", "nav", 1, 0)}
    assert ga.plan[("r1", "det", 0, 0)] == "r1" and ga.plan[("r2", "nav", 1, 0)] in ("r1", "r2")
    assert set(ga.plan.values()) <= {"r1", "e1", "r2"}
    timers[0][1]()  # the periodic call is replan
    assert ga.plans_made == 2
    empty, _ = _ctx()
    empty.pipelines = ()
    idle = GAScheduler()
    idle.start(empty)
    idle.replan()
    assert idle.plans_made == 0 and idle.plan == {}


def test_a_stage_goes_where_the_plan_says_or_else_to_its_host():
    ga = GAScheduler(slots_per_pipeline=3)
    ga.plan = {("r1", "det", 2, 1): "e1"}
    req = NS(host=NS(id="r1"), pipeline="det", frame_id=5, stage_index=1)  # 5 % 3 = slot 2
    bidders = [NS(device=NS(id="r2"), is_host=False), NS(device=NS(id="r1"), is_host=True),
               NS(device=NS(id="e1"), is_host=False)]
    assert ga.choose(req, bidders) == 2
    assert ga.choose(req, bidders[:2]) == 1  # the planned device did not answer: the host keeps it
    assert ga.choose(NS(host=NS(id="r1"), pipeline="det", frame_id=4, stage_index=1), bidders) == 1  # unplanned
    assert ga.choose(req, [NS(device=NS(id="r2"), is_host=False)]) == 0


def test_the_options_and_their_messages():
    ga = GAScheduler()
    assert (ga.params.population, ga.params.generations, ga.plans_made, ga.plan) == (32, 20, 0, {})
    with pytest.raises(ValueError) as err:
        GAScheduler(nope=1)
    assert str(err.value) == ("nope: unknown key (its options: population, generations, tournament, crossover_rate, "
                              "mutation_rate, elite, interval_s, horizon_s, slots_per_pipeline, miss_weight, "
                              "energy_weight)")
    with pytest.raises(ValueError) as err:
        GAScheduler(population=2, nope=1)
    assert str(err.value).startswith("population: must be >= 4") and "; nope: unknown key (its options: " in str(err.value)
    with pytest.raises(ValueError) as err:
        GAScheduler(population=5, elite=5)
    assert str(err.value) == "elite must be smaller than population"
    GAScheduler(population=5, elite=4)
