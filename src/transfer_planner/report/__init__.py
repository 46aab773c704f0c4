"""``report.html``: the transfer animated, its contact loads over time and the verification verdict, in one offline page.

* ``scene``: per-frame 2-D geometry in the patient plane (stick figure, robot torso and arms, pad
  silhouettes, contact points and forces, bed and chair) as arrays;
* ``curves``: peak pressure (with the model's band) and friction utilization over time;
* ``html``: the plotly figure (animation frames that move the scene and the time markers on the
  curves together, one slider) and the page around it; ``write_report`` writes it atomically.
"""

from transfer_planner._lazy import lazy_exports

_EXPORTS = {
    "LoadCurves": "curves",
    "PeakPressure": "curves",
    "load_curves": "curves",
    "build_figure": "html",
    "report_html": "html",
    "write_report": "html",
    "Scene": "scene",
    "build_scene": "scene",
    "frame_indices": "scene",
    "pad_silhouette": "scene",
    "to_patient_plane": "scene",
}
"""Public name -> the submodule that defines it (imported on first use: ``_lazy.lazy_exports``)."""


__all__ = ["LoadCurves", "PeakPressure", "Scene", "build_figure", "build_scene", "frame_indices", "load_curves",
           "pad_silhouette", "report_html", "to_patient_plane", "write_report"]

__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
