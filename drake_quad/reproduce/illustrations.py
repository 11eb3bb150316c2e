"""The thesis's illustrations that the project can draw from its own
models, each checked by a number:

- Fig 4.2: the vehicle resting on its skids, rendered side-on; the skid
  height h_lz is measured in the render's label image;
- Fig 4.5: Hermite-Simpson transcription on the altitude problem of Fig
  6.60: the knots, the midpoints and the input at both, with the dynamics'
  defect at every midpoint;
- Fig 5.13: the pinhole model of the eye-in-hand camera over the cap,
  drawn with the camera's true intrinsics.
"""

from __future__ import annotations

import pathlib

import numpy as np

from drake_quad.reproduce.claim import register
from drake_quad.reproduce.figure_catalog import figure_phrase
from drake_quad.reproduce.rules import Bound, Rule, ThesisPhrase

# [m] the camera's distance from the vehicle (the third-person camera's 45 deg
# view: 1.5 mm per pixel there).
SIDE_DISTANCE = 1.1

SKID = register("illustration_4.2", Rule(
    ThesisPhrase("In this work, $h_{Lz} = 0.15\\text{m}$", "4.3.3", 1470),
    agree=(Bound("skid_height_error_px", "<=", 1.0, "px"),),
    interval="the render's label and depth images: the lowest visible "
             "point of the vehicle resting with its body origin at h_lz",
    why="one pixel: 1.5 mm at 1.1 m with the 45 deg, 600 px view"))
KNOTS = register("illustration_4.5", Rule(
    ThesisPhrase("Interval points between knot points are also introduced",
                 "4.4.5", 1610),
    agree=(Bound("max_midpoint_defect", "<=", 1e-6),),
    interval="every midpoint of the altitude optimum of Fig 6.60",
    why="|x'(t_c) - f(x_c, u_c)| relative to max |f|: the collocation "
        "constraint, met to the solver's tolerance"))
PINHOLE = register("illustration_5.13", Rule(
    figure_phrase("5.13"),
    agree=(Bound("projection_difference_px", "<=", 1e-9, "px"),),
    interval="the cap's centre drawn through the pinhole",
    why="the drawing's u = f X/Z + c against vision.projection's "
        "world_to_pixel (rounding)"))


def fig_4_2(out: pathlib.Path) -> dict:
    import cv2

    from drake_quad.plants.parameters import QuadrotorParams
    from drake_quad.reproduce import scene_views as sv
    from drake_quad.vision.camera import camera_intrinsics
    from drake_quad.vision.scene import state_from_pose
    skid = QuadrotorParams().skid_height
    v = sv.MakeSceneViews(eye=(0.5, -SIDE_DISTANCE, 0.6),
                          target=(0.0, 0.0, 0.08), capsule_xyz=(5.0, 5.0, 0))
    v.set(state_from_pose(z=skid), (5.0, 5.0, 0.0))
    img = v.world_view()
    pts = v.vehicle_points_W()
    # The skids' bottom: the lowest visible point of the vehicle.
    bottom = float(np.min(pts[:, 2])) if len(pts) else float("nan")
    measured = skid - bottom
    K = camera_intrinsics(v.world_config)
    metres_per_px = SIDE_DISTANCE / K[1, 1]
    top_px = v.project([0.3, -0.25, skid])[0]
    low_px = v.project([0.3, -0.25, bottom])[0]
    out_img = img.copy()
    a = (int(round(top_px[0])), int(round(top_px[1])))
    b = (int(round(low_px[0])), int(round(low_px[1])))
    cv2.arrowedLine(out_img, a, b, (255, 230, 0), 2, tipLength=0.08)
    cv2.arrowedLine(out_img, b, a, (255, 230, 0), 2, tipLength=0.08)
    cv2.putText(out_img, f"h_lz = {measured:.3f} m", (a[0] + 10, (a[1] + b[1])
                // 2), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (255, 230, 0), 2,
                cv2.LINE_AA)
    path = out / "fig4_2_skid_height.png"
    cv2.imwrite(str(path), cv2.cvtColor(out_img, cv2.COLOR_RGB2BGR))
    return dict(
        figure="Fig 4.2", file="chapter4/fig4_2_skid_height.png",
        rule=SKID, values={"skid_height_error_px": abs(measured - skid)
                           / metres_per_px},
        claim="the vehicle on landing skids of height h_lz = 0.15 m",
        check=f"render of the vehicle resting at z = {skid} m: its lowest "
              f"visible point (label and depth images) at z = {bottom:.4f} "
              f"m, so h_lz = {measured:.4f} m (QuadrotorParams.skid_height "
              f"{skid} m)",
        phrase=figure_phrase("4.2"))


def fig_4_5(out: pathlib.Path, quick: bool) -> dict:
    import matplotlib.pyplot as plt

    from drake_quad.planning.dynamics import channel_dynamics
    from drake_quad.plants.quadrotor import PlantConfig
    from drake_quad.reproduce.trajopt_figures import solutions
    r = solutions(quick)["altitude"]
    cfg = PlantConfig(model="A", ground_contact=False)
    t = np.asarray(r.knot_times)
    tc = 0.5 * (t[:-1] + t[1:])
    xs, us = r.state_trajectory, r.input_trajectory
    dxs = xs.derivative(1)
    f = np.array([channel_dynamics("altitude", xs.value(ti).ravel(),
                                   us.value(ti).ravel(), cfg) for ti in tc])
    d = np.array([dxs.value(ti).ravel() for ti in tc])
    fk = np.array([channel_dynamics("altitude", x, u, cfg) for x, u in zip(
        r.knot_states.T, r.knot_inputs.T)])
    defect = float(np.max(np.abs(d - f)) / np.max(np.abs(fk)))
    tt = np.linspace(t[0], t[-1], 600)
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    ax[0].plot(tt, [xs.value(ti)[0, 0] for ti in tt], lw=1, color="0.4",
               label="cubic Hermite state")
    ax[0].plot(t, r.knot_states[0], "o", ms=4, label="knots x_k")
    ax[0].plot(tc, [xs.value(ti)[0, 0] for ti in tc], "x", ms=5,
               label="midpoints x_{k+1/2} (collocation)")
    ax[0].set_ylabel("z [m]")
    ax[1].plot(tt, [us.value(ti)[0, 0] for ti in tt], lw=1, color="0.4",
               label="input (first-order hold)")
    ax[1].plot(t, r.knot_inputs[0], "o", ms=4, label="u_k")
    ax[1].plot(tc, [us.value(ti)[0, 0] for ti in tc], "x", ms=5,
               label="u_{k+1/2}")
    ax[1].set_ylabel("U1 [N]")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.legend(fontsize=7)
        a.grid(True, alpha=0.3)
    fig.suptitle(f"Transcription: Hermite-Simpson, {r.num_segments} "
                 "segments (altitude of Fig 6.60)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "fig4_5_transcription.png", dpi=110)
    plt.close(fig)
    return dict(
        figure="Fig 4.5", file="chapter4/fig4_5_transcription.png",
        rule=KNOTS, values={"max_midpoint_defect": defect},
        claim="knots and midpoints: the dynamics collocated at each "
              "segment's midpoint (Hermite-Simpson)",
        check=f"{len(t)} knots, {len(tc)} midpoints; max |x'(t_c) - f(x_c, "
              f"u_c)| / max |f| = {defect:.1e}",
        phrase=figure_phrase("4.5"))


def fig_5_13(out: pathlib.Path) -> dict:
    import matplotlib.pyplot as plt

    from drake_quad.vision.camera import HandCameraConfig, camera_intrinsics
    from drake_quad.vision.projection import world_to_pixel
    from drake_quad.vision.scene import X_WB_from_state, state_from_pose
    cam = HandCameraConfig()
    K = camera_intrinsics(cam)
    height = 1.2
    X_WC = X_WB_from_state(state_from_pose(z=height)) @ cam.X_BC
    p_W = np.array([0.18, 0.0, 0.0])
    p_C = X_WC.inverse().multiply(p_W)
    u = K[0, 0] * p_C[0] / p_C[2] + K[0, 2]
    v = K[1, 1] * p_C[1] / p_C[2] + K[1, 2]
    u_ref = world_to_pixel(p_W, X_WC, K)
    diff = float(np.max(np.abs(np.array([u, v]) - np.asarray(u_ref)[:2])))
    f_m = 0.2          # drawn focal length [m] (schematic scale)
    Z = p_C[2]
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    apex = np.array([0.0, height + cam.p_BC[2]])
    ax.plot([-0.6, 0.6], [0, 0], color="0.5", lw=2)
    ax.plot([apex[0]], [apex[1]], "ko")
    ax.annotate("optical centre C", apex, (0.05, apex[1] + 0.05), fontsize=8)
    plane_y = apex[1] + f_m
    ax.plot([-0.35, 0.35], [plane_y, plane_y], "b-", lw=1)
    ax.text(0.36, plane_y, "image plane (f)", fontsize=8, va="center")
    ax.plot([p_W[0], apex[0] - f_m * p_C[0] / Z], [0.0, plane_y], "r--",
            lw=1)
    ax.plot([p_W[0]], [0.0], "bs")
    ax.annotate(f"cap (X = {p_W[0]:.2f} m)", (p_W[0], 0.0), (p_W[0] + 0.03,
                0.08), fontsize=8)
    ax.annotate("Z", (-0.05, apex[1] / 2), fontsize=9)
    ax.plot([0, 0], [0, apex[1]], "k:", lw=1)
    ax.set_aspect("equal")
    ax.set_title(f"Pinhole model: u = f_x X/Z + c_x = {u:.1f} px (f_x = "
                 f"{K[0, 0]:.1f} px, c_x = {K[0, 2]:.1f} px, Z = {Z:.2f} m)",
                 fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("height [m]")
    fig.tight_layout()
    fig.savefig(out / "fig5_13_pinhole.png", dpi=110)
    plt.close(fig)
    return dict(
        figure="Fig 5.13", file="chapter5/fig5_13_pinhole.png",
        rule=PINHOLE, values={"projection_difference_px": diff},
        claim="the eye-in-hand camera as a pinhole (Eq 5.2)",
        check=f"cap centre at ({u:.2f}, {v:.2f}) px by u = f X/Z + c; "
              f"vision.projection.world_to_pixel gives ({u_ref[0]:.2f}, "
              f"{u_ref[1]:.2f}) px",
        phrase=figure_phrase("5.13"))


def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    out_dir = pathlib.Path(out_dir)
    for d in ("chapter4", "chapter5"):
        (out_dir / d).mkdir(parents=True, exist_ok=True)
    return [fig_4_2(out_dir / "chapter4"), fig_4_5(out_dir / "chapter4",
                                                   quick),
            fig_5_13(out_dir / "chapter5")]
