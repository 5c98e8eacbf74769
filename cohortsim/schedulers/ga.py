"""The paper's genetic-algorithm baseline (section VI): periodic planning, no adaptation between.

Every ``interval_s`` the GA plans the stages expected in the next ``horizon_s`` across all
hosts. Each (host, pipeline) gets ``slots_per_pipeline`` frame slots (frame id modulo slots);
a gene assigns one stage of one slot to a device. The fitness is a predicted cost built only
from what is public at planning time: the devices' published per-stage service times, the last
telemetry broadcast (queue, up/down, position -> link estimate), and the announced workload:

    cost = sum over slots of w * (latency / budget + miss_weight * [latency > budget])
           + energy_weight * predicted dynamic compute energy (J)

with latency = sum over stages of (queue wait + service + input transfer) + result return,
queue wait from each device's predicted utilisation rho (M/D/1: rho S / (2 (1 - rho)), growing
linearly past rho = 0.95), the shared channel's airtime queued the same way, and w = frames per
slot. Between planning points stages follow the
plan; a stage whose planned device did not answer the call for bids falls back to the host.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydantic import Field, ValidationError

from cohortsim.core.errors import format_validation_error
from cohortsim.models.radio import RadioModel
from cohortsim.models.route import direct, via_access_point
from cohortsim.protocol.contract import Scheduler, SchedulerContext
from cohortsim.protocol.observation import BidderView
from cohortsim.protocol.request import StageRequest
from cohortsim.schedulers.evolver import EvolverSettings, evolve

RHO_KNEE = 0.95


def md1_wait(rho: np.ndarray, mean_s: np.ndarray, horizon_s: float) -> np.ndarray:
    """Predicted queue wait of a server at utilisation rho with deterministic jobs of mean_s:
    M/D/1 (rho S / (2 (1 - rho))) below the knee; past it a backlog builds linearly over the
    horizon. The GA prices processors and the shared channel with it."""
    below = rho * mean_s / np.maximum(2.0 * (1.0 - rho), 1e-9)
    at_knee = RHO_KNEE * mean_s / (2.0 * (1.0 - RHO_KNEE))
    return np.where(rho < RHO_KNEE, below, at_knee + (rho - RHO_KNEE) * horizon_s / 2.0)


@dataclass(frozen=True)
class PlanTables:
    """What the fitness needs, per gene (g) and device (d), frozen at a planning point."""

    allowed: np.ndarray  # (g, d) bool: feasible, up and reachable from the host
    seed: np.ndarray  # (g,) the all-local assignment
    service: np.ndarray  # (g, d) mean service time, s
    dyn_w: np.ndarray  # (g, d) dynamic power of the processor it runs on, W
    slots: np.ndarray  # (g, d) capacity of that processor
    host: np.ndarray  # (g,) host device index
    in_bytes: np.ndarray  # (g,) input tensor size
    from_host: np.ndarray  # (g,) input lives on the host (else: previous stage's executor)
    out_bytes: np.ndarray  # (g,) result size for a chain's last stage, else 0
    weight: np.ndarray  # (g,) frames per slot over the horizon
    spb: np.ndarray  # (d, d) estimated airtime per byte
    rtt: np.ndarray  # (d, d) estimated RTT, s
    backlog: np.ndarray  # (d,) queue length at the last broadcast


class GAParams(EvolverSettings):
    """Options of the ``ga`` scheduler: the evolution settings, plus planning and fitness
    (defaults documented here and in docs/schedulers.md)."""

    interval_s: float = Field(10.0, gt=0, description="Time between planning points, s.")
    horizon_s: float = Field(10.0, gt=0, description="Span of work each plan covers, s.")
    slots_per_pipeline: int = Field(4, ge=1, description="Frame slots per (host, pipeline): frame id modulo slots picks the slot.")
    miss_weight: float = Field(2.0, ge=0, description="Cost of a predicted deadline miss, in budgets.")
    energy_weight: float = Field(1e-4, ge=0, description="Cost per predicted joule of dynamic compute energy.")


class GAScheduler(Scheduler):
    """Genetic-algorithm planner over stage-to-device assignments."""

    name = "ga"

    def __init__(self, **options: object) -> None:
        try:
            self.params = GAParams(**options)
        except ValidationError as exc:
            takes = f": unknown key (its options: {', '.join(GAParams.model_fields)})"
            lines = [line.replace(": unknown key", takes, 1)  # an unknown option: name what it takes
                     for line in format_validation_error(exc, model=GAParams)]
            raise ValueError("; ".join(lines)) from None
        p = self.params
        if p.elite >= p.population:
            raise ValueError("elite must be smaller than population")
        self.plan: dict[tuple[str, str, int, int], str] = {}
        self.plans_made = 0

    # ------------------------------------------------------------------ contract
    def start(self, ctx: SchedulerContext) -> None:
        super().start(ctx)
        self._ids = [f.id for f in ctx.fleet]
        self._radio = RadioModel(ctx.network) if ctx.network is not None else None
        self._genes = [(pi, slot, k) for pi, p in enumerate(ctx.pipelines)
                       for slot in range(self.params.slots_per_pipeline) for k in range(len(p.stages))]
        ctx.every(self.params.interval_s, self.replan)

    def choose(self, request: StageRequest, bidders: Sequence[BidderView]) -> int:
        key = (request.host.id, request.pipeline, request.frame_id % self.params.slots_per_pipeline,
               request.stage_index)
        planned = self.plan.get(key)
        host_i = 0
        for i, b in enumerate(bidders):
            if b.device.id == planned:
                return i
            if b.is_host:
                host_i = i
        return host_i  # the planned device is gone (or nothing planned): the host keeps it

    # ------------------------------------------------------------------ planning
    def replan(self) -> None:
        ctx = self.ctx
        if not self._genes:
            return
        t = self._tables()
        best, _ = evolve(lambda pop: self._cost(pop, t), t.allowed, self.params, ctx.np_rng,
                         seeds=t.seed[None, :])
        self.plan = {}
        for g, (pi, slot, k) in enumerate(self._genes):
            p = ctx.pipelines[pi]
            self.plan[(p.host, p.name, slot, k)] = self._ids[int(best[g])]
        self.plans_made += 1

    def _links(self) -> tuple[np.ndarray, np.ndarray]:
        """Estimated airtime per byte and RTT between every pair, from broadcast positions."""
        ctx, n = self.ctx, len(self._ids)
        spb = np.zeros((n, n))
        rtt = np.zeros((n, n))
        tel = ctx.telemetry
        if self._radio is None:
            return spb, rtt
        pos = [(tel.get(i, {}).get("x_m", 0.0), tel.get(i, {}).get("y_m", 0.0)) for i in self._ids]
        net = ctx.network
        fleet = ctx.fleet
        radio = self._radio
        if net.topology == "access_point":
            ax, ay = net.access_point_position_m
            states = [radio.ap_link(f.eirp_dbm, f.rx_gain_dbi, net.access_point_tx_power_dbm,
                                    math.hypot(x - ax, y - ay), 0.0) for f, (x, y) in zip(fleet, pos, strict=True)]
            routes = {(a, b): via_access_point(states[a], states[b]) for a in range(n) for b in range(n) if a != b}
        else:
            routes = {}
            for a in range(n):
                for b in range(a + 1, n):
                    d = math.hypot(pos[a][0] - pos[b][0], pos[a][1] - pos[b][1])
                    link = radio.peer_link(fleet[a].eirp_dbm, fleet[a].rx_gain_dbi, fleet[b].eirp_dbm,
                                           fleet[b].rx_gain_dbi, d, 0.0)
                    routes[a, b] = routes[b, a] = direct(link)
        for (a, b), r in routes.items():  # NO_ROUTE carries inf airtime and RTT
            spb[a, b], rtt[a, b] = r.s_per_byte, r.rtt_s
        return spb, rtt

    def _tables(self) -> PlanTables:
        """Per-gene service, bytes and host tables, and the allowed-device mask."""
        ctx, ids = self.ctx, self._ids
        n, genes = len(ids), len(self._genes)
        tel = ctx.telemetry
        up = np.array([bool(tel.get(i, {}).get("up", True)) for i in ids])
        service = np.full((genes, n), math.inf)
        dyn = np.zeros((genes, n))
        slots = np.ones((genes, n))
        host = np.zeros(genes, dtype=np.int64)
        in_bytes = np.zeros(genes)
        from_host = np.zeros(genes, dtype=bool)
        out_bytes = np.zeros(genes)
        weight = np.zeros(genes)
        for g, (pi, _slot, k) in enumerate(self._genes):
            p = ctx.pipelines[pi]
            host[g] = ids.index(p.host)
            stage = p.stages[k]
            for d, f in enumerate(ctx.fleet):
                facts = f.stages.get(stage)
                if facts is not None and (up[d] or d == host[g]):
                    service[g, d] = facts.mean_s
                    dyn[g, d] = facts.dyn_power_w
                    slots[g, d] = facts.slots
            in_bytes[g] = p.input_bytes[k]
            from_host[g] = p.from_host[k]
            out_bytes[g] = p.output_bytes if k == len(p.stages) - 1 else 0.0
            weight[g] = p.fps * self.params.horizon_s / self.params.slots_per_pipeline
        spb, rtt = self._links()
        reach = np.isfinite(spb[host, :]) | (np.arange(n)[None, :] == host[:, None])
        allowed = np.isfinite(service) & reach
        for g in np.flatnonzero(~allowed.any(axis=1)):
            allowed[g, host[g]] = True  # infeasible everywhere: leave it on the host (it fails there)
        service = np.where(np.isfinite(service), service, 1e3)
        backlog = np.array([float(tel.get(i, {}).get("queue", 0.0)) for i in ids])
        return PlanTables(allowed, host.copy(), service, dyn, slots, host, in_bytes, from_host,
                          out_bytes, weight, spb, rtt, backlog)

    def _cost(self, pop: np.ndarray, t: PlanTables) -> np.ndarray:
        """Predicted cost of each individual (rows of ``pop``)."""
        service, dyn, slots, host, weight, spb, rtt = t.service, t.dyn_w, t.slots, t.host, t.weight, t.spb, t.rtt
        in_bytes, from_host, out_bytes, backlog = t.in_bytes, t.from_host, t.out_bytes, t.backlog
        m, genes = pop.shape
        n = service.shape[1]
        horizon = self.params.horizon_s
        gi = np.arange(genes)
        rows, cols = np.repeat(np.arange(m), genes), pop.ravel()
        s = service[gi, pop]  # (m, genes): each gene's service time where it is placed
        busy = np.zeros((m, n))  # predicted busy seconds per unit of processor capacity
        np.add.at(busy, (rows, cols), (weight * s / slots[gi, pop]).ravel())
        jobs = np.zeros((m, n))
        np.add.at(jobs, (rows, cols), np.broadcast_to(weight, (m, genes)).ravel())
        mean_job = np.divide(busy * 1.0, jobs, out=np.zeros_like(busy), where=jobs > 0)
        wq = md1_wait(busy / horizon, mean_job, horizon) + backlog[None, :] * mean_job  # work already queued at planning time
        wait = np.take_along_axis(wq, pop, axis=1)
        # input transfer: from the host, or from wherever the previous stage of the chain ran
        prev = np.concatenate([pop[:, :1], pop[:, :-1]], axis=1)
        src = np.where(from_host[None, :], host[None, :], prev)
        hosts = np.broadcast_to(host, (m, genes))
        air_in = np.where(src != pop, spb[src, pop] * in_bytes, 0.0)
        air_out = np.where(pop != hosts, spb[pop, hosts] * out_bytes, 0.0)
        airtime = np.nan_to_num(air_in + air_out, nan=horizon, posinf=horizon)
        n_moves = (src != pop).astype(float) + (pop != hosts)
        # the one shared channel: transfers queue for airtime like jobs for a processor
        ch_busy = (weight * airtime).sum(axis=1, keepdims=True)
        ch_jobs = np.maximum((weight * n_moves).sum(axis=1, keepdims=True), 1e-9)
        ch_wait = md1_wait(ch_busy / horizon, ch_busy / ch_jobs, horizon)
        t_in = np.where(src != pop, air_in + 0.5 * rtt[src, pop], 0.0)
        t_out = np.where(pop != hosts, air_out + 0.5 * rtt[pop, hosts], 0.0)
        per_gene = np.nan_to_num(wait + s + t_in + t_out + n_moves * ch_wait, nan=1e3, posinf=1e3)
        # a frame's latency is the sum over its stages; genes of one (pipeline, slot) are contiguous
        cost = np.zeros(m)
        start, k = 0, self.params.slots_per_pipeline
        for p in self.ctx.pipelines:
            span = k * len(p.stages)
            lat = per_gene[:, start:start + span].reshape(m, k, len(p.stages)).sum(axis=2)
            cost += weight[start] * (lat / p.budget_s + self.params.miss_weight * (lat > p.budget_s)).sum(axis=1)
            start += span
        energy = (weight * s * dyn[gi, pop]).sum(axis=1)
        return cost + self.params.energy_weight * energy
