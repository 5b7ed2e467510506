"""3D views of a run or a robot: a video replayed from a run's log (:mod:`armdyn.viz.video`)
and a browser view served by viser (:mod:`armdyn.viz.view`). Both are optional extras
(``armdyn[video]``, ``armdyn[view]``), imported when used."""
