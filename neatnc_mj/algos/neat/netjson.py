"""Networks from neat-python's JSON export (``winner.json``): a winner without unpickling.

``replay``, ``render``, ``view`` and ``report --videos`` read results folders that people share;
a pickle runs code from whoever wrote it, a JSON file cannot. The export lists each evaluated
node in the network's own evaluation order with its inputs in order, so the network rebuilt here
computes exactly (bit for bit) what the network it was exported from computes.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import neat

from neatnc_mj.core.errors import NeatncError


class NetJSONError(NeatncError, ValueError):
    """A ``winner.json`` that is not a network this program can run."""


_ACTIVATIONS = neat.activations.ActivationFunctionSet()
_AGGREGATIONS = neat.aggregations.AggregationFunctionSet()
_TYPES = {"feedforward": neat.nn.FeedForwardNetwork, "recurrent": neat.nn.RecurrentNetwork}


def _function(defs: Any, spec: Any, where: str) -> Any:
    if not isinstance(spec, dict) or spec.get("custom") or not isinstance(spec.get("name"), str):
        raise NetJSONError(f"{where}: only neat-python's built-in functions can be loaded")
    try:
        return defs.get(spec["name"])
    except Exception:  # noqa: BLE001 (neat-python raises its own InvalidActivationFunction...)
        raise NetJSONError(f"{where}: unknown function {spec['name']!r}") from None


def _finite(value: Any, what: str, where: str) -> float:
    """``value`` as a float; a ``NetJSONError`` if it is not a finite number (NaN is no weight)."""
    x = float(value)
    if not math.isfinite(x):
        raise NetJSONError(f"{where}: {what} is {x!r}, not a finite number")
    return x


def net_from_json(data: Any, where: str = "network") -> Any:
    """The neat-python network of an ``export_network_json`` document."""
    try:
        kind = _TYPES.get(data["network_type"])
        if kind is None:
            raise NetJSONError(f"{where}: unsupported network_type {data['network_type']!r}")
        top = data["topology"]
        links: dict[int, list[tuple[int, float]]] = {}
        for c in data["connections"]:
            if c.get("enabled", True):
                w = _finite(c["weight"], f"the weight {c['from']} -> {c['to']}", where)
                links.setdefault(int(c["to"]), []).append((int(c["from"]), w))
        evals = [
            (
                int(n["id"]),
                _function(_ACTIVATIONS, n["activation"], f"{where}: node {n['id']}"),
                _function(_AGGREGATIONS, n["aggregation"], f"{where}: node {n['id']}"),
                _finite(n["bias"], f"node {n['id']}'s bias", where),
                _finite(n["response"], f"node {n['id']}'s response", where),
                links.get(int(n["id"]), []),
            )
            for n in data["nodes"]
            if n["type"] != "input"
        ]
        inputs = [int(k) for k in top["input_keys"]]
        outputs = [int(k) for k in top["output_keys"]]
    except NetJSONError:
        raise
    except (KeyError, TypeError, ValueError) as e:
        raise NetJSONError(f"{where}: not a neat-python network export ({e!r})") from None
    return kind(inputs, outputs, evals)


def load_net(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """The network in a ``winner.json`` file and its metadata (fitness, generation)."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except (OSError, ValueError) as e:
        raise NetJSONError(f"{p} cannot be read: {e}") from None
    return net_from_json(data, str(p)), dict(data.get("metadata") or {})
