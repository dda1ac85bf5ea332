"""vib_smoother_ros: swing-free velocity commands for cranes, slung loads and flexible links.

Layers, in the direction of dependence (``test/test_architecture.py`` enforces it):

* :mod:`vib_smoother_ros.shaping` -- shapers, smoothers, discretiser, analysis, streaming engine
  (numpy and scipy only);
* :mod:`vib_smoother_ros.plants` -- simulated plants and swing metrics (numpy and scipy only);
* :mod:`vib_smoother_ros.cli` -- the ``vib-smoother`` command line (no ROS);
* :mod:`vib_smoother_ros.nodes` -- the rclpy adapters, the only place that imports ROS.
"""
