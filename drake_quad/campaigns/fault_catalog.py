"""The deterministic fault scenarios of ``kind: faults`` (diagrams/mc_mission_faults.yaml).

Each fault is data: a YAML overlay of the mission scenario (``mission.faults``
and friends, :class:`~drake_quad.mission.scenario.FaultSection`), merged onto
the base mission by the typed loader, and the safe mode it must end in.
Timed faults start at a supervisor mode (``start_mode``) in the run itself.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Fault:
    description: str
    # DONE or ABORTED (the safe modes).
    expected_final_mode: str
    # Mission-scenario YAML overlay (field -> value, nested as in the file).
    changes: dict


FAULTS = {
    "capsule_absent": Fault(
        "retrieval with no capsule on the ground: search, then abort to base",
        "ABORTED", {"deploy": False, "faults": {"ground_capsules": []}}),
    "landed_beside_capsule": Fault(
        "descent set-point 0.3 m beside the capsule (outside the 0.12 m zone"
        " of reach): the grasp is refused, retries, then abort to base",
        "ABORTED", {"faults": {"descent_offset": [0.3, 0.0]}}),
    "payload_heavier": Fault(
        "capsule 2.5x heavier than declared (0.5 kg instead of 0.2 kg): the "
        "controllers keep the declared model; mission completes",
        "DONE", {"faults": {"capsule_mass_factor": 2.5}}),
    "camera_blind_temporarily": Fault(
        "camera blind for 4 s from the moment it is switched on over the "
        "stored point: the supervisor searches, finds the cap, completes",
        "DONE", {"faults": {"camera_blackout": {
            "start_mode": "HOVER_CAMERA", "delay": 0.0, "length": 4.0}}}),
    "camera_blind_permanently": Fault(
        "camera blind from the moment it is switched on: search rounds, then "
        "abort to base",
        "ABORTED", {"faults": {"camera_blackout": {
            "start_mode": "HOVER_CAMERA", "delay": 0.0}}}),
    "gust_during_descent": Fault(
        "MIL-F-8785C 1-cosine lateral gust (peak 3 m/s, 2 s) 1 s into the "
        "descent onto the capsule: lands in the zone of reach or retries; "
        "completes",
        "DONE", {"faults": {"gust": {
            "start_mode": "DESCEND", "delay": 1.0, "length": 2.0,
            "peak_speed": 3.0, "direction": [0.0, 1.0, 0.0]}}}),
    "one_rotor_limited": Fault(
        "rotor 1 limited to 75 % of its maximum speed (525 rad/s, above the "
        "404 rad/s hover speed with the capsule): degraded but completes",
        "DONE", {"faults": {"rotor_limit_factors": [0.75, 1.0, 1.0, 1.0]}}),
}

__all__ = ["FAULTS", "Fault"]
