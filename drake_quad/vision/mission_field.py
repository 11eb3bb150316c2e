"""The survey field of a mission: one call that adds the ground, clutter and lights, and
returns what the capsule geometries and CapsuleVision need (burial, image effects).

The capsules are dropped from ``release_height``: the impact energy is taken as
E = m g h (drag neglected: 0.2 kg from 3 m gives 5.9 J; mission/capsules/sensor_capsules.py records the
simulated 5.8 J), each capsule's burial is drawn from it (field.draw_burial, seeded by the
mission's seed) and CapsuleVision projects onto the cap plane lowered by the depth expected
at the geometric-mean soil resistance (it does not know the soil).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_quad.vision.field import FieldConfig, burial_depth, draw_burial, validate_field
from drake_quad.vision.optics import ImageEffects
from drake_quad.vision.terrain import AddField, FieldLayout


@dataclasses.dataclass
class MissionField:
    """``burials[i]`` for capsule i (None on the flat field); ``vision_kwargs`` for
    CapsuleVision (image effects, noise seed, expected burial depth)."""

    layout: FieldLayout
    burials: list
    vision_kwargs: dict

    def burial(self, i: int):
        return self.burials[i] if self.burials else None


def mission_burials(field: FieldConfig, *, seed: int, n_capsules: int,
                    release_height: float, capsule_mass: float, gravity: float,
                    body_radius: float, body_length: float) -> list:
    """How each of a mission's capsules rests in the soil of a realistic ``field``
    (field.draw_burial from the drop's impact energy m g h; [] for the flat field): the
    draws :func:`AddMissionField` gives the capsule geometry, and the capsules' lean."""
    if not field.realistic:
        return []
    rng = np.random.default_rng([field.seed, 2, int(seed)])
    energy = capsule_mass * gravity * release_height
    return [draw_burial(field, rng, impact_energy=energy, body_radius=body_radius,
                        body_length=body_length) for _ in range(n_capsules)]


def AddMissionField(scene_graph, field: FieldConfig, *, seed: int, base, cap_sites,
                    n_capsules: int, release_height: float, capsule_mass: float,
                    body_radius: float, body_length: float, gravity: float = 9.81,
                    cache_dir=None) -> MissionField:
    """Adds the field around the base and the cap sites (survey points, ground capsules)."""
    validate_field(field, "mission.field")
    sites = [tuple(base)] + [tuple(p) for p in cap_sites]
    layout = AddField(scene_graph, field, sites=sites, cap_sites=[tuple(p) for p in cap_sites],
                      cache_dir=cache_dir, layout_seed=seed)
    if not field.realistic:
        return MissionField(layout=layout, burials=[], vision_kwargs={})
    energy = capsule_mass * gravity * release_height
    burials = mission_burials(field, seed=seed, n_capsules=n_capsules,
                              release_height=release_height, capsule_mass=capsule_mass,
                              gravity=gravity, body_radius=body_radius,
                              body_length=body_length)
    q_mid = math.sqrt(field.soil_resistance[0] * field.soil_resistance[1])
    expected = min(burial_depth(energy, q_mid, body_radius), 0.8 * body_length)
    return MissionField(layout=layout, burials=burials, vision_kwargs=dict(
        effects=ImageEffects.from_field(field), seed=int(seed), burial_depth=expected))


__all__ = ["AddMissionField", "MissionField", "mission_burials"]
