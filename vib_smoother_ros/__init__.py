"""vib_smoother_ros: swing-free velocity commands for cranes, slung loads and flexible links.

Layers, lowest first; a module imports only from its own layer or a lower one
(``test/test_architecture.py`` enforces the order, README "Layout" describes each):
``types``, ``params``, ``params_file``, ``shaping`` (shapers, smoothers, discretiser, analysis),
``plants`` (simulated plants, swing metrics), ``engine`` (the streaming smoother and its one
driver), ``codec``, ``messages``, ``plots``, ``bags``, ``cli`` (the ``vib-smoother`` command line,
no ROS) and ``nodes`` (the rclpy adapters, the only place that imports ROS).
"""
