"""A bidder's local view: o_t^i = [r_t^i, n_t^i, c_t] (paper section IV-A).

r = [battery_horizon, SoC, power, temp, cpu, gpu, ram, queue], n = [RSSI, RTT],
c = [onehot(stage), deadline_ms, tensor_bytes]. In a call for bids n is what the bidder
measures towards the stage's input: the weakest hop's RSSI and the round trip to the input's
holder, plus the sensed channel backlog (0 ms when the input is already on the bidder). A
bidder's own AP link alone cannot tell it what moving the input costs over a two-hop route. The auction's cost bid, the RL actor and the
Gym environments all read these same properties, so the heuristic and the learned policy see
exactly the same information. Nothing here reads another device's state.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from cohortsim.config.workload import STAGE_INDEX, STAGES

if TYPE_CHECKING:
    from cohortsim.models.compute import Placement
    from cohortsim.models.device import Device
    from cohortsim.models.radio import LinkState
    from cohortsim.models.route import Route
    from cohortsim.protocol.request import StageRequest

R_FIELDS = ("battery_horizon_s", "soc", "power_w", "temp_c", "cpu", "gpu", "ram", "queue")
N_FIELDS = ("rssi_dbm", "rtt_ms")
C_FIELDS = tuple(f"stage_{s}" for s in STAGES) + ("deadline_ms", "tensor_bytes")
OBS_FIELDS: tuple[str, ...] = R_FIELDS + N_FIELDS + C_FIELDS
"""Names of the observation vector's entries, in order (the observation spec)."""
OBS_DIM = len(OBS_FIELDS)
STAGE_ONEHOT: dict[str, tuple[float, ...]] = {
    s: tuple(1.0 if STAGE_INDEX[s] == k else 0.0 for k in range(len(STAGES))) for s in STAGES}


def expected_cost_s(device: Device, placement: Placement) -> float:
    """What a bidder expects a stage to cost on one of its processors, s: the work already
    queued there spread over its slots, plus the mean service stretched by throttling. When
    stages run as ROS 2 callbacks, what is queued is the module's executor line (its callbacks'
    mean times over its threads), and a callback's own time includes its CPU phases, its kernels
    stretched by the jobs that share their processor now (a time-sliced GPU, the cores)."""
    if device.callbacks:
        line = device.executors.get(placement.stage)
        ahead = (device.line_backlog_s[placement.stage] / line.capacity if line is not None
                 else device.backlog_s[placement.processor] / placement.slots)
        # the kernels share their processor with what runs there now (time-slicing)
        shared = device.cpu_shared if placement.processor == "cpu" else device.gpu_shared
        assert shared is not None  # the callback model always has both shared processors
        stretch = (1.0 / shared.rate(shared.active + 1)  # 1 with a server to spare
                   if (device.time_sliced or placement.processor == "cpu") and shared.active >= shared.servers
                   else 1.0)
        return (ahead + placement.cpu_in_s + placement.cpu_out_s
                + placement.mean_s * stretch * device.thermal.slowdown())
    return (device.backlog_s[placement.processor] / placement.slots
            + placement.mean_s * device.thermal.slowdown())


def quickest(device: Device, stage: str, offered: Placement) -> tuple[Placement, float]:
    """The device's processor with the lowest ``expected_cost_s`` for the stage and that cost
    (e.g. an idle CPU beating a long GPU queue); ``offered`` wins ties."""
    best, cost = offered, expected_cost_s(device, offered)
    for alt in device.placements[stage]:
        if alt is not best:
            c = expected_cost_s(device, alt)
            if c < cost:
                best, cost = alt, c
    return best, cost


class BidderView:
    """What one device knows when it answers a call for bids.

    ``route`` is the route from the stage's input to this device (what an offload would pay),
    a :class:`~cohortsim.models.route.Route`: ``up``, ``s_per_byte`` (airtime per byte summed
    over its hops, s), ``rtt_s`` and ``rssi_dbm`` (the weakest hop); all zeros when the input
    is already here. ``moves_input`` says whether running the stage here means sending its
    input over the radio. ``link`` is this device's own radio link (to the AP, or to the
    calling host when ad hoc). ``placement`` is the processor the bidder offers, as the
    scenario's ``protocol.offer`` rule set it in the bid window; ``options`` lists every
    processor it could run the stage on.
    """

    __slots__ = ("device", "request", "placement", "route", "link", "channel_wait_s")

    def __init__(self, device: Device, request: StageRequest, placement: Placement | None,
                 route: Route, link: LinkState, channel_wait_s: float) -> None:
        self.device = device
        self.request = request
        self.placement = placement
        self.route = route
        self.link = link
        self.channel_wait_s = channel_wait_s  # sensed channel occupancy; part of measured RTT

    # r: resources (the bidder's own telemetry)
    @property
    def battery_horizon_s(self) -> float:
        d = self.device
        return d.battery.horizon_s(d.mean_power_w)

    @property
    def soc(self) -> float:
        return self.device.battery.soc

    @property
    def power_w(self) -> float:
        return self.device.power_w

    @property
    def temp_c(self) -> float:
        return self.device.thermal.temp_c

    @property
    def cpu(self) -> float:
        return self.device.cpu_util

    @property
    def gpu(self) -> float:
        return self.device.gpu_util

    @property
    def ram(self) -> float:
        return self.device.ram_util

    @property
    def queue(self) -> int:
        """Stages waiting or running on this device."""
        return self.device.queued

    # n: network, as the bidder measures it towards the stage's input (answering the call)
    @property
    def moves_input(self) -> bool:
        """Whether running here means moving the stage input over the radio."""
        p = self.route
        return p.s_per_byte > 0.0 or p.rtt_s > 0.0

    def network(self) -> tuple[float, float]:
        """n = (RSSI dBm, RTT ms). RSSI of the weakest hop between the input and this bidder;
        RTT to the input's holder plus the airtime queued ahead on the shared channel (1e4 ms
        when unreachable). When the input is already here: its own link's RSSI and 0 ms."""
        if not self.moves_input:
            return self.link.rssi_dbm, 0.0
        p = self.route
        rtt = p.rtt_s
        return p.rssi_dbm, (1000.0 * (rtt + self.channel_wait_s) if rtt != float("inf") else 1e4)

    @property
    def rssi_dbm(self) -> float:
        return self.network()[0]

    @property
    def rtt_ms(self) -> float:
        return self.network()[1]

    # c: the stage context, shared by all bidders
    @property
    def deadline_ms(self) -> float:
        return 1000.0 * self.request.slack_s

    @property
    def tensor_bytes(self) -> int:
        return self.request.input_bytes

    # derived quantities a bidder can compute from its own profile
    @property
    def is_host(self) -> bool:
        return self.device is self.request.host

    @property
    def options(self) -> tuple[Placement, ...]:
        """Every processor this device could run the stage on, default first."""
        return self.device.placements[self.request.stage]

    def cost_on(self, placement: Placement) -> float:
        """Expected wait + service (with throttling) if the stage ran on ``placement``, s."""
        return expected_cost_s(self.device, placement)

    def values(self) -> list[float]:
        """The observation o_t^i as plain floats, in ``OBS_FIELDS`` order (raw, not normalised).
        One list per bidder is cheaper to batch than element-wise array writes."""
        # the r and c properties above, read directly: this runs for every bidder of every auction
        # under rl, where a property call per field costs more than the actor's forward pass
        d, req, bat = self.device, self.request, self.device.battery
        rssi, rtt = self.network()
        return [bat.horizon_s(d.mean_power_w), bat.soc, d.power_w,
                d.thermal.temp_c, d.cpu_util, d.gpu_util, d.ram_util, float(d.queued), rssi, rtt,
                *STAGE_ONEHOT[req.stage], 1000.0 * req.slack_s, float(req.input_bytes)]

    def vector(self, out: np.ndarray | None = None) -> np.ndarray:
        """The observation o_t^i as float32, in ``OBS_FIELDS`` order (raw, not normalised)."""
        v = np.zeros(OBS_DIM, dtype=np.float32) if out is None else out
        v[:] = self.values()
        return v
