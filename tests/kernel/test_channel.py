"""The shared channel's record (the channel figure's data): exact integrals of airtime on air and
queued, checked on hand-worked transfers, against M/D/1 theory, and in a run's summary."""

from __future__ import annotations

import random

import pytest
import simpy

import cohortsim as cs
from cohortsim.config.loading import with_changes
from cohortsim.core.rng import Streams
from cohortsim.kernel.counters import Collector
from cohortsim.kernel.network import Network
from cohortsim.kernel.world import World
from cohortsim.metrics.summary import channel_series
from tests.models.test_radio import CFG, _Dev


def _network() -> tuple[simpy.Environment, Network, _Dev, _Dev]:
    env = simpy.Environment()
    return env, Network(env, CFG, Streams(0), Collector()), _Dev("a", 0.0, 0), _Dev("b", 20.0, 1)


@pytest.mark.source_only
def test_two_transfers_at_once_give_the_hand_worked_integrals():
    """Two transfers of airtime e queued at t = 0: the queue holds 2e for e seconds, then e for e
    seconds, so its integral is 3 e^2; the air is busy 2e; the peak is 2e."""
    env, net, a, b = _network()
    nbytes = 921_600
    e = net.transfer_time_s(net.route(a, b, 0.0), nbytes)
    assert net.channel_sample(0.0) == (0.0, 0.0, 0.0)
    mid = []

    def mover():
        yield from net.transfer(a, b, nbytes)

    def probe():
        yield env.timeout(0.5 * e)
        mid.append(net.channel_sample(env.now))

    env.process(mover())
    env.process(mover())
    env.process(probe())
    env.run()
    assert mid[0] == pytest.approx((0.5 * e, e * e, 2 * e), rel=1e-12)
    air, queued, peak = net.channel_totals(env.now)
    assert env.now == pytest.approx(2 * e, rel=1e-12)
    assert (air, queued) == pytest.approx((2 * e, 3 * e * e), rel=1e-12)
    assert peak == pytest.approx(2 * e, rel=1e-12)  # the sample at 0.5 e restarted it at 2e
    assert net.channel_sample(env.now)[2] == pytest.approx(2 * e) and net.channel_totals(env.now)[2] == 0.0


@pytest.mark.source_only
def test_an_interrupted_transfer_leaves_the_air_and_the_queue():
    """The second transfer gives up while it waits; only the first one's airtime counts."""
    env, net, a, b = _network()
    e = net.transfer_time_s(net.route(a, b, 0.0), 100_000)

    def mover():
        try:
            yield from net.transfer(a, b, 100_000)
        except simpy.Interrupt:
            pass

    env.process(mover())
    waiter = env.process(mover())

    def quitter():
        yield env.timeout(0.25 * e)
        waiter.interrupt()

    env.process(quitter())
    env.run()
    air, queued, _ = net.channel_totals(env.now)
    assert air == pytest.approx(e, rel=1e-12)
    # 2e queued for 0.25 e, then e for the remaining 0.75 e
    assert queued == pytest.approx(2 * e * 0.25 * e + e * 0.75 * e, rel=1e-12)
    assert net.channel_wait_s == 0.0


@pytest.mark.source_only
def test_poisson_transfers_of_fixed_airtime_match_md1():
    """Poisson arrivals of one fixed transfer: the channel is an M/D/1 queue. On air a share
    rho = lambda D of the time; queued airtime (each transfer's whole airtime, from arrival to its
    end) averages D L, with L = rho + rho^2 / (2 (1 - rho)) transfers in the system."""
    env, net, a, b = _network()
    nbytes = 200_000
    d = net.transfer_time_s(net.route(a, b, 0.0), nbytes)
    lam = 0.6 / d
    rng = random.Random(1)

    def arrivals():
        while True:
            yield env.timeout(rng.expovariate(lam))
            env.process(net.transfer(a, b, nbytes))

    env.process(arrivals())
    horizon = 100_000 * d
    env.run(until=horizon)
    air, queued, _ = net.channel_totals(horizon)
    rho = lam * d
    assert air / horizon == pytest.approx(rho, rel=0.03)
    assert queued / horizon == pytest.approx(d * (rho + rho * rho / (2 * (1 - rho))), rel=0.05)


def test_the_summary_bins_telescope_to_the_channel_totals_and_close_at_its_time():
    """fault-sprint for 25 s with 10 s bins: two whole bins and a closing half bin; summed back
    over the bins, the series give the network's totals. Peaks are at least the means."""
    sc = with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 25.0, "timeline_bin_s": 10.0})
    world = World(sc, "auction", 0)
    world.run()
    ch = channel_series(world, 25.0)
    assert ch["channels"] == 1 and len(ch["utilisation"]) == 3
    widths = [10.0, 10.0, 5.0]
    air, queued, _ = world.network.channel_totals(25.0)
    assert sum(u * w for u, w in zip(ch["utilisation"], widths, strict=True)) == pytest.approx(air, rel=1e-12)
    assert sum(q * w for q, w in zip(ch["queued_airtime_mean_s"], widths, strict=True)) == pytest.approx(
        queued, rel=1e-12)
    assert all(0.0 < u <= 1.0 for u in ch["utilisation"])
    assert all(p >= m for p, m in zip(ch["queued_airtime_peak_s"], ch["queued_airtime_mean_s"], strict=True))
    assert cs.summarize(world).timeline["channel"] == ch
    local = World(sc, "local", 0)
    local.run()
    assert set(channel_series(local, 25.0)["utilisation"]) == {0.0}  # nothing moves under Baseline


def test_with_two_channels_the_series_are_per_channel():
    """Doubling the channels halves nothing that one channel carried alone; the series divide
    the summed integrals by the number of channels."""
    sc = with_changes(cs.load_scenario("fault-sprint"), {"duration_s": 20.0, "network.channels": 2})
    world = World(sc, "auction", 0)
    world.run()
    ch = channel_series(world, 20.0)
    air = world.network.channel_totals(20.0)[0]
    assert ch["channels"] == 2
    assert sum(ch["utilisation"]) * 10.0 == pytest.approx(air / 2, rel=1e-12)
    # the peaks too are per channel: the last bin's is the network's own since its last sample
    peak = world.network.channel_totals(20.0)[2]
    assert peak > 0 and ch["queued_airtime_peak_s"][-1] == pytest.approx(peak / 2, rel=1e-12)
