"""Tracking real running: ``GaitRunTorque-v1``, ``GaitRunMTG-v1``.

The gait tracking envs (:mod:`mtg_envs.envs.gait_track`: same actions, observation,
reward, termination and info) on OpenSim's Hamner 2010 running example: subject02's
first right running cycle (heel strike to heel strike, with flight phases; treadmill,
belt speed detected from the pelvis and feet), the library's own inverse dynamics as the
torque reference (the trial has no ID file), and subject02's planar HAT model converted
from its scaled .osim on first use (:func:`mtg_envs.models.example_model`; arms welded
into the torso). The data: ``mtg-envs data fetch --dataset subject02-running``, or
``MTG_ENVS_DATA`` naming subject01's folder with ``opensim-hamner2010-running`` beside it.

Every kwarg of the gait envs applies; ``xml_file`` and ``trial`` default to subject02's.
The MTG env's default MTG parameters are still the thesis' Table 3 (walking, another
subject): pass ``mtg_params`` (e.g. a table fitted with ``mtg-envs fit-mtg --trial ...``).
"""

from __future__ import annotations

from .gait_track import GaitTrackMTGEnv, GaitTrackTorqueEnv

DATASET = "subject02-running"


def _running_defaults(kwargs: dict, kind: str) -> dict:
    from ..data import subject02_running_trial
    from ..models import example_model

    if kwargs.get("xml_file") is None:
        kwargs["xml_file"] = example_model(DATASET, kind)
    if kwargs.get("trial") is None:
        kwargs["trial"] = subject02_running_trial().gait_cycle(kwargs.get("cycle_body",
                                                                          "calcn_r"))
    return kwargs


class GaitRunTorqueEnv(GaitTrackTorqueEnv):
    """Torque-driven tracking of subject02's running cycle (see the module docstring)."""

    dataset = DATASET

    def __init__(self, **kwargs):
        super().__init__(**_running_defaults(kwargs, "torque"))


class GaitRunMTGEnv(GaitTrackMTGEnv):
    """MTG-driven tracking of subject02's running cycle (see the module docstring)."""

    dataset = DATASET

    def __init__(self, **kwargs):
        super().__init__(**_running_defaults(kwargs, "mtg"))
