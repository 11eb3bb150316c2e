"""The sensor capsules: their physics (fall, impact, burial, grasp,
coupling and breakout) and the SensorCapsules system of a mission."""
