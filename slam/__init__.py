"""CuikSLAM: online SLAM as a kinematic problem (the paper's algorithm).

``scenario`` reads and writes ``kind = "slam"`` files, ``datasets`` reads pose graphs
(2-D g2o, TORO, GTSAM's text formats) into the same scenarios, ``simulate`` makes them
with ground truth, ``online`` runs them step by step on the kinematic graph,
``enclosure`` turns contracted links into pose boxes, ``plot`` draws them and
``cli`` is the command line.
"""
