"""A small vision diagram: ground, capsule, optional distractors, the vehicle and its camera.

Used by the tests, the benchmarks, the figures and the notebook. The vehicle state and the
capsule position are inputs that are fixed in the context, so one built diagram renders
any number of poses.

    bed = MakeVisionTestbed()
    rgb = bed.render(state_from_pose(z=2.0), capsule_xy=(0.3, -0.2))
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_quad.vision.camera import AddEyeInHandCamera, AddVtkRenderer, HandCameraConfig, vtk_params
from drake_quad.vision.capsule_vision import CapsuleVision
from drake_quad.vision.capsule_geometry import CapsuleGeometry, CapsuleShape
from drake_quad.vision.scene import AddDistractors, AddGround, VehicleGeometry, X_WB_from_state


@dataclasses.dataclass
class VisionTestbed:
    """Handles to a built vision diagram and its context."""

    diagram: object
    context: object
    scene_graph: object
    vehicle: VehicleGeometry
    capsule: CapsuleGeometry
    cameras: dict  # name -> RgbdSensor (one per renderer / lighting)
    camera_config: HandCameraConfig
    capsule_shape: CapsuleShape
    vision: CapsuleVision | None = None
    state_source: object | None = None

    def set_state(self, state) -> None:
        s = np.asarray(state, dtype=float)
        if self.state_source is not None:
            self.state_source.get_mutable_source_value(
                self.state_source.GetMyMutableContextFromRoot(self.context)).SetFromVector(s)
        else:
            self.vehicle.get_input_port(0).FixValue(
                self.vehicle.GetMyMutableContextFromRoot(self.context), s)

    def set_capsule(self, xy, z: float = 0.0) -> None:
        self.capsule.get_input_port(0).FixValue(
            self.capsule.GetMyMutableContextFromRoot(self.context), [xy[0], xy[1], z])

    def render(self, state=None, capsule_xy=None, *, camera: str = "main") -> np.ndarray:
        """RGB uint8 (H, W, 3) copy of the camera's colour image at the given state/capsule."""
        if state is not None:
            self.set_state(state)
        if capsule_xy is not None:
            self.set_capsule(capsule_xy)
        sensor = self.cameras[camera]
        image = sensor.color_image_output_port().Eval(sensor.GetMyContextFromRoot(self.context))
        return np.array(image.data[:, :, :3], copy=True)

    def X_WC(self, state):
        return X_WB_from_state(state) @ self.camera_config.X_BC


def MakeVisionTestbed(*, capsule_xy=(0.0, 0.0), red_xy=None, green_xy=None,
                      camera: HandCameraConfig = HandCameraConfig(),
                      capsule_shape: CapsuleShape = CapsuleShape(),
                      extra_lightings: dict | None = None,
                      with_vision: bool = False, vision_kwargs: dict | None = None
                      ) -> VisionTestbed:
    """Builds the diagram.

    ``extra_lightings``: name -> list of LightParameter; each adds a renderer with those
    lights and a second camera at the same mount (``bed.render(camera=name)``).
    ``with_vision``: also add CapsuleVision, fed by a ConstantVectorSource for the state
    (change it with ``bed.set_state``) and the main camera.
    """
    builder = DiagramBuilder()
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    AddVtkRenderer(scene_graph, camera.renderer_name)
    AddGround(scene_graph)
    if red_xy is not None or green_xy is not None:
        AddDistractors(scene_graph, red_xy=red_xy, green_xy=green_xy)
    capsule = CapsuleGeometry.AddToBuilder(builder, scene_graph, position=(*capsule_xy, 0.0),
                                           shape=capsule_shape)
    state_source = None
    state_port = None
    if with_vision:
        state_source = builder.AddNamedSystem("vehicle_state", ConstantVectorSource(np.zeros(12)))
        state_port = state_source.get_output_port()
    vehicle = VehicleGeometry.AddToBuilder(builder, scene_graph, state_port)
    cameras = {"main": AddEyeInHandCamera(builder, scene_graph, vehicle.body_frame_id, camera)}
    for name, lights in (extra_lightings or {}).items():
        cfg = dataclasses.replace(camera, renderer_name=f"vtk_{name}")
        AddVtkRenderer(scene_graph, cfg.renderer_name, params=vtk_params(lights=lights))
        cameras[name] = AddEyeInHandCamera(builder, scene_graph, vehicle.body_frame_id, cfg,
                                           name=f"camera_{name}")
    vision = None
    if with_vision:
        vision = CapsuleVision.AddToBuilder(builder, sensor=cameras["main"], state_port=state_port,
                                            camera=camera, capsule=capsule_shape,
                                            **(vision_kwargs or {}))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    bed = VisionTestbed(diagram=diagram, context=context, scene_graph=scene_graph, vehicle=vehicle,
                        capsule=capsule, cameras=cameras, camera_config=camera,
                        capsule_shape=capsule_shape, vision=vision, state_source=state_source)
    bed.set_capsule(capsule_xy)
    return bed


__all__ = ["MakeVisionTestbed", "VisionTestbed"]
