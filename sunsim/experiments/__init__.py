"""Experiments that drive the pipeline: ablation sweeps (:mod:`~.sweep`, :mod:`~.sweep_run`,
:mod:`~.sweep_figures`), datasets of many scenes (:mod:`~.dataset`; both on the executors of
:mod:`~.executors`), the scene-1 calibration (:mod:`~.calibration`) and the v2e-style toy
comparison (:mod:`~.v2e_style`). They run :mod:`sunsim.pipeline`, measure with
:mod:`sunsim.analysis` and judge with :mod:`sunsim.validation`.
"""
