"""Radio: path loss, link range, RTT, and transfer time = overhead + RTT/2 + bytes / rate."""

from __future__ import annotations

import math

import pytest
import simpy

from cohortsim.config.scenario import Network as NetworkConfig
from cohortsim.core.rng import Streams
from cohortsim.kernel.counters import Collector
from cohortsim.kernel.network import Network
from cohortsim.models.radio import PHY_RATE_MBPS, SENSITIVITY_DBM, RadioModel

CFG = NetworkConfig(topology="ad_hoc", shadowing={"sigma_db": 0.0})


def test_rssi_follows_log_distance_formula():
    m = RadioModel(CFG)
    for d in (1.0, 2.0, 10.0, 37.5, 100.0):
        expected = 18.0 + 2.0 - (46.68 + 30.0 * math.log10(d))
        assert m.rssi_dbm(18.0, 2.0, d, 0.0) == pytest.approx(expected, abs=1e-12)
    # inside the reference distance the loss stays at PL0
    assert m.path_loss_db(0.2) == pytest.approx(46.68)


def test_the_reference_distance_and_the_noise_figure_move_the_loss_and_the_thresholds():
    far = RadioModel(NetworkConfig(topology="ad_hoc", shadowing={"sigma_db": 0.0},
                                   path_loss={"reference_distance_m": 2.0}))
    assert far.path_loss_db(20.0) == pytest.approx(46.68 + 30.0, abs=1e-12)  # one decade past d0
    deaf = RadioModel(NetworkConfig(topology="ad_hoc", shadowing={"sigma_db": 0.0},
                                    phy={"noise_figure_db": 3.0}))
    edge = SENSITIVITY_DBM[80][0]
    assert RadioModel(CFG).state(edge + 1.0).up and not deaf.state(edge + 1.0).up
    assert deaf.state(edge + 3.0).up


def test_rate_adaptation_and_link_down_beyond_range():
    m = RadioModel(CFG)
    sens = SENSITIVITY_DBM[80]
    strong = m.state(-40.0)
    assert strong.up and strong.mcs == 9
    assert strong.rate_bps == pytest.approx(433.3e6 * 2 * 0.5)
    # just above MCS0 sensitivity but inside the 5 dB margin of MCS1: MCS0
    weak = m.state(sens[0] + 1.0)
    assert weak.up and weak.mcs == 0 and weak.rate_bps == pytest.approx(PHY_RATE_MBPS[80][0] * 1e6)
    assert not m.state(sens[0] - 0.01).up
    # range: the distance where RSSI meets MCS0 sensitivity
    d_max = 10 ** ((18.0 + 2.0 - 46.68 - sens[0]) / 30.0)
    assert m.state(m.rssi_dbm(18.0, 2.0, d_max * 0.99, 0.0)).up
    assert not m.state(m.rssi_dbm(18.0, 2.0, d_max * 1.01, 0.0)).up


def test_rtt_grows_as_rssi_falls():
    m = RadioModel(CFG)
    rtts = [m.state(r).rtt_s for r in (-40, -60, -65, -70, -75)]
    assert rtts == sorted(rtts) and rtts[0] == pytest.approx(0.004) and rtts[-1] > rtts[1]
    assert m.state(-70).rtt_s == pytest.approx(0.004 + 0.002 * 10)


class _Dev:
    """Minimal device stand-in for the network: an id, a position, radio counters."""

    def __init__(self, dev_id, x, index=0):
        self.id, self.x, self.index = dev_id, x, index
        self.eirp_dbm, self.rx_gain_dbi = 20.0, 2.0
        self.tx = self.rx = 0

    def position(self, now):
        return self.x, 0.0

    def radio(self, now, tx, rx):
        self.tx += tx
        self.rx += rx


@pytest.mark.source_only
def test_transfer_takes_rtt_half_plus_bytes_over_rate_and_channel_is_shared():
    env = simpy.Environment()
    net = Network(env, CFG, Streams(0), Collector())
    a, b = _Dev("a", 0.0, 0), _Dev("b", 20.0, 1)
    link = net.direct_link(a, b, 0.0)
    nbytes = 921_600
    expected = CFG.per_message_overhead_s + link.rtt_s / 2 + nbytes * 8 / link.rate_bps
    done = []

    def mover():
        t0 = env.now
        ok = yield from net.transfer(a, b, nbytes)
        done.append((ok, env.now - t0))

    env.process(mover())
    env.process(mover())  # a second transfer at the same time must wait for the channel
    env.run()
    assert done[0] == (True, pytest.approx(expected, rel=1e-12))
    assert done[1] == (True, pytest.approx(2 * expected, rel=1e-12))
    assert a.tx == 0 and b.rx == 0  # radio power counters return to idle
    assert net.collector.bytes_moved == 2 * nbytes


def test_shadowing_is_independent_of_query_pattern():
    from cohortsim.config.scenario import Shadowing
    from cohortsim.models.radio import ShadowingProcess

    cfg = Shadowing(sigma_db=6.0, correlation_time_s=5.0, step_s=1.0)
    dense = ShadowingProcess(cfg, Streams(7).py("shadowing", "x"))
    sparse = ShadowingProcess(cfg, Streams(7).py("shadowing", "x"))
    dense_vals = {t: dense.at(t) for t in [i * 0.25 for i in range(400)]}
    for t in (3.0, 17.5, 60.25, 99.75):
        assert sparse.at(t) == pytest.approx(dense_vals[t], abs=1e-12)
    vals = [dense.at(float(t)) for t in range(100, 5000)]
    mean = sum(vals) / len(vals)
    sd = math.sqrt(sum((v - mean) ** 2 for v in vals) / len(vals))
    assert abs(mean) < 1.5 and 4.5 < sd < 7.5
