"""The parts of :func:`ocp.figures.animate.animate`, one concept each.

* :mod:`~ocp.figures.animation.geometry`: :class:`Strike` (what is drawn), joint and point-mass
  positions, the hand speed, :func:`fit_lengths`;
* :mod:`~ocp.figures.animation.load`: :func:`load_strike` from a trajectory or a trajectory CSV
  (the chain from metadata beside it, or fitted);
* :mod:`~ocp.figures.animation.frames`: frame timing (:func:`frame_times`) and layout
  (:func:`frame_layout`);
* :mod:`~ocp.figures.animation.render`: the renderer (an Agg figure, blitted);
* :mod:`~ocp.figures.animation.sinks`: the GIF (Pillow) and MP4 (ffmpeg) writers, atomic.

Every public name is importable from :mod:`ocp.figures.animate`.
"""
