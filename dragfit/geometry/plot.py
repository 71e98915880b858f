"""A picture of the segmented arm (Fig. 3): the surface coloured by segment."""

from __future__ import annotations

import numpy as np

from dragfit.geometry.arm import BASE, SegmentedArm


def plot_arm(arm: SegmentedArm, ax=None, cmap: str = "tab10"):
    """Return the matplotlib 3-D axes with the arm's faces coloured by segment label.

    arm : SegmentedArm
        The arm to draw; lengths shown in mm.
    ax : mpl_toolkits.mplot3d.Axes3D, optional
        Axes to draw into; a new figure when omitted.
    """
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if ax is None:
        ax = plt.figure(figsize=(8, 4.5)).add_subplot(projection="3d")
    colours = plt.get_cmap(cmap)
    labels = arm.face_segment
    face_colours = np.array([(0.5, 0.5, 0.5, 1.0) if k == BASE else colours((k - 1) % 10) for k in labels])
    # simple Lambert shading toward a light over the viewer's shoulder keeps the suckers visible
    light = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    shade = 0.55 + 0.45 * np.clip(arm.mesh.face_normals @ light, 0, 1)
    face_colours[:, :3] *= shade[:, None]
    ax.add_collection3d(Poly3DCollection(arm.mesh.triangles * 1e3, facecolors=face_colours, linewidths=0))
    lo, hi = arm.mesh.bounds * 1e3
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2
    for axis, c in zip("xyz", centre):
        getattr(ax, f"set_{axis}lim")(c - half, c + half)
        getattr(ax, f"set_{axis}label")(f"{axis} [mm]")
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=35, azim=-60)
    ax.set_title(f"{arm.configuration}: segments 1-{arm.params.n_segments}, base grey")
    return ax
