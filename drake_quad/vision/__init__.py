"""Vision (thesis 5.4): rendered eye-in-hand camera, calibration, cap detection, projection.

- :mod:`~drake_quad.vision.scene`       -- SceneGraph geometry: ground, vehicle, distractors
  (``VehicleGeometry``, ``AddGround`` ...)
- :mod:`~drake_quad.vision.capsule_geometry` -- the sensor capsule (``CapsuleShape``,
  ``CapsuleGeometry``)
- :mod:`~drake_quad.vision.camera`      -- ``HandCameraConfig``, ``AddEyeInHandCamera`` (RgbdSensor +
  RenderEngineVtk or RenderEngineGl), ``camera_intrinsics``
- :mod:`~drake_quad.vision.display`     -- the X server RenderEngineGl needs (Xvfb)
- :mod:`~drake_quad.vision.calibration` -- checkerboard views + OpenCV calibration (5.4.2)
- :mod:`~drake_quad.vision.detection`   -- ``detect_capsule`` (5.4.4.1)
- :mod:`~drake_quad.vision.projection`  -- pixel <-> world (Eq 5.2-5.7), attitude compensated
- :mod:`~drake_quad.vision.capsule_vision` -- the ``CapsuleVision`` LeafSystem (5.4.5)
- :mod:`~drake_quad.vision.testbed`     -- a small rendered diagram for tests and figures
- ``benchmarks`` / ``reproduce``         -- hooks for ``drake-quad bench`` / ``reproduce``

OpenCV is imported inside the functions that use it.
"""
