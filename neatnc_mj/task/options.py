"""The simulator options a run was made with, read from its stored spec: one owner, so an
episode replayed, evaluated or rendered senses what the run sensed."""

from __future__ import annotations

from typing import Any


def sensing_options(spec: dict[str, Any]) -> dict[str, Any]:
    """The sensing options a run was made with (``cells``, ``radar_range``), the perturbations
    it trained under, and its ``fitness`` where it is not the paper's."""
    out = {"cells": spec["cells"], "radar_range": float(spec["radar_range"])}
    out |= {"perturb": spec["perturb"]} if spec.get("perturb") else {}
    return out | ({"fitness": spec["fitness"]} if spec.get("fitness", "paper") != "paper" else {})


def sim_options(spec: dict[str, Any]) -> dict[str, Any]:
    """The simulator options a run was made with (its sensing and ``motion``)."""
    return {**sensing_options(spec), "motion": spec.get("motion", "physics")}
