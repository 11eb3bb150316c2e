"""A geometry at rest drawn as anchored geometry: what keeps a camera's shadow map baked.

RenderEngineVtk bakes the sun's shadow map again whenever any of its props was modified,
and every geometry on a moving frame is modified at each render (SceneGraph updates the
pose of every dynamic geometry whenever any pose input changed: the vehicle's pose
changes every frame). A body at rest on the ground therefore costs a full shadow-map
pass per frame (about half of a 512x512 frame of the realistic field, 1024 px map) unless
its geometry is anchored (registered on the world frame: never pose-updated).

:func:`anchor_frame` swaps a frame's perceived geometry for anchored copies at a given
pose in a SceneGraph *context* (Drake's context-side geometry API: ``RegisterGeometry``
on the world frame, ``RemoveRole``), :func:`release_frame` swaps back. The record of the
swap is the context's geometry itself (the copies, named ``<geometry>@rest``), so two
contexts of one diagram never share it. The model (``scene_graph.model_inspector()``)
keeps the frame's geometry and its perception properties: releasing restores them.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import GeometryInstance, PerceptionProperties, Role

REST_SUFFIX = "@rest"


def _perceived(scene_graph, frame_id) -> list:
    """The geometry ids the model gives ``frame_id`` with the perception role."""
    return list(scene_graph.model_inspector().GetGeometries(frame_id, Role.kPerception))


def anchored_copies(scene_graph, sg_context, frame_id) -> list:
    """(copy id, X_WG) of each anchored copy of ``frame_id``'s geometry in the context
    (empty: the frame's own geometry is perceived)."""
    inspector = scene_graph.get_query_output_port().Eval(sg_context).inspector()
    model = scene_graph.model_inspector()
    world = scene_graph.world_frame_id()
    out = []
    for gid in _perceived(scene_graph, frame_id):
        if inspector.GetPerceptionProperties(gid) is not None:
            continue
        name = model.GetName(gid) + REST_SUFFIX
        copy = inspector.GetGeometryIdByName(world, Role.kPerception, name)
        out.append((copy, inspector.GetPoseInFrame(copy)))
    return out


def is_anchored(scene_graph, sg_context, frame_id) -> bool:
    """Whether ``frame_id``'s perceived geometry is swapped for anchored copies."""
    gids = _perceived(scene_graph, frame_id)
    if not gids:
        return False
    inspector = scene_graph.get_query_output_port().Eval(sg_context).inspector()
    return inspector.GetPerceptionProperties(gids[0]) is None


def anchor_frame(scene_graph, sg_context, source_id, frame_id, X_WF) -> None:
    """In ``sg_context``: anchored copies of ``frame_id``'s perceived geometry at the frame
    pose ``X_WF`` (same shape, pose in F and perception properties), and the frame's own
    geometry without its perception role. Its other roles (illustration) stay."""
    model = scene_graph.model_inspector()
    world = scene_graph.world_frame_id()
    for gid in _perceived(scene_graph, frame_id):
        copy = scene_graph.RegisterGeometry(
            sg_context, source_id, world, GeometryInstance(
                X_WF @ model.GetPoseInFrame(gid), model.GetShape(gid),
                model.GetName(gid) + REST_SUFFIX))
        scene_graph.AssignRole(sg_context, source_id, copy,
                               PerceptionProperties(model.GetPerceptionProperties(gid)))
        scene_graph.RemoveRole(sg_context, source_id, gid, Role.kPerception)


def release_frame(scene_graph, sg_context, source_id, frame_id) -> None:
    """Undoes :func:`anchor_frame` in ``sg_context``: the copies go, the frame's geometry
    gets its perception properties (the model's) back."""
    model = scene_graph.model_inspector()
    for copy, _ in anchored_copies(scene_graph, sg_context, frame_id):
        scene_graph.RemoveGeometry(sg_context, source_id, copy)
    for gid in _perceived(scene_graph, frame_id):
        scene_graph.AssignRole(sg_context, source_id, gid,
                               PerceptionProperties(model.GetPerceptionProperties(gid)))


def anchored_at(scene_graph, sg_context, frame_id, X_WF, tol: float = 1e-9) -> bool:
    """Whether the frame's geometry is anchored at the frame pose ``X_WF`` (within
    ``tol`` in every entry of X_WG)."""
    model = scene_graph.model_inspector()
    copies = anchored_copies(scene_graph, sg_context, frame_id)
    if not copies:
        return False
    gids = _perceived(scene_graph, frame_id)
    return all(np.allclose((X_WF @ model.GetPoseInFrame(gid)).GetAsMatrix34(),
                           X.GetAsMatrix34(), rtol=0.0, atol=tol)
               for gid, (_, X) in zip(gids, copies))


__all__ = ["REST_SUFFIX", "anchor_frame", "anchored_at", "anchored_copies", "is_anchored",
           "release_frame"]
