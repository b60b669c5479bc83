"""A population of neat-python networks activated together, equal to neat-python bit for bit.

``neat.nn.RecurrentNetwork.activate`` and ``FeedForwardNetwork.activate`` cost a Python call per
node and a list per link; a population of 50 pays that 50 times per control step. Here every
node of every network is a slot of one value array, and a step is a few numpy operations per
*wave* of nodes (all of a recurrent network's nodes form one wave: each reads the previous step's
values; a feed-forward network's nodes form one wave per layer).

The arithmetic is neat-python's, operation for operation, so the outputs are identical, not just
close: a link's input is ``value * weight``; ``sum`` adds the inputs left to right from 0.0
(``numpy.add.reduce`` over the first axis of a (links, nodes) array accumulates row by row),
``product`` multiplies them from 1.0; then ``bias + response * s``. ``relu`` is vectorised exactly;
``tanh`` and ``sigmoid`` clamp as neat-python does and call ``math.tanh`` and ``math.exp`` per
node (numpy's own ``tanh`` and ``exp`` round differently in the last bit). Any other activation or
aggregation function is called per node, as neat-python calls it.

Where every node uses the shipped functions (sum, product; tanh, sigmoid, relu), the waves run
as one compiled loop instead (``kernels.population_step``, the same arithmetic in the same
order; ``tests/test_kernels.py``); otherwise the numpy waves above.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from neat import activations as act
from neat import aggregations as agg
from neat.nn import FeedForwardNetwork, RecurrentNetwork

from neatnc_mj.physics.kernels import PRODUCT, RELU, SIGMOID, SUM, TANH, population_step

_ZERO, _ONE = 0, 1
"""Slots that always hold 0.0 and 1.0 (the start and the padding of sums and products)."""


def supported(nets: Sequence[Any]) -> bool:
    """Whether every one of ``nets`` is a neat-python network this class can run."""
    return bool(nets) and all(type(n) in (RecurrentNetwork, FeedForwardNetwork) for n in nets)


class _Wave:
    """Nodes evaluated together: their links as (rows, nodes) arrays, by aggregation."""

    def __init__(self, nodes: list[tuple[int, Any, Any, float, float, list[tuple[int, float]]]]):
        self.slots = np.array([n[0] for n in nodes], dtype=np.intp)
        self.bias = np.array([n[3] for n in nodes], dtype=np.float64)
        self.response = np.array([n[4] for n in nodes], dtype=np.float64)
        self.n = len(nodes)
        self.groups: list[tuple[Any, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        by_agg: dict[Any, list[int]] = {}
        for j, n in enumerate(nodes):
            by_agg.setdefault(n[2], []).append(j)
        for fn, members in by_agg.items():
            pad = _ONE if fn is agg.product_aggregation else _ZERO
            k = max(len(nodes[j][5]) for j in members)
            src = np.full((k + 1, len(members)), pad, dtype=np.intp)
            w = np.full((k + 1, len(members)), 1.0 if pad == _ONE else 0.0)
            for c, j in enumerate(members):
                for r, (s, wt) in enumerate(nodes[j][5]):
                    src[r + 1, c], w[r + 1, c] = s, wt
            deg = np.array([len(nodes[j][5]) for j in members])
            self.groups.append((fn, np.array(members, dtype=np.intp), src, w, deg))
        by_act: dict[Any, list[int]] = {}
        for j, n in enumerate(nodes):
            by_act.setdefault(n[1], []).append(j)
        self.acts = [(fn, np.array(m, dtype=np.intp)) for fn, m in by_act.items()]

    def evaluate(self, source: np.ndarray) -> np.ndarray:
        """The wave's new node values, reading link inputs from ``source``."""
        s = np.empty(self.n)
        for fn, members, src, w, deg in self.groups:
            terms = source[src] * w  # row 0 is the start value: 0.0 * 0.0 or 1.0 * 1.0
            if fn is agg.sum_aggregation:
                s[members] = np.add.reduce(terms, axis=0)
            elif fn is agg.product_aggregation:
                s[members] = np.multiply.reduce(terms, axis=0)
            else:  # any other function, called as neat-python calls it
                cols = terms.T.tolist()
                s[members] = [fn(c[1 : 1 + d]) for c, d in zip(cols, deg.tolist(), strict=True)]
        z = self.bias + self.response * s
        out = np.empty(self.n)
        for fn, m in self.acts:
            zm = z[m]
            if fn is act.relu_activation:
                out[m] = np.where(zm > 0.0, zm, 0.0)
            elif fn is act.tanh_activation or fn is act.sigmoid_activation:
                # max(-60, min(60, k z)) as Python evaluates it (NaN -> 60)
                zk = zm * (2.5 if fn is act.tanh_activation else 5.0)
                zk = np.where(zk < 60.0, zk, 60.0)
                zk = np.where(zk > -60.0, zk, -60.0).tolist()
                if fn is act.tanh_activation:
                    out[m] = [math.tanh(v) for v in zk]
                else:
                    exp = math.exp
                    out[m] = [1.0 / (1.0 + exp(-v)) for v in zk]
            else:
                out[m] = [fn(v) for v in zm.tolist()]
        return out


class PopulationNet:
    """neat-python networks (recurrent or feed-forward, mixed) activated in one call per step.

    ``activate(obs)`` steps every network with its row of ``obs`` and returns (n, outputs); the
    networks' own state is read once at construction and never written back."""

    def __init__(self, nets: Sequence[Any]) -> None:
        if not supported(nets):
            raise TypeError("PopulationNet needs neat-python RecurrentNetwork/FeedForwardNetwork")
        if len({(len(n.input_nodes), len(n.output_nodes)) for n in nets}) != 1:
            raise ValueError("every network of a population needs the same inputs and outputs")
        values: list[float] = [0.0, 1.0]
        inputs, outputs = [], []
        waves: list[list[tuple]] = []
        stale: list[tuple[int, int, int]] = []  # (wave, node, link) read from the snapshot
        own: list[list[int]] = []  # each network's slots, in the order they were made
        for net in nets:
            recurrent = type(net) is RecurrentNetwork
            now = net.values[net.active] if recurrent else net.values
            keys = [*net.input_nodes, *net.output_nodes]
            for node, *_, links in net.node_evals:
                keys += [node, *(i for i, _ in links)]
            slot: dict[int, int] = {}
            for k in keys:
                if k not in slot:
                    slot[k] = len(values)
                    values.append(now.get(k, 0.0))
            own.append(list(slot.values()))
            inputs.append([slot[k] for k in net.input_nodes])
            outputs.append([slot[k] for k in net.output_nodes])
            if recurrent:  # one wave: every node reads the previous step's values
                nodes = [
                    (slot[e[0]], *e[1:5], [(slot[i], w) for i, w in e[5]]) for e in net.node_evals
                ]
                _put(waves, 0, nodes)
                continue
            # feed-forward, in neat-python's order: a link reads this step's value of an input or
            # of a node evaluated before it, else the value left from the previous step
            given = set(net.input_nodes)
            order = {e[0]: j for j, e in enumerate(net.node_evals)}
            depth: dict[int, int] = {}
            for j, (node, a, g, b, r, links) in enumerate(net.node_evals):
                fresh = [i in given or order.get(i, j) < j for i, _ in links]
                depth[node] = 1 + max(
                    (
                        depth[i]
                        for (i, _), f in zip(links, fresh, strict=True)
                        if f and i not in given
                    ),
                    default=-1,
                )
                d = depth[node]
                _put(waves, d, [(slot[node], a, g, b, r, [(slot[i], w) for i, w in links])])
                stale += [(d, len(waves[d]) - 1, li) for li, f in enumerate(fresh) if not f]
        self.n = len(nets)
        self.size = len(values)
        self.values = np.array(values, dtype=np.float64)
        self.inputs = np.array(inputs, dtype=np.intp)
        self.outputs = np.array(outputs, dtype=np.intp)
        self._net_slots = [np.array(o, dtype=np.intp) for o in own]
        """Each network's slots: its whole state (``export``, ``load``)."""
        self._snapshot = bool(stale)
        for d, j, li in stale:  # slot s of the snapshot is at size + s of [values, snapshot]
            s, a, g, b, r, links = waves[d][j]
            links = list(links)
            links[li] = (self.size + links[li][0], links[li][1])
            waves[d][j] = (s, a, g, b, r, links)
        self.waves = [_Wave(nodes) for nodes in waves if nodes]
        self._flat = _flatten(self.waves)
        """The waves as flat arrays for ``kernels.population_step``, or None where a node uses
        a function the kernel does not hold (then the numpy waves run)."""

    def export(self, j: int) -> np.ndarray:
        """Network ``j``'s state between two steps: a ``PopulationNet`` made of the same
        network (anywhere in its list) that ``load``s it goes on bit for bit as this one."""
        return self.values[self._net_slots[j]].copy()

    def load(self, j: int, state: np.ndarray) -> None:
        """Give network ``j`` a state ``export`` took from the same network."""
        if len(state) != len(self._net_slots[j]):
            raise ValueError(
                f"a state of {len(state)} values for a network of {len(self._net_slots[j])}"
            )
        self.values[self._net_slots[j]] = state

    def activate(self, obs: np.ndarray) -> np.ndarray:
        """(n, outputs): one step of every network; ``obs`` (n, inputs)."""
        if self._flat is not None:  # the compiled loop: no numpy arithmetic to warn
            return self._activate(obs)
        with np.errstate(all="ignore"):  # overflow and inf * 0 as in Python floats
            return self._activate(obs)

    def _activate(self, obs: np.ndarray, compiled: bool = True) -> np.ndarray:
        v = self.values
        v[self.inputs] = obs
        flat = self._flat if compiled else None
        both = np.concatenate([v, v]) if self._snapshot else v
        if flat is not None:
            population_step(both, *flat)
        else:
            for wave in self.waves:
                both[wave.slots] = wave.evaluate(both)
        if self._snapshot:
            v[:] = both[: self.size]
        return v[self.outputs]


def _put(waves: list[list[tuple]], depth: int, nodes: list[tuple]) -> None:
    while len(waves) <= depth:
        waves.append([])
    waves[depth].extend(nodes)


_ACTS = {act.relu_activation: RELU, act.tanh_activation: TANH, act.sigmoid_activation: SIGMOID}
_AGGS = {agg.sum_aggregation: SUM, agg.product_aggregation: PRODUCT}


def _flatten(waves: list[_Wave]) -> tuple[np.ndarray, ...] | None:
    """``waves`` as the flat arrays of ``kernels.population_step`` (its argument order after
    ``source``), or None if a node's activation or aggregation is not one the kernel holds."""
    codes, wave_nodes, wave_groups = [], [0], [0]
    group_agg, group_rows, group_members, group_links = [], [], [0], [0]
    members, src, weight = [], [], []
    for wave in waves:
        node_act = np.empty(wave.n, dtype=np.intp)
        for fn, m in wave.acts:
            if fn not in _ACTS:
                return None
            node_act[m] = _ACTS[fn]
        codes.append(node_act)
        for fn, mem, s, w, _ in wave.groups:
            if fn not in _AGGS:
                return None
            group_agg.append(_AGGS[fn])
            group_rows.append(len(s))
            members.append(mem)
            group_members.append(group_members[-1] + len(mem))
            src.append(s.reshape(-1))
            weight.append(w.reshape(-1))
            group_links.append(group_links[-1] + s.size)
        wave_nodes.append(wave_nodes[-1] + wave.n)
        wave_groups.append(len(group_agg))

    def cat(parts: list[np.ndarray], dtype: type) -> np.ndarray:
        return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype=dtype)

    ints = np.intp
    return (
        np.array(wave_nodes, dtype=ints),
        cat([w.slots for w in waves], ints),
        cat([w.bias for w in waves], np.float64),
        cat([w.response for w in waves], np.float64),
        cat(codes, ints),
        np.array(wave_groups, dtype=ints),
        np.array(group_agg, dtype=ints),
        np.array(group_rows, dtype=ints),
        np.array(group_members, dtype=ints),
        cat(members, ints),
        np.array(group_links, dtype=ints),
        cat(src, ints),
        cat(weight, np.float64),
    )
