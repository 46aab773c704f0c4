"""``report.html``: the transfer animated, its contact loads over time and the verification verdict, in one offline page.

* ``scene``: per-frame 2-D geometry in the patient plane (stick figure, robot torso and arms, pad
  silhouettes, contact points and forces, bed and chair) as arrays;
* ``curves``: peak pressure (with the model's band) and friction utilization over time;
* ``html``: the plotly figure (animation frames that move the scene and the time markers on the
  curves together, one slider) and the page around it; ``write_report`` writes it atomically.
"""

from transfer_planner.report.curves import LoadCurves, PeakPressure, load_curves
from transfer_planner.report.html import build_figure, report_html, write_report
from transfer_planner.report.scene import Scene, build_scene, frame_indices, pad_silhouette, to_patient_plane

__all__ = ["LoadCurves", "PeakPressure", "Scene", "build_figure", "build_scene", "frame_indices", "load_curves",
           "pad_silhouette", "report_html", "to_patient_plane", "write_report"]
